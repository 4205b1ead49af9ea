//! Writing a summary's files into the run folder, for every experiment kind: per figure its
//! SVGs (drawn by [`crate::report`]) and its CSV, then `summary.json`; the text files through
//! a temp file and a rename.

use super::{FigureFiles, Outputs};
use crate::report::{self, ReportError};
use crate::trials::{write_atomic, LogError};
use serde::Serialize;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error(transparent)]
    Report(#[from] ReportError),
    #[error(transparent)]
    File(#[from] LogError),
}

/// The names of the files [`write()`] writes for `figures`, in writing order (the summary
/// itself not included).
pub fn file_names(figures: &[FigureFiles]) -> Vec<String> {
    figures
        .iter()
        .flat_map(FigureFiles::names)
        .map(String::from)
        .collect()
}

/// Writes every file of `outputs` into `out_dir`, the summary as `summary_file`; returns
/// their names in writing order.
pub fn write<S: Serialize>(
    out_dir: &Path,
    summary_file: &str,
    outputs: &Outputs<S>,
) -> Result<Vec<String>, WriteError> {
    // A figure that cannot be drawn does not keep the other files from being written; the
    // first such error is returned after them.
    let mut undrawn = None;
    for figure in &outputs.figures {
        for (file, drawing) in &figure.svgs {
            match report::render_svg(drawing, &out_dir.join(file)) {
                Err(ReportError::Draw(why)) => {
                    undrawn.get_or_insert(ReportError::Draw(format!("{file}: {why}")));
                }
                other => other?,
            }
        }
        let (file, csv) = &figure.csv;
        write_atomic(&out_dir.join(file), csv.as_bytes())?;
    }
    let text = report::json_string(&outputs.summary)?;
    write_atomic(&out_dir.join(summary_file), text.as_bytes())?;
    if let Some(e) = undrawn {
        return Err(e.into());
    }
    let mut files = file_names(&outputs.figures);
    files.push(summary_file.to_string());
    Ok(files)
}
