//! The learned primitive model (GP over θ → dx, dy, heading) on synthetic trials: it must
//! predict held-out steps well, keep honest uncertainty, and plan through the maze.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::gp::GpConfig;
use flik::primitives::*;
use flik::spec::{Goal, Maze, PlanSpec, Point2, Pose2, Segment};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

fn seg(ax: f64, ay: f64, bx: f64, by: f64) -> Segment {
    Segment {
        a: Point2 { x: ax, y: ay },
        b: Point2 { x: bx, y: by },
    }
}

/// Trials of the synthetic robot with observation noise (sd 0.5 mm, 1°), as a curve
/// experiment would log them (heading in degrees is converted by `PrimitiveData`).
fn synthetic_data(n: usize, seed: u64) -> PrimitiveData {
    let truth = SyntheticPrimitives::new();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut data = PrimitiveData {
        param_names: vec!["amp_l".into(), "amp_r".into()],
        bounds: truth.bounds().to_vec(),
        theta: vec![],
        dx: vec![],
        dy: vec![],
        heading: vec![],
        excluded: 0,
    };
    for _ in 0..n {
        let theta: Vec<f64> = truth
            .bounds()
            .iter()
            .map(|&(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
            .collect();
        let s = truth.predict(&theta);
        let z: [f64; 3] = [
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        ];
        data.theta.push(theta);
        data.dx.push(s.dx + 0.5 * z[0]);
        data.dy.push(s.dy + 0.5 * z[1]);
        data.heading.push(s.dheading + 1f64.to_radians() * z[2]);
    }
    data
}

fn fitted(n: usize) -> LearnedPrimitives {
    let config = GpConfig {
        seed: 1,
        ..GpConfig::default()
    };
    LearnedPrimitives::fit(&synthetic_data(n, 11), &config).unwrap()
}

#[test]
fn learned_primitives_predict_held_out_steps() {
    let model = fitted(60);
    assert_eq!(model.dim(), 2);
    let truth = SyntheticPrimitives::new();
    let held_out = synthetic_data(200, 99);
    let (mut se_pos, mut se_h, mut covered) = (0.0, 0.0, 0usize);
    for theta in &held_out.theta {
        let (g, t) = (model.predict(theta), truth.predict(theta));
        assert!(g.is_valid());
        se_pos += (g.dx - t.dx).powi(2) + (g.dy - t.dy).powi(2);
        se_h += (g.dheading - t.dheading).powi(2);
        // the truth lies within 3 predictive sd on dx
        covered += ((g.dx - t.dx).abs() <= 3.0 * g.var_dx.sqrt()) as usize;
    }
    let n = held_out.theta.len() as f64;
    let rmse_pos = (se_pos / n).sqrt();
    let rmse_h_deg = (se_h / n).sqrt().to_degrees();
    eprintln!("held-out RMSE: position {rmse_pos:.3} mm, heading {rmse_h_deg:.3} deg, 3-sd coverage {covered}/200");
    assert!(rmse_pos < 1.0, "position RMSE {rmse_pos} mm");
    assert!(rmse_h_deg < 1.5, "heading RMSE {rmse_h_deg} deg");
    assert!(covered >= 180, "coverage {covered}");
    // The learned noise is near the data's (0.5 mm sd).
    let sd = model.predict(&[0.6, 0.6]).var_dx.sqrt();
    assert!((0.3..1.5).contains(&sd), "predictive sd {sd}");
    // A wrong-length θ gives an invalid (NaN) prediction, never a silent number.
    assert!(!model.predict(&[0.5]).is_valid());
}

#[test]
fn learned_primitives_need_data() {
    let mut data = synthetic_data(2, 1);
    assert!(matches!(
        LearnedPrimitives::fit(&data, &GpConfig::default()),
        Err(PrimitiveFitError::TooFew { got: 2, .. })
    ));
    data = synthetic_data(10, 1);
    data.dx[3] = f64::NAN;
    assert!(matches!(
        LearnedPrimitives::fit(&data, &GpConfig::default()),
        Err(PrimitiveFitError::Gp(_))
    ));
}

#[test]
fn learned_primitives_plan_through_the_maze() {
    let model = fitted(60);
    let maze = Maze {
        walls: vec![
            seg(-25.0, -25.0, 130.0, -25.0),
            seg(130.0, -25.0, 130.0, 140.0),
            seg(130.0, 140.0, -25.0, 140.0),
            seg(-25.0, 140.0, -25.0, -25.0),
            seg(-25.0, 45.0, 75.0, 45.0),
        ],
        start: Pose2 {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
        },
        goal: Goal {
            center: Point2 { x: 30.0, y: 100.0 },
            radius: 15.0,
        },
    };
    let spec = PlanSpec {
        steps: 6,
        candidates: 10_000,
        grid: 5,
        ..PlanSpec::DEFAULT
    };
    let started = std::time::Instant::now();
    let plan = plan(&model, &maze, &spec, 7).unwrap();
    eprintln!(
        "learned model, 10,000 candidates: {:?}, distance {:.2} mm, clear {} / {}",
        started.elapsed(),
        plan.predicted_goal_distance_mm,
        plan.candidates_clear,
        plan.candidates_tried
    );
    assert!(plan.reached_goal);
    assert!(path_clear(&plan.path, &maze.walls, FOOTPRINT_RADIUS_MM));
    // The synthetic truth agrees with the learned plan's end point within a few mm.
    let truth = SyntheticPrimitives::new();
    let steps: Vec<StepPrediction> = plan.steps.iter().map(|t| truth.predict(t)).collect();
    let end = *chain(maze.start, &steps).poses.last().unwrap();
    let predicted_end = *plan.predicted.last().unwrap();
    let gap = (end.x - predicted_end.x).hypot(end.y - predicted_end.y);
    assert!(gap < 5.0, "truth ends {gap} mm from the plan");
}

/// Timing at the paper's data size (250 trials); `--ignored` to run.
#[test]
#[ignore]
fn plan_timing_with_250_trials() {
    let t = std::time::Instant::now();
    let model = fitted(250);
    let fit = t.elapsed();
    let maze = Maze {
        walls: vec![seg(-25.0, 45.0, 75.0, 45.0)],
        start: Pose2 {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
        },
        goal: Goal {
            center: Point2 { x: 30.0, y: 100.0 },
            radius: 15.0,
        },
    };
    let spec = PlanSpec {
        steps: 6,
        candidates: 10_000,
        grid: 5,
        ..PlanSpec::DEFAULT
    };
    let mut times: Vec<f64> = (0..5)
        .map(|seed| {
            let t = std::time::Instant::now();
            plan(&model, &maze, &spec, seed).unwrap();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    eprintln!(
        "250 trials: fit {fit:?}, plan 10,000 x 6 steps median {:.0} ms (min {:.0}, max {:.0})",
        times[2], times[0], times[4]
    );
}

#[test]
fn learned_solve_target_is_accurate_against_the_truth() {
    let model = fitted(60);
    let truth = SyntheticPrimitives::new();
    let grid = target_grid(40.0, 5);
    let mut reachable = 0;
    for target in &grid {
        let sol = solve_target(&model, *target, 5).unwrap();
        let t = truth.predict(&sol.theta);
        let executed_error = (t.dx - target.x).hypot(t.dy - target.y);
        // The accuracy map the model predicts is the one the truth produces.
        assert!(
            (executed_error - sol.predicted_error_mm).abs() < 1.5,
            "{target:?}: predicted {} mm, truth {executed_error} mm",
            sol.predicted_error_mm
        );
        reachable += (executed_error < 1.0) as usize;
    }
    assert!(reachable >= 2, "only {reachable} grid targets reached");
}
