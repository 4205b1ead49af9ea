//! Stand-alone maze study (issue 14): for each maze × data seed, fit g on the curve data,
//! check its calibration, plan open loop with the risk-aware planner, execute in the
//! simulator with the walls, and replan after every step when the open loop misses.
//!
//! ```sh
//! cargo run --release --example maze_study -- \
//!     --data '/tmp/mz/{seed}/out/data-curve' --seeds 0,1,2,3,4 \
//!     specs/maze.flik examples/mazes/*.flik
//! ```
//!
//! `--data` is a folder pattern (`{seed}` replaced) holding a curve run's `trials.jsonl`
//! (e.g. the `data-curve/` folder `flik run specs/maze.flik --seed S` makes on a fresh
//! checkout). Options: `--curve FILE` (default `specs/curve.flik`), `--risk R` (0.05),
//! `--candidates N` (the spec's), `--no-replan`, `--accuracy` (also execute g's solutions
//! over the reachable part of the 9 × 9 target grid, and score their calibration),
//! `--jitter J` and `--refine-rounds R` (the planner's proposal jitter and local refinement
//! rounds; default the maze stage's 0 and 0), `--steps-csv FILE` (one row per open-loop plan
//! step: g's prediction and sd, the step as executed in the chain, the same θ from rest on
//! flat ground (a fresh settled robot, as the curve trials start), and the same θ after a
//! 5-s walk of itself without re-centring (steady gait); diagnoses the chained-step
//! calibration), `--recorded-data` (fit g on the data run's own outcomes, where each trial
//! ended with the body still moving, instead of on each θ executed rest to rest as the maze
//! stage does), `--beam-width N` (the planner's beam search, default the maze stage's 16;
//! 0 for random shooting alone).
#![allow(clippy::print_stdout, clippy::print_stderr)]

use flik::eval::{TrialInput, Values};
use flik::gp::GpConfig;
use flik::primitives::{
    calibration, cross_validated, plan_risk_aware, reachable_targets, relative_step, solve_target,
    target_grid, Calibration, LearnedPrimitives, MetricNames, PrimitiveData, PrimitiveModel,
    RiskOptions, StepOutcome, StepPrediction,
};
use flik::sim::{settled_pose, HexapodEvaluator, Transition, TrialSetup};
use flik::spec::{EvaluatorSpec, Experiment, Maze, Pose2, RobotSpec, Terrain};
use std::path::{Path, PathBuf};

type Error = Box<dyn std::error::Error>;

struct Args {
    data: String,
    seeds: Vec<u64>,
    curve: PathBuf,
    mazes: Vec<PathBuf>,
    risk: f64,
    candidates: Option<usize>,
    replan: bool,
    accuracy: bool,
    steps_csv: Option<PathBuf>,
    jitter: Option<f64>,
    refine_rounds: Option<usize>,
    recorded_data: bool,
    beam_width: Option<usize>,
}

fn parse_args() -> Result<Args, Error> {
    let mut args = Args {
        data: "/tmp/mz/{seed}/out/data-curve".into(),
        seeds: vec![0, 1, 2, 3, 4],
        curve: PathBuf::from("specs/curve.flik"),
        mazes: Vec::new(),
        risk: RiskOptions::default().risk,
        candidates: None,
        replan: true,
        accuracy: false,
        steps_csv: None,
        jitter: None,
        refine_rounds: None,
        recorded_data: false,
        beam_width: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--data" => args.data = value()?,
            "--seeds" => {
                args.seeds = value()?
                    .split(',')
                    .map(|s| s.trim().parse())
                    .collect::<Result<_, _>>()?
            }
            "--curve" => args.curve = value()?.into(),
            "--risk" => args.risk = value()?.parse()?,
            "--candidates" => args.candidates = Some(value()?.parse()?),
            "--no-replan" => args.replan = false,
            "--accuracy" => args.accuracy = true,
            "--steps-csv" => args.steps_csv = Some(value()?.into()),
            "--jitter" => args.jitter = Some(value()?.parse()?),
            "--refine-rounds" => args.refine_rounds = Some(value()?.parse()?),
            "--recorded-data" => args.recorded_data = true,
            "--beam-width" => args.beam_width = Some(value()?.parse()?),
            _ => args.mazes.push(a.into()),
        }
    }
    if args.mazes.is_empty() {
        args.mazes.push("specs/maze.flik".into());
    }
    Ok(args)
}

fn load_experiment(path: &Path) -> Result<Experiment, Error> {
    let (spec, _) = flik::load::load(path, &[]).map_err(|d| format!("{}: {d}", path.display()))?;
    spec.experiments
        .into_iter()
        .next()
        .ok_or_else(|| format!("{}: no experiment", path.display()).into())
}

fn maze_of(e: &Experiment) -> Result<(RobotSpec, Maze), Error> {
    match &e.evaluator {
        EvaluatorSpec::Hexapod(robot) => match &robot.terrain {
            Terrain::Maze(m) => Ok((robot.clone(), m.clone())),
            _ => Err(format!("{}: no maze terrain", e.name).into()),
        },
        _ => Err(format!("{}: not the hexapod", e.name).into()),
    }
}

/// θ → CPG through the curve experiment's evaluator (as the maze experiment does).
struct Steps {
    evaluator: HexapodEvaluator,
    names: Vec<String>,
    curve: Experiment,
}

impl Steps {
    fn new(curve: &Experiment) -> Result<Self, Error> {
        let EvaluatorSpec::Hexapod(robot) = &curve.evaluator else {
            return Err("curve does not run the hexapod".into());
        };
        let gait = curve.gaits.first().ok_or("curve has no gait")?;
        Ok(Steps {
            evaluator: HexapodEvaluator::new(
                robot,
                gait,
                curve.trial_seconds,
                &curve.params,
                curve.context.as_ref(),
            )?,
            names: curve.params.iter().map(|p| p.name.clone()).collect(),
            curve: curve.clone(),
        })
    }

    fn input(&self, theta: &[f64]) -> TrialInput {
        TrialInput {
            trial: 0,
            params: self
                .names
                .iter()
                .cloned()
                .zip(theta.iter().copied())
                .collect::<Values>(),
            context: Values::new(),
        }
    }

    /// Executes a sequence from `start` as the maze does (legs re-centred after every step):
    /// per-step executed poses (the settled start first), contacts.
    fn execute(
        &self,
        setup: &TrialSetup,
        start: Pose2,
        thetas: &[Vec<f64>],
    ) -> Result<(Vec<Pose2>, usize, bool), Error> {
        self.execute_with(setup, start, thetas, Transition::Recentre)
    }

    fn execute_with(
        &self,
        setup: &TrialSetup,
        start: Pose2,
        thetas: &[Vec<f64>],
        transition: Transition,
    ) -> Result<(Vec<Pose2>, usize, bool), Error> {
        let cpgs = thetas
            .iter()
            .map(|t| self.evaluator.cpg_params(&self.input(t)))
            .collect::<Result<Vec<_>, _>>()?;
        let seconds = self.curve.trial_seconds;
        let result = flik::sim::simulate_sequence(setup, start, &cpgs, seconds, transition)?;
        Ok((result.step_poses, result.wall_contacts, result.fell))
    }

    /// One flat-ground trial: its (dx, dy, heading change).
    fn single(&self, theta: &[f64]) -> Result<StepOutcome, Error> {
        let setup = TrialSetup::from_overrides(&Default::default(), Vec::new())?;
        let (poses, _, _) = self.execute(
            &setup,
            Pose2 {
                x: 0.0,
                y: 0.0,
                heading: 0.0,
            },
            &[theta.to_vec()],
        )?;
        Ok(relative_step(poses[0], poses[1]))
    }

    /// The same θ walked twice on flat ground without re-centring in between: its second step
    /// (steady gait, no start-up).
    fn steady(&self, theta: &[f64]) -> Result<StepOutcome, Error> {
        let setup = TrialSetup::from_overrides(&Default::default(), Vec::new())?;
        let origin = Pose2 {
            x: 0.0,
            y: 0.0,
            heading: 0.0,
        };
        let (poses, _, _) = self.execute_with(
            &setup,
            origin,
            &[theta.to_vec(), theta.to_vec()],
            Transition::Continue,
        )?;
        Ok(relative_step(poses[1], poses[2]))
    }
}

fn goal_distance(maze: &Maze, p: Pose2) -> f64 {
    (p.x - maze.goal.center.x).hypot(p.y - maze.goal.center.y)
}

fn print_calibration(c: &Calibration) {
    println!(
        "  calibration [{}], n = {}: 1-sd {:.0}/{:.0}/{:.0} %  2-sd {:.0}/{:.0}/{:.0} % (dx/dy/heading); \
         2-D Mahalanobis 1-sd {:.0} %, 2-sd {:.0} %; rms z {:.2}/{:.2}/{:.2}; mean z {:+.2}/{:+.2}/{:+.2}; median error {:.1} mm vs median sd {:.1} mm",
        c.source,
        c.samples,
        100.0 * c.dx.within_1sd,
        100.0 * c.dy.within_1sd,
        100.0 * c.heading.within_1sd,
        100.0 * c.dx.within_2sd,
        100.0 * c.dy.within_2sd,
        100.0 * c.heading.within_2sd,
        100.0 * c.position.within_1sd,
        100.0 * c.position.within_2sd,
        c.dx.rms_z,
        c.dy.rms_z,
        c.heading.rms_z,
        c.dx.mean_z,
        c.dy.mean_z,
        c.heading.mean_z,
        c.position.median_error_mm,
        c.position.median_sd_mm,
    );
}

struct Row {
    maze: String,
    seed: u64,
    steps: usize,
    p_success: f64,
    open_reached: bool,
    open_contacts: usize,
    /// The chassis touched the ground or the body tilted past 45° during the execution.
    open_fell: bool,
    open_dist: f64,
    planned_vs_executed: f64,
    replanned: Option<(bool, usize, usize, f64)>,
}

fn main() -> Result<(), Error> {
    let args = parse_args()?;
    let curve = load_experiment(&args.curve)?;
    let steps_of = Steps::new(&curve)?;
    let gp = GpConfig::default();
    let mut rows: Vec<Row> = Vec::new();
    let mut executed_pred: Vec<StepPrediction> = Vec::new();
    let mut executed_obs: Vec<StepOutcome> = Vec::new();
    let mut map_pred: Vec<StepPrediction> = Vec::new();
    let mut map_obs: Vec<StepOutcome> = Vec::new();
    let mut csv = String::from(
        "seed,maze,k,freq,phase,amp_l,amp_r,p_dx,p_dy,p_dh,sd_dx,sd_dy,sd_dh,\
         c_dx,c_dy,c_dh,r_dx,r_dy,r_dh,s_dx,s_dy,s_dh\n",
    );
    let mut rest_obs: Vec<StepOutcome> = Vec::new();
    let mut steady_obs: Vec<StepOutcome> = Vec::new();
    for &seed in &args.seeds {
        let dir = PathBuf::from(args.data.replace("{seed}", &seed.to_string()));
        let jsonl = std::fs::read_to_string(dir.join("trials.jsonl"))?;
        let study = curve.name.clone();
        let all = PrimitiveData::from_jsonl(
            &curve.params,
            &MetricNames::default(),
            &jsonl,
            Some(&study),
        )?;
        // repeat 0 of the main study: the first 250 lines of that study in a minimal run.
        let mut data = all.subset(&(0..all.len().min(250)).collect::<Vec<_>>());
        if !args.recorded_data {
            // As the maze stage does (`run::maze`'s `library`): each library θ executed once
            // more as a chained primitive is (from rest, walk, re-centre, at rest), and g
            // fitted on those steps.
            use rayon::prelude::*;
            let outcomes = data
                .theta
                .par_iter()
                .map(|t| steps_of.single(t).map_err(|e| e.to_string()))
                .collect::<Result<Vec<_>, _>>()?;
            for (i, o) in outcomes.into_iter().enumerate() {
                data.dx[i] = o.dx;
                data.dy[i] = o.dy;
                data.heading[i] = o.dheading;
            }
        }
        let t0 = std::time::Instant::now();
        let g = LearnedPrimitives::fit(&data, &gp)?;
        println!(
            "seed {seed}: g fitted on {} trials in {:.1} s",
            data.len(),
            t0.elapsed().as_secs_f64()
        );
        print_calibration(&cross_validated(&data, 5, &gp)?);
        if args.accuracy {
            let targets = target_grid(60.0, 9);
            let reachable = reachable_targets(&data, &targets);
            let mut errors = Vec::new();
            for &i in &reachable {
                let sol = solve_target(&g, targets[i], seed ^ i as u64)?;
                let out = steps_of.single(&sol.theta)?;
                errors.push((out.dx - targets[i].x).hypot(out.dy - targets[i].y));
                map_pred.push(g.predict(&sol.theta));
                map_obs.push(out);
            }
            errors.sort_by(f64::total_cmp);
            println!(
                "  accuracy map: {} of {} targets inside the data's hull; g median error there {:.1} mm",
                reachable.len(),
                targets.len(),
                errors.get(errors.len() / 2).copied().unwrap_or(f64::NAN)
            );
        }
        for path in &args.mazes {
            let experiment = load_experiment(path)?;
            let (robot, maze) = maze_of(&experiment)?;
            let mut plan_spec = experiment.plan.clone().ok_or("no plan")?;
            if let Some(c) = args.candidates {
                plan_spec.candidates = c;
            }
            // The maze stage's planner (`flik::run::maze::library_planner`), unless overridden.
            let defaults = flik::run::maze::library_planner();
            let options = RiskOptions {
                risk: args.risk,
                proposals: Some(data.theta.clone()),
                proposal_jitter: args.jitter.unwrap_or(defaults.proposal_jitter),
                refine_rounds: args.refine_rounds.unwrap_or(defaults.refine_rounds),
                beam_width: args.beam_width.unwrap_or(defaults.beam_width),
                ..defaults
            };
            let setup = TrialSetup::from_overrides(&robot.overrides, maze.walls.clone())?;
            // Plans start where the settled robot stands, as the main job's do.
            let planning = Maze {
                start: settled_pose(&setup, maze.start)?,
                ..maze.clone()
            };
            let t0 = std::time::Instant::now();
            let plan = plan_risk_aware(&g, &planning, &plan_spec, seed, &options)?;
            let plan_s = t0.elapsed().as_secs_f64();
            let (poses, contacts, fell) = steps_of.execute(&setup, maze.start, &plan.plan.steps)?;
            let end = *poses.last().ok_or("no pose")?;
            let planned_end = *plan.plan.predicted.last().ok_or("no prediction")?;
            for (k, theta) in plan.plan.steps.iter().enumerate() {
                let p = g.predict(theta);
                let c = relative_step(poses[k], poses[k + 1]);
                executed_pred.push(p);
                executed_obs.push(c);
                if args.steps_csv.is_some() {
                    let r = steps_of.single(theta)?;
                    let st = steps_of.steady(theta)?;
                    rest_obs.push(r);
                    steady_obs.push(st);
                    let nums = theta
                        .iter()
                        .copied()
                        .chain([p.dx, p.dy, p.dheading])
                        .chain([p.var_dx.sqrt(), p.var_dy.sqrt(), p.var_dheading.sqrt()])
                        .chain([c.dx, c.dy, c.dheading, r.dx, r.dy, r.dheading])
                        .chain([st.dx, st.dy, st.dheading])
                        .map(|v| format!("{v}"))
                        .collect::<Vec<_>>()
                        .join(",");
                    csv.push_str(&format!("{seed},{},{k},{nums}\n", experiment.name));
                }
            }
            let open_reached = goal_distance(&maze, end) <= maze.goal.radius;
            let replanned = if args.replan && !(open_reached && contacts == 0) {
                Some(replan(
                    &g,
                    &maze,
                    &plan_spec,
                    seed,
                    &options,
                    &setup,
                    &steps_of,
                    planning.start,
                )?)
            } else {
                None
            };
            let row = Row {
                maze: experiment.name.clone(),
                seed,
                steps: plan.plan.steps.len(),
                p_success: plan.success_probability,
                open_reached,
                open_contacts: contacts,
                open_fell: fell,
                open_dist: goal_distance(&maze, end),
                planned_vs_executed: (planned_end.x - end.x).hypot(planned_end.y - end.y),
                replanned,
            };
            println!(
                "  {:<11} steps {} P(success) {:.2} (search {:.2}, clear {:.2}, goal {:.2}) plan {:.1} s | open loop: {} contacts {}{} end {:.1} mm from goal, planned vs executed {:.1} mm{}",
                row.maze,
                row.steps,
                row.p_success,
                plan.search_success_probability,
                plan.clear_probability,
                plan.goal_probability,
                plan_s,
                if row.open_reached { "REACHED" } else { "missed " },
                row.open_contacts,
                if row.open_fell { " FELL" } else { "" },
                row.open_dist,
                row.planned_vs_executed,
                match row.replanned {
                    Some((r, c, n, d)) => format!(" | replanned: {} contacts {c} in {n} steps, {d:.1} mm", if r { "REACHED" } else { "missed" }),
                    None => String::new(),
                }
            );
            rows.push(row);
        }
    }
    println!("\nsummary (open loop success = inside the goal with 0 wall contacts):");
    println!("| maze | seed | steps | predicted P(success) | open loop | contacts | end–goal mm | planned vs executed mm | replanned |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {} | {:.2} | {} | {} | {:.1} | {:.1} | {} |",
            r.maze,
            r.seed,
            r.steps,
            r.p_success,
            if r.open_reached { "reached" } else { "missed" },
            r.open_contacts,
            r.open_dist,
            r.planned_vs_executed,
            match r.replanned {
                Some((true, c, n, _)) => format!("reached, {c} contacts, {n} steps"),
                Some((false, c, n, _)) => format!("missed, {c} contacts, {n} steps"),
                None => "-".into(),
            }
        );
    }
    let ok = rows
        .iter()
        .filter(|r| r.open_reached && r.open_contacts == 0)
        .count();
    let fallback = rows
        .iter()
        .filter(|r| {
            (r.open_reached && r.open_contacts == 0)
                || r.replanned
                    .is_some_and(|(reached, c, _, _)| reached && c == 0)
        })
        .count();
    let fell = rows.iter().filter(|r| r.open_fell).count();
    let mean_p = rows.iter().map(|r| r.p_success).sum::<f64>() / rows.len().max(1) as f64;
    println!(
        "\nopen loop: {ok} of {} cases reach the goal with 0 contacts (mean predicted P {:.2}); with the replanned fallback {fallback} of {}; the chassis touched the ground or the body tipped in {fell} open-loop executions",
        rows.len(),
        mean_p,
        rows.len()
    );
    print_calibration(&calibration(
        "open-loop maze steps, executed in a chain",
        &executed_pred,
        &executed_obs,
    ));
    if let Some(path) = &args.steps_csv {
        std::fs::write(path, &csv)?;
        print_calibration(&calibration(
            "the same plan steps, each from rest on flat ground",
            &executed_pred,
            &rest_obs,
        ));
        print_calibration(&calibration(
            "the same plan steps, each after a 5-s walk of itself",
            &executed_pred,
            &steady_obs,
        ));
    }
    if !map_pred.is_empty() {
        print_calibration(&calibration(
            "accuracy-map executions (reachable targets)",
            &map_pred,
            &map_obs,
        ));
    }
    Ok(())
}

/// Closed loop: plan from the observed pose, execute its first step, repeat (at most twice
/// the plan's steps). Returns (reached, contacts, steps, end distance).
#[allow(clippy::too_many_arguments)]
fn replan(
    g: &LearnedPrimitives,
    maze: &Maze,
    spec: &flik::spec::PlanSpec,
    seed: u64,
    options: &RiskOptions,
    setup: &TrialSetup,
    steps_of: &Steps,
    start: Pose2,
) -> Result<(bool, usize, usize, f64), Error> {
    let mut executed: Vec<Vec<f64>> = Vec::new();
    let mut pose = start;
    let mut contacts = 0;
    while executed.len() < 2 * spec.steps && goal_distance(maze, pose) > maze.goal.radius {
        let here = Maze {
            start: pose,
            ..maze.clone()
        };
        let mut opts = options.clone();
        let step_seed = seed ^ ((executed.len() as u64 + 1) << 20);
        let mut next = plan_risk_aware(g, &here, spec, step_seed, &opts);
        while matches!(next, Err(flik::primitives::PlanError::StartBlocked { .. }))
            && opts.clearance_mm > 0.5
        {
            opts.clearance_mm /= 2.0;
            next = plan_risk_aware(g, &here, spec, step_seed, &opts);
        }
        let Ok(next) = next else { break };
        let Some(theta) = next.plan.steps.first().cloned() else {
            break;
        };
        executed.push(theta);
        let (poses, c, _) = steps_of.execute(setup, maze.start, &executed)?;
        pose = *poses.last().ok_or("no pose")?;
        contacts = c;
    }
    let d = goal_distance(maze, pose);
    Ok((d <= maze.goal.radius, contacts, executed.len(), d))
}
