//! Writing a summary's files into the run folder: per figure its SVGs (drawn by
//! [`crate::report`]) and its CSV, then `summary.json`; the text files through a temp file
//! and a rename.

use super::Outputs;
use crate::report::{self, ReportError};
use crate::trials::{write_atomic, LogError};
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error(transparent)]
    Report(#[from] ReportError),
    #[error(transparent)]
    File(#[from] LogError),
}

/// Writes every file of `outputs` into `out_dir`, the summary as `summary_file`; returns
/// their names in writing order.
pub fn write(
    out_dir: &Path,
    summary_file: &str,
    outputs: &Outputs,
) -> Result<Vec<String>, WriteError> {
    let mut files = Vec::new();
    for figure in &outputs.figures {
        for (file, drawing) in &figure.svgs {
            report::render_svg(drawing, &out_dir.join(file))?;
            files.push(file.clone());
        }
        let (file, csv) = &figure.csv;
        write_atomic(&out_dir.join(file), csv.as_bytes())?;
        files.push(file.clone());
    }
    let text = report::json_string(&outputs.summary)?;
    write_atomic(&out_dir.join(summary_file), text.as_bytes())?;
    files.push(summary_file.to_string());
    Ok(files)
}
