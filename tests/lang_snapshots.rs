//! One insta snapshot per spec per stage (AST, checked Spec), driven by globs over specs/ and
//! examples/specs/ so a new spec is covered without new code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;

/// Rounds every number to 6 significant digits so snapshots do not pin float noise.
fn round(v: Value) -> Value {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() => {
                if f.abs() < 1e-9 || !f.is_finite() {
                    Value::from(0.0)
                } else {
                    let digits = 6 - 1 - f.abs().log10().floor() as i32;
                    let scale = 10f64.powi(digits);
                    let r = (f * scale).round() / scale;
                    serde_json::Number::from_f64(r).map_or(Value::Null, Value::Number)
                }
            }
            _ => Value::Number(n),
        },
        Value::Array(a) => Value::Array(a.into_iter().map(round).collect()),
        Value::Object(o) => Value::Object(o.into_iter().map(|(k, v)| (k, round(v))).collect()),
        other => other,
    }
}

fn snapshot_dir(base: &str, prefix: &str) {
    insta::glob!(base, "*.flik", |path| {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(path).unwrap();
        let ast = flik::syntax::parse(&name, &text).unwrap_or_else(|d| panic!("{d}"));
        insta::assert_snapshot!(format!("{prefix}_ast"), format!("{:#?}", ast.items));
        let spec = flik::check::check(&ast, &[]).unwrap_or_else(|d| panic!("{d}"));
        let json = round(serde_json::to_value(&spec).unwrap());
        insta::assert_json_snapshot!(format!("{prefix}_spec"), json);
    });
}

#[test]
fn paper_specs() {
    snapshot_dir("../specs", "paper");
}

#[test]
fn example_specs() {
    snapshot_dir("../examples/specs", "example");
}

#[test]
fn load_reads_and_checks_with_sets() {
    let (spec, _) = flik::load::load(
        std::path::Path::new("specs/walk_straight.flik"),
        &[
            "repeat=3".into(),
            "optimizer.iterations=10".into(),
            "trial=0.5".into(),
            "seed=7".into(),
        ],
    )
    .unwrap_or_else(|d| panic!("{d}"));
    let e = &spec.experiments[0];
    assert_eq!(
        (e.repeat, e.optimizer.iterations, e.trial_seconds, e.seed),
        (3, 10, 0.5, 7)
    );
    assert_eq!(e.gaits.len(), 4);
}

#[test]
fn curve_targets_lie_on_the_front_quadrant() {
    let (spec, _) = flik::load::load(std::path::Path::new("specs/curve.flik"), &[]).unwrap();
    let ctx = spec.experiments[0].context.as_ref().unwrap();
    assert_eq!(ctx.train.len(), 5);
    for (i, p) in ctx.train.iter().enumerate() {
        let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let a = p[1].atan2(p[0]).to_degrees();
        assert!((r - 40.0).abs() < 1e-9, "radius {r}");
        assert!((a - (-45.0 + 22.5 * i as f64)).abs() < 1e-9, "angle {a}");
    }
    let cmp = &spec.experiments[0].compare[0];
    let a = cmp.at[1].atan2(cmp.at[0]);
    assert!((a - std::f64::consts::PI / 16.0).abs() < 1e-12);
}
