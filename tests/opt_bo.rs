#![allow(clippy::unwrap_used, clippy::expect_used)]
//! BO on Branin and a 4-D problem, against random search; resume determinism; failure
//! policies.

use flik::opt::bench_functions::{branin, hartmann4, BRANIN_BOUNDS, BRANIN_MIN, HARTMANN4_MIN};
use flik::opt::{build, default_spec, run_loop, Observation, Optimizer, Outcome, Problem};
use flik::spec::{FailurePolicy, OptimizerKind, Sense};

fn best_min(obs: &[Observation]) -> f64 {
    obs.iter()
        .filter_map(|o| match &o.outcome {
            Outcome::Values(v) => Some(v[0]),
            Outcome::Failed => None,
        })
        .fold(f64::INFINITY, f64::min)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn branin_regret(kind: OptimizerKind, seed: u64) -> f64 {
    let problem = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Minimize]);
    let spec = default_spec(kind, 10, 40);
    let mut opt = build(&spec, problem, seed).unwrap();
    let obs = run_loop(opt.as_mut(), 50, |x| Some(vec![branin(x)])).unwrap();
    best_min(&obs) - BRANIN_MIN
}

#[test]
fn bo_branin_median_regret_below_1e_3() {
    let regrets: Vec<f64> = (0..10).map(|s| branin_regret(OptimizerKind::Bo, s)).collect();
    let m = median(regrets.clone());
    eprintln!("BO Branin regrets {regrets:?} median {m:e}");
    assert!(m < 1e-3, "median regret {m}");
}
