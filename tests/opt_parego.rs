#![allow(clippy::unwrap_used, clippy::expect_used)]
//! ParEGO on ZDT1 (6 variables, both minimised), hypervolume w.r.t. (11, 11).

use flik::eval::benchmarks::functions::{zdt1, ZDT1_HV_REF11};
use flik::opt::{build, default_spec, pareto, run_loop, Outcome, Parego, Problem};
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

/// 2-D ZDT1 for 40 evaluations (10 initial); the third trial reports `f2 = outlier` when
/// given. The hypervolume at (1.1, 1.1) of the other trials.
fn zdt1_2d_hypervolume(kind: OptimizerKind, seed: u64, outlier: Option<f64>) -> f64 {
    let problem = Problem::new(vec![(0.0, 1.0); 2], vec![Sense::Minimize, Sense::Minimize]);
    let mut opt = build(&default_spec(kind, 10, 30), problem, seed).unwrap();
    let mut trial = 0;
    let obs = run_loop(opt.as_mut(), 40, |x| {
        trial += 1;
        let g = 1.0 + 9.0 * x[1];
        let f2 = g * (1.0 - (x[0] / g).sqrt());
        Some(vec![
            x[0],
            if trial == 3 {
                outlier.unwrap_or(f2)
            } else {
                f2
            },
        ])
    })
    .unwrap();
    let values: Vec<Vec<f64>> = obs
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != 2)
        .filter_map(|(_, o)| match &o.outcome {
            Outcome::Values(v) => Some(v.clone()),
            Outcome::Failed => None,
        })
        .collect();
    pareto::hypervolume(&values, &[Sense::Minimize, Sense::Minimize], &[1.1, 1.1])
}

/// One made-up value (f2 = 1e6 where the others lie in [0, 10]) must not stretch an
/// objective's scale so far that the front's differences vanish (`opt::warp`'s squeeze, in
/// ParEGO's normalisation and EHVI's models). Without the squeeze ParEGO's median here was
/// 0.634 (0.814 with no outlier; 0.788 with the squeeze; the composite model: 0.840 and
/// 0.804); EHVI's fell as far through the external evaluator (BENCHMARKS.md). About 15 s in the dev profile.
#[test]
fn one_huge_value_does_not_flatten_the_front() {
    for (kind, floor) in [(OptimizerKind::Parego, 0.75), (OptimizerKind::Ehvi, 0.80)] {
        let clean = median(
            (1..=5)
                .map(|s| zdt1_2d_hypervolume(kind, s, None))
                .collect(),
        );
        let hurt = median(
            (1..=5)
                .map(|s| zdt1_2d_hypervolume(kind, s, Some(1e6)))
                .collect(),
        );
        eprintln!("{kind:?}: median HV {clean:.4} clean, {hurt:.4} with one f2 = 1e6");
        assert!(
            hurt >= floor,
            "{kind:?}: {hurt:.4} with the outlier ({clean:.4} without)"
        );
    }
}

/// VLMOP2 (Fonseca–Fleming, n = 2, on [-2, 2]²: a concave front, true hypervolume 0.342113
/// at (1, 1)) for 40 evaluations (10 initial): the hypervolume of the told values.
fn vlmop2_hypervolume(model: flik::spec::ParegoModel, seed: u64) -> f64 {
    let problem = Problem::new(vec![(-2.0, 2.0); 2], vec![Sense::Minimize, Sense::Minimize]);
    let spec = flik::spec::OptimizerSpec {
        model,
        ..default_spec(OptimizerKind::Parego, 10, 30)
    };
    let mut opt = Parego::new(&spec, problem, seed).unwrap();
    let c = std::f64::consts::FRAC_1_SQRT_2;
    run_loop(&mut opt, 40, |x| {
        let d = |s: f64| (x[0] - s * c).powi(2) + (x[1] - s * c).powi(2);
        Some(vec![1.0 - (-d(1.0)).exp(), 1.0 - (-d(-1.0)).exp()])
    })
    .unwrap();
    opt.hypervolume(&[1.0, 1.0])
}

/// The default composite model (one GP per objective, `opt::scalarised`) against the
/// scalarised one (Knowles's single GP of the scalarised values) on a problem neither was
/// tuned on, 5 seeds at 40 evaluations. Measured medians: 0.3162 against 0.2746 (at 100
/// evaluations, 10 seeds: 0.3343 against 0.3215, BENCHMARKS.md).
#[test]
fn the_composite_model_beats_the_scalarised_one_on_a_concave_front() {
    use flik::spec::ParegoModel;
    let composite = median(
        (1..=5)
            .map(|s| vlmop2_hypervolume(ParegoModel::Composite, s))
            .collect(),
    );
    let scalarised = median(
        (1..=5)
            .map(|s| vlmop2_hypervolume(ParegoModel::Scalarised, s))
            .collect(),
    );
    eprintln!("VLMOP2 at 40: composite {composite:.4}, scalarised {scalarised:.4}");
    assert!(composite > scalarised, "{composite:.4} vs {scalarised:.4}");
    assert!(composite >= 0.9 * 0.342_113, "{composite:.4}");
}
