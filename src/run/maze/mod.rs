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
//! trials of repeat 0 of the main cBO study, failed ones left out, each θ executed once more
//! as the maze executes a primitive (from rest, walk, re-centre, at rest; study
//! `maze/library`, `library`), so g learns the step a primitive makes when chained and not
//! where a trial's still-moving body was at its end.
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
//! Maze: the risk-aware planner (`plan_risk_aware`, [`RiskOptions`]) from where the robot
//! settled at the maze's start ([`crate::sim::settled_pose`]):
//! each of `plan.candidates` random sequences is scored by the probability, sampling g's
//! posterior through the chained steps, that it ends inside the goal and touches no wall,
//! under the chance constraint P(wall) ≤ `plan.risk`; among equally likely ones the shorter
//! wins. A beam search over the library runs beside the random sequences
//! (`primitives::risk`). Every candidate step is the θ of one of g's training trials (the primitive library:
//! no jitter, no local perturbation off the data; [`MazeOptions::default`]): g, trained on
//! 250 cBO trials clustered round five targets, predicts best where it has seen the robot
//! walk, and knows little elsewhere. With
//! `plan.refine = k`, the chosen plan is executed k times first (study `maze/refine`), its
//! steps added to g's data, g refitted and the plan remade. Then the sequence runs in the
//! simulator with the walls (open loop), the legs re-centred and the robot at rest after
//! every primitive ([`crate::sim::Transition::Recentre`]: each starts as its training trials
//! did; steps are measured rest to rest). If that misses the goal or touches a wall, a
//! closed-loop run replans (risk-aware) from the observed pose after each executed step
//! (receding horizon, `plan.steps` ahead, at most `2 · plan.steps` steps in all); both are
//! reported, and `reached_by` says which one reached the goal.
//!
//! Outputs: `trials.jsonl` (every simulator execution, the interpreter's record format;
//! studies `maze/library`, `accuracy/cbo`, `accuracy/g`, `maze/refine`, `maze/open_loop`,
//! `maze/replanned`),
//! `run.json`, `summary.json`, `accuracy_map.{svg,csv}`, `maze_path.{svg,csv}` (and
//! `maze_path_replanned.{svg,csv}`), `maze_plan.csv`, `maze_calibration.{svg,csv}`.
//! The summary and the figures' data are [`crate::summarize::maze`]'s, written after the log
//! by [`crate::run::outputs::write_maze_outputs`] through the writer every kind uses.
//!
//! | concern | module |
//! |---|---|
//! | the driver ([`run_maze`]): the folder, the stages in order, the log, the summary | this file |
//! | finding (or making) the `data from` run and reading its trials | `data` |
//! | the stages: fit g, accuracy map, plan, open loop, replanned | `stages` |
//! | the library's rest-to-rest steps, what g is fitted on | `library` |
//! | the accuracy map's executions | `accuracy` |
//! | executing step sequences in the maze, open loop and replanned | `execute` |
//! | θ → the CPG of one step | `steps` |

mod accuracy;
mod data;
mod execute;
mod library;
mod stages;
mod steps;

use crate::eval::{TrialInput, Values};
use crate::gp::GpConfig;
use crate::opt::{Observation, Outcome};
use crate::primitives::{
    compose, cross_validated_with, outcomes, plan_refined, plan_risk_aware, reachable_targets,
    relative_step, solve_target, target_grid, DataError, LearnedPrimitives, MetricNames, Plan,
    PlanError, PrimitiveData, PrimitiveFitError, PrimitiveModel, PrimitiveTrial, RefineError,
    RiskOptions, RiskPlan, StepOutcome, StepPrediction,
};
use crate::report;
use crate::run::folder::RunFolder;
use crate::run::log::{self, RunMeta, Status, TrialRecord, RUN_FILE, TRIALS_FILE};
use crate::run::plan::{self as run_plan, StudyRole};
use crate::run::pool::Pool;
use crate::run::{ExperimentReport, RunOptions};
use crate::sim::{HexapodEvaluator, TrialSetup};
use crate::spec::{
    EvaluatorSpec, Experiment, Gait, Maze, PlanSpec, Point2, Pose2, RobotSpec, Spec, Terrain,
};
use crate::summarize::maze::{
    accuracy_summary, Accuracy, AccuracyErrors, Executed, Input as MazeInput, Steps,
};
pub use crate::summarize::maze::{
    AccuracySummary, DataSummary, ExecutionSummary, MazeCalibration, MazeSummary, Summary,
};
use accuracy::*;
use data::*;
use execute::*;
use library::*;
use stages::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use steps::*;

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
    /// Draw the planner's candidate steps from the training θ (jittered by
    /// `planner.proposal_jitter`), not uniformly.
    pub propose_from_data: bool,
    /// Closed-loop replanning when the open-loop execution misses the goal.
    pub replan: bool,
    pub gp: GpConfig,
}

/// The maze's planner settings: candidate steps are the training trials' θ themselves (no
/// jitter), and the local refinement swaps steps for other training θ instead of perturbing
/// them off the data (`primitives::plan_risk_aware`). Jittering the steps by 5 % of each
/// range and perturbing the plan, the previous settings, put the planner's steps where g's
/// error is larger than it predicts; REPRODUCTION.md's maze study has the comparison on the
/// same data and the figures on each re-run's data.
pub fn library_planner() -> RiskOptions {
    RiskOptions {
        proposal_jitter: 0.0,
        ..RiskOptions::default()
    }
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
            planner: library_planner(),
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
    data_dir: Option<PathBuf>,
) -> Result<ExperimentReport, MazeError> {
    let outcome = run_maze(
        experiment,
        spec_dir,
        out_dir,
        &MazeOptions {
            data_dir,
            ..MazeOptions::from_run(options)
        },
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

/// What [`run_maze`] did.
#[derive(Debug, Clone)]
pub struct MazeOutcome {
    pub summary: Summary,
    pub records: Vec<TrialRecord>,
    pub wall_seconds: f64,
}

/// Runs the maze experiment (module docs): the folder checked, the data found (or run), g
/// fitted and calibrated, the simulator executions, then the log and the summary with its
/// figures.
pub fn run_maze(
    experiment: &Experiment,
    spec_dir: &Path,
    out_dir: &Path,
    options: &MazeOptions,
) -> Result<MazeOutcome, MazeError> {
    let started = Instant::now();
    let say = Progress {
        name: &experiment.name,
        quiet: options.quiet,
    };
    let job = Job::new(experiment, options)?;
    // The folder is checked (and refused if it holds another spec's run) before anything,
    // the data run in `data-<name>/` included, is written.
    let folder = open_folder(&job, out_dir)?;
    let mut reused = resolve_data(experiment, spec_dir, out_dir, options)?;
    stop_if_asked()?;
    let main = main_study(&reused)?;
    let steps_of = StepMapper::new(&reused.experiment, main.gait)?;
    let pool = Pool::new(options.jobs);
    let in_folder = |e| MazeError::Folder(Box::new(e));
    // Each stage's executions are on disk as soon as the stage ends, so an interrupted or
    // failed run keeps what it measured (a re-run measures it again, to the same bytes).
    let flush = |records: &[TrialRecord]| folder.write_trials(records).map_err(in_folder);
    // A re-run measures again from the first stage: until it has written its own summary, the
    // folder must not pair a previous run's summary with this run's shorter log.
    let summary_path = out_dir.join(crate::run::folder::SUMMARY_FILE);
    match std::fs::remove_file(&summary_path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(MazeError::Folder(Box::new(crate::run::RunError::Io {
                path: summary_path,
                source: e,
            })));
        }
        _ => {}
    }
    let fitted = fit_g(&mut reused, &job, main, &steps_of, &pool, &say)?;
    flush(&fitted.library)?;
    stop_if_asked()?;
    let measured = measure(&job, &reused, &fitted, &steps_of, &pool, &say, &flush)?;
    flush(&measured.records)?;
    let input = summary_input(&job, &reused, &fitted, &measured);
    let summary = crate::run::outputs::write_maze_outputs(out_dir, &input).map_err(in_folder)?;
    let maze_summary = &summary.maze;
    say.line(format!(
        "reached goal: {} ({}), {} wall contacts, {:.1} s",
        maze_summary.reached_goal,
        maze_summary.reached_by,
        maze_summary.collisions,
        started.elapsed().as_secs_f64()
    ));
    Ok(MazeOutcome {
        summary,
        records: measured.records,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// What a maze run is asked to do, fixed before anything runs.
pub(super) struct Job<'a> {
    pub(super) experiment: &'a Experiment,
    pub(super) options: &'a MazeOptions,
    pub(super) plan_spec: PlanSpec,
    pub(super) robot: &'a RobotSpec,
    pub(super) maze: Maze,
    pub(super) seed: u64,
    pub(super) fingerprint: String,
}

impl<'a> Job<'a> {
    fn new(experiment: &'a Experiment, options: &'a MazeOptions) -> Result<Self, MazeError> {
        let plan_spec = experiment
            .plan
            .clone()
            .ok_or_else(|| MazeError::Unsupported("the experiment has no `plan`".into()))?;
        let (robot, maze) = maze_of(experiment)?;
        let seed = options.seed.unwrap_or(experiment.seed);
        Ok(Job {
            experiment,
            options,
            plan_spec,
            robot,
            maze,
            seed,
            fingerprint: crate::run::fingerprint(experiment, seed, &options.overrides_text),
        })
    }
}

/// Everything the maze stage executed in the simulator, after fitting g.
struct Measured {
    accuracy: Option<AccuracyMap>,
    planned: Planned,
    open: OpenLoop,
    replanned: Option<Replanned>,
    /// Every execution's trial line, in execution order.
    records: Vec<TrialRecord>,
}

/// The accuracy map, the plan (refined when asked), the open-loop execution and, when that
/// misses, the replanned one.
fn measure(
    job: &Job,
    reused: &Reused,
    fitted: &Fitted,
    steps_of: &StepMapper,
    pool: &Pool,
    say: &Progress,
    flush: &dyn Fn(&[TrialRecord]) -> Result<(), MazeError>,
) -> Result<Measured, MazeError> {
    let options = job.options;
    let mut records = fitted.library.clone();
    let accuracy = if job.plan_spec.grid > 0 {
        let map = run_accuracy_map(job, reused, fitted, steps_of, pool, say)?;
        records.extend(map.records.iter().cloned());
        flush(&records)?;
        Some(map)
    } else {
        None
    };
    stop_if_asked()?;
    let setup = trial_setup(job.robot, job.maze.walls.clone())?;
    let planning = Maze {
        start: crate::sim::settled_pose(&setup, job.maze.start)
            .map_err(|e| MazeError::Sim(e.to_string()))?,
        ..job.maze.clone()
    };
    let world = World {
        maze: &job.maze,
        planning,
        setup,
        steps_of,
        seconds: reused.experiment.trial_seconds,
    };
    let planner = planner_options(options, &job.plan_spec, &fitted.data);
    let planned = make_plan(job, fitted, &world, &planner, &mut records, say)?;
    flush(&records)?;
    let model = planned.model.as_ref().unwrap_or(&fitted.g);
    let open = run_open_loop(&world, &planned.risk_plan, model, say)?;
    records.extend(open.execution.records.iter().cloned());
    flush(&records)?;
    stop_if_asked()?;
    let replanned = if options.replan && !open.execution.summary.success() {
        let closed = run_replanned(job, &world, model, &planner, say)?;
        records.extend(closed.execution.records.iter().cloned());
        Some(closed)
    } else {
        None
    };
    Ok(Measured {
        accuracy,
        planned,
        open,
        replanned,
        records,
    })
}

/// The summary's plain input: what was asked, where the data came from, and what was measured.
fn summary_input<'a>(
    job: &'a Job,
    reused: &'a Reused,
    fitted: &'a Fitted,
    measured: &'a Measured,
) -> MazeInput<'a> {
    let open = &measured.open;
    MazeInput {
        experiment: &job.experiment.name,
        fingerprint: &job.fingerprint,
        seed: job.seed,
        overrides: &job.options.overrides_text,
        data: &reused.summary,
        maze: &job.maze,
        param_names: &fitted.data.param_names,
        folds: job.options.calibration_folds,
        held_out: Steps {
            predictions: &fitted.cv,
            observed: &fitted.trained,
        },
        accuracy: measured.accuracy.as_ref().map(|map| Accuracy {
            errors: &map.errors,
            steps: Steps {
                predictions: &map.predictions,
                observed: &map.outcomes,
            },
        }),
        plan: &measured.planned.risk_plan,
        refine: job.plan_spec.refine,
        refine_predicted_success: &measured.planned.rounds,
        open_loop: open.execution.executed(),
        open_loop_steps: Steps {
            predictions: &open.predictions,
            observed: &open.chained,
        },
        replanned: measured
            .replanned
            .as_ref()
            .map(|r| (r.execution.executed(), &r.plan)),
    }
}

/// Progress lines on stderr (`<experiment>: ...`), unless quiet.
pub(super) struct Progress<'a> {
    name: &'a str,
    quiet: bool,
}

impl Progress<'_> {
    pub(super) fn line(&self, line: String) {
        if !self.quiet {
            eprintln!("{}: {line}", self.name);
        }
    }
}

pub(super) fn stop_if_asked() -> Result<(), MazeError> {
    if crate::run::interrupt::requested() {
        Err(MazeError::Interrupted)
    } else {
        Ok(())
    }
}

/// The maze's run folder, checked against this run (refused if it holds another spec's).
fn open_folder(job: &Job, out_dir: &Path) -> Result<RunFolder, MazeError> {
    let options = job.options;
    let meta = RunMeta {
        experiment: job.experiment.name.clone(),
        fingerprint: job.fingerprint.clone(),
        seed: job.seed,
        overrides: options.overrides_text.clone(),
        flik_version: env!("CARGO_PKG_VERSION").to_string(),
    };
    RunFolder::open(out_dir, &meta, options.fresh).map_err(|e| MazeError::Folder(Box::new(e)))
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
