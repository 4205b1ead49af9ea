#![allow(clippy::unwrap_used, clippy::expect_used)]
//! BO on Branin and a 4-D problem, against random search; resume determinism; failure
//! policies.

use flik::eval::benchmarks::functions::{
    branin, hartmann4, BRANIN_BOUNDS, BRANIN_MIN, HARTMANN4_MIN,
};
use flik::opt::{build, default_spec, run_loop, Observation, Outcome, Problem};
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
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn branin_regret(kind: OptimizerKind, seed: u64) -> f64 {
    let problem = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Minimize]);
    let spec = default_spec(kind, 10, 40);
    let mut opt = build(&spec, problem, seed).unwrap();
    let obs = run_loop(opt.as_mut(), 50, |x| Some(vec![branin(x)])).unwrap();
    best_min(&obs) - BRANIN_MIN
}

/// Near an optimum of a noise-free objective BO must resolve small differences: with the
/// GPs' noise floor at 1e-6 these ten seeds had a median of 2.5e-5, at 1e-8 (now) 1.3e-6.
#[test]
fn bo_branin_median_regret_below_1e_5() {
    let regrets: Vec<f64> = (0..10)
        .map(|s| branin_regret(OptimizerKind::Bo, s))
        .collect();
    let m = median(regrets.clone());
    eprintln!("BO Branin regrets {regrets:?} median {m:e}");
    assert!(m < 1e-5, "median regret {m}");
}

#[test]
fn bo_beats_random_search_on_hartmann4() {
    let run = |kind: OptimizerKind, seed: u64| {
        let problem = Problem::new(vec![(0.0, 1.0); 4], vec![Sense::Minimize]);
        let mut opt = build(&default_spec(kind, 10, 30), problem, seed).unwrap();
        let obs = run_loop(opt.as_mut(), 40, |x| Some(vec![hartmann4(x)])).unwrap();
        best_min(&obs) - HARTMANN4_MIN
    };
    let bo: Vec<f64> = (0..3).map(|s| run(OptimizerKind::Bo, s)).collect();
    let random: Vec<f64> = (0..3).map(|s| run(OptimizerKind::Random, s)).collect();
    eprintln!("Hartmann-4 regrets: BO {bo:?}, random {random:?}");
    assert!(median(bo.clone()) < 0.5 * median(random.clone()));
    assert!(
        bo.iter().all(|&r| r > -1e-6),
        "regret below the known minimum: {bo:?}"
    );
}

#[test]
fn maximisation_sense_is_honoured() {
    // Maximise -branin: the same problem mirrored. The median of five seeds, so that the
    // test is about the sense and not about one seed's luck at 25 trials.
    let run = |seed: u64| {
        let problem = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Maximize]);
        let mut opt = build(&default_spec(OptimizerKind::Bo, 8, 17), problem, seed).unwrap();
        let obs = run_loop(opt.as_mut(), 25, |x| Some(vec![-branin(x)])).unwrap();
        let best = obs
            .iter()
            .filter_map(|o| match &o.outcome {
                Outcome::Values(v) => Some(v[0]),
                Outcome::Failed => None,
            })
            .fold(f64::NEG_INFINITY, f64::max);
        let rec = opt.recommend(&[]).unwrap();
        (-best - BRANIN_MIN, branin(&rec) - BRANIN_MIN)
    };
    let (regrets, recommended): (Vec<f64>, Vec<f64>) = (1..=5).map(run).unzip();
    let (regret, rec) = (median(regrets.clone()), median(recommended.clone()));
    assert!(regret < 0.05, "regrets {regrets:?}");
    assert!(rec < 0.5, "recommended {recommended:?}");
}

/// A resumed optimizer re-told the log proposes exactly what the uninterrupted one does.
#[test]
fn resume_is_bit_identical() {
    for kind in [OptimizerKind::Bo, OptimizerKind::Random] {
        let problem = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Minimize]);
        let spec = default_spec(kind, 5, 20);
        let mut uninterrupted = build(&spec, problem.clone(), 11).unwrap();
        let log = run_loop(uninterrupted.as_mut(), 13, |x| Some(vec![branin(x)])).unwrap();
        let next = uninterrupted.ask(&[]).unwrap();
        let mut resumed = build(&spec, problem, 11).unwrap();
        for o in &log {
            resumed.tell(o.clone());
        }
        assert_eq!(resumed.ask(&[]).unwrap(), next, "{kind:?}");
        // A repeated ask without a tell is the same proposal too.
        assert_eq!(resumed.ask(&[]).unwrap(), next, "{kind:?}");
    }
}

fn failing_branin(x: &[f64]) -> Option<Vec<f64>> {
    // Fails on the left third of the box.
    (x[0] > 0.0).then(|| vec![branin(x)])
}

/// Fails at about a quarter of the points, scattered (a flaky evaluator).
fn flaky_branin(x: &[f64]) -> Option<Vec<f64>> {
    let h = (x[0] * 1e6).to_bits() ^ (x[1] * 1e6).to_bits().rotate_left(17);
    let h = h.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 60;
    (h >= 4).then(|| vec![branin(x)])
}

#[test]
fn skip_policy_never_reproposes_failures_and_still_optimises() {
    let mut problem = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Minimize]);
    problem.on_failure = FailurePolicy::Skip;
    let mut opt = build(&default_spec(OptimizerKind::Bo, 8, 22), problem, 5).unwrap();
    let obs = run_loop(opt.as_mut(), 30, flaky_branin).unwrap();
    let failed: Vec<&Vec<f64>> = obs
        .iter()
        .filter(|o| o.outcome == Outcome::Failed)
        .map(|o| &o.x)
        .collect();
    assert!(!failed.is_empty());
    for (i, a) in failed.iter().enumerate() {
        for b in &failed[i + 1..] {
            assert_ne!(a, b, "a failed point was proposed twice");
        }
    }
    assert!(
        best_min(&obs) - BRANIN_MIN < 0.05,
        "best {}",
        best_min(&obs)
    );
}

#[test]
fn penalize_policy_steers_away_from_failures() {
    let mut problem = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Minimize]);
    problem.on_failure = FailurePolicy::Penalize;
    let mut opt = build(&default_spec(OptimizerKind::Bo, 8, 32), problem, 5).unwrap();
    let obs = run_loop(opt.as_mut(), 40, failing_branin).unwrap();
    let late_failures = obs[8..]
        .iter()
        .filter(|o| o.outcome == Outcome::Failed)
        .count();
    let design_failures = obs[..8]
        .iter()
        .filter(|o| o.outcome == Outcome::Failed)
        .count();
    eprintln!(
        "penalize: {design_failures} design failures, {late_failures} BO failures, best {}",
        best_min(&obs)
    );
    assert!(design_failures > 0);
    assert!(
        late_failures <= 8,
        "{late_failures} of 32 BO proposals failed"
    );
    // The penalty cliff at x1 = 0 makes the model rougher; a right-hand basin is still found.
    assert!(
        best_min(&obs) - BRANIN_MIN < 0.25,
        "best {}",
        best_min(&obs)
    );
}

#[test]
fn all_failures_still_give_proposals() {
    let problem = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Minimize]);
    let mut opt = build(&default_spec(OptimizerKind::Bo, 3, 3), problem, 1).unwrap();
    let obs = run_loop(opt.as_mut(), 6, |_| None).unwrap();
    assert!(obs.iter().all(|o| o.outcome == Outcome::Failed));
    assert!(opt.recommend(&[]).is_ok());
}

/// A 2-D quadratic (minimum 0 at (0.3, 0.7)) whose third trial reports `outlier` instead.
fn quadratic_with_one_outlier(outlier: f64, seed: u64) -> f64 {
    let problem = Problem::new(vec![(0.0, 1.0); 2], vec![Sense::Minimize]);
    let mut opt = build(&default_spec(OptimizerKind::Bo, 6, 24), problem, seed).unwrap();
    let mut trial = 0;
    let obs = run_loop(opt.as_mut(), 30, |x| {
        trial += 1;
        let y = (x[0] - 0.3).powi(2) + (x[1] - 0.7).powi(2);
        Some(vec![if trial == 3 { outlier } else { y }])
    })
    .unwrap();
    obs.iter()
        .enumerate()
        .filter(|(i, _)| *i != 2)
        .filter_map(|(_, o)| match &o.outcome {
            Outcome::Values(v) => Some(v[0]),
            Outcome::Failed => None,
        })
        .fold(f64::INFINITY, f64::min)
}

/// One finite but huge value (a penalty an evaluator made up, or a unit slip) must not set
/// the scale the GP sees: before the far-tail compression (`opt::warp`), one value of 100
/// among values in [0, 1] left BO at 3.7e-2 on seed 3, against 2.3e-5 without it.
#[test]
fn one_huge_bad_value_does_not_flatten_the_model() {
    for outlier in [100.0, 1e150] {
        let best = median(
            (1..=5)
                .map(|seed| quadratic_with_one_outlier(outlier, seed))
                .collect(),
        );
        assert!(best < 1e-3, "outlier {outlier}: median best {best:.2e}");
    }
}

/// Figures for the notes: 10 seeds each, BO vs random on Branin (50 trials) and Hartmann-4
/// (40 trials). `cargo test --release --test opt_bo -- --ignored --nocapture`
#[test]
#[ignore = "report figures; ~10 s in release"]
fn report_ten_seed_medians() {
    let h4 = |kind: OptimizerKind, seed: u64| {
        let problem = Problem::new(vec![(0.0, 1.0); 4], vec![Sense::Minimize]);
        let mut opt = build(&default_spec(kind, 10, 30), problem, seed).unwrap();
        let obs = run_loop(opt.as_mut(), 40, |x| Some(vec![hartmann4(x)])).unwrap();
        best_min(&obs) - HARTMANN4_MIN
    };
    let rb = median(
        (0..10)
            .map(|s| branin_regret(OptimizerKind::Random, s))
            .collect(),
    );
    let bb = median(
        (0..10)
            .map(|s| branin_regret(OptimizerKind::Bo, s))
            .collect(),
    );
    let rh = median((0..10).map(|s| h4(OptimizerKind::Random, s)).collect());
    let bh = median((0..10).map(|s| h4(OptimizerKind::Bo, s)).collect());
    eprintln!("median regret Branin/50: BO {bb:e}, random {rb:e}; Hartmann-4/40: BO {bh:e}, random {rh:e}");
    assert!(bb < rb && bh < rh);
}
