//! The maze stage of the interpreter (paper §VI-G, issue 7): an experiment with `data from` + `plan { }`
//! reuses a curve experiment's trials, learns the primitive model `g`, compares `g` with the
//! cBO policy over a grid of targets (Fig. 11), plans a path through the maze with `g` and
//! executes it in the simulator with the walls present (Fig. 12).
//!
//! Data: `data from "curve.flik"` is resolved relative to the spec's folder; its trials are
//! read from the interpreter's default output folder of that experiment, `runs/<name>/`
//! (relative to the working folder, as `flik run` writes it), or [`MazeOptions::data_dir`].
//! A run there is reused when its `run.json` fingerprint matches the file as it is now (with
//! the `--set` texts recorded in `run.json`, so a reduced run made with `--set repeat=1` is
//! reused as such and said so in `summary.json`) and its log is complete; an incomplete one is
//! resumed, a missing one is run first at the file's own budget; a run of a different version
//! of the file is refused. The training set is the paper's "learned within 250 trials": the
//! trials of repeat 0 of the main cBO study, failed ones left out.
//!
//! Accuracy map: an `n × n` grid of targets over the front area (`x ∈ [0, e]`,
//! `y ∈ [−e, e]`, `e` the smallest context bound); at each, the cBO policy (the curve's
//! optimizer rebuilt and told the same repeat-0 trials, then `recommend(target)`) and
//! `solve_target(g, target)` are executed on flat ground for one trial length; the error is
//! `|(dx, dy) − target|` (mm).
//!
//! Calibration (`maze.calibration`): g's predicted 1-sd / 2-sd regions against what happened
//! on steps it was not fitted on: its training trials by k-fold cross-validation, every
//! accuracy-map execution, and the open-loop plan's steps as executed in a chain.
//!
//! Maze: the risk-aware planner (`plan_risk_aware`, [`RiskOptions`]) from the maze's start:
//! each of `plan.candidates` random sequences is scored by the probability, sampling g's
//! posterior through the chained steps, that it ends inside the goal and touches no wall,
//! under the chance constraint P(wall) ≤ `plan.risk`; among equally likely ones the shorter
//! wins. Candidate steps are drawn round the training θ (5 % of each range jitter): g,
//! trained on 250 cBO trials clustered round five targets, knows little elsewhere. With
//! `plan.refine = k`, the chosen plan is executed k times first (study `maze/refine`), its
//! steps added to g's data, g refitted and the plan remade. Then the sequence runs in the
//! simulator with the walls (open loop). If that misses the goal or touches a wall, a
//! closed-loop run replans (risk-aware) from the observed pose after each executed step
//! (receding horizon, `plan.steps` ahead, at most `2 · plan.steps` steps in all); both are
//! reported, and `reached_by` says which one reached the goal.
//!
//! Outputs: `trials.jsonl` (every simulator execution, the interpreter's record format;
//! studies `accuracy/cbo`, `accuracy/g`, `maze/refine`, `maze/open_loop`, `maze/replanned`),
//! `run.json`, `summary.json`, `accuracy_map.{svg,csv}`, `maze_path.{svg,csv}` (and
//! `maze_path_replanned.{svg,csv}`), `maze_plan.csv`, `maze_calibration.{svg,csv}`.

mod accuracy;
mod data;
mod execute;
mod figures;
mod steps;
mod summary;

use crate::eval::{TrialInput, Values};
use crate::gp::GpConfig;
use crate::opt::{Observation, Outcome};
use crate::primitives::{
    calibration, compose, cross_validated_with, outcomes, plan_refined, plan_risk_aware,
    reachable_targets, relative_step, solve_target, target_grid, Calibration, DataError,
    LearnedPrimitives, MetricNames, Plan, PlanError, PrimitiveData, PrimitiveFitError,
    PrimitiveModel, PrimitiveTrial, RefineError, RiskOptions, StepOutcome, StepPrediction,
};
use crate::report::{
    self, Figure, HeatmapPanel, Heatmaps, MazeFigure, ParetoFronts, PlannedPoint, PointSet,
};
use crate::run::folder::RunFolder;
use crate::run::log::{self, RunMeta, Status, TrialRecord, RUN_FILE, TRIALS_FILE};
use crate::run::plan::{self as run_plan, StudyRole};
use crate::run::pool::Pool;
use crate::run::{ExperimentReport, RunOptions};
use crate::sim::{HexapodEvaluator, TrialSetup};
use crate::spec::{
    EvaluatorSpec, Experiment, Gait, Maze, PlanSpec, Point2, Pose2, RobotSpec, Spec, Terrain,
};
use accuracy::*;
use data::*;
use execute::*;
use figures::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use steps::*;
pub use summary::*;

/// Why the maze experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum MazeError {
    #[error("experiment '{0}': a `plan` needs `data from` another experiment")]
    NoData(String),
    #[error("{path}: {message}")]
    Load { path: PathBuf, message: String },
    #[error("{0}")]
    Unsupported(String),
    #[error("running the data experiment: {0}")]
    DataRun(Box<crate::run::RunError>),
    #[error(transparent)]
    Folder(Box<crate::run::RunError>),
    #[error("interrupted")]
    Interrupted,
    #[error("{dir}: {message}")]
    DataFolder { dir: PathBuf, message: String },
    #[error("training data: {0}")]
    Data(#[from] DataError),
    #[error(transparent)]
    Fit(#[from] PrimitiveFitError),
    #[error("planning: {0}")]
    Plan(#[from] PlanError),
    #[error("the cBO policy: {0}")]
    Policy(#[from] crate::opt::OptError),
    #[error("simulator: {0}")]
    Sim(String),
    #[error(transparent)]
    Log(#[from] log::LogError),
    #[error(transparent)]
    Report(#[from] report::ReportError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// How to run a maze experiment.
#[derive(Debug, Clone)]
pub struct MazeOptions {
    /// Overrides the experiment's seed.
    pub seed: Option<u64>,
    /// Parallel simulator executions (0 or 1: sequential). Also the data run's `--jobs`.
    pub jobs: usize,
    pub quiet: bool,
    /// Discard an existing run in the output folder (`--fresh`).
    pub fresh: bool,
    /// The `--set` texts (part of the fingerprint).
    pub overrides_text: Vec<String>,
    /// Where the data experiment's run lives; default `runs/<name>/`.
    pub data_dir: Option<PathBuf>,
    /// The risk-aware planner's settings; its `risk` is replaced by the spec's `plan { risk }`.
    pub planner: RiskOptions,
    /// Folds of the cross-validated calibration of g on its training trials.
    pub calibration_folds: usize,
    /// Draw the planner's candidate steps around the training θ (jittered), not uniformly.
    pub propose_from_data: bool,
    /// Closed-loop replanning when the open-loop execution misses the goal.
    pub replan: bool,
    pub gp: GpConfig,
}

impl Default for MazeOptions {
    fn default() -> Self {
        MazeOptions {
            seed: None,
            jobs: 1,
            quiet: false,
            fresh: false,
            overrides_text: Vec::new(),
            data_dir: None,
            planner: RiskOptions::default(),
            calibration_folds: 5,
            propose_from_data: true,
            replan: true,
            gp: GpConfig::default(),
        }
    }
}

impl MazeOptions {
    /// The interpreter's options mapped onto a maze run (default data folder, planner, GP).
    pub fn from_run(options: &RunOptions) -> Self {
        MazeOptions {
            seed: options.seed,
            jobs: options.jobs,
            quiet: options.quiet,
            fresh: options.fresh,
            overrides_text: options.overrides_text.clone(),
            ..MazeOptions::default()
        }
    }
}

/// The interpreter's hook: runs a `data from` + `plan` experiment into `out_dir`.
pub fn run_for_interpreter(
    experiment: &Experiment,
    spec_dir: &Path,
    out_dir: &Path,
    options: &RunOptions,
) -> Result<ExperimentReport, MazeError> {
    let outcome = run_maze(
        experiment,
        spec_dir,
        out_dir,
        &MazeOptions::from_run(options),
    )?;
    let mut failed_by_study = BTreeMap::new();
    for record in outcome.records.iter().filter(|r| !r.is_ok()) {
        *failed_by_study.entry(record.study.clone()).or_insert(0) += 1;
    }
    Ok(ExperimentReport {
        experiment: experiment.name.clone(),
        out_dir: out_dir.to_path_buf(),
        fingerprint: outcome.summary.fingerprint.clone(),
        trials: outcome.records.len(),
        new_trials: outcome.records.len(),
        failed: failed_by_study.values().sum(),
        failed_by_study,
        stops: Vec::new(),
        files: outcome.summary.files.clone(),
        wall_seconds: outcome.wall_seconds,
    })
}

/// Runs the maze experiment (module docs).
pub fn run_maze(
    experiment: &Experiment,
    spec_dir: &Path,
    out_dir: &Path,
    options: &MazeOptions,
) -> Result<MazeOutcome, MazeError> {
    let started = Instant::now();
    let say = |line: String| {
        if !options.quiet {
            eprintln!("{}: {line}", experiment.name);
        }
    };
    let plan_spec = experiment
        .plan
        .clone()
        .ok_or_else(|| MazeError::Unsupported("the experiment has no `plan`".into()))?;
    let (robot, maze) = maze_of(experiment)?;
    let seed = options.seed.unwrap_or(experiment.seed);
    let fingerprint = crate::run::fingerprint(experiment, seed, &options.overrides_text);
    // The folder is checked (and refused if it holds another spec's run) before anything,
    // the data run in `data-<name>/` included, is written.
    let folder = RunFolder::open(
        out_dir,
        &RunMeta {
            experiment: experiment.name.clone(),
            fingerprint: fingerprint.clone(),
            seed,
            overrides: options.overrides_text.clone(),
            flik_version: env!("CARGO_PKG_VERSION").to_string(),
        },
        options.fresh,
    )
    .map_err(|e| MazeError::Folder(Box::new(e)))?;

    let mut reused = resolve_data(experiment, spec_dir, out_dir, options)?;
    let stop_if_asked = || {
        if crate::run::interrupt::requested() {
            Err(MazeError::Interrupted)
        } else {
            Ok(())
        }
    };
    stop_if_asked()?;
    let main = main_study(&reused)?;
    let training: Vec<TrialRecord> = reused
        .records
        .iter()
        .filter(|r| r.study == main.name && r.repeat == 0)
        .cloned()
        .collect();
    let data = PrimitiveData::from_trials(
        &reused.experiment.params,
        &MetricNames::default(),
        training.iter().map(|r| PrimitiveTrial {
            params: &r.params,
            metrics: &r.metrics,
            ok: r.is_ok(),
        }),
    )?;
    reused.summary.study = main.name.clone();
    reused.summary.trials_used = data.len();
    reused.summary.trials_excluded = data.excluded;
    say(format!(
        "fitting g on {} trials of {} repeat 0 ({} left out)",
        data.len(),
        main.name,
        data.excluded
    ));
    let g = LearnedPrimitives::fit(&data, &options.gp)?;
    let steps_of = StepMapper::new(&reused.experiment, main.gait)?;
    let pool = Pool::new(options.jobs);
    let mut records = Vec::new();
    let mut files = vec![RUN_FILE.to_string(), TRIALS_FILE.to_string()];

    say(format!(
        "calibrating g: {}-fold cross-validation on its training trials",
        options.calibration_folds
    ));
    let folds = options.calibration_folds;
    let cv = cross_validated_with(&data, folds, |d| LearnedPrimitives::fit(d, &options.gp))?;
    let trained = outcomes(&data);
    let held_out = calibration(
        &format!("curve trials, {folds}-fold cross-validation"),
        &cv,
        &trained,
    );
    let mut map_calibration = None;
    let mut calibration_points = vec![calibration_points_of(
        "held-out curve trials",
        &cv,
        &trained,
    )];

    let accuracy = if plan_spec.grid > 0 {
        say(format!(
            "accuracy map: {0}x{0} targets, cBO policy vs g",
            plan_spec.grid
        ));
        let map = accuracy_map(
            &reused, &main, &training, &g, &data, &steps_of, &plan_spec, seed, &pool,
        )?;
        records.extend(map.records);
        files.extend(write_figure(out_dir, "accuracy_map", &map.figure)?);
        say(format!(
            "median target error: cBO {} mm, g {} mm; over the {} reachable targets: cBO {} mm, g {} mm",
            fmt_mm(map.summary.median_error_mm_cbo),
            fmt_mm(map.summary.median_error_mm_g),
            map.summary.reachable_targets,
            fmt_mm(map.summary.median_error_mm_cbo_reachable),
            fmt_mm(map.summary.median_error_mm_g_reachable),
        ));
        map_calibration = Some(calibration(
            "accuracy-map executions (cBO and g parameters), flat ground",
            &map.predictions,
            &map.outcomes,
        ));
        calibration_points.push(calibration_points_of(
            "accuracy-map executions",
            &map.predictions,
            &map.outcomes,
        ));
        Some(map.summary)
    } else {
        None
    };

    stop_if_asked()?;
    say(format!(
        "planning {} steps from {} candidates, risk {}",
        plan_spec.steps, plan_spec.candidates, plan_spec.risk
    ));
    let maze_setup = trial_setup(robot, maze.walls.clone())?;
    let seconds = reused.experiment.trial_seconds;
    let mut planner = options.planner.clone();
    planner.risk = plan_spec.risk;
    if options.propose_from_data && planner.proposals.is_none() {
        planner.proposals = Some(data.theta.clone());
    }
    let (refined_model, risk_plan, refine_rounds) = if plan_spec.refine > 0 {
        say(format!(
            "refining: {} executions of the chosen plan added to g's data",
            plan_spec.refine
        ));
        let mut round = 0;
        let refined = plan_refined(
            &data,
            &options.gp,
            &maze,
            &plan_spec,
            seed,
            &planner,
            plan_spec.refine,
            |steps: &[Vec<f64>]| {
                let (result, poses) =
                    simulate_steps(&maze_setup, &maze, steps, &steps_of, seconds)?;
                records.extend(refine_records(round, steps, &steps_of, &poses, &result));
                round += 1;
                Ok::<_, MazeError>(poses)
            },
        )
        .map_err(refine_error)?;
        let rounds = refined
            .rounds
            .iter()
            .map(|r| r.success_probability)
            .collect();
        (Some(refined.model), refined.plan, rounds)
    } else {
        let plan = plan_risk_aware(&g, &maze, &plan_spec, seed, &planner)?;
        (None, plan, Vec::new())
    };
    let model = refined_model.as_ref().unwrap_or(&g);
    let plan = &risk_plan.plan;
    let open = execute_open_loop(&maze_setup, &maze, plan, &steps_of, seconds)?;
    let open_loop_success = open.summary.reached_goal && open.summary.collisions == 0;
    say(format!(
        "open loop: {} steps, predicted P(success) {:.2}, end ({:.1}, {:.1}) mm, {:.1} mm from the goal, {} wall contacts, planned vs executed {:.1} mm",
        plan.steps.len(),
        risk_plan.success_probability,
        open.summary.end.x,
        open.summary.end.y,
        open.summary.end_goal_distance_mm,
        open.summary.collisions,
        open.summary.planned_vs_executed_mm
    ));
    let chained: Vec<StepOutcome> = open
        .step_poses
        .windows(2)
        .map(|w| relative_step(w[0], w[1]))
        .collect();
    let chained_predictions = model.predict_batch(&plan.steps);
    let open_loop_steps = calibration(
        "open-loop maze steps, executed in a chain",
        &chained_predictions,
        &chained,
    );
    calibration_points.push(calibration_points_of(
        "open-loop maze steps",
        &chained_predictions,
        &chained,
    ));
    records.extend(open.records.iter().cloned());
    files.extend(write_figure(
        out_dir,
        "maze_path",
        &maze_figure("Maze: planned and executed (open loop)", &maze, plan, &open),
    )?);
    stop_if_asked()?;
    let replanned = if options.replan && !open_loop_success {
        say("open loop missed the goal or touched a wall: replanning after every step".into());
        let closed = execute_replanned(
            &maze_setup,
            &maze,
            &plan_spec,
            model,
            &steps_of,
            seconds,
            seed,
            &planner,
        )?;
        say(format!(
            "replanned: {} steps, end ({:.1}, {:.1}) mm, {:.1} mm from the goal, {} wall contacts",
            closed.execution.summary.steps,
            closed.execution.summary.end.x,
            closed.execution.summary.end.y,
            closed.execution.summary.end_goal_distance_mm,
            closed.execution.summary.collisions
        ));
        records.extend(closed.execution.records.iter().cloned());
        files.extend(write_figure(
            out_dir,
            "maze_path_replanned",
            &maze_figure(
                "Maze: replanned after every step",
                &maze,
                &closed.plan,
                &closed.execution,
            ),
        )?);
        Some(closed.execution)
    } else {
        None
    };
    let plan_table = plan_csv(&data.param_names, plan, &open);
    let plan_path = out_dir.join("maze_plan.csv");
    std::fs::write(&plan_path, plan_table).map_err(io_error(&plan_path))?;
    files.push("maze_plan.csv".into());
    files.extend(write_figure(
        out_dir,
        CALIBRATION_FIGURE,
        &calibration_figure(calibration_points),
    )?);

    // Open loop counts when it reached the goal without touching a wall; else the replanned
    // run when it reached it; else open loop when it reached it touching a wall.
    let (reached_goal, reached_by, collisions) = match &replanned {
        _ if open_loop_success => (true, "open_loop", open.summary.collisions),
        Some(r) if r.summary.reached_goal => (true, "replanned", r.summary.collisions),
        _ if open.summary.reached_goal => (true, "open_loop", open.summary.collisions),
        Some(r) => (false, "none", r.summary.collisions),
        None => (false, "none", open.summary.collisions),
    };
    files.push("summary.json".into());
    let summary = Summary {
        experiment: experiment.name.clone(),
        fingerprint: fingerprint.clone(),
        seed,
        overrides: options.overrides_text.clone(),
        data: reused.summary.clone(),
        accuracy,
        maze: MazeSummary {
            reached_goal,
            reached_by: reached_by.into(),
            collisions,
            planned_vs_executed_mm: open.summary.planned_vs_executed_mm,
            planned_steps: plan.steps.len(),
            plan_reaches_goal: plan.reached_goal,
            plan_goal_distance_mm: plan.predicted_goal_distance_mm,
            candidates_tried: plan.candidates_tried,
            candidates_clear: plan.candidates_clear,
            candidates_reached_goal: plan.candidates_reached_goal,
            risk: risk_plan.risk,
            meets_risk: risk_plan.meets_risk,
            predicted_success_probability: risk_plan.success_probability,
            predicted_clear_probability: risk_plan.clear_probability,
            predicted_goal_probability: risk_plan.goal_probability,
            open_loop_success,
            refine: plan_spec.refine,
            refine_predicted_success: refine_rounds,
            calibration: MazeCalibration {
                held_out_curve: held_out,
                accuracy_map: map_calibration,
                open_loop_steps,
            },
            open_loop: open.summary.clone(),
            replanned: replanned.as_ref().map(|r| r.summary.clone()),
        },
        files,
    };
    folder
        .write_trials(&records)
        .map_err(|e| MazeError::Folder(Box::new(e)))?;
    report::write_json(&summary, &out_dir.join("summary.json"))?;
    say(format!(
        "reached goal: {reached_goal} ({reached_by}), {collisions} wall contacts, {:.1} s",
        started.elapsed().as_secs_f64()
    ));
    Ok(MazeOutcome {
        summary,
        records,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

fn fmt_mm(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.1}"))
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> MazeError + '_ {
    move |source| MazeError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn maze_of(experiment: &Experiment) -> Result<(&RobotSpec, Maze), MazeError> {
    match &experiment.evaluator {
        EvaluatorSpec::Hexapod(robot) => match &robot.terrain {
            Terrain::Maze(maze) => Ok((robot, maze.clone())),
            _ => Err(MazeError::Unsupported(format!(
                "experiment '{}': `plan` needs `terrain = maze {{ ... }}`",
                experiment.name
            ))),
        },
        _ => Err(MazeError::Unsupported(format!(
            "experiment '{}': `plan` needs the built-in hexapod",
            experiment.name
        ))),
    }
}

/// The physical setup of the maze robot (overrides as [`HexapodEvaluator`] reads them).
fn trial_setup(
    robot: &RobotSpec,
    walls: Vec<crate::spec::Segment>,
) -> Result<TrialSetup, MazeError> {
    TrialSetup::from_overrides(&robot.overrides, walls).map_err(|e| MazeError::Sim(e.to_string()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn record(study: &str, repeat: usize, trial: usize) -> TrialRecord {
        TrialRecord {
            study: study.into(),
            repeat,
            trial,
            params: BTreeMap::new(),
            context: BTreeMap::new(),
            metrics: BTreeMap::new(),
            objectives: Vec::new(),
            status: Status::Ok,
            error: None,
            seconds: 0.0,
        }
    }

    #[test]
    fn training_needs_every_trial_of_main_repeat_zero() {
        let curve = crate::load::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/curve.flik"),
            &["optimizer.init=2".into(), "optimizer.iterations=1".into()],
        )
        .unwrap()
        .0
        .experiments
        .remove(0);
        let plan = run_plan::plan(&curve, None);
        let full: Vec<TrialRecord> = (0..3).map(|t| record("curve", 0, t)).collect();
        assert!(training_complete(&plan, &full));
        assert!(!training_complete(&plan, &full[..2]));
        let other_repeat: Vec<TrialRecord> = (0..3).map(|t| record("curve", 1, t)).collect();
        assert!(!training_complete(&plan, &other_repeat));
        let gap = vec![
            record("curve", 0, 0),
            record("curve", 0, 2),
            record("curve", 0, 3),
        ];
        assert!(!training_complete(&plan, &gap));
    }

    #[test]
    fn reading_a_log_in_progress_ignores_a_torn_line_and_leaves_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trials.jsonl");
        let text = format!("{}{{\"study\":\"cu", log::to_line(&record("curve", 0, 0)));
        std::fs::write(&path, &text).unwrap();
        let records = read_records(&path).unwrap();
        assert_eq!(records, vec![record("curve", 0, 0)]);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        assert!(read_records(&dir.path().join("missing"))
            .unwrap()
            .is_empty());
    }
}
