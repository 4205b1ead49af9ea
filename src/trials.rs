//! The trial record and `trials.jsonl`, once: the record type, its line format, reading a log
//! back (repairing a torn last line) and writing it (live appends, the canonical rewrite).
//!
//! Every trial is appended to `trials.jsonl` and flushed the moment it finishes, by one
//! mutex-guarded writer, one `write_all` of a whole line per record. With `--jobs N > 1` the
//! live file is therefore in completion order; when the run ends the file is rewritten in
//! canonical (study, repeat, trial) order (temp file + atomic rename), so the finished file is
//! the same bytes (except `seconds`) whatever `--jobs` and however often it was interrupted.
//!
//! A `kill -9` can only tear the last line (no newline yet): loading keeps the complete lines,
//! truncates the file after them, and the torn trial is run again.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub const TRIALS_FILE: &str = "trials.jsonl";

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Ok,
    Failed,
}

/// One line of `trials.jsonl`; the field order is the key order on disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    pub study: String,
    pub repeat: usize,
    pub trial: usize,
    /// Display units.
    pub params: BTreeMap<String, f64>,
    pub context: BTreeMap<String, f64>,
    pub metrics: BTreeMap<String, f64>,
    /// Raw objective values in spec order; empty when failed.
    pub objectives: Vec<f64>,
    pub status: Status,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Wall time of the evaluation, rounded to milliseconds.
    pub seconds: f64,
}

impl TrialRecord {
    pub fn is_ok(&self) -> bool {
        self.status == Status::Ok
    }
}

#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}: not a trial record: {message}")]
    Corrupt {
        path: PathBuf,
        line: usize,
        message: String,
    },
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> LogError + '_ {
    move |source| LogError::Io {
        path: path.to_path_buf(),
        source,
    }
}

pub fn to_line(record: &TrialRecord) -> String {
    // Serialising plain maps and finite floats cannot fail; a failure would be a bug.
    let mut line = serde_json::to_string(record).unwrap_or_default();
    line.push('\n');
    line
}

/// Reads the complete records of a log, truncating a torn last line off the file.
/// A missing file is an empty log.
pub fn load_and_repair(path: &Path) -> Result<Vec<TrialRecord>, LogError> {
    let (records, complete, len) = read_complete(path)?;
    if complete < len {
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io(path))?;
        file.set_len(complete as u64).map_err(io(path))?;
    }
    Ok(records)
}

/// Reads the complete records of a log and leaves the file as it is (a torn last line is
/// ignored): for readers of another run's folder, such as `flik merge` reading its shards.
pub fn load_complete(path: &Path) -> Result<Vec<TrialRecord>, LogError> {
    read_complete(path).map(|(records, _, _)| records)
}

/// The complete records, the byte length they take, and the file's length.
fn read_complete(path: &Path) -> Result<(Vec<TrialRecord>, usize, usize), LogError> {
    let mut bytes = Vec::new();
    match File::open(path) {
        Ok(mut file) => {
            file.read_to_end(&mut bytes).map_err(io(path))?;
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), 0, 0)),
        Err(e) => return Err(io(path)(e)),
    }
    let complete = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    let mut records = Vec::new();
    for (index, raw) in bytes[..complete].split(|b| *b == b'\n').enumerate() {
        if raw.is_empty() {
            continue;
        }
        let corrupt = |message: String| LogError::Corrupt {
            path: path.to_path_buf(),
            line: index + 1,
            message,
        };
        let text = std::str::from_utf8(raw).map_err(|e| corrupt(e.to_string()))?;
        let record: TrialRecord = serde_json::from_str(text).map_err(|e| corrupt(e.to_string()))?;
        // Resume re-tells these values; they must be exactly what was written.
        if to_line(&record).trim_end() != text {
            return Err(corrupt("the record does not read back exactly".into()));
        }
        records.push(record);
    }
    Ok((records, complete, bytes.len()))
}

/// The live appender shared by all workers.
pub struct LogSink {
    path: PathBuf,
    file: Mutex<File>,
}

impl LogSink {
    pub fn open(path: &Path) -> Result<Self, LogError> {
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(io(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// Appends and flushes one record.
    pub fn append(&self, record: &TrialRecord) -> Result<(), LogError> {
        let line = to_line(record);
        let mut file = self.file.lock().unwrap_or_else(|p| p.into_inner());
        file.write_all(line.as_bytes())
            .and_then(|()| file.flush())
            .map_err(io(&self.path))
    }
}

/// Writes `contents` to `path` through a temp file and a rename.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), LogError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut file = File::create(&tmp).map_err(io(&tmp))?;
        file.write_all(contents).map_err(io(&tmp))?;
        file.sync_all().map_err(io(&tmp))?;
    }
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// Writes the records (already in canonical order) as the final log.
pub fn write_canonical(path: &Path, records: &[TrialRecord]) -> Result<(), LogError> {
    let mut text = String::new();
    for record in records {
        text.push_str(&to_line(record));
    }
    write_atomic(path, text.as_bytes())
}
