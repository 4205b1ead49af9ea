//! The run folder, for every experiment kind (learning studies, compares, policies and the
//! maze): its fingerprint, the check that it holds no other spec's run (refusal), `--fresh`,
//! the list of files a run owns, and the final canonical rewrite of the trial log.
//!
//! [`RunFolder::open`] is the one way into an output folder: it refuses a folder whose
//! `run.json` has another fingerprint, or which holds a trial log and no `run.json`, before
//! anything in it is touched; with `fresh` it first removes the files a run owns (and only
//! those, [`is_owned`]); then it writes `run.json`.
//!
//! A shard's folder (`flik run --shard`, docs/sharding.md) has the same fingerprint as the
//! unsharded run's, and its `run.json` also names the shard and holds the resolved
//! experiment ([`FolderMeta`]); opening a folder for another shard, or for the unsharded run
//! (a merge's OUT included), is refused like another spec's run.
//!
//! Lock: the folder is held for the whole run by an advisory lock (`flock`) on `run.lock`,
//! which names the holder's pid. A second run on the same folder is refused at once with
//! that pid. The lock dies with its process, so a `run.lock` left by a killed run (its pid
//! gone) is simply taken over; a finished or interrupted run removes it.

use super::log::{self, RunMeta, TrialRecord, RUN_FILE, TRIALS_FILE};
use super::RunError;
use crate::shard::Shard;
use crate::spec::Experiment;
use fs4::fs_std::FileExt;
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// The lock file of a run in progress (holds the pid).
pub const LOCK_FILE: &str = "run.lock";

/// `summary.json`.
pub const SUMMARY_FILE: &str = "summary.json";

/// The files a run may write into its folder (fixed names; see [`is_owned`] for the
/// per-study figure names).
pub fn owned_files() -> Vec<&'static str> {
    vec![
        TRIALS_FILE,
        "trials.jsonl.tmp",
        RUN_FILE,
        "run.json.tmp",
        SUMMARY_FILE,
        "summary.json.tmp",
        "learning_curve.csv",
        "learning_curve.svg",
        "pareto_front.csv",
        "pareto_front.svg",
        "context_generalisation.csv",
        "context_generalisation.svg",
        "compare_curve.csv",
        "compare_curve.svg",
        "cpg_trace.csv",
        "cpg_trace.svg",
        "gait_pattern.csv",
        "gait_pattern.svg",
        // The maze stage.
        "accuracy_map.csv",
        "accuracy_map.svg",
        "maze_path.csv",
        "maze_path.svg",
        "maze_path_replanned.csv",
        "maze_path_replanned.svg",
        "maze_plan.csv",
        "maze_calibration.csv",
        "maze_calibration.svg",
    ]
}

/// Whether `file` in an output folder is one a run writes (what `--fresh` removes).
pub fn is_owned(file: &str) -> bool {
    owned_files().contains(&file)
        || ((file.starts_with("context_generalisation-") || file.starts_with("learning_curve-"))
            && file.ends_with(".svg"))
        || file == "pareto_front_combined.svg"
}

/// The fingerprint of a resolved experiment: FNV-1a of its JSON, the seed and the overrides.
pub fn fingerprint(experiment: &Experiment, seed: u64, overrides: &[String]) -> String {
    let mut text = serde_json::to_string(experiment).unwrap_or_default();
    text.push_str(&format!("\nseed={seed}"));
    for o in overrides {
        text.push_str("\nset ");
        text.push_str(o);
    }
    let a = super::plan::fnv1a(text.as_bytes());
    let b = super::plan::splitmix64(a ^ super::plan::fnv1a(&text.as_bytes()[text.len() / 2..]));
    format!("{a:016x}{b:016x}")
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `run.json` as a folder holds it: the run's [`RunMeta`], plus, for a shard, which shard it
/// is and the resolved experiment (so `flik merge` needs no spec file). An unsharded run's
/// `run.json` has neither field, so it reads as a plain [`RunMeta`] and vice versa.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FolderMeta {
    #[serde(flatten)]
    pub run: RunMeta,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolved: Option<Experiment>,
}

impl FolderMeta {
    /// The `run.json` of an unsharded run.
    pub fn unsharded(run: RunMeta) -> Self {
        FolderMeta {
            run,
            shard: None,
            resolved: None,
        }
    }

    /// What the folder holds, for messages: `shard 2/3` or `the unsharded run`.
    fn describe(&self) -> String {
        match self.shard {
            Some(shard) => format!("shard {shard}"),
            None => "the unsharded run".into(),
        }
    }
}

/// Reads a folder's `run.json` with its shard fields; `None` when there is none.
pub fn read_folder_meta(dir: &Path) -> Result<Option<FolderMeta>, RunError> {
    let path = dir.join(RUN_FILE);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text).map(Some).map_err(|e| {
            RunError::Log(log::LogError::Corrupt {
                path: path.clone(),
                line: 1,
                message: e.to_string(),
            })
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io_error(&path)(e)),
    }
}

fn write_folder_meta(dir: &Path, meta: &FolderMeta) -> Result<(), RunError> {
    let mut text = serde_json::to_string_pretty(meta).unwrap_or_default();
    text.push('\n');
    Ok(log::write_atomic(&dir.join(RUN_FILE), text.as_bytes())?)
}

/// An output folder opened for one run of one experiment.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
    _lock: FolderLock,
}

impl RunFolder {
    /// Opens `dir` for the run described by `meta` (module docs): refuses another spec's run,
    /// clears the owned files first with `fresh`, and writes `run.json`.
    pub fn open(dir: &Path, meta: &RunMeta, fresh: bool) -> Result<Self, RunError> {
        Self::open_with(dir, &FolderMeta::unsharded(meta.clone()), fresh)
    }

    /// [`RunFolder::open`] for a shard's or an unsharded run's `run.json`: a folder holding
    /// another shard of the same run (or the unsharded run, for a shard) is refused too.
    pub fn open_with(dir: &Path, meta: &FolderMeta, fresh: bool) -> Result<Self, RunError> {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
        let lock = FolderLock::take(dir)?;
        if fresh {
            remove_owned(dir)?;
        }
        let refused = || RunError::ResumeRefused {
            dir: dir.to_path_buf(),
        };
        match read_folder_meta(dir)? {
            Some(found) if found.run.fingerprint != meta.run.fingerprint => return Err(refused()),
            Some(found) if found.shard != meta.shard => {
                return Err(RunError::ShardRefused {
                    dir: dir.to_path_buf(),
                    found: found.describe(),
                    wanted: meta.describe(),
                })
            }
            Some(_) => {}
            None => {
                let has_log = std::fs::metadata(dir.join(TRIALS_FILE)).is_ok_and(|m| m.len() > 0);
                if has_log {
                    return Err(refused());
                }
            }
        }
        write_folder_meta(dir, meta)?;
        Ok(RunFolder {
            dir: dir.to_path_buf(),
            _lock: lock,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `trials.jsonl`.
    pub fn trials_path(&self) -> PathBuf {
        self.dir.join(TRIALS_FILE)
    }

    /// The final rewrite of the trial log: `records`, already in canonical order.
    pub fn write_trials(&self, records: &[TrialRecord]) -> Result<(), RunError> {
        Ok(log::write_canonical(&self.trials_path(), records)?)
    }
}

/// Removes the files a run owns from `dir` (`--fresh`); other files stay.
fn remove_owned(dir: &Path) -> Result<(), RunError> {
    let entries = std::fs::read_dir(dir).map_err(io_error(dir))?;
    let owned: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_str().is_some_and(is_owned))
        .map(|e| e.path())
        .collect();
    for path in owned {
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io_error(&path)(e)),
        }
    }
    Ok(())
}

/// Refuses a folder whose lock another process holds (a run or shard still writing it),
/// without taking the lock or writing anything: for readers such as `flik merge`.
pub(crate) fn refuse_if_in_use(dir: &Path) -> Result<(), RunError> {
    let path = dir.join(LOCK_FILE);
    let mut file = match File::open(&path) {
        Ok(file) => file,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_error(&path)(e)),
    };
    if FileExt::try_lock_shared(&file).map_err(io_error(&path))? {
        let _ = FileExt::unlock(&file);
        return Ok(());
    }
    Err(locked(dir, &mut file))
}

/// The refusal of a folder whose lock `file` another process holds, naming its pid.
fn locked(dir: &Path, file: &mut File) -> RunError {
    let mut holder = String::new();
    let _ = file.read_to_string(&mut holder);
    RunError::Locked {
        dir: dir.to_path_buf(),
        pid: match holder.trim() {
            "" => "unknown".into(),
            pid => pid.into(),
        },
    }
}

/// The held lock on a run folder; dropping it removes `run.lock` and releases it.
#[derive(Debug)]
struct FolderLock {
    path: PathBuf,
    file: File,
}

impl FolderLock {
    fn take(dir: &Path) -> Result<Self, RunError> {
        let path = dir.join(LOCK_FILE);
        // A holder that finishes removes the file: a lock taken on a file no longer at `path`
        // protects nothing, so open again (a bounded number of times).
        for _ in 0..8 {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(io_error(&path))?;
            if !file.try_lock_exclusive().map_err(io_error(&path))? {
                return Err(locked(dir, &mut file));
            }
            let same = match (std::fs::metadata(&path), file.metadata()) {
                (Ok(at_path), Ok(held)) => {
                    at_path.ino() == held.ino() && at_path.dev() == held.dev()
                }
                _ => false,
            };
            if !same {
                continue;
            }
            // Taken (possibly over from a process that no longer exists): write our pid.
            file.set_len(0)
                .and_then(|()| file.rewind())
                .and_then(|()| writeln!(file, "{}", std::process::id()))
                .and_then(|()| file.flush())
                .map_err(io_error(&path))?;
            return Ok(FolderLock { path, file });
        }
        Err(RunError::Locked {
            dir: dir.to_path_buf(),
            pid: "unknown".into(),
        })
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still held, so no other run can lock this file after us and miss it.
        let _ = std::fs::remove_file(&self.path);
        let _ = FileExt::unlock(&self.file);
    }
}
