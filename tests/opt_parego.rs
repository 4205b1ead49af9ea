#![allow(clippy::unwrap_used, clippy::expect_used)]
//! ParEGO on ZDT1 (6 variables, both minimised), hypervolume w.r.t. (11, 11).

use flik::eval::benchmarks::functions::{zdt1, ZDT1_HV_REF11};
use flik::opt::{default_spec, pareto, run_loop, Outcome, Parego, Problem};
use flik::spec::{OptimizerKind, Sense};

fn hypervolume_after(seed: u64, trials: usize) -> f64 {
    let problem = Problem::new(vec![(0.0, 1.0); 6], vec![Sense::Minimize, Sense::Minimize]);
    let spec = default_spec(OptimizerKind::Parego, 10, trials - 10);
    let mut opt = Parego::new(&spec, problem, seed).unwrap();
    let obs = run_loop(&mut opt, trials, |x| Some(zdt1(x).to_vec())).unwrap();
    let values: Vec<Vec<f64>> = obs
        .iter()
        .filter_map(|o| match &o.outcome {
            Outcome::Values(v) => Some(v.clone()),
            Outcome::Failed => None,
        })
        .collect();
    let senses = [Sense::Minimize, Sense::Minimize];
    let hv = pareto::hypervolume(&values, &senses, &[11.0, 11.0]);
    assert!((hv - opt.hypervolume(&[11.0, 11.0])).abs() < 1e-12);
    assert!(!opt.pareto_front().is_empty());
    assert!(hv <= ZDT1_HV_REF11 + 1e-9);
    hv
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    0.5 * (v[(v.len() - 1) / 2] + v[v.len() / 2])
}

/// The budget: 100 evaluations (10 initial), 10 seeds, median ≥ 116 (~30 s in the
/// dev profile, ~20 s in release).
#[test]
fn parego_zdt1_median_hypervolume() {
    let hvs: Vec<f64> = (0..10).map(|s| hypervolume_after(s, 100)).collect();
    let m = median(hvs.clone());
    eprintln!("ParEGO ZDT1 hypervolumes {hvs:?} median {m}");
    assert!(m >= 116.0, "median {m}");
}

/// Three objectives with mixed senses: the front improves on the initial design's.
#[test]
fn parego_three_mixed_objectives() {
    let senses = vec![Sense::Minimize, Sense::Maximize, Sense::Minimize];
    // Conflicting: distances to three corners, the middle one negated (to be maximised).
    let f = |x: &[f64]| {
        let d = |a: f64, b: f64| ((x[0] - a).powi(2) + (x[1] - b).powi(2)).sqrt();
        vec![d(0.0, 0.0), -d(1.0, 0.0), d(0.0, 1.0)]
    };
    let problem = Problem::new(vec![(0.0, 1.0), (0.0, 1.0)], senses.clone());
    let spec = default_spec(OptimizerKind::Parego, 8, 22);
    let mut opt = Parego::new(&spec, problem, 3).unwrap();
    let obs = run_loop(&mut opt, 30, |x| Some(f(x))).unwrap();
    let values: Vec<Vec<f64>> = obs
        .iter()
        .map(|o| match &o.outcome {
            Outcome::Values(v) => v.clone(),
            Outcome::Failed => unreachable!(),
        })
        .collect();
    let reference = [2.0, -2.0, 2.0];
    let design_hv = pareto::hypervolume(&values[..8], &senses, &reference);
    let final_hv = opt.hypervolume(&reference);
    eprintln!("3-objective hypervolume: design {design_hv}, after 30 {final_hv}");
    assert!(final_hv > design_hv);
    assert!(opt.pareto_front().len() >= 5);
}

#[test]
fn parego_resume_is_bit_identical() {
    use flik::opt::Optimizer;
    let problem = Problem::new(vec![(0.0, 1.0); 6], vec![Sense::Minimize, Sense::Minimize]);
    let spec = default_spec(OptimizerKind::Parego, 6, 10);
    let mut first = Parego::new(&spec, problem.clone(), 8).unwrap();
    let log = run_loop(&mut first, 12, |x| Some(zdt1(x).to_vec())).unwrap();
    let next = first.ask(&[]).unwrap();
    let mut resumed = Parego::new(&spec, problem, 8).unwrap();
    for o in log {
        resumed.tell(o);
    }
    assert_eq!(resumed.weights(12), first.weights(12));
    assert_eq!(resumed.ask(&[]).unwrap(), next);
}
