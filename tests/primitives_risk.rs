//! Issue 14's primitive tools on the synthetic model: calibration scoring, the risk-aware
//! planner and the reachable-target hull.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::primitives::*;
use flik::spec::{Goal, Maze, PlanSpec, Point2, Pose2, Segment};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn p(x: f64, y: f64) -> Point2 {
    Point2 { x, y }
}

fn seg(ax: f64, ay: f64, bx: f64, by: f64) -> Segment {
    Segment {
        a: p(ax, ay),
        b: p(bx, by),
    }
}

/// A box with a wall straight ahead; the goal behind it.
fn detour() -> Maze {
    Maze {
        walls: vec![
            seg(-25.0, -75.0, 160.0, -75.0),
            seg(160.0, -75.0, 160.0, 75.0),
            seg(160.0, 75.0, -25.0, 75.0),
            seg(-25.0, 75.0, -25.0, -75.0),
            seg(55.0, -25.0, 55.0, 25.0),
        ],
        start: Pose2 {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
        },
        goal: Goal {
            center: p(110.0, 0.0),
            radius: 15.0,
        },
    }
}

fn spec(steps: usize, candidates: usize) -> PlanSpec {
    PlanSpec {
        steps,
        candidates,
        grid: 3,
        ..PlanSpec::DEFAULT
    }
}

/// A 7 × 7 grid over the synthetic model's box: a library of steps.
fn grid_library(model: &SyntheticPrimitives) -> Vec<Vec<f64>> {
    let bounds = model.bounds().to_vec();
    (0..7)
        .flat_map(|i| (0..7).map(move |j| (i, j)))
        .map(|(i, j)| {
            let at = |(lo, hi): (f64, f64), u: f64| lo + (hi - lo) * u;
            vec![at(bounds[0], i as f64 / 6.0), at(bounds[1], j as f64 / 6.0)]
        })
        .collect()
}

fn quick() -> RiskOptions {
    RiskOptions {
        particles: 16,
        evaluation_particles: 400,
        refine_rounds: 40,
        ..RiskOptions::default()
    }
}

#[test]
fn outcomes_drawn_from_the_prediction_are_calibrated() {
    let model = SyntheticPrimitives::new();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut preds = Vec::new();
    let mut obs = Vec::new();
    for i in 0..4000 {
        let t = (i % 50) as f64 / 50.0;
        let pred = model.predict(&[0.2 + 0.8 * t, 1.0 - 0.8 * t]);
        let z = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
        obs.push(StepOutcome {
            dx: pred.dx + pred.var_dx.sqrt() * z(&mut rng),
            dy: pred.dy + pred.var_dy.sqrt() * z(&mut rng),
            dheading: pred.dheading + pred.var_dheading.sqrt() * z(&mut rng),
        });
        preds.push(pred);
    }
    let c = calibration("synthetic", &preds, &obs);
    assert_eq!(c.samples, 4000);
    for out in [&c.dx, &c.dy, &c.heading] {
        assert!((out.within_1sd - ONE_SD).abs() < 0.03, "{out:?}");
        assert!((out.within_2sd - TWO_SD).abs() < 0.02, "{out:?}");
        assert!((out.rms_z - 1.0).abs() < 0.05, "{out:?}");
    }
    assert!(
        (c.position.within_1sd - ONE_SD).abs() < 0.03,
        "{:?}",
        c.position
    );
    assert!(
        (c.position.within_2sd - TWO_SD).abs() < 0.02,
        "{:?}",
        c.position
    );

    // Over-confidence shows: the same outcomes against sds halved.
    let narrow: Vec<StepPrediction> = preds
        .iter()
        .map(|s| StepPrediction {
            var_dx: s.var_dx / 4.0,
            var_dy: s.var_dy / 4.0,
            var_dheading: s.var_dheading / 4.0,
            ..*s
        })
        .collect();
    let c = calibration("narrow", &narrow, &obs);
    assert!(c.dx.within_1sd < 0.45 && c.dx.rms_z > 1.8, "{:?}", c.dx);
}

#[test]
fn invalid_predictions_are_left_out() {
    let good = StepPrediction {
        dx: 1.0,
        var_dx: 1.0,
        var_dy: 1.0,
        var_dheading: 1.0,
        ..StepPrediction::default()
    };
    let bad = StepPrediction {
        dx: f64::NAN,
        ..good
    };
    let o = StepOutcome {
        dx: 1.5,
        dy: 0.0,
        dheading: 0.0,
    };
    let c = calibration("x", &[good, bad], &[o, o]);
    assert_eq!(c.samples, 1);
    assert_eq!(c.z, vec![[0.5, 0.0, 0.0]]);
}

#[test]
fn risk_aware_plan_reaches_an_open_goal_and_is_deterministic() {
    let model = SyntheticPrimitives::new();
    // The detour maze with the wall ahead moved aside: a goal 110 mm ahead in the open.
    let mut maze = detour();
    maze.walls.pop();
    let a = plan_risk_aware(&model, &maze, &spec(4, 2000), 7, &quick()).unwrap();
    let b = plan_risk_aware(&model, &maze, &spec(4, 2000), 7, &quick()).unwrap();
    assert_eq!(a, b);
    assert!(a.success_probability > 0.5, "{a:?}");
    assert!(a.plan.reached_goal);
    assert!(a.clear_probability >= a.success_probability);
    assert!(a.goal_probability >= a.success_probability);
    assert!(a.meets_risk);
    assert!(path_clear(&a.plan.path, &maze.walls, FOOTPRINT_RADIUS_MM));
    assert_eq!(a.plan.predicted.len(), a.plan.steps.len() + 1);
}

#[test]
fn a_library_plan_uses_only_library_steps_and_refining_helps() {
    // Proposals without jitter: every candidate step, and every step the refinement swaps
    // in, is one of the library's θ (the trials the robot has walked).
    let model = SyntheticPrimitives::new();
    let library = grid_library(&model);
    let options = |rounds| RiskOptions {
        proposals: Some(library.clone()),
        proposal_jitter: 0.0,
        refine_rounds: rounds,
        ..quick()
    };
    // The goal 110 mm ahead in the open, and few candidates: refining has work to do.
    let mut maze = detour();
    maze.walls.pop();
    let plain = plan_risk_aware(&model, &maze, &spec(6, 20), 5, &options(0)).unwrap();
    let refined = plan_risk_aware(&model, &maze, &spec(6, 20), 5, &options(300)).unwrap();
    let again = plan_risk_aware(&model, &maze, &spec(6, 20), 5, &options(300)).unwrap();
    assert_eq!(refined, again);
    for plan in [&plain, &refined] {
        assert!(!plan.plan.steps.is_empty());
        assert!(
            plan.plan.steps.iter().all(|t| library.contains(t)),
            "{plan:?}"
        );
    }
    assert!(
        refined.search_success_probability >= plain.search_success_probability,
        "refined {} < plain {}",
        refined.search_success_probability,
        plain.search_success_probability
    );
    assert!(
        refined.success_probability > plain.success_probability + 0.2,
        "refined {} vs plain {}",
        refined.success_probability,
        plain.success_probability
    );
}

#[test]
fn an_unreachable_goal_has_zero_probability() {
    let mut maze = detour();
    // Goal sealed off by a ring of walls.
    let (cx, cy) = (110.0, 0.0);
    maze.walls.extend([
        seg(cx - 20.0, cy - 20.0, cx + 20.0, cy - 20.0),
        seg(cx + 20.0, cy - 20.0, cx + 20.0, cy + 20.0),
        seg(cx + 20.0, cy + 20.0, cx - 20.0, cy + 20.0),
        seg(cx - 20.0, cy + 20.0, cx - 20.0, cy - 20.0),
    ]);
    let plan = plan_risk_aware(
        &SyntheticPrimitives::new(),
        &maze,
        &spec(4, 500),
        1,
        &quick(),
    )
    .unwrap();
    assert_eq!(plan.success_probability, 0.0);
    assert_eq!(plan.search_success_probability, 0.0);
    assert!(!plan.plan.steps.is_empty());
}

#[test]
fn bad_risk_options_are_refused() {
    let model = SyntheticPrimitives::new();
    for options in [
        RiskOptions {
            risk: 1.5,
            ..quick()
        },
        RiskOptions {
            particles: 0,
            ..quick()
        },
        RiskOptions {
            proposals: Some(vec![vec![0.5]]),
            ..quick()
        },
    ] {
        assert!(matches!(
            plan_risk_aware(&model, &detour(), &spec(3, 10), 0, &options),
            Err(PlanError::BadOption(_))
        ));
    }
}

#[test]
fn hull_selects_the_targets_inside_the_data() {
    let square = [
        p(0.0, 0.0),
        p(10.0, 0.0),
        p(10.0, 10.0),
        p(0.0, 10.0),
        p(5.0, 5.0),
    ];
    let hull = convex_hull(&square);
    assert_eq!(hull.len(), 4);
    assert!(inside_hull(&hull, p(5.0, 5.0)));
    assert!(inside_hull(&hull, p(10.0, 5.0)));
    assert!(!inside_hull(&hull, p(10.1, 5.0)));
    assert!(!inside_hull(&convex_hull(&square[..2]), p(5.0, 0.0)));

    let mut data = PrimitiveData {
        param_names: vec!["a".into()],
        bounds: vec![(0.0, 1.0)],
        theta: Vec::new(),
        dx: Vec::new(),
        dy: Vec::new(),
        heading: Vec::new(),
        excluded: 0,
    };
    data.extend(square.iter().map(|q| {
        (
            vec![0.5],
            StepOutcome {
                dx: q.x,
                dy: q.y,
                dheading: 0.0,
            },
        )
    }));
    let targets = [p(1.0, 1.0), p(20.0, 0.0), p(9.0, 9.0)];
    assert_eq!(reachable_targets(&data, &targets), vec![0, 2]);
    assert_eq!(data.subset(&[4, 0]).dx, vec![5.0, 0.0]);
}

#[test]
fn refining_adds_the_executed_steps_and_replans() {
    // Data: a synthetic model's mean steps over a grid of θ; the "robot" is that model.
    let truth = SyntheticPrimitives::new();
    let mut data = PrimitiveData {
        param_names: vec!["amp_l".into(), "amp_r".into()],
        bounds: vec![(0.2, 1.0), (0.2, 1.0)],
        theta: Vec::new(),
        dx: Vec::new(),
        dy: Vec::new(),
        heading: Vec::new(),
        excluded: 0,
    };
    let grid: Vec<Vec<f64>> = (0..5)
        .flat_map(|i| (0..5).map(move |j| vec![0.2 + 0.2 * i as f64, 0.2 + 0.2 * j as f64]))
        .collect();
    data.extend(grid.iter().map(|t| {
        let s = truth.predict(t);
        (
            t.clone(),
            StepOutcome {
                dx: s.dx,
                dy: s.dy,
                dheading: s.dheading,
            },
        )
    }));
    let mut maze = detour();
    maze.walls.pop();
    let mut executions = 0;
    let refined = plan_refined(
        &data,
        &flik::gp::GpConfig::default(),
        &maze,
        &spec(4, 300),
        3,
        &quick(),
        2,
        |steps: &[Vec<f64>]| -> Result<Vec<Pose2>, std::io::Error> {
            executions += 1;
            let mut pose = maze.start;
            let mut poses = vec![pose];
            for t in steps {
                pose = compose(pose, &truth.predict(t));
                poses.push(pose);
            }
            Ok(poses)
        },
    )
    .unwrap();
    assert_eq!(executions, 2);
    assert_eq!(refined.rounds.len(), 3);
    let added: usize = refined.rounds[..2].iter().map(|r| r.plan.steps.len()).sum();
    assert_eq!(refined.data.len(), 25 + added);
}

#[test]
fn the_beam_search_crosses_a_winding_maze_that_shooting_does_not() {
    // Two baffles from alternate sides: up round the first, down round the second. Random
    // sequences of library steps rarely string the turns together; the beam extends the
    // best partial plans step by step down the geodesic distance to the goal.
    let model = SyntheticPrimitives::new();
    let library = grid_library(&model);
    let mut maze = detour();
    maze.walls = vec![
        seg(-40.0, -110.0, 220.0, -110.0),
        seg(220.0, -110.0, 220.0, 110.0),
        seg(220.0, 110.0, -40.0, 110.0),
        seg(-40.0, 110.0, -40.0, -110.0),
        seg(60.0, -110.0, 60.0, 20.0),
        seg(150.0, 110.0, 150.0, -20.0),
    ];
    maze.goal = Goal {
        center: p(190.0, -70.0),
        radius: 15.0,
    };
    let options = |beam_width| RiskOptions {
        proposals: Some(library.clone()),
        proposal_jitter: 0.0,
        beam_width,
        ..quick()
    };
    let plan_spec = spec(10, 2000);
    let shooting = plan_risk_aware(&model, &maze, &plan_spec, 3, &options(0)).unwrap();
    let beam = plan_risk_aware(&model, &maze, &plan_spec, 3, &options(16)).unwrap();
    let again = plan_risk_aware(&model, &maze, &plan_spec, 3, &options(16)).unwrap();
    assert_eq!(beam, again);
    assert!(beam.plan.steps.iter().all(|t| library.contains(t)));
    // The synthetic model's errors grow along the six turning steps (0.28 here); what is
    // asserted is that the beam finds a plan that reaches the goal where shooting finds none.
    assert!(beam.success_probability > 0.2, "beam {beam:?}");
    assert!(beam.success_probability > shooting.success_probability + 0.2);
}
