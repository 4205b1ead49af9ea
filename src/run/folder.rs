//! The run folder, for every experiment kind (learning studies, compares, policies and the
//! maze): its fingerprint, the check that it holds no other spec's run (refusal), `--fresh`,
//! the list of files a run owns, and the final canonical rewrite of the trial log.
//!
//! [`RunFolder::open`] is the one way into an output folder: it refuses a folder whose
//! `run.json` has another fingerprint, or which holds a trial log and no `run.json`, before
//! anything in it is touched; with `fresh` it first removes the files a run owns (and only
//! those, [`is_owned`]); then it writes `run.json`.

use super::log::{self, RunMeta, TrialRecord, RUN_FILE, TRIALS_FILE};
use super::RunError;
use crate::spec::Experiment;
use std::path::{Path, PathBuf};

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

/// An output folder opened for one run of one experiment.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// Opens `dir` for the run described by `meta` (module docs): refuses another spec's run,
    /// clears the owned files first with `fresh`, and writes `run.json`.
    pub fn open(dir: &Path, meta: &RunMeta, fresh: bool) -> Result<Self, RunError> {
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
        if fresh {
            remove_owned(dir)?;
        }
        let refused = || RunError::ResumeRefused {
            dir: dir.to_path_buf(),
        };
        match log::read_meta(&dir.join(RUN_FILE))? {
            Some(found) if found.fingerprint != meta.fingerprint => return Err(refused()),
            Some(_) => {}
            None => {
                let has_log = std::fs::metadata(dir.join(TRIALS_FILE)).is_ok_and(|m| m.len() > 0);
                if has_log {
                    return Err(refused());
                }
            }
        }
        log::write_meta(&dir.join(RUN_FILE), meta)?;
        Ok(RunFolder {
            dir: dir.to_path_buf(),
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
