//! The maze experiment (paper §VI-G, issue 7): an experiment with `data from` + `plan { }`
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
//! Maze: `plan_with(g, maze, plan)` from the maze's start, with two guards against planning
//! with what `g` does not know (trained on 250 cBO trials clustered round five targets, it
//! reverts to its mean elsewhere): candidate steps are drawn round the training θ (5% of each
//! range jitter, [`PlanOptions::proposals`]) and steps whose predictive sd exceeds 10 mm /
//! 15° are rejected ([`Trusted`]). Then the sequence runs in the
//! simulator with the walls (open loop). If that misses the goal, a closed-loop run replans
//! from the observed pose after each executed step (receding horizon, `plan.steps` ahead, at
//! most `2 · plan.steps` steps in all); both are reported, and `reached_by` says which one
//! reached the goal.
//!
//! Outputs: `trials.jsonl` (every simulator execution, the interpreter's record format;
//! studies `accuracy/cbo`, `accuracy/g`, `maze/open_loop`, `maze/replanned`), `run.json`,
//! `summary.json`, `accuracy_map.{svg,csv}`, `maze_path.{svg,csv}` (and
//! `maze_path_replanned.{svg,csv}`), `maze_plan.csv`.

use super::{
    compose, plan_with, solve_target, target_grid, LearnedPrimitives, MetricNames, Plan,
    PlanOptions, PrimitiveData, PrimitiveModel, PrimitiveTrial,
};
use crate::eval::{TrialInput, Values};
use crate::gp::GpConfig;
use crate::opt::{Observation, Outcome};
use crate::report::{self, Figure, HeatmapPanel, Heatmaps, MazeFigure, PlannedPoint};
use crate::run::folder::RunFolder;
use crate::run::log::{self, RunMeta, Status, TrialRecord, RUN_FILE, TRIALS_FILE};
use crate::run::plan::{self as run_plan, StudyRole};
use crate::run::{ExperimentReport, RunOptions};
use crate::sim::{HexapodEvaluator, TrialSetup};
use crate::spec::{
    EvaluatorSpec, Experiment, Gait, Maze, PlanSpec, Point2, Pose2, RobotSpec, Spec, Terrain,
};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    Data(#[from] super::DataError),
    #[error(transparent)]
    Fit(#[from] super::PrimitiveFitError),
    #[error("planning: {0}")]
    Plan(#[from] super::PlanError),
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
    pub planner: PlanOptions,
    /// Steps whose predicted position sd (mm, `sqrt(var_dx + var_dy)`) or heading sd (rad)
    /// exceed these are not planned with: far from the training data `g` reverts to its mean
    /// and its prediction says nothing (see [`Trusted`]).
    pub max_step_sd_mm: f64,
    pub max_step_heading_sd: f64,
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
            planner: PlanOptions {
                uncertainty_weight: 0.3,
                proposal_jitter: 0.05,
                ..PlanOptions::default()
            },
            max_step_sd_mm: 10.0,
            max_step_heading_sd: 15f64.to_radians(),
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

/// A primitive model restricted to where it is trustworthy: a step whose predictive sd
/// exceeds the limits is reported as invalid (NaN), which the planner rejects.
pub struct Trusted<'a, M: PrimitiveModel + ?Sized> {
    pub model: &'a M,
    pub max_sd_mm: f64,
    pub max_heading_sd: f64,
}

impl<M: PrimitiveModel + ?Sized> Trusted<'_, M> {
    fn screen(&self, step: super::StepPrediction) -> super::StepPrediction {
        let sd = (step.var_dx + step.var_dy).sqrt();
        if sd <= self.max_sd_mm && step.var_dheading.sqrt() <= self.max_heading_sd {
            step
        } else {
            super::StepPrediction {
                dx: f64::NAN,
                ..step
            }
        }
    }
}

impl<M: PrimitiveModel + ?Sized> PrimitiveModel for Trusted<'_, M> {
    fn dim(&self) -> usize {
        self.model.dim()
    }
    fn bounds(&self) -> &[(f64, f64)] {
        self.model.bounds()
    }
    fn predict(&self, theta: &[f64]) -> super::StepPrediction {
        self.screen(self.model.predict(theta))
    }
    fn predict_batch(&self, thetas: &[Vec<f64>]) -> Vec<super::StepPrediction> {
        self.model
            .predict_batch(thetas)
            .into_iter()
            .map(|s| self.screen(s))
            .collect()
    }
}

/// Where the training data came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSummary {
    pub spec: String,
    pub experiment: String,
    pub dir: String,
    pub fingerprint: String,
    /// The `--set` texts of that run (empty: the file's own budget).
    pub overrides: Vec<String>,
    /// The data run was made (or resumed) by this invocation.
    pub ran_now: bool,
    /// The data run's log holds every trial of its plan (else only what the maze uses is
    /// guaranteed: repeat 0 of the main study, e.g. while that run is still going).
    pub complete: bool,
    pub study: String,
    pub repeat: usize,
    pub trials_used: usize,
    pub trials_excluded: usize,
}

/// The accuracy map's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracySummary {
    pub grid: usize,
    pub extent_mm: f64,
    pub median_error_mm_cbo: Option<f64>,
    pub median_error_mm_g: Option<f64>,
    pub mean_error_mm_cbo: Option<f64>,
    pub mean_error_mm_g: Option<f64>,
    /// Targets where the executed g parameters came closer than the cBO policy's.
    pub g_better_count: usize,
    pub targets: usize,
    pub failed_cbo: usize,
    pub failed_g: usize,
}

/// One executed maze run (open loop or replanned).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExecutionSummary {
    pub steps: usize,
    pub reached_goal: bool,
    pub collisions: usize,
    pub fell: bool,
    pub end: Pose2,
    pub end_goal_distance_mm: f64,
    /// Distance between the planned and executed end points (mm); for the replanned run,
    /// between the last step's prediction (from the observed pose before it) and its result.
    pub planned_vs_executed_mm: f64,
}

/// The `maze` object of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MazeSummary {
    /// The run named by `reached_by` reached the goal in the simulator.
    pub reached_goal: bool,
    /// `"open_loop"`, `"replanned"` or `"none"`.
    pub reached_by: String,
    /// Wall contacts of the run reported in `reached_goal` (the replanned one when used).
    pub collisions: usize,
    /// Open-loop planned vs executed end point (mm).
    pub planned_vs_executed_mm: f64,
    pub planned_steps: usize,
    pub plan_reaches_goal: bool,
    pub plan_goal_distance_mm: f64,
    pub candidates_tried: usize,
    pub candidates_clear: usize,
    pub candidates_reached_goal: usize,
    pub open_loop: ExecutionSummary,
    pub replanned: Option<ExecutionSummary>,
}

/// `summary.json` of a maze experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub experiment: String,
    pub fingerprint: String,
    pub seed: u64,
    pub overrides: Vec<String>,
    pub data: DataSummary,
    pub accuracy: Option<AccuracySummary>,
    pub maze: MazeSummary,
    pub files: Vec<String>,
}

/// What [`run_maze`] did.
#[derive(Debug, Clone)]
pub struct MazeOutcome {
    pub summary: Summary,
    pub records: Vec<TrialRecord>,
    pub wall_seconds: f64,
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

/// Everything about the reused experiment.
struct Reused {
    experiment: Experiment,
    plan: run_plan::Plan,
    records: Vec<TrialRecord>,
    summary: DataSummary,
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

    let accuracy = if plan_spec.grid > 0 {
        say(format!(
            "accuracy map: {0}x{0} targets, cBO policy vs g",
            plan_spec.grid
        ));
        let map = accuracy_map(
            &reused, &main, &training, &g, &steps_of, &plan_spec, seed, &pool,
        )?;
        records.extend(map.records);
        files.extend(write_figure(out_dir, "accuracy_map", &map.figure)?);
        say(format!(
            "median target error: cBO {} mm, g {} mm",
            fmt_mm(map.summary.median_error_mm_cbo),
            fmt_mm(map.summary.median_error_mm_g)
        ));
        Some(map.summary)
    } else {
        None
    };

    stop_if_asked()?;
    say(format!(
        "planning {} steps from {} candidates",
        plan_spec.steps, plan_spec.candidates
    ));
    let maze_setup = trial_setup(robot, maze.walls.clone())?;
    let seconds = reused.experiment.trial_seconds;
    let trusted = Trusted {
        model: &g,
        max_sd_mm: options.max_step_sd_mm,
        max_heading_sd: options.max_step_heading_sd,
    };
    let mut planner = options.planner.clone();
    if options.propose_from_data && planner.proposals.is_none() {
        planner.proposals = Some(data.theta.clone());
    }
    let plan = plan_with(&trusted, &maze, &plan_spec, seed, &planner)?;
    let open = execute_open_loop(&maze_setup, &maze, &plan, &steps_of, seconds)?;
    say(format!(
        "open loop: {} steps, end ({:.1}, {:.1}) mm, {:.1} mm from the goal, {} wall contacts, planned vs executed {:.1} mm",
        plan.steps.len(),
        open.summary.end.x,
        open.summary.end.y,
        open.summary.end_goal_distance_mm,
        open.summary.collisions,
        open.summary.planned_vs_executed_mm
    ));
    records.extend(open.records.iter().cloned());
    files.extend(write_figure(
        out_dir,
        "maze_path",
        &maze_figure(
            "Maze: planned and executed (open loop)",
            &maze,
            &plan,
            &open,
        ),
    )?);
    stop_if_asked()?;
    let replanned = if options.replan && !open.summary.reached_goal {
        say("open loop missed the goal: replanning after every step".into());
        let closed = execute_replanned(
            &maze_setup,
            &maze,
            &plan_spec,
            &trusted,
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
    let plan_table = plan_csv(&data.param_names, &plan, &open);
    let plan_path = out_dir.join("maze_plan.csv");
    std::fs::write(&plan_path, plan_table).map_err(io_error(&plan_path))?;
    files.push("maze_plan.csv".into());

    let (reached_goal, reached_by, collisions) = match &replanned {
        _ if open.summary.reached_goal => (true, "open_loop", open.summary.collisions),
        Some(r) if r.summary.reached_goal => (true, "replanned", r.summary.collisions),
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

/// Loads the `data from` file and finds (or makes) a complete run of it.
fn resolve_data(
    experiment: &Experiment,
    spec_dir: &Path,
    out_dir: &Path,
    options: &MazeOptions,
) -> Result<Reused, MazeError> {
    let reuse = experiment
        .reuse
        .as_ref()
        .ok_or_else(|| MazeError::NoData(experiment.name.clone()))?;
    let path = spec_dir.join(&reuse.path);
    let load = |sets: &[String]| -> Result<Experiment, MazeError> {
        let (spec, _) = crate::check::load(&path, sets).map_err(|d| MazeError::Load {
            path: path.clone(),
            message: d.to_string(),
        })?;
        let found = match &reuse.experiment {
            Some(name) => spec.experiments.into_iter().find(|e| &e.name == name),
            None => spec.experiments.into_iter().next(),
        };
        found.ok_or_else(|| MazeError::Load {
            path: path.clone(),
            message: format!(
                "no experiment {}",
                reuse.experiment.as_deref().unwrap_or("in the file")
            ),
        })
    };
    let base = load(&[])?;
    let mut dir = options
        .data_dir
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(&base.name));
    let mut meta = log::read_meta(&dir.join(RUN_FILE))?;
    // With no run of the data experiment at hand, run only what the maze uses — the main
    // study's repeat 0 (the paper's 250 trials), without its compare studies and figures —
    // into the maze's own folder, so `flik run specs/maze.flik` on a fresh checkout takes
    // minutes, not the full curriculum's hour, and never leaves a partial run in runs/curve.
    let mut minimal = false;
    if meta.is_none() && options.data_dir.is_none() {
        dir = out_dir.join(format!("data-{}", base.name));
        meta = log::read_meta(&dir.join(RUN_FILE))?;
        minimal = true;
    }
    let minimal_experiment = |mut e: Experiment| {
        e.repeat = 1;
        e.compare.clear();
        e.figures.clear();
        e
    };
    let folder_error = |message: String| MazeError::DataFolder {
        dir: dir.clone(),
        message,
    };
    let (data_experiment, seed, overrides, needs_run) = match meta {
        Some(meta) => {
            if meta.experiment != base.name {
                return Err(folder_error(format!(
                    "holds a run of '{}', not of '{}'",
                    meta.experiment, base.name
                )));
            }
            let mut with_sets = load(&meta.overrides)?;
            if minimal {
                with_sets = minimal_experiment(with_sets);
            }
            if crate::run::fingerprint(&with_sets, meta.seed, &meta.overrides) != meta.fingerprint {
                return Err(folder_error(format!(
                    "holds a run of another version of {}; rerun it with `flik run {} --fresh` \
                     or remove the folder",
                    path.display(),
                    path.display()
                )));
            }
            let plan = run_plan::plan(&with_sets, Some(meta.seed));
            let logged = read_records(&dir.join(TRIALS_FILE))?;
            (
                with_sets,
                meta.seed,
                meta.overrides,
                !training_complete(&plan, &logged),
            )
        }
        None => {
            let seed = options.seed.unwrap_or(base.seed);
            let data = if minimal {
                minimal_experiment(base)
            } else {
                base
            };
            (data, seed, Vec::new(), true)
        }
    };
    if needs_run {
        if !options.quiet {
            eprintln!(
                "{}: running {} into {} first (its trials are the training data)",
                experiment.name,
                path.display(),
                dir.display()
            );
        }
        let spec = Spec {
            experiments: vec![data_experiment.clone()],
        };
        let run_options = RunOptions {
            out: Some(dir.clone()),
            seed: Some(seed),
            jobs: options.jobs,
            quiet: options.quiet,
            fresh: false,
            overrides_text: overrides.clone(),
        };
        crate::run::run_file(&spec, &path, &run_options)
            .map_err(|e| MazeError::DataRun(Box::new(e)))?;
    }
    let meta = log::read_meta(&dir.join(RUN_FILE))?
        .ok_or_else(|| folder_error("no run.json after the run".into()))?;
    let plan = run_plan::plan(&data_experiment, Some(seed));
    let records = read_records(&dir.join(TRIALS_FILE))?;
    if !training_complete(&plan, &records) {
        return Err(folder_error(
            "the data run did not complete repeat 0 of its main study".into(),
        ));
    }
    let complete = records.len() >= plan.total_trials();
    if !complete && !options.quiet {
        eprintln!(
            "{}: note: {} holds {} of {} trials (a run in progress?); repeat 0 of the main \
             study, all the maze uses, is complete",
            experiment.name,
            dir.display(),
            records.len(),
            plan.total_trials()
        );
    }
    Ok(Reused {
        summary: DataSummary {
            spec: reuse.path.clone(),
            experiment: data_experiment.name.clone(),
            dir: dir.display().to_string(),
            fingerprint: meta.fingerprint,
            overrides,
            ran_now: needs_run,
            complete,
            study: String::new(),
            repeat: 0,
            trials_used: 0,
            trials_excluded: 0,
        },
        experiment: data_experiment,
        plan,
        records,
    })
}

/// The records of a trial log, read-only (another process may be appending: a torn last
/// line is ignored, never truncated).
fn read_records(path: &Path) -> Result<Vec<TrialRecord>, MazeError> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_error(path)(e)),
    };
    let complete = text.rfind('\n').map_or(0, |i| i + 1);
    text[..complete]
        .lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, line)| {
            serde_json::from_str(line).map_err(|e| MazeError::DataFolder {
                dir: path.to_path_buf(),
                message: format!("line {}: {e}", i + 1),
            })
        })
        .collect()
}

/// Repeat 0 of the main study holds all its trials, 0..n in order.
fn training_complete(plan: &run_plan::Plan, records: &[TrialRecord]) -> bool {
    let Some(main) = plan.studies.iter().find(|s| s.role == StudyRole::Main) else {
        return false;
    };
    let mut trials: Vec<usize> = records
        .iter()
        .filter(|r| r.study == main.name && r.repeat == 0)
        .map(|r| r.trial)
        .collect();
    trials.sort_unstable();
    trials.dedup();
    trials.len() >= main.trials
        && trials
            .iter()
            .take(main.trials)
            .enumerate()
            .all(|(i, t)| i == *t)
}

fn main_study(reused: &Reused) -> Result<run_plan::StudyPlan, MazeError> {
    reused
        .plan
        .studies
        .iter()
        .find(|s| s.role == StudyRole::Main)
        .cloned()
        .ok_or_else(|| MazeError::Unsupported("the data experiment has no main study".into()))
}

/// θ (display units, the data experiment's parameter order) → the CPG of one step.
struct StepMapper {
    evaluator: HexapodEvaluator,
    names: Vec<String>,
    robot: RobotSpec,
    gait: Gait,
    experiment: Experiment,
}

impl StepMapper {
    fn new(experiment: &Experiment, gait: usize) -> Result<Self, MazeError> {
        let EvaluatorSpec::Hexapod(robot) = &experiment.evaluator else {
            return Err(MazeError::Unsupported(format!(
                "the data experiment '{}' does not run the built-in hexapod",
                experiment.name
            )));
        };
        let gait = experiment
            .gaits
            .get(gait)
            .cloned()
            .ok_or_else(|| MazeError::Unsupported("the data experiment has no gait".into()))?;
        let evaluator = Self::evaluator_for(robot, &gait, experiment)?;
        Ok(StepMapper {
            evaluator,
            names: experiment.params.iter().map(|p| p.name.clone()).collect(),
            robot: robot.clone(),
            gait,
            experiment: experiment.clone(),
        })
    }

    fn evaluator_for(
        robot: &RobotSpec,
        gait: &Gait,
        experiment: &Experiment,
    ) -> Result<HexapodEvaluator, MazeError> {
        HexapodEvaluator::new(
            robot,
            gait,
            experiment.trial_seconds,
            &experiment.params,
            experiment.context.as_ref(),
        )
        .map_err(|e| MazeError::Sim(e.to_string()))
    }

    /// A fresh evaluator of the data experiment (flat ground, its trial length).
    fn flat_evaluator(&self) -> Result<HexapodEvaluator, MazeError> {
        Self::evaluator_for(&self.robot, &self.gait, &self.experiment)
    }

    fn values(&self, theta: &[f64]) -> Values {
        self.names
            .iter()
            .cloned()
            .zip(theta.iter().copied())
            .collect()
    }

    fn cpg(&self, theta: &[f64]) -> Result<crate::cpg::CpgParams, MazeError> {
        let input = TrialInput {
            trial: 0,
            params: self.values(theta),
            context: Values::new(),
        };
        self.evaluator
            .cpg_params(&input)
            .map_err(|e| MazeError::Sim(e.to_string()))
    }
}

/// The physical setup of the maze robot (overrides as [`HexapodEvaluator`] reads them).
fn trial_setup(
    robot: &RobotSpec,
    walls: Vec<crate::spec::Segment>,
) -> Result<TrialSetup, MazeError> {
    TrialSetup::from_overrides(&robot.overrides, walls).map_err(|e| MazeError::Sim(e.to_string()))
}

/// A rayon pool of `jobs` threads, or sequential.
struct Pool(Option<rayon::ThreadPool>);

impl Pool {
    fn new(jobs: usize) -> Self {
        Pool(if jobs > 1 {
            rayon::ThreadPoolBuilder::new()
                .num_threads(jobs)
                .build()
                .ok()
        } else {
            None
        })
    }

    /// `f` over `items` in order; in parallel with one `init()` per worker when pooled.
    fn map<T: Sync, S, R: Send>(
        &self,
        items: &[T],
        init: impl Fn() -> S + Sync + Send,
        f: impl Fn(&mut S, &T) -> R + Sync + Send,
    ) -> Vec<R> {
        match &self.0 {
            Some(pool) => pool.install(|| items.par_iter().map_init(&init, &f).collect()),
            None => {
                let mut state = init();
                items.iter().map(|t| f(&mut state, t)).collect()
            }
        }
    }
}

struct AccuracyMap {
    summary: AccuracySummary,
    figure: Figure,
    records: Vec<TrialRecord>,
}

/// The observation a logged training record tells the rebuilt cBO optimizer.
fn observation(experiment: &Experiment, record: &TrialRecord) -> Option<Observation> {
    let x: Option<Vec<f64>> = experiment
        .params
        .iter()
        .map(|p| record.params.get(&p.name).copied())
        .collect();
    let context: Option<Vec<f64>> = experiment
        .context
        .iter()
        .flat_map(|c| c.dims.iter())
        .map(|d| record.context.get(&d.name).copied())
        .collect();
    let outcome = match record.status {
        Status::Ok if record.objectives.len() == experiment.objectives.len() => {
            Outcome::Values(record.objectives.clone())
        }
        Status::Ok => return None,
        Status::Failed => Outcome::Failed,
    };
    Some(Observation {
        x: x?,
        context: context?,
        outcome,
    })
}

#[allow(clippy::too_many_arguments)]
fn accuracy_map(
    reused: &Reused,
    main: &run_plan::StudyPlan,
    training: &[TrialRecord],
    g: &LearnedPrimitives,
    steps_of: &StepMapper,
    plan_spec: &PlanSpec,
    seed: u64,
    pool: &Pool,
) -> Result<AccuracyMap, MazeError> {
    let curve = &reused.experiment;
    let context = curve
        .context
        .as_ref()
        .filter(|c| c.dims.len() == 2 && main.contextual)
        .ok_or_else(|| {
            MazeError::Unsupported(format!(
                "the accuracy map needs '{}' to be a cBO study over a 2-D target context",
                curve.name
            ))
        })?;
    let extent = context
        .dims
        .iter()
        .map(|d| d.hi.abs().min(d.lo.abs()))
        .fold(f64::INFINITY, f64::min);
    if !(extent.is_finite() && extent > 0.0) {
        return Err(MazeError::Unsupported(
            "the target context box does not contain the origin".into(),
        ));
    }
    let targets = target_grid(extent, plan_spec.grid);
    let problem = crate::run::executor::problem(curve, main);
    let seed0 = main.seeds.first().copied().unwrap_or(curve.seed);
    let mut cbo = crate::opt::build(&main.optimizer, problem, seed0)?;
    for record in training {
        if let Some(obs) = observation(curve, record) {
            cbo.tell(obs);
        }
    }
    let mut jobs: Vec<(String, usize, Point2, Vec<f64>)> = Vec::new();
    for (i, target) in targets.iter().enumerate() {
        let theta = cbo.recommend(&[target.x, target.y])?;
        jobs.push(("accuracy/cbo".into(), i, *target, theta));
    }
    for (i, target) in targets.iter().enumerate() {
        let solution = solve_target(g, *target, run_plan::splitmix64(seed ^ i as u64))?;
        jobs.push(("accuracy/g".into(), i, *target, solution.theta));
    }
    let names: Vec<String> = context.dims.iter().map(|d| d.name.clone()).collect();
    let results = pool.map(
        &jobs,
        || steps_of.flat_evaluator(),
        |evaluator, (study, i, target, theta)| {
            let mut record = TrialRecord {
                study: study.clone(),
                repeat: 0,
                trial: *i,
                params: steps_of.values(theta),
                context: names.iter().cloned().zip([target.x, target.y]).collect(),
                metrics: BTreeMap::new(),
                objectives: Vec::new(),
                status: Status::Ok,
                error: None,
                seconds: 0.0,
            };
            let started = Instant::now();
            let outcome = match evaluator {
                Ok(ev) => ev
                    .run(&TrialInput {
                        trial: *i,
                        params: record.params.clone(),
                        context: record.context.clone(),
                    })
                    .map_err(|e| e.to_string()),
                Err(e) => Err(e.to_string()),
            };
            record.seconds = (started.elapsed().as_secs_f64() * 1000.0).round() / 1000.0;
            match outcome {
                Ok(result) => {
                    let error = (result.metrics.dx - target.x).hypot(result.metrics.dy - target.y);
                    record.metrics = result.metrics.to_values();
                    if error.is_finite() {
                        record.objectives = vec![error];
                    } else {
                        record.status = Status::Failed;
                        record.error = Some("non-finite error".into());
                    }
                }
                Err(e) => {
                    record.status = Status::Failed;
                    record.error = Some(e);
                }
            }
            record
        },
    );
    let n = plan_spec.grid;
    let error_of = |r: &TrialRecord| r.objectives.first().copied().unwrap_or(f64::NAN);
    let (cbo_records, g_records) = results.split_at(targets.len());
    let errors_cbo: Vec<f64> = cbo_records.iter().map(error_of).collect();
    let errors_g: Vec<f64> = g_records.iter().map(error_of).collect();
    let grid_of = |errors: &[f64]| -> Vec<Vec<f64>> {
        errors.chunks(n.max(1)).map(|row| row.to_vec()).collect()
    };
    let axis = |lo: f64, hi: f64| -> Vec<f64> {
        if n == 1 {
            vec![hi]
        } else {
            (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect()
        }
    };
    let figure = Figure::Heatmaps(Heatmaps {
        title: "Target error in the simulator: cBO policy vs learned primitives".into(),
        x_label: "target Δx (mm)".into(),
        y_label: "target Δy (mm)".into(),
        value_label: "error (mm)".into(),
        x: axis(0.0, extent),
        y: axis(-extent, extent),
        panels: vec![
            HeatmapPanel {
                title: "cBO policy".into(),
                values: grid_of(&errors_cbo),
            },
            HeatmapPanel {
                title: "learned model g".into(),
                values: grid_of(&errors_g),
            },
        ],
        targets: context
            .train
            .iter()
            .filter_map(|t| match t.as_slice() {
                [x, y] => Some((*x, *y)),
                _ => None,
            })
            .collect(),
    });
    let mean = |v: &[f64]| -> Option<f64> {
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        (!finite.is_empty()).then(|| finite.iter().sum::<f64>() / finite.len() as f64)
    };
    let summary = AccuracySummary {
        grid: n,
        extent_mm: extent,
        median_error_mm_cbo: report::median(&errors_cbo),
        median_error_mm_g: report::median(&errors_g),
        mean_error_mm_cbo: mean(&errors_cbo),
        mean_error_mm_g: mean(&errors_g),
        g_better_count: errors_cbo
            .iter()
            .zip(&errors_g)
            .filter(|(c, g)| g < c)
            .count(),
        targets: targets.len(),
        failed_cbo: errors_cbo.iter().filter(|e| !e.is_finite()).count(),
        failed_g: errors_g.iter().filter(|e| !e.is_finite()).count(),
    };
    Ok(AccuracyMap {
        summary,
        figure,
        records: results,
    })
}

/// One executed sequence.
struct Execution {
    summary: ExecutionSummary,
    /// World-frame trajectory (mm).
    path: Vec<(f64, f64)>,
    /// Executed pose after each step (the start first).
    step_poses: Vec<Pose2>,
    records: Vec<TrialRecord>,
}

fn goal_distance(maze: &Maze, pose: &Pose2) -> f64 {
    (pose.x - maze.goal.center.x).hypot(pose.y - maze.goal.center.y)
}

/// Executes `steps` from the maze's start; poses after each step from the trajectory.
fn simulate_steps(
    setup: &TrialSetup,
    maze: &Maze,
    steps: &[Vec<f64>],
    steps_of: &StepMapper,
    seconds: f64,
) -> Result<(crate::sim::SequenceResult, Vec<Pose2>), MazeError> {
    let cpgs = steps
        .iter()
        .map(|t| steps_of.cpg(t))
        .collect::<Result<Vec<_>, _>>()?;
    let result = crate::sim::simulate_sequence(setup, maze.start, &cpgs, seconds)
        .map_err(|e| MazeError::Sim(e.to_string()))?;
    let mut poses = vec![maze.start];
    for k in 1..=steps.len() {
        let t = k as f64 * seconds;
        let nearest = result
            .trajectory
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()));
        let pose = match (k == steps.len(), nearest) {
            (true, _) | (_, None) => result.end_pose,
            (false, Some(s)) => Pose2 {
                x: s.x_mm,
                y: s.y_mm,
                heading: s.heading_rad,
            },
        };
        poses.push(pose);
    }
    Ok((result, poses))
}

#[allow(clippy::too_many_arguments)]
fn step_record(
    study: &str,
    k: usize,
    steps_of: &StepMapper,
    theta: &[f64],
    predicted: Option<&Pose2>,
    executed: &Pose2,
    contacts: usize,
    seconds: f64,
) -> TrialRecord {
    let mut metrics = BTreeMap::new();
    metrics.insert("x".to_string(), executed.x);
    metrics.insert("y".to_string(), executed.y);
    metrics.insert("heading".to_string(), executed.heading.to_degrees());
    metrics.insert("wall_contacts".to_string(), contacts as f64);
    if let Some(p) = predicted {
        metrics.insert("predicted_x".to_string(), p.x);
        metrics.insert("predicted_y".to_string(), p.y);
        metrics.insert("predicted_heading".to_string(), p.heading.to_degrees());
        metrics.insert(
            "predicted_error".to_string(),
            (p.x - executed.x).hypot(p.y - executed.y),
        );
    }
    TrialRecord {
        study: study.into(),
        repeat: 0,
        trial: k,
        params: steps_of.values(theta),
        context: BTreeMap::new(),
        metrics,
        objectives: Vec::new(),
        status: Status::Ok,
        error: None,
        seconds: (seconds * 1000.0).round() / 1000.0,
    }
}

fn execute_open_loop(
    setup: &TrialSetup,
    maze: &Maze,
    plan: &Plan,
    steps_of: &StepMapper,
    seconds: f64,
) -> Result<Execution, MazeError> {
    let started = Instant::now();
    let (result, poses) = simulate_steps(setup, maze, &plan.steps, steps_of, seconds)?;
    let elapsed = started.elapsed().as_secs_f64() / plan.steps.len().max(1) as f64;
    let end = result.end_pose;
    let planned_end = plan.predicted.last().copied().unwrap_or(maze.start);
    let records = plan
        .steps
        .iter()
        .enumerate()
        .map(|(k, theta)| {
            let last = k + 1 == plan.steps.len();
            step_record(
                "maze/open_loop",
                k,
                steps_of,
                theta,
                plan.predicted.get(k + 1),
                &poses[k + 1],
                if last { result.wall_contacts } else { 0 },
                elapsed,
            )
        })
        .collect();
    Ok(Execution {
        summary: ExecutionSummary {
            steps: plan.steps.len(),
            reached_goal: goal_distance(maze, &end) <= maze.goal.radius,
            collisions: result.wall_contacts,
            fell: result.fell,
            end,
            end_goal_distance_mm: goal_distance(maze, &end),
            planned_vs_executed_mm: (planned_end.x - end.x).hypot(planned_end.y - end.y),
        },
        path: result.trajectory.iter().map(|s| (s.x_mm, s.y_mm)).collect(),
        step_poses: poses,
        records,
    })
}

struct Replanned {
    execution: Execution,
    /// The executed θ with each step's prediction from the pose observed before it.
    plan: Plan,
}

/// Closed loop: plan from the observed pose, execute the first step, repeat (module docs).
#[allow(clippy::too_many_arguments)]
fn execute_replanned(
    setup: &TrialSetup,
    maze: &Maze,
    plan_spec: &PlanSpec,
    g: &Trusted<'_, LearnedPrimitives>,
    steps_of: &StepMapper,
    seconds: f64,
    seed: u64,
    planner: &PlanOptions,
) -> Result<Replanned, MazeError> {
    let max_steps = 2 * plan_spec.steps.max(1);
    let mut executed: Vec<Vec<f64>> = Vec::new();
    let mut predicted = vec![maze.start];
    let mut sds = vec![0.0];
    let mut pose = maze.start;
    let mut records = Vec::new();
    let mut last: Option<(crate::sim::SequenceResult, Vec<Pose2>)> = None;
    let mut contacts_before = 0;
    while executed.len() < max_steps && goal_distance(maze, &pose) > maze.goal.radius {
        let here = Maze {
            start: pose,
            ..maze.clone()
        };
        let step_seed = run_plan::splitmix64(seed ^ (executed.len() as u64 + 1));
        let mut options = planner.clone();
        let mut next = plan_with(g, &here, plan_spec, step_seed, &options);
        // Near a wall the full clearance may already be violated: relax it rather than stop.
        while matches!(next, Err(super::PlanError::StartBlocked { .. }))
            && options.clearance_mm > 0.5
        {
            options.clearance_mm /= 2.0;
            next = plan_with(g, &here, plan_spec, step_seed, &options);
        }
        let Ok(next) = next else { break };
        let Some(theta) = next.steps.first().cloned() else {
            break;
        };
        let prediction = compose(pose, &g.model.predict(&theta));
        executed.push(theta.clone());
        predicted.push(prediction);
        sds.push(next.predicted_sd_mm.get(1).copied().unwrap_or(0.0));
        let started = Instant::now();
        let (result, poses) = simulate_steps(setup, maze, &executed, steps_of, seconds)?;
        pose = result.end_pose;
        let k = executed.len() - 1;
        records.push(step_record(
            "maze/replanned",
            k,
            steps_of,
            &theta,
            Some(&prediction),
            &pose,
            result.wall_contacts - contacts_before.min(result.wall_contacts),
            started.elapsed().as_secs_f64(),
        ));
        contacts_before = result.wall_contacts;
        last = Some((result, poses));
    }
    let (path, step_poses, collisions, fell, end) = match &last {
        Some((result, poses)) => (
            result.trajectory.iter().map(|s| (s.x_mm, s.y_mm)).collect(),
            poses.clone(),
            result.wall_contacts,
            result.fell,
            result.end_pose,
        ),
        None => (
            vec![(maze.start.x, maze.start.y)],
            vec![maze.start],
            0,
            false,
            maze.start,
        ),
    };
    let last_prediction = predicted.last().copied().unwrap_or(maze.start);
    let reached = goal_distance(maze, &end) <= maze.goal.radius;
    let plan = Plan {
        steps: executed.clone(),
        predicted: predicted.clone(),
        predicted_sd_mm: sds,
        path: predicted
            .iter()
            .map(|p| Point2 { x: p.x, y: p.y })
            .collect(),
        predicted_goal_distance_mm: goal_distance(maze, &last_prediction),
        shooting_goal_distance_mm: goal_distance(maze, &last_prediction),
        reached_goal: goal_distance(maze, &last_prediction) <= maze.goal.radius,
        score: 0.0,
        candidates_tried: 0,
        candidates_clear: 0,
        candidates_reached_goal: 0,
    };
    Ok(Replanned {
        execution: Execution {
            summary: ExecutionSummary {
                steps: executed.len(),
                reached_goal: reached,
                collisions,
                fell,
                end,
                end_goal_distance_mm: goal_distance(maze, &end),
                planned_vs_executed_mm: (last_prediction.x - end.x)
                    .hypot(last_prediction.y - end.y),
            },
            path,
            step_poses,
            records,
        },
        plan,
    })
}

fn maze_figure(title: &str, maze: &Maze, plan: &Plan, execution: &Execution) -> Figure {
    Figure::Maze(MazeFigure {
        title: title.into(),
        x_label: "x (mm)".into(),
        y_label: "y (mm)".into(),
        walls: maze
            .walls
            .iter()
            .map(|w| ((w.a.x, w.a.y), (w.b.x, w.b.y)))
            .collect(),
        goal_center: (maze.goal.center.x, maze.goal.center.y),
        goal_radius: maze.goal.radius,
        start: (maze.start.x, maze.start.y, maze.start.heading),
        planned: plan
            .predicted
            .iter()
            .zip(&plan.predicted_sd_mm)
            .map(|(p, sd)| PlannedPoint {
                x: p.x,
                y: p.y,
                sd_x: *sd,
                sd_y: *sd,
            })
            .collect(),
        executed: execution.path.clone(),
        step_ends: execution
            .step_poses
            .iter()
            .skip(1)
            .map(|p| (p.x, p.y))
            .collect(),
    })
}

fn write_figure(out_dir: &Path, name: &str, figure: &Figure) -> Result<Vec<String>, MazeError> {
    let svg = format!("{name}.svg");
    let csv = format!("{name}.csv");
    report::render_svg(figure, &out_dir.join(&svg))?;
    report::write_csv(figure, &out_dir.join(&csv))?;
    Ok(vec![svg, csv])
}

/// The plan as a table: θ per step, the predicted and the executed pose after it.
fn plan_csv(names: &[String], plan: &Plan, open: &Execution) -> String {
    let mut out = String::from("step");
    for n in names {
        out.push(',');
        out.push_str(n);
    }
    out.push_str(
        ",predicted_x_mm,predicted_y_mm,predicted_heading_deg,predicted_sd_mm,\
         executed_x_mm,executed_y_mm,executed_heading_deg,error_mm\n",
    );
    for (k, theta) in plan.steps.iter().enumerate() {
        out.push_str(&(k + 1).to_string());
        for v in theta {
            out.push_str(&format!(",{v}"));
        }
        let p = plan.predicted.get(k + 1);
        let e = open.step_poses.get(k + 1);
        let cell = |v: Option<f64>| {
            v.filter(|x| x.is_finite())
                .map_or(String::new(), |x| x.to_string())
        };
        out.push_str(&format!(
            ",{},{},{},{},{},{},{},{}\n",
            cell(p.map(|p| p.x)),
            cell(p.map(|p| p.y)),
            cell(p.map(|p| p.heading.to_degrees())),
            cell(plan.predicted_sd_mm.get(k + 1).copied()),
            cell(e.map(|e| e.x)),
            cell(e.map(|e| e.y)),
            cell(e.map(|e| e.heading.to_degrees())),
            cell(p.zip(e).map(|(p, e)| (p.x - e.x).hypot(p.y - e.y))),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::primitives::{StepPrediction, SyntheticPrimitives};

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
    fn trusted_rejects_uncertain_steps_only() {
        let model = SyntheticPrimitives::new();
        let sure = Trusted {
            model: &model,
            max_sd_mm: f64::INFINITY,
            max_heading_sd: f64::INFINITY,
        };
        let theta: Vec<f64> = model
            .bounds()
            .iter()
            .map(|(lo, hi)| (lo + hi) / 2.0)
            .collect();
        assert_eq!(sure.predict(&theta), model.predict(&theta));
        let step = StepPrediction {
            dx: 1.0,
            var_dx: 9.0,
            var_dy: 16.0,
            ..StepPrediction::default()
        };
        let strict = Trusted {
            model: &model,
            max_sd_mm: 4.9,
            max_heading_sd: 1.0,
        };
        assert!(!strict.screen(step).is_valid());
        let loose = Trusted {
            max_sd_mm: 5.0,
            ..strict
        };
        assert!(loose.screen(step).is_valid());
    }

    #[test]
    fn training_needs_every_trial_of_main_repeat_zero() {
        let curve = crate::check::load(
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
