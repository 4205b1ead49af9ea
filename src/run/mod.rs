//! The interpreter: a checked [`Spec`] → planned studies → trials run through the evaluator
//! and optimizer → `trials.jsonl`, `run.json`, `summary.json` and figure tables in the
//! output folder (stages and contracts: docs/design.md).
//!
//! | piece | module |
//! |---|---|
//! | studies, repeats, seeds | [`plan`] |
//! | the ask → evaluate → log → tell loop | [`executor`] |
//! | the run folder: fingerprint, refusal, `--fresh`, owned files | [`folder`] |
//! | trial log, fingerprint sidecar, repair | [`log`] |
//! | summary.json and figure CSVs | [`outputs`] |
//! | progress bars / lines | [`progress`] |
//! | Ctrl-C | [`interrupt`] |
//! | the thread pool | [`pool`] |
//! | the maze stage (`data from` + `plan`) | [`maze`] |
//! | `--shard` runs and `flik merge` | [`shard`] |
//!
//! Output folder (default `runs/<experiment>/`; with several experiments in one file,
//! `<out>/<experiment>/`): `run.json` (fingerprint), `trials.jsonl` (see [`log`]),
//! `summary.json` and one CSV per figure (see [`outputs`]).
//!
//! Resume: rerunning into a folder whose `run.json` has the same fingerprint (hash of the
//! serialized experiment, the effective seed and the `--set` texts) replays each
//! (study, repeat)'s logged trials into a fresh optimizer and continues; any other log is
//! refused unless `fresh`.

pub mod executor;
pub mod folder;
pub mod interrupt;
pub mod log;
pub mod maze;
pub mod outputs;
pub mod plan;
pub mod pool;
pub mod progress;
pub mod shard;

use crate::eval::{BenchmarkEvaluator, CommandEvaluator, Evaluator};
use crate::opt::{OptError, Optimizer, Problem};
use crate::spec::{EvaluatorSpec, Experiment, OptimizerSpec, Spec};
pub use folder::fingerprint;
use folder::{FolderMeta, RunFolder};
use log::{LogError, LogSink, RunMeta, TrialRecord, RUN_FILE, TRIALS_FILE};
use maze::MazeError;
use plan::{Plan, StudyPlan};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run (from the command line).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOptions {
    /// Output folder; default `runs/<experiment>/`.
    pub out: Option<PathBuf>,
    /// Overrides every experiment's seed.
    pub seed: Option<u64>,
    /// Units run in parallel: 1 sequential, 0 one per CPU.
    pub jobs: usize,
    pub quiet: bool,
    /// Discard an existing run in the output folder instead of resuming or refusing.
    pub fresh: bool,
    /// The `--set key=value` texts, part of the fingerprint.
    pub overrides_text: Vec<String>,
    /// Runs only this experiment of the file (`--experiment`), into the folder a run of the
    /// whole file gives it; `None` runs them all.
    pub experiment: Option<String>,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    pub experiments: Vec<ExperimentReport>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentReport {
    pub experiment: String,
    pub out_dir: PathBuf,
    pub fingerprint: String,
    /// Trials in the finished log.
    pub trials: usize,
    /// Trials evaluated by this invocation (the rest were replayed from the log).
    pub new_trials: usize,
    /// Failed trials in the finished log, total and per study.
    pub failed: usize,
    pub failed_by_study: BTreeMap<String, usize>,
    /// Studies (repeats) that stopped early, with the reason.
    pub stops: Vec<StudyStop>,
    /// Files written, relative to `out_dir`.
    pub files: Vec<String>,
    pub wall_seconds: f64,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StudyStop {
    pub study: String,
    pub repeat: usize,
    pub trial: usize,
    pub reason: String,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Log(#[from] LogError),
    #[error(transparent)]
    Report(#[from] crate::report::ReportError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("refused: {dir} holds a run of a different spec; use --fresh")]
    ResumeRefused { dir: PathBuf },
    #[error("interrupted after {trials} trials; run the same command to resume")]
    Interrupted { trials: usize },
    #[error("refused: {dir} holds {found} of this run, not {wanted}; use --fresh")]
    ShardRefused {
        dir: PathBuf,
        found: String,
        wanted: String,
    },
    #[error(transparent)]
    Shard(#[from] crate::shard::ShardError),
    #[error(
        "--shard: experiment '{experiment}' reuses data or plans a maze (`data from`, `plan`), \
         which is not split into shards; run it without --shard"
    )]
    ShardUnsupported { experiment: String },
    #[error(
        "--shard: experiment '{experiment}' has {units} unit(s) (studies × repeats), so a set \
         of {count} shards would leave some empty and could never be merged; use at most \
         {units} shards"
    )]
    TooManyShards {
        experiment: String,
        count: usize,
        units: usize,
    },
    #[error(transparent)]
    Merge(#[from] crate::shard::MergeErrors),
    #[error("{dir}: {reason}")]
    NotAShard { dir: PathBuf, reason: String },
    /// A merge's replay reached a trial still to run (the unit is incomplete).
    #[error("study '{study}' has a trial left to run, and a merge evaluates nothing")]
    WouldEvaluate { study: String },
    #[error("refused: {dir} is in use by another flik run (pid {pid}); wait for it or stop it")]
    Locked { dir: PathBuf, pid: String },
    #[error(transparent)]
    Maze(Box<MazeError>),
    #[error("--experiment: the file has no experiment '{name}' (it has {known}){hint}")]
    UnknownExperiment {
        name: String,
        known: String,
        /// `; did you mean '…'?`, or empty.
        hint: String,
    },
    #[error("experiment '{experiment}': {what} is not built into the interpreter yet")]
    NotBuilt { experiment: String, what: String },
    #[error("study '{study}': cannot set up the evaluator: {message}")]
    EvaluatorSetup { study: String, message: String },
    #[error("study '{study}': cannot build the optimizer: {source}")]
    Optimizer { study: String, source: OptError },
    #[error("the log does not fit this spec ({study} repeat {repeat} trial {trial}): {message}; use --fresh")]
    LogMismatch {
        study: String,
        repeat: usize,
        trial: usize,
        message: String,
    },
}

/// Builds an optimizer for a study (normally `opt::build`).
pub type OptimizerFactory =
    dyn Fn(&OptimizerSpec, Problem, u64) -> Result<Box<dyn Optimizer>, OptError> + Sync;
/// Builds the evaluator of one (study, repeat).
pub type EvaluatorFactory =
    dyn Fn(&Experiment, &StudyPlan, &Path) -> Result<Box<dyn Evaluator>, RunError> + Sync;

/// The pluggable pieces of a run; tests substitute their own.
pub struct Factories<'a> {
    pub optimizer: &'a OptimizerFactory,
    pub evaluator: &'a EvaluatorFactory,
}

/// The optimizers built into this binary ([`crate::opt::build`]).
pub fn build_optimizer(
    spec: &OptimizerSpec,
    problem: Problem,
    seed: u64,
) -> Result<Box<dyn Optimizer>, OptError> {
    crate::opt::build(spec, problem, seed)
}

/// The evaluator of one (study, repeat) of `experiment`; `spec_dir` is the spec file's folder
/// (the working folder of `evaluator command`).
pub fn make_evaluator(
    experiment: &Experiment,
    study: &StudyPlan,
    spec_dir: &Path,
) -> Result<Box<dyn Evaluator>, RunError> {
    match &experiment.evaluator {
        EvaluatorSpec::Benchmark(benchmark) => {
            BenchmarkEvaluator::new(*benchmark, &experiment.params)
                .map(|e| Box::new(e) as Box<dyn Evaluator>)
                .map_err(|e| RunError::EvaluatorSetup {
                    study: study.name.clone(),
                    message: e.to_string(),
                })
        }
        EvaluatorSpec::Command { command } => Ok(Box::new(CommandEvaluator::new(
            command,
            spec_dir,
            experiment.timeout_seconds,
        ))),
        EvaluatorSpec::Hexapod(robot) => {
            let setup = |message: String| RunError::EvaluatorSetup {
                study: study.name.clone(),
                message,
            };
            let gait = experiment
                .gaits
                .get(study.gait)
                .ok_or_else(|| setup("the experiment names no gait".into()))?;
            crate::sim::HexapodEvaluator::new(
                robot,
                gait,
                experiment.trial_seconds,
                &experiment.params,
                experiment.context.as_ref(),
            )
            .map(|e| Box::new(e) as Box<dyn Evaluator>)
            .map_err(|e| setup(e.to_string()))
        }
    }
}

/// Runs every experiment of `spec` (read from `spec_path`) with the built-in optimizers and
/// evaluators.
pub fn run_file(
    spec: &Spec,
    spec_path: &Path,
    options: &RunOptions,
) -> Result<RunReport, RunError> {
    let factories = Factories {
        optimizer: &build_optimizer,
        evaluator: &make_evaluator,
    };
    run_file_with(spec, spec_path, options, &factories)
}

/// [`run_file`] with substitutable optimizers and evaluators.
pub fn run_file_with(
    spec: &Spec,
    spec_path: &Path,
    options: &RunOptions,
    factories: &Factories<'_>,
) -> Result<RunReport, RunError> {
    run_shard_with(spec, spec_path, options, None, factories)
}

/// [`run_file`] of one shard (`flik run --shard`, docs/sharding.md): only the shard's units
/// of each experiment, into the same folders, with no summary or figures. `None` runs all.
pub fn run_shard(
    spec: &Spec,
    spec_path: &Path,
    options: &RunOptions,
    shard: Option<crate::shard::Shard>,
) -> Result<RunReport, RunError> {
    let factories = Factories {
        optimizer: &build_optimizer,
        evaluator: &make_evaluator,
    };
    run_shard_with(spec, spec_path, options, shard, &factories)
}

/// [`run_shard`] with substitutable optimizers and evaluators.
pub fn run_shard_with(
    spec: &Spec,
    spec_path: &Path,
    options: &RunOptions,
    shard: Option<crate::shard::Shard>,
    factories: &Factories<'_>,
) -> Result<RunReport, RunError> {
    if let Some(name) = &options.experiment {
        check_experiment_name(spec, name)?;
    }
    let selected = |e: &Experiment| options.experiment.as_ref().is_none_or(|n| *n == e.name);
    if shard.is_some() {
        // Refused before any experiment runs, so a spec is sharded whole or not at all.
        if let Some(e) = spec
            .experiments
            .iter()
            .find(|e| selected(e) && shard::is_unshardable(e))
        {
            return Err(RunError::ShardUnsupported {
                experiment: e.name.clone(),
            });
        }
    }
    if let Some(shard) = shard {
        // Every shard of the set must have units in every experiment, or the set can never
        // be merged: refused before any shard does work.
        for e in spec.experiments.iter().filter(|e| selected(e)) {
            let units = plan::plan(e, options.seed).units.len();
            if shard.count() > units {
                return Err(RunError::TooManyShards {
                    experiment: e.name.clone(),
                    count: shard.count(),
                    units,
                });
            }
        }
    }
    let spec_dir = match spec_path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // The whole file's count, so `--experiment` writes where a run of the whole file does.
    let several = spec.experiments.len() > 1;
    let mut experiments = Vec::new();
    for experiment in spec.experiments.iter().filter(|e| selected(e)) {
        let out_dir = match (&options.out, several) {
            (Some(out), false) => out.clone(),
            (Some(out), true) => out.join(&experiment.name),
            (None, _) => Path::new("runs").join(&experiment.name),
        };
        let data_dir = sibling_data_dir(spec, spec_path, experiment, options, several);
        experiments.push(run_experiment(
            experiment, &spec_dir, &out_dir, options, shard, factories, data_dir,
        )?);
    }
    Ok(RunReport { experiments })
}

/// For a maze that reuses another experiment of its own file, run with `--out DIR`: the folder
/// this run gives that experiment (`DIR/<name>/`), when it holds a run, so the maze reuses what
/// the same command ran instead of looking in `runs/<name>/`.
fn sibling_data_dir(
    spec: &Spec,
    spec_path: &Path,
    experiment: &Experiment,
    options: &RunOptions,
    several: bool,
) -> Option<PathBuf> {
    let (Some(out), Some(reuse)) = (&options.out, &experiment.reuse) else {
        return None;
    };
    let dir_of = |p: &Path| p.parent().map(Path::to_path_buf).unwrap_or_default();
    let same_file = std::fs::canonicalize(dir_of(spec_path).join(&reuse.path)).ok()
        == std::fs::canonicalize(spec_path).ok();
    let name = reuse.experiment.as_deref()?;
    let in_file = spec.experiments.iter().any(|e| e.name == name);
    let dir = out.join(name);
    (several && same_file && in_file && dir.join(RUN_FILE).exists()).then_some(dir)
}

/// `--experiment NAME` names one of the file's experiments.
fn check_experiment_name(spec: &Spec, name: &str) -> Result<(), RunError> {
    if spec.experiments.iter().any(|e| e.name == name) {
        return Ok(());
    }
    let names: Vec<&str> = spec.experiments.iter().map(|e| e.name.as_str()).collect();
    let known = names
        .iter()
        .map(|n| format!("'{n}'"))
        .collect::<Vec<_>>()
        .join(", ");
    Err(RunError::UnknownExperiment {
        name: name.to_string(),
        known,
        hint: crate::diag::did_you_mean(name, names.iter().copied())
            .map(|h| format!("; {h}"))
            .unwrap_or_default(),
    })
}

fn run_experiment(
    experiment: &Experiment,
    spec_dir: &Path,
    out_dir: &Path,
    options: &RunOptions,
    shard: Option<crate::shard::Shard>,
    factories: &Factories<'_>,
    data_dir: Option<PathBuf>,
) -> Result<ExperimentReport, RunError> {
    let started = Instant::now();
    // WIRE: `data from` + `plan { }` (maze planning with learned primitives) belong to the
    // primitives module; such experiments learn nothing themselves.
    if experiment.reuse.is_some() || experiment.plan.is_some() {
        return maze::run_for_interpreter(experiment, spec_dir, out_dir, options, data_dir)
            .map_err(|e| match e {
                MazeError::DataRun(inner) if matches!(*inner, RunError::Interrupted { .. }) => {
                    *inner
                }
                MazeError::Interrupted => RunError::Interrupted { trials: 0 },
                e => RunError::Maze(Box::new(e)),
            });
    }
    if experiment.objectives.is_empty() {
        return Err(RunError::NotBuilt {
            experiment: experiment.name.clone(),
            what: "reusing another experiment's data / maze planning (`data from`, `plan`)".into(),
        });
    }
    let plan = plan::plan(experiment, options.seed);
    let units: Vec<plan::Unit> = match shard {
        Some(shard) => shard
            .units(plan.units.len())?
            .into_iter()
            .filter_map(|k| plan.units.get(k).cloned())
            .collect(),
        None => plan.units.clone(),
    };
    let fingerprint = fingerprint(experiment, plan.seed, &options.overrides_text);
    let folder = RunFolder::open_with(
        out_dir,
        &FolderMeta {
            run: run_meta(experiment, &fingerprint, plan.seed, &options.overrides_text),
            shard,
            resolved: shard.map(|_| experiment.clone()),
        },
        options.fresh,
    )?;
    let trials_path = folder.trials_path();

    let logged = group_logged(&plan, log::load_and_repair(&trials_path)?)?;
    if let EvaluatorSpec::Command { command } = &experiment.evaluator {
        let folder = std::fs::canonicalize(spec_dir).unwrap_or_else(|_| spec_dir.to_path_buf());
        let per = match experiment.optimizer.batch {
            0 | 1 => "one process".to_string(),
            q => format!("{q} processes (batch = {q})"),
        };
        eprintln!(
            "{}: running `{command}` in {} ({per} per study and repeat)",
            experiment.name,
            folder.display()
        );
    }
    let sink = LogSink::open(&trials_path)?;
    let first_sense = experiment.objectives.first().map(|o| o.sense);
    let progress = progress::Progress::new(&plan, first_sense, options.quiet);
    let shared = executor::Shared {
        experiment,
        plan: &plan,
        spec_dir,
        factories,
        sink: &sink,
        progress: &progress,
    };
    let results = run_units(&shared, &units, &logged, options.jobs);
    progress.finish();
    if interrupt::requested() {
        // Every unit has stopped; the live log holds each finished trial (module docs of
        // `interrupt`), which a rerun replays.
        let trials = log::load_and_repair(&trials_path)?.len();
        return Err(RunError::Interrupted { trials });
    }
    let results = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let finished = Finished {
        experiment,
        plan: &plan,
        fingerprint: &fingerprint,
        overrides: &options.overrides_text,
        started,
    };
    // A shard's summary and figures would be read as the run's: only `flik merge` writes them.
    finished.write(&folder, results, shard.is_none())
}

/// `run.json`'s run fields.
fn run_meta(
    experiment: &Experiment,
    fingerprint: &str,
    seed: u64,
    overrides: &[String],
) -> RunMeta {
    RunMeta {
        experiment: experiment.name.clone(),
        fingerprint: fingerprint.to_string(),
        seed,
        overrides: overrides.to_vec(),
        flik_version: env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// Runs (or replays) `units` on the one pool of `jobs` workers (0: one per CPU); results in
/// the order of `units`.
fn run_units(
    shared: &executor::Shared<'_>,
    units: &[plan::Unit],
    logged: &BTreeMap<(usize, usize), Vec<TrialRecord>>,
    jobs: usize,
) -> Vec<Result<executor::UnitResult, RunError>> {
    let jobs = match jobs {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    pool::Pool::new(jobs).map_sharing(units, |unit, spare| {
        executor::run_unit(shared, unit, logged, spare)
    })
}

/// The end of a run whose units have all finished: the canonical log, and (unless a shard)
/// summary.json and the figures.
struct Finished<'a> {
    experiment: &'a Experiment,
    plan: &'a Plan,
    fingerprint: &'a str,
    overrides: &'a [String],
    started: Instant,
}

impl Finished<'_> {
    fn write(
        &self,
        folder: &RunFolder,
        results: Vec<executor::UnitResult>,
        with_outputs: bool,
    ) -> Result<ExperimentReport, RunError> {
        let plan = self.plan;
        let mut records = Vec::new();
        let mut stops = Vec::new();
        let mut new_trials = 0;
        for result in results {
            records.extend(result.records);
            stops.extend(result.stops);
            new_trials += result.new_trials;
        }
        let order = |r: &TrialRecord| {
            (
                plan.study_index(&r.study).unwrap_or(usize::MAX),
                r.repeat,
                r.trial,
            )
        };
        records.sort_by_key(order);
        stops.sort_by_key(|s| (plan.study_index(&s.study).unwrap_or(usize::MAX), s.repeat));
        folder.write_trials(&records)?;

        let mut files = vec![RUN_FILE.to_string(), TRIALS_FILE.to_string()];
        if with_outputs {
            files.extend(outputs::write_outputs(
                folder.dir(),
                self.experiment,
                plan,
                &records,
                self.fingerprint,
                self.overrides,
                &stops,
            )?);
        }
        let mut failed_by_study = BTreeMap::new();
        for record in records.iter().filter(|r| !r.is_ok()) {
            *failed_by_study.entry(record.study.clone()).or_insert(0) += 1;
        }
        Ok(ExperimentReport {
            experiment: self.experiment.name.clone(),
            out_dir: folder.dir().to_path_buf(),
            fingerprint: self.fingerprint.to_string(),
            trials: records.len(),
            new_trials,
            failed: failed_by_study.values().sum(),
            failed_by_study,
            stops,
            files,
            wall_seconds: self.started.elapsed().as_secs_f64(),
        })
    }
}

/// The logged records by (study index, repeat); a record of a study this plan lacks means
/// the log is not this spec's.
fn group_logged(
    plan: &Plan,
    records: Vec<TrialRecord>,
) -> Result<BTreeMap<(usize, usize), Vec<TrialRecord>>, RunError> {
    let mut grouped: BTreeMap<(usize, usize), Vec<TrialRecord>> = BTreeMap::new();
    for record in records {
        let known = plan
            .study_index(&record.study)
            .filter(|i| record.repeat < plan.studies[*i].seeds.len());
        let Some(index) = known else {
            return Err(RunError::LogMismatch {
                study: record.study.clone(),
                repeat: record.repeat,
                trial: record.trial,
                message: "no such study or repeat in this spec".into(),
            });
        };
        grouped
            .entry((index, record.repeat))
            .or_default()
            .push(record);
    }
    Ok(grouped)
}
