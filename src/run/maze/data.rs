//! The maze stage: finding (or making) the run of the `data from` experiment and reading its trials.

use super::*;
use crate::spec::Reuse;

/// Everything about the reused experiment.
pub(super) struct Reused {
    pub(super) experiment: Experiment,
    pub(super) plan: run_plan::Plan,
    pub(super) records: Vec<TrialRecord>,
    pub(super) summary: DataSummary,
}

/// Loads the `data from` file and finds (or makes) a complete run of it.
pub(super) fn resolve_data(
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
    let base = load_data_experiment(&path, reuse, &[])?;
    let found = find_data_run(&base, out_dir, options)?;
    let (data_experiment, seed, overrides, needs_run) =
        what_to_run(&path, reuse, base, &found, options)?;
    let dir = &found.dir;
    if needs_run {
        if !options.quiet {
            eprintln!(
                "{}: running {} into {} first (its trials are the training data)",
                experiment.name,
                path.display(),
                dir.display()
            );
        }
        run_data(&data_experiment, &path, dir, seed, &overrides, options)?;
    }
    let meta = log::read_meta(&dir.join(RUN_FILE))?
        .ok_or_else(|| found.error("no run.json after the run".into()))?;
    let plan = run_plan::plan(&data_experiment, Some(seed));
    let records = read_records(&dir.join(TRIALS_FILE))?;
    if !training_complete(&plan, &records) {
        return Err(found.error("the data run did not complete repeat 0 of its main study".into()));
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

/// The `data from` experiment with the `--set` texts `sets`.
fn load_data_experiment(
    path: &Path,
    reuse: &Reuse,
    sets: &[String],
) -> Result<Experiment, MazeError> {
    let (spec, _) = crate::load::load(path, sets).map_err(|d| MazeError::Load {
        path: path.to_path_buf(),
        message: d.to_string(),
    })?;
    let found = match &reuse.experiment {
        Some(name) => spec.experiments.into_iter().find(|e| &e.name == name),
        None => spec.experiments.into_iter().next(),
    };
    found.ok_or_else(|| MazeError::Load {
        path: path.to_path_buf(),
        message: format!(
            "no experiment {}",
            reuse.experiment.as_deref().unwrap_or("in the file")
        ),
    })
}

/// The folder the data run lives in (or will), and its `run.json` if there is one.
struct DataRun {
    dir: PathBuf,
    meta: Option<RunMeta>,
    /// The maze's own `data-<name>/`, holding only what the maze uses.
    minimal: bool,
}

impl DataRun {
    fn error(&self, message: String) -> MazeError {
        MazeError::DataFolder {
            dir: self.dir.clone(),
            message,
        }
    }
}

/// `--data-dir` (or, for a file holding both, the data experiment's folder of the same run),
/// else `runs/<name>/`; with no run there (and no data folder given), the maze's own
/// `data-<name>/`.
fn find_data_run(
    base: &Experiment,
    out_dir: &Path,
    options: &MazeOptions,
) -> Result<DataRun, MazeError> {
    let dir = options
        .data_dir
        .clone()
        .unwrap_or_else(|| Path::new("runs").join(&base.name));
    let meta = log::read_meta(&dir.join(RUN_FILE))?;
    // With no run of the data experiment at hand, run only what the maze uses — the main
    // study's repeat 0 (the paper's 250 trials), without its compare studies and figures —
    // into the maze's own folder, so `flik run specs/maze.flik` on a fresh checkout takes
    // minutes, not the full curriculum's hour, and never leaves a partial run in runs/curve.
    if meta.is_none() && options.data_dir.is_none() {
        let dir = out_dir.join(format!("data-{}", base.name));
        let meta = log::read_meta(&dir.join(RUN_FILE))?;
        return Ok(DataRun {
            dir,
            meta,
            minimal: true,
        });
    }
    Ok(DataRun {
        dir,
        meta,
        minimal: false,
    })
}

/// Only what the maze uses: repeat 0, no compare studies, no figures.
fn minimal_experiment(mut e: Experiment) -> Experiment {
    e.repeat = 1;
    e.compare.clear();
    e.figures.clear();
    e
}

/// The data experiment as run (with the run's `--set` texts), its seed and `--set` texts,
/// and whether it must be run (or resumed) first; a run of another experiment or of another
/// version of the file is refused.
fn what_to_run(
    path: &Path,
    reuse: &Reuse,
    base: Experiment,
    found: &DataRun,
    options: &MazeOptions,
) -> Result<(Experiment, u64, Vec<String>, bool), MazeError> {
    let Some(meta) = &found.meta else {
        let seed = options.seed.unwrap_or(base.seed);
        let data = if found.minimal {
            minimal_experiment(base)
        } else {
            base
        };
        return Ok((data, seed, Vec::new(), true));
    };
    if meta.experiment != base.name {
        return Err(found.error(format!(
            "holds a run of '{}', not of '{}'",
            meta.experiment, base.name
        )));
    }
    let mut with_sets = load_data_experiment(path, reuse, &meta.overrides)?;
    if found.minimal {
        with_sets = minimal_experiment(with_sets);
    }
    if crate::run::fingerprint(&with_sets, meta.seed, &meta.overrides) != meta.fingerprint {
        return Err(found.error(format!(
            "holds a run of another version of {}; rerun it with `flik run {} --fresh` \
             or remove the folder",
            path.display(),
            path.display()
        )));
    }
    let plan = run_plan::plan(&with_sets, Some(meta.seed));
    let logged = read_records(&found.dir.join(TRIALS_FILE))?;
    let needs_run = !training_complete(&plan, &logged);
    Ok((with_sets, meta.seed, meta.overrides.clone(), needs_run))
}

/// Runs (or resumes) the data experiment into `dir` through the interpreter.
fn run_data(
    data_experiment: &Experiment,
    path: &Path,
    dir: &Path,
    seed: u64,
    overrides: &[String],
    options: &MazeOptions,
) -> Result<(), MazeError> {
    let spec = Spec {
        experiments: vec![data_experiment.clone()],
    };
    let run_options = RunOptions {
        out: Some(dir.to_path_buf()),
        seed: Some(seed),
        jobs: options.jobs,
        quiet: options.quiet,
        fresh: false,
        overrides_text: overrides.to_vec(),
        experiment: None,
    };
    crate::run::run_file(&spec, path, &run_options)
        .map(|_| ())
        .map_err(|e| MazeError::DataRun(Box::new(e)))
}

/// The records of a trial log, read-only (another process may be appending: a torn last
/// line is ignored, never truncated).
pub(super) fn read_records(path: &Path) -> Result<Vec<TrialRecord>, MazeError> {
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
pub(super) fn training_complete(plan: &run_plan::Plan, records: &[TrialRecord]) -> bool {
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

pub(super) fn main_study(reused: &Reused) -> Result<run_plan::StudyPlan, MazeError> {
    reused
        .plan
        .studies
        .iter()
        .find(|s| s.role == StudyRole::Main)
        .cloned()
        .ok_or_else(|| MazeError::Unsupported("the data experiment has no main study".into()))
}
