//! The run folder's sidecar `run.json` (what the log in this folder is a run of); the trial
//! record and `trials.jsonl` itself live in [`crate::trials`], re-exported here.

use crate::trials::io;
pub use crate::trials::{
    load_and_repair, load_complete, to_line, write_atomic, write_canonical, LogError, LogSink,
    Status, TrialRecord, TRIALS_FILE,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub const RUN_FILE: &str = "run.json";

/// `run.json`: what the log in this folder is a run of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunMeta {
    pub experiment: String,
    pub fingerprint: String,
    pub seed: u64,
    pub overrides: Vec<String>,
    pub flik_version: String,
}

pub fn read_meta(path: &Path) -> Result<Option<RunMeta>, LogError> {
    match std::fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| LogError::Corrupt {
                path: path.to_path_buf(),
                line: 1,
                message: e.to_string(),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io(path)(e)),
    }
}

pub fn write_meta(path: &Path, meta: &RunMeta) -> Result<(), LogError> {
    let mut text = serde_json::to_string_pretty(meta).unwrap_or_default();
    text.push('\n');
    write_atomic(path, text.as_bytes())
}
