//! Sharded runs and `flik merge` (the contract is docs/sharding.md; the slicing and the merge
//! checks themselves are [`crate::shard`]).
//!
//! A shard (`flik run --shard i/n`) is an ordinary run of a subset of the plan's units, so it
//! resumes like any run; [`super::run_shard`] only narrows the units, marks `run.json` with
//! the shard and the resolved experiment ([`super::folder::FolderMeta`]) and skips the
//! summary and figures. Experiments that reuse data or plan a maze (`data from`, `plan`) are
//! not split: they learn nothing themselves ([`is_unshardable`]).
//!
//! [`merge`] rebuilds the plan from the first shard's resolved experiment (no spec file),
//! then *replays* every shard's units through the executor exactly as a resume does, with an
//! evaluator that refuses to evaluate: a unit whose replay would run a trial is incomplete,
//! one that replays to its end (or to a stop by the spec's rules) is complete. With
//! [`check_merge`] satisfied, the replayed units, taken in canonical order from their shards,
//! go through the same final step as an unsharded run (`run::Finished`): the canonical
//! log, summary.json, every CSV and SVG. So OUT is byte for byte the unsharded run's folder
//! (each trial's wall-clock `seconds` aside), and nothing is evaluated twice.

use super::executor::{Shared, UnitResult};
use super::folder::{read_folder_meta, FolderMeta, RunFolder};
use super::log::{self, LogSink, TrialRecord, TRIALS_FILE};
use super::plan::{self, Plan};
use super::{
    fingerprint, progress, run_meta, run_units, ExperimentReport, Factories, Finished,
    OptimizerFactory, RunError,
};
use crate::shard::{check_merge, MergeError, MergeErrors, Shard, ShardFolder, UnitKey, UnitStatus};
use crate::spec::Experiment;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Whether `--shard` refuses `experiment`: `data from` and `plan` experiments (the maze
/// stage) run no units of their own to split.
pub fn is_unshardable(experiment: &Experiment) -> bool {
    experiment.reuse.is_some() || experiment.plan.is_some()
}

/// How to merge (from the command line).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MergeOptions {
    /// Workers replaying the shards' units: 1 sequential, 0 one per CPU.
    pub jobs: usize,
    /// Discard another run in OUT instead of refusing it.
    pub fresh: bool,
}

/// `flik merge OUT DIR…` with the built-in optimizers (module docs).
pub fn merge(
    out: &Path,
    dirs: &[PathBuf],
    options: &MergeOptions,
) -> Result<ExperimentReport, RunError> {
    merge_with(out, dirs, options, &super::build_optimizer)
}

/// [`merge`] with substitutable optimizers (they must be the ones the shards ran with).
pub fn merge_with(
    out: &Path,
    dirs: &[PathBuf],
    options: &MergeOptions,
    optimizer: &OptimizerFactory,
) -> Result<ExperimentReport, RunError> {
    let started = Instant::now();
    if dirs.is_empty() {
        return Err(MergeErrors(vec![MergeError::NoShards]).into());
    }
    refuse_out_among_shards(out, dirs)?;
    let metas = dirs
        .iter()
        .map(|dir| shard_meta(dir))
        .collect::<Result<Vec<_>, _>>()?;
    let (reference, _, experiment) = &metas[0];
    let run = &reference.run;
    if fingerprint(experiment, run.seed, &run.overrides) != run.fingerprint {
        return Err(not_a_shard(
            &dirs[0],
            "its run.json's resolved experiment does not give its fingerprint (was it edited?)",
        ));
    }
    let plan = plan::plan(experiment, Some(run.seed));
    let canonical: Vec<UnitKey> = plan
        .units
        .iter()
        .map(|u| UnitKey::new(plan.studies[u.study].name.clone(), u.repeat))
        .collect();

    let replay = Replay::new(experiment, &plan, optimizer, options.jobs);
    let mut folders = Vec::new();
    let mut replayed: Vec<BTreeMap<usize, UnitResult>> = Vec::new();
    for (dir, (meta, shard, _)) in dirs.iter().zip(&metas) {
        // A shard's folder is read, never repaired: a torn last line is left in place.
        super::folder::refuse_if_in_use(dir)?;
        let records = log::load_complete(&dir.join(TRIALS_FILE))?;
        // Another run's shard is reported by check_merge; its units are not replayed.
        let ours = meta.run.fingerprint == run.fingerprint;
        let (folder, results) = replay.folder(dir, *shard, &meta.run.fingerprint, records, ours)?;
        folders.push(folder);
        replayed.push(results);
    }
    let merge_plan = check_merge(&canonical, &folders)?;

    let folder = RunFolder::open_with(
        out,
        &FolderMeta::unsharded(run_meta(
            experiment,
            &run.fingerprint,
            run.seed,
            &run.overrides,
        )),
        options.fresh,
    )?;
    let mut results = Vec::new();
    for (k, &source) in merge_plan.source.iter().enumerate() {
        let result = replayed
            .get_mut(source)
            .and_then(|held| held.remove(&k))
            .ok_or_else(|| not_a_shard(&dirs[source], "lost a unit between check and merge"))?;
        results.push(result);
    }
    let finished = Finished {
        experiment,
        plan: &plan,
        fingerprint: &run.fingerprint,
        overrides: &run.overrides,
        started,
    };
    finished.write(&folder, results, true)
}

fn not_a_shard(dir: &Path, reason: &str) -> RunError {
    RunError::NotAShard {
        dir: dir.to_path_buf(),
        reason: reason.into(),
    }
}

/// OUT must not be a shard folder (merging into one would overwrite its log).
fn refuse_out_among_shards(out: &Path, dirs: &[PathBuf]) -> Result<(), RunError> {
    let Ok(out_real) = std::fs::canonicalize(out) else {
        return Ok(()); // OUT does not exist yet.
    };
    for dir in dirs {
        if std::fs::canonicalize(dir).is_ok_and(|d| d == out_real) {
            return Err(not_a_shard(
                dir,
                "is both OUT and a shard folder; merge into a new folder",
            ));
        }
    }
    Ok(())
}

/// A shard folder's `run.json`, its shard and resolved experiment.
fn shard_meta(dir: &Path) -> Result<(FolderMeta, Shard, Experiment), RunError> {
    let meta = read_folder_meta(dir)?
        .ok_or_else(|| not_a_shard(dir, "holds no run.json: not a run folder"))?;
    let shard = meta.shard.ok_or_else(|| {
        not_a_shard(
            dir,
            "is not a shard: its run.json names no shard (it was run without --shard)",
        )
    })?;
    let experiment = meta
        .resolved
        .clone()
        .ok_or_else(|| not_a_shard(dir, "its run.json lacks the resolved experiment"))?;
    Ok((meta, shard, experiment))
}

/// Replays shards' units without evaluating anything.
struct Replay<'a> {
    experiment: &'a Experiment,
    plan: &'a Plan,
    optimizer: &'a OptimizerFactory,
    jobs: usize,
    /// (study index, repeat) → index of the unit that runs it (riders included).
    unit_of: BTreeMap<(usize, usize), usize>,
}

/// The evaluator of a replay: asking for one means the unit has a trial left to run.
fn refuse_to_evaluate(
    _: &Experiment,
    study: &plan::StudyPlan,
    _: &Path,
) -> Result<Box<dyn crate::eval::Evaluator>, RunError> {
    Err(RunError::WouldEvaluate {
        study: study.name.clone(),
    })
}

impl<'a> Replay<'a> {
    fn new(
        experiment: &'a Experiment,
        plan: &'a Plan,
        optimizer: &'a OptimizerFactory,
        jobs: usize,
    ) -> Self {
        let mut unit_of = BTreeMap::new();
        for (k, unit) in plan.units.iter().enumerate() {
            for study in std::iter::once(unit.study).chain(unit.riders.iter().copied()) {
                unit_of.insert((study, unit.repeat), k);
            }
        }
        Replay {
            experiment,
            plan,
            optimizer,
            jobs,
            unit_of,
        }
    }

    /// What one shard folder holds ([`ShardFolder`] for [`check_merge`]) and the replayed
    /// results of its complete units, by unit index. With `ours` false (another run's
    /// folder), nothing is replayed.
    fn folder(
        &self,
        dir: &Path,
        shard: Shard,
        fingerprint: &str,
        records: Vec<TrialRecord>,
        ours: bool,
    ) -> Result<(ShardFolder, BTreeMap<usize, UnitResult>), RunError> {
        let mut held: BTreeMap<usize, usize> = BTreeMap::new();
        let mut foreign: BTreeMap<UnitKey, usize> = BTreeMap::new();
        let mut logged: BTreeMap<(usize, usize), Vec<TrialRecord>> = BTreeMap::new();
        for record in records {
            let study = self.plan.study_index(&record.study);
            match study.and_then(|s| self.unit_of.get(&(s, record.repeat)).map(|k| (s, *k))) {
                Some((s, k)) => {
                    *held.entry(k).or_default() += 1;
                    logged.entry((s, record.repeat)).or_default().push(record);
                }
                None => {
                    *foreign
                        .entry(UnitKey::new(record.study.clone(), record.repeat))
                        .or_default() += 1;
                }
            }
        }
        let total = self.plan.units.len();
        // Every unit the shard owns is replayed, logged or not (a unit with no trial yet is
        // incomplete); more shards than units is reported by check_merge.
        let owned: Vec<usize> = if ours {
            shard.units(total).unwrap_or_default()
        } else {
            Vec::new()
        };
        let replayed = self.replay(&owned, &logged)?;
        let mut units = Vec::new();
        let mut complete = BTreeMap::new();
        for (k, result) in owned.iter().zip(replayed) {
            let trials = held.get(k).copied().unwrap_or(0);
            let done = result.as_ref().is_some_and(|r| r.new_trials == 0);
            units.push(UnitStatus {
                key: self.key(*k),
                trials,
                complete: done,
            });
            if let (true, Some(result)) = (done, result) {
                complete.insert(*k, result);
            }
        }
        // Units the shard does not own: check_merge names them as in the wrong shard.
        for (&k, &trials) in held.iter().filter(|(k, _)| !owned.contains(k)) {
            units.push(UnitStatus {
                key: self.key(k),
                trials,
                complete: true,
            });
        }
        units.extend(foreign.into_iter().map(|(key, trials)| UnitStatus {
            key,
            trials,
            complete: true,
        }));
        let folder = ShardFolder {
            folder: dir.display().to_string(),
            fingerprint: fingerprint.to_string(),
            shard,
            units,
        };
        Ok((folder, complete))
    }

    fn key(&self, k: usize) -> UnitKey {
        let unit = &self.plan.units[k];
        UnitKey::new(self.plan.studies[unit.study].name.clone(), unit.repeat)
    }

    /// Replays `units` (indices into the plan) from `logged`: `Some(result)` for a unit that
    /// replayed without asking for an evaluation, `None` for one with a trial left to run.
    fn replay(
        &self,
        units: &[usize],
        logged: &BTreeMap<(usize, usize), Vec<TrialRecord>>,
    ) -> Result<Vec<Option<UnitResult>>, RunError> {
        let factories = Factories {
            optimizer: self.optimizer,
            evaluator: &refuse_to_evaluate,
        };
        // The replay writes nothing: the evaluator refuses before any trial is made, and the
        // one record made without it (a non-finite proposal) marks the unit incomplete.
        let sink = LogSink::open(Path::new("/dev/null"))?;
        let progress = progress::Progress::new(self.plan, None, true);
        let shared = Shared {
            experiment: self.experiment,
            plan: self.plan,
            spec_dir: Path::new("."),
            factories: &factories,
            sink: &sink,
            progress: &progress,
        };
        let chosen: Vec<plan::Unit> = units
            .iter()
            .filter_map(|&k| self.plan.units.get(k).cloned())
            .collect();
        run_units(&shared, &chosen, logged, self.jobs)
            .into_iter()
            .map(|result| match result {
                Ok(result) => Ok(Some(result)),
                Err(RunError::WouldEvaluate { .. }) => Ok(None),
                Err(e) => Err(e),
            })
            .collect()
    }
}
