#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Initial designs are a pure function of the seed: snapshot of each kind (rounded).

use flik::opt::design::initial_design;
use flik::spec::InitialDesign;

fn rounded(points: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    points
        .into_iter()
        .map(|p| p.into_iter().map(|v| (v * 1e6).round() / 1e6).collect())
        .collect()
}

#[test]
fn designs_snapshot() {
    let bounds = [(-5.0, 10.0), (0.0, 15.0)];
    for (name, kind) in [
        ("sobol", InitialDesign::Sobol),
        ("lhs", InitialDesign::Lhs),
        ("random", InitialDesign::Random),
    ] {
        let points = rounded(initial_design(kind, 6, &bounds, &[], 42).unwrap());
        insta::assert_json_snapshot!(format!("design_{name}"), points);
    }
}
