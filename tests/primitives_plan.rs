//! Primitive chaining, wall clearance, the shooting planner and the accuracy-map helpers
//! (paper §V, §VI-G), on hand-made steps and the synthetic primitive model.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::primitives::*;
use flik::spec::{Goal, Maze, Param, PlanSpec, Point2, Pose2, Segment, Unit};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

fn p(x: f64, y: f64) -> Point2 {
    Point2 { x, y }
}

fn seg(ax: f64, ay: f64, bx: f64, by: f64) -> Segment {
    Segment {
        a: p(ax, ay),
        b: p(bx, by),
    }
}

fn step(dx: f64, dy: f64, dheading: f64) -> StepPrediction {
    StepPrediction {
        dx,
        dy,
        dheading,
        ..StepPrediction::default()
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// The maze of specs/maze.flik (mm): a box with an inner wall from the left side; the robot
/// must walk right, round the wall's end and come back left to the goal.
fn maze() -> Maze {
    Maze {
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
            center: p(30.0, 100.0),
            radius: 15.0,
        },
    }
}

fn maze_spec(steps: usize, candidates: usize) -> PlanSpec {
    PlanSpec {
        steps,
        candidates,
        grid: 5,
        ..PlanSpec::DEFAULT
    }
}

// ---- composition ----------------------------------------------------------------------

#[test]
fn four_quarter_turns_return_to_start() {
    let start = Pose2 {
        x: 3.0,
        y: -2.0,
        heading: 0.4,
    };
    let mut pose = start;
    for _ in 0..4 {
        pose = compose(pose, &step(10.0, 0.0, FRAC_PI_2));
    }
    assert!(close(pose.x, start.x) && close(pose.y, start.y), "{pose:?}");
    assert!(close(pose.heading, start.heading + TAU));
}

#[test]
fn composition_rotates_the_step_into_the_world_frame() {
    let facing_left = Pose2 {
        x: 1.0,
        y: 1.0,
        heading: FRAC_PI_2,
    };
    let moved = compose(facing_left, &step(10.0, 2.0, 0.3));
    assert!(close(moved.x, 1.0 - 2.0) && close(moved.y, 1.0 + 10.0));
    assert!(close(moved.heading, FRAC_PI_2 + 0.3));
    let facing_back = Pose2 {
        x: 0.0,
        y: 0.0,
        heading: PI,
    };
    let moved = compose(facing_back, &step(0.0, 5.0, 0.0));
    assert!(close(moved.x, 0.0) && close(moved.y, -5.0), "{moved:?}");
}

#[test]
fn chain_propagates_covariance_to_first_order() {
    let start = Pose2 {
        x: 0.0,
        y: 0.0,
        heading: FRAC_PI_2,
    };
    // One step: its covariance is only rotated (x and y swap at 90°).
    let s = StepPrediction {
        var_dx: 4.0,
        var_dy: 1.0,
        ..step(10.0, 0.0, 0.0)
    };
    let c = chain(start, &[s]);
    assert_eq!(c.poses.len(), 2);
    assert!(close(c.covariances[1][0][0], 1.0) && close(c.covariances[1][1][1], 4.0));
    assert!(close(c.sd_mm[1], 5f64.sqrt()));
    assert_eq!(c.sd_mm[0], 0.0);

    // Heading uncertainty of the first step is carried by the second step's lever arm:
    // var_perp = 10² · var_h on top of nothing else.
    let turn = StepPrediction {
        var_dheading: 0.01,
        ..step(0.0, 0.0, 0.0)
    };
    let c = chain(
        Pose2 {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
        },
        &[turn, step(10.0, 0.0, 0.0)],
    );
    assert!(
        close(c.covariances[2][1][1], 100.0 * 0.01),
        "{:?}",
        c.covariances[2]
    );
    assert!(close(c.covariances[2][0][0], 0.0));
    // Monotone spread along a chain of noisy steps.
    let noisy = StepPrediction {
        var_dx: 1.0,
        var_dy: 1.0,
        var_dheading: 0.001,
        ..step(20.0, 0.0, 0.2)
    };
    let c = chain(maze().start, &[noisy; 5]);
    assert!(c.sd_mm.windows(2).all(|w| w[1] > w[0]), "{:?}", c.sd_mm);
}

#[test]
fn step_arc_passes_through_both_ends_on_a_circle() {
    let start = Pose2 {
        x: 5.0,
        y: 5.0,
        heading: 0.3,
    };
    // A quarter circle of radius 20 starting along the heading.
    let r = 20.0;
    let s = step(r, r, FRAC_PI_2);
    let arc = step_arc(start, &s, 8);
    assert_eq!(arc.len(), 9);
    let end = compose(start, &s);
    assert!(close(arc[0].x, 5.0) && close(arc[0].y, 5.0));
    assert!(close(arc[8].x, end.x) && close(arc[8].y, end.y));
    // Centre of the circle: to the robot's left of the start, at distance r.
    let centre = p(
        start.x - r * start.heading.sin(),
        start.y + r * start.heading.cos(),
    );
    for q in &arc {
        assert!(((q.x - centre.x).hypot(q.y - centre.y) - r).abs() < 1e-9);
    }
    let sag = arc_sagitta(&s, 8);
    assert!(close(sag, r * (1.0 - (PI / 32.0).cos())));
    // A straight step samples the chord.
    let line = step_arc(start, &step(10.0, 0.0, 0.0), 4);
    assert!(line
        .iter()
        .all(|q| close((q.y - 5.0) * 0.3f64.cos() - (q.x - 5.0) * 0.3f64.sin(), 0.0)));
}

// ---- wall clearance -------------------------------------------------------------------

#[test]
fn segment_distance_handles_crossing_touching_parallel_and_end_points() {
    let wall = seg(0.0, 0.0, 10.0, 0.0);
    // proper crossing
    assert_eq!(segment_distance(&seg(5.0, -1.0, 5.0, 1.0), &wall), 0.0);
    // T-touch: an end point on the wall
    assert_eq!(segment_distance(&seg(5.0, 0.0, 5.0, 3.0), &wall), 0.0);
    // end point to end point touch
    assert_eq!(segment_distance(&seg(10.0, 0.0, 12.0, 4.0), &wall), 0.0);
    // parallel, overlapping in x
    assert!(close(
        segment_distance(&seg(2.0, 3.0, 8.0, 3.0), &wall),
        3.0
    ));
    // collinear, overlapping
    assert_eq!(segment_distance(&seg(5.0, 0.0, 15.0, 0.0), &wall), 0.0);
    // collinear, disjoint: gap between ends
    assert!(close(
        segment_distance(&seg(13.0, 0.0, 20.0, 0.0), &wall),
        3.0
    ));
    // parallel, offset beyond the end: end point to end point
    assert!(close(
        segment_distance(&seg(13.0, 4.0, 20.0, 4.0), &wall),
        5.0
    ));
    // perpendicular near miss past the wall's end
    assert!(close(
        segment_distance(&seg(12.0, -5.0, 12.0, 5.0), &wall),
        2.0
    ));
    // degenerate (a point)
    assert!(close(
        segment_distance(&seg(5.0, 4.0, 5.0, 4.0), &wall),
        4.0
    ));
    // symmetric
    let a = seg(1.0, 2.0, 7.0, 9.0);
    let b = seg(-3.0, 5.0, 0.0, 11.0);
    assert!(close(segment_distance(&a, &b), segment_distance(&b, &a)));
}

#[test]
fn path_clear_rejects_crossing_touching_and_too_close_paths() {
    let walls = [seg(0.0, 0.0, 10.0, 0.0), seg(20.0, -10.0, 20.0, 10.0)];
    // clear: well above the first wall, stops short of the second
    assert!(path_clear(&[p(0.0, 10.0), p(10.0, 10.0)], &walls, 8.0));
    // crossing the first wall
    assert!(!path_clear(&[p(5.0, 5.0), p(5.0, -5.0)], &walls, 0.0));
    // the middle segment of a longer polyline crosses the second wall
    assert!(!path_clear(
        &[p(10.0, 20.0), p(15.0, 5.0), p(25.0, 5.0), p(25.0, 20.0)],
        &walls,
        1.0
    ));
    // touching is rejected even with zero clearance
    assert!(!path_clear(&[p(5.0, 5.0), p(5.0, 0.0)], &walls, 0.0));
    // parallel at exactly the clearance is accepted, closer is not
    assert!(path_clear(&[p(0.0, 8.0), p(10.0, 8.0)], &walls, 8.0));
    assert!(!path_clear(&[p(0.0, 7.9), p(10.0, 7.9)], &walls, 8.0));
    // end point case: the path ends near the wall's end point, diagonally
    assert!(!path_clear(&[p(20.0, 30.0), p(23.0, 14.0)], &walls, 8.0));
    assert!(path_clear(&[p(20.0, 30.0), p(27.0, 17.0)], &walls, 8.0));
    // a single point, an empty path, a NaN
    assert!(path_clear(&[p(5.0, 9.0)], &walls, 8.0));
    assert!(!path_clear(&[p(5.0, 7.0)], &walls, 8.0));
    assert!(!path_clear(&[], &walls, 8.0));
    assert!(!path_clear(&[p(5.0, f64::NAN), p(5.0, 9.0)], &walls, 8.0));
}

// ---- planner --------------------------------------------------------------------------

fn assert_plan_is_clear(plan: &Plan, maze: &Maze) {
    assert!(
        path_clear(&plan.path, &maze.walls, FOOTPRINT_RADIUS_MM),
        "path through a wall: {:?}",
        plan.path
    );
    assert_eq!(plan.predicted.len(), plan.steps.len() + 1);
    assert_eq!(plan.predicted_sd_mm.len(), plan.predicted.len());
    assert!(plan.steps.len() <= 6);
}

fn rounded_plan(plan: &Plan) -> String {
    let r = |v: f64| (v * 100.0).round() / 100.0;
    let mut out = String::new();
    for (i, theta) in plan.steps.iter().enumerate() {
        let th: Vec<String> = theta.iter().map(|v| format!("{:.3}", v)).collect();
        let pose = plan.predicted[i + 1];
        out.push_str(&format!(
            "step {}: theta [{}] -> ({}, {}) heading {} deg, sd {} mm\n",
            i + 1,
            th.join(", "),
            r(pose.x),
            r(pose.y),
            r(pose.heading.to_degrees()),
            r(plan.predicted_sd_mm[i + 1])
        ));
    }
    out.push_str(&format!(
        "goal distance {} mm (shooting {} mm), reached {}, clear {} / {}, reaching the goal {}\n",
        r(plan.predicted_goal_distance_mm),
        r(plan.shooting_goal_distance_mm),
        plan.reached_goal,
        plan.candidates_clear,
        plan.candidates_tried,
        plan.candidates_reached_goal
    ));
    out
}

#[test]
fn planner_crosses_the_maze_with_synthetic_primitives() {
    let model = SyntheticPrimitives::new();
    let maze = maze();
    let spec = maze_spec(6, 10_000);
    let started = std::time::Instant::now();
    let plan = plan(&model, &maze, &spec, 7).unwrap();
    eprintln!("10,000 candidates, 6 steps: {:?}", started.elapsed());
    assert!(plan.reached_goal, "{}", rounded_plan(&plan));
    assert!(plan.predicted_goal_distance_mm <= maze.goal.radius);
    assert!((3..=6).contains(&plan.steps.len()));
    assert_plan_is_clear(&plan, &maze);
    // the route turns at least 90° in total
    let last = plan.predicted.last().unwrap();
    assert!(last.heading >= FRAC_PI_2, "{}", rounded_plan(&plan));
    assert_eq!(plan.candidates_tried, 10_000);
    assert!(plan.candidates_clear > 0 && plan.candidates_clear < 10_000);
    // deterministic for a seed
    let again = flik::primitives::plan(&model, &maze, &spec, 7).unwrap();
    assert_eq!(plan, again);
    insta::assert_snapshot!("maze_plan_seed7", rounded_plan(&plan));
}

#[test]
fn maze_is_solvable_over_seeds_and_step_budgets() {
    let model = SyntheticPrimitives::new();
    let maze = maze();
    for (steps, seed) in [(5, 0), (5, 1), (6, 2), (6, 3)] {
        let plan = plan(&model, &maze, &maze_spec(steps, 10_000), seed).unwrap();
        assert!(plan.reached_goal, "steps {steps} seed {seed}");
        assert_plan_is_clear(&plan, &maze);
    }
}

/// The easier maze proposed for specs/maze.flik: inner wall to x = 60 mm, goal (50, 100) mm.
fn easier_maze() -> Maze {
    let mut m = maze();
    m.walls[4] = seg(-25.0, 45.0, 60.0, 45.0);
    m.goal.center = p(50.0, 100.0);
    m
}

#[test]
fn easier_maze_is_solved_by_shooting_alone_in_four_steps() {
    let model = SyntheticPrimitives::new();
    let maze = easier_maze();
    let line = [p(0.0, 0.0), maze.goal.center];
    assert!(!path_clear(&line, &maze.walls, 0.0));
    let shooting_only = PlanOptions {
        refine_rounds: 0,
        ..PlanOptions::default()
    };
    for seed in 0..4 {
        let plan = plan_with(&model, &maze, &maze_spec(4, 10_000), seed, &shooting_only).unwrap();
        assert!(plan.reached_goal, "seed {seed}");
        assert!(plan.candidates_reached_goal > 0);
        assert_plan_is_clear(&plan, &maze);
        // the way round the wall's end turns at least 90°
        assert!(plan.predicted.last().unwrap().heading >= FRAC_PI_2);
    }
}

#[test]
fn the_straight_line_to_the_goal_crosses_a_wall() {
    let maze = maze();
    let line = [p(maze.start.x, maze.start.y), maze.goal.center];
    assert!(!path_clear(&line, &maze.walls, 0.0));
}

#[test]
fn planner_never_returns_a_path_through_a_wall() {
    let model = SyntheticPrimitives::new();
    // The goal is sealed off by a closed box: no plan can reach it, yet every returned plan
    // must stay clear of every wall.
    let mut sealed = maze();
    let (cx, cy) = (30.0, 100.0);
    sealed.walls.extend([
        seg(cx - 20.0, cy - 20.0, cx + 20.0, cy - 20.0),
        seg(cx + 20.0, cy - 20.0, cx + 20.0, cy + 20.0),
        seg(cx + 20.0, cy + 20.0, cx - 20.0, cy + 20.0),
        seg(cx - 20.0, cy + 20.0, cx - 20.0, cy - 20.0),
    ]);
    for seed in 0..6 {
        let plan = plan(&model, &sealed, &maze_spec(6, 800), seed).unwrap();
        assert!(!plan.reached_goal);
        assert!(plan.predicted_goal_distance_mm > 20.0);
        assert_plan_is_clear(&plan, &sealed);
    }
    // And on the open maze with few candidates.
    let open = maze();
    for seed in 0..6 {
        let plan = plan(&model, &open, &maze_spec(4, 300), seed).unwrap();
        assert_plan_is_clear(&plan, &open);
    }
}

#[test]
fn planner_errors_are_typed() {
    let model = SyntheticPrimitives::new();
    let maze = maze();
    assert_eq!(
        plan(&model, &maze, &maze_spec(0, 10), 0),
        Err(PlanError::NoSteps)
    );
    assert_eq!(
        plan(&model, &maze, &maze_spec(3, 0), 0),
        Err(PlanError::NoCandidates)
    );
    let mut blocked = maze.clone();
    blocked.walls.push(seg(3.0, -10.0, 3.0, 10.0));
    assert!(matches!(
        plan(&model, &blocked, &maze_spec(3, 10), 0),
        Err(PlanError::StartBlocked { .. })
    ));
    // A wall just ahead of the start that every first step hits.
    let mut boxed = maze.clone();
    boxed.walls.extend([
        seg(-12.0, -12.0, 12.0, -12.0),
        seg(12.0, -12.0, 12.0, 12.0),
        seg(12.0, 12.0, -12.0, 12.0),
        seg(-12.0, 12.0, -12.0, -12.0),
    ]);
    assert_eq!(
        plan(&model, &boxed, &maze_spec(3, 50), 0),
        Err(PlanError::NoClearPath { tried: 50 })
    );
}

// ---- accuracy map ---------------------------------------------------------------------

#[test]
fn target_grid_covers_the_front_half_plane() {
    let grid = target_grid(50.0, 5);
    assert_eq!(grid.len(), 25);
    assert_eq!(grid[0], p(0.0, -50.0));
    assert_eq!(grid[24], p(50.0, 50.0));
    assert_eq!(grid[1], p(12.5, -50.0));
    assert!(grid.iter().all(|q| q.x >= 0.0 && q.y.abs() <= 50.0));
    assert!(target_grid(50.0, 0).is_empty());
    assert_eq!(target_grid(40.0, 1), vec![p(40.0, 0.0)]);
}

#[test]
fn solve_target_reaches_reachable_displacements() {
    let model = SyntheticPrimitives::new();
    for target in [p(45.0, 0.0), p(35.0, 15.0), p(38.0, -10.0)] {
        let sol = solve_target(&model, target, 3).unwrap();
        assert!(sol.predicted_error_mm < 0.5, "{target:?}: {sol:?}");
        let pred = model.predict(&sol.theta);
        assert!(close(pred.dx, sol.predicted.x) && close(pred.dy, sol.predicted.y));
        assert_eq!(sol, solve_target(&model, target, 3).unwrap());
    }
    // Out of reach: the best effort is reported with its error.
    let far = solve_target(&model, p(0.0, 50.0), 3).unwrap();
    assert!(far.predicted_error_mm > 10.0);
}

// ---- data set -------------------------------------------------------------------------

#[test]
fn primitive_data_reads_the_trial_log() {
    let params = vec![
        Param {
            name: "amp_l".into(),
            lo: 0.2,
            hi: 1.0,
            unit: Unit::None,
        },
        Param {
            name: "amp_r".into(),
            lo: 0.2,
            hi: 1.0,
            unit: Unit::None,
        },
    ];
    let log = r#"{"study":"curve","repeat":0,"trial":0,"params":{"amp_l":0.5,"amp_r":0.9},"context":{"tx":40,"ty":0},"metrics":{"dx":40.0,"dy":6.0,"heading":30.0},"objectives":[6.0],"status":"ok","seconds":0.1}
{"study":"curve","repeat":0,"trial":1,"params":{"amp_l":0.6,"amp_r":0.6},"context":{},"metrics":{},"objectives":[],"status":"failed","error":"the robot fell","seconds":0.1}

{"study":"curve","repeat":0,"trial":2,"params":{"amp_l":0.7},"context":{},"metrics":{"dx":1,"dy":2,"heading":3},"objectives":[1],"status":"ok","seconds":0.1}
{"study":"other","repeat":0,"trial":0,"params":{"amp_l":0.3,"amp_r":0.4},"context":{},"metrics":{"dx":30.0,"dy":-1.0,"heading":-90.0},"objectives":[1],"status":"ok","seconds":0.1}
"#;
    let all = PrimitiveData::from_jsonl(&params, &MetricNames::default(), log, None).unwrap();
    assert_eq!(all.len(), 2);
    assert_eq!(all.excluded, 2);
    assert_eq!(all.param_names, vec!["amp_l", "amp_r"]);
    assert_eq!(all.bounds, vec![(0.2, 1.0), (0.2, 1.0)]);
    assert_eq!(all.theta[0], vec![0.5, 0.9]);
    assert!(close(all.heading[0], 30f64.to_radians()));
    assert!(close(all.heading[1], -FRAC_PI_2));
    let curve =
        PrimitiveData::from_jsonl(&params, &MetricNames::default(), log, Some("curve")).unwrap();
    assert_eq!(curve.len(), 1);
    assert!(matches!(
        PrimitiveData::from_jsonl(&params, &MetricNames::default(), "{not json", None),
        Err(DataError::Malformed { line: 1, .. })
    ));
    assert!(matches!(
        PrimitiveData::from_jsonl(&params, &MetricNames::default(), "", None),
        Err(DataError::Empty { excluded: 0 })
    ));
}

/// Maze design survey: shooting-only success over 20 seeds for candidate mazes;
/// `--ignored --nocapture` to print.
#[test]
#[ignore]
fn survey_seeds() {
    let model = SyntheticPrimitives::new();
    for (gx, gy, wall_end) in [
        (30.0, 100.0, 75.0),
        (75.0, 105.0, 75.0),
        (60.0, 100.0, 75.0),
        (50.0, 100.0, 60.0),
    ] {
        let mut maze = maze();
        maze.goal.center = p(gx, gy);
        maze.walls[4] = seg(-25.0, 45.0, wall_end, 45.0);
        for steps in [4, 5, 6] {
            let mut refined_ok = 0;
            for seed in 0..20 {
                refined_ok += plan(&model, &maze, &maze_spec(steps, 10_000), seed)
                    .unwrap()
                    .reached_goal as usize;
            }
            println!("goal ({gx},{gy}) wall end {wall_end} steps {steps}: with refinement reached {refined_ok}/20");
            let mut ok = 0;
            let mut hits = 0;
            let mut d = vec![];
            let mut sd = vec![];
            for seed in 0..20 {
                let plan = plan_with(
                    &model,
                    &maze,
                    &maze_spec(steps, 10_000),
                    seed,
                    &PlanOptions {
                        refine_rounds: 0,
                        ..PlanOptions::default()
                    },
                )
                .unwrap();
                ok += plan.reached_goal as usize;
                hits += plan.candidates_reached_goal;
                d.push((plan.predicted_goal_distance_mm * 10.0).round() / 10.0);
                sd.push(plan.predicted_sd_mm.last().unwrap().round());
            }
            println!("goal ({gx},{gy}) wall end {wall_end} steps {steps}: shooting-only reached {ok}/20, raw hits {hits}, dist {d:?} sd {sd:?}");
        }
    }
}

/// Median wall time of a 10,000-candidate, 6-step plan on the maze; `--ignored` to run.
#[test]
#[ignore]
fn timing_10000_candidates() {
    let model = SyntheticPrimitives::new();
    let maze = maze();
    let spec = maze_spec(6, 10_000);
    let mut times: Vec<f64> = (0..7)
        .map(|seed| {
            let t = std::time::Instant::now();
            let plan = plan(&model, &maze, &spec, seed).unwrap();
            assert!(plan.candidates_tried == 10_000);
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    eprintln!(
        "synthetic model, 10,000 candidates x 6 steps: median {:.1} ms (min {:.1}, max {:.1})",
        times[3], times[0], times[6]
    );
    let mut shooting_only: Vec<f64> = (0..7)
        .map(|seed| {
            let t = std::time::Instant::now();
            let options = PlanOptions {
                refine_rounds: 0,
                ..PlanOptions::default()
            };
            plan_with(&model, &maze, &spec, seed, &options).unwrap();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    shooting_only.sort_by(f64::total_cmp);
    eprintln!("  shooting only: median {:.1} ms", shooting_only[3]);
}

mod random_mazes {
    use super::*;
    use proptest::prelude::*;

    fn wall() -> impl Strategy<Value = Segment> {
        (
            -30.0..130.0f64,
            -30.0..130.0f64,
            -30.0..130.0f64,
            -30.0..130.0f64,
        )
            .prop_map(|(ax, ay, bx, by)| seg(ax, ay, bx, by))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

        /// Whatever the walls, a returned plan's sampled path keeps the footprint clearance.
        #[test]
        fn plans_never_cross_walls(walls in prop::collection::vec(wall(), 1..8), seed in 0u64..1000) {
            let mut maze = maze();
            maze.walls.extend(walls);
            match plan(&SyntheticPrimitives::new(), &maze, &maze_spec(4, 200), seed) {
                Ok(plan) => {
                    prop_assert!(path_clear(&plan.path, &maze.walls, FOOTPRINT_RADIUS_MM));
                    prop_assert!(plan.predicted_goal_distance_mm.is_finite());
                }
                Err(PlanError::StartBlocked { .. }) | Err(PlanError::NoClearPath { .. }) => {}
                Err(e) => prop_assert!(false, "unexpected error {e}"),
            }
        }

        /// The exact distance agrees with brute force: never above the sampled minimum, and
        /// within the sampling resolution of it.
        #[test]
        fn segment_distance_matches_brute_force(a in wall(), b in wall()) {
            let exact = segment_distance(&a, &b);
            let n = 400;
            let at = |s: &Segment, t: f64| p(s.a.x + t * (s.b.x - s.a.x), s.a.y + t * (s.b.y - s.a.y));
            let mut sampled = f64::INFINITY;
            for i in 0..=n {
                let q = at(&a, i as f64 / n as f64);
                sampled = sampled.min(point_segment_distance(q, b.a, b.b));
            }
            let len = (a.b.x - a.a.x).hypot(a.b.y - a.a.y);
            prop_assert!(exact <= sampled + 1e-9);
            prop_assert!(sampled - exact <= len / n as f64 + 1e-9);
            prop_assert!((exact - segment_distance(&b, &a)).abs() < 1e-9);
        }
    }
}

/// A 4-parameter stand-in for the hexapod's (freq, phase, amp_l, amp_r): step length scales
/// with frequency, mean amplitude and phase efficiency, so most of the box walks little.
struct FourParam {
    bounds: Vec<(f64, f64)>,
}

impl PrimitiveModel for FourParam {
    fn dim(&self) -> usize {
        4
    }
    fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }
    fn predict(&self, t: &[f64]) -> StepPrediction {
        let (freq, phase, l, r) = (t[0], t[1], t[2], t[3]);
        let efficiency = 0.5 + 0.5 * (phase - 1.0).cos();
        let length = 70.0 * (freq / 60.0) * (l + r) / 2.0 * efficiency;
        let turn = 60f64.to_radians() * (r - l) * (freq / 60.0);
        let (f, g) = if turn.abs() < 1e-9 {
            (1.0, 0.0)
        } else {
            (turn.sin() / turn, (1.0 - turn.cos()) / turn)
        };
        let sd = 0.05 * length + 0.5;
        StepPrediction {
            dx: length * f,
            dy: length * g,
            dheading: turn,
            var_dx: sd * sd,
            var_dy: sd * sd,
            var_dheading: 2f64.to_radians().powi(2),
        }
    }
}

/// Survey with the 4-parameter stand-in; `--ignored --nocapture` to print.
#[test]
#[ignore]
fn survey_four_parameters() {
    let model = FourParam {
        bounds: vec![(1.0, 60.0), (-PI, PI), (0.0, 1.0), (0.0, 1.0)],
    };
    for (name, maze) in [("spec maze", maze()), ("easier maze", easier_maze())] {
        for steps in [4, 6] {
            let (mut ok, mut raw, mut d) = (0, 0, vec![]);
            for seed in 0..10 {
                let plan = plan(&model, &maze, &maze_spec(steps, 10_000), seed).unwrap();
                ok += plan.reached_goal as usize;
                raw += plan.candidates_reached_goal;
                d.push(plan.predicted_goal_distance_mm.round());
            }
            println!("{name} steps {steps}: reached {ok}/10, raw hits {raw}, dist {d:?}");
        }
    }
}

#[test]
fn geodesic_scoring_escapes_the_wall_trap() {
    // With mostly short steps, the straight-distance score parks in front of the wall; the
    // distance measured round the walls rewards walking round its end.
    let model = FourParam {
        bounds: vec![(1.0, 60.0), (-PI, PI), (0.0, 1.0), (0.0, 1.0)],
    };
    let maze = maze();
    let straight = PlanOptions {
        geodesic_cell_mm: None,
        ..PlanOptions::default()
    };
    let (mut geodesic_sum, mut straight_sum) = (0.0, 0.0);
    for seed in 0..4 {
        let g = plan(&model, &maze, &maze_spec(6, 4000), seed).unwrap();
        let s = plan_with(&model, &maze, &maze_spec(6, 4000), seed, &straight).unwrap();
        assert_plan_is_clear(&g, &maze);
        assert_plan_is_clear(&s, &maze);
        geodesic_sum += g.predicted_goal_distance_mm;
        straight_sum += s.predicted_goal_distance_mm;
    }
    assert!(
        geodesic_sum < straight_sum,
        "geodesic {geodesic_sum} vs straight {straight_sum}"
    );
}
