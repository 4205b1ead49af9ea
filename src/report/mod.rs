//! The report layer: figure data types, statistics over trials, SVG figures, CSV tables and
//! the JSON writer. It knows nothing about trial logs: [`crate::summarize`] turns records
//! into the plain data types of [`figure`], and this module draws and writes them.
//!
//! - [`stats`]: best-so-far, percentiles, central bands, aggregation over repeats, Pareto
//!   fronts in 2-D, rounding.
//! - [`figure`]: one serde type per figure kind, wrapped in [`Figure`].
//! - [`render_svg`] / [`render_svg_string`]: deterministic ~800×500 SVG (embedded font, Okabe–Ito
//!   palette; see [`style`]).
//! - [`write_csv`] / [`csv_string`]: the numbers behind each figure.
//! - [`write_json`] / [`json_string`]: pretty JSON with keys sorted, for `summary.json`.

pub mod csv;
pub mod figure;
pub mod stats;
pub mod style;
pub mod svg;

use std::path::{Path, PathBuf};

use serde::Serialize;

pub use csv::{csv_string, field as csv_field, write_csv};
pub use figure::{
    ContextCurve, CpgTrace, CurveSeries, Figure, GaitPattern, GaitPatterns, HeatmapPanel, Heatmaps,
    LearningCurves, MazeFigure, ParetoFronts, PlannedPoint, PointSet,
};
pub use stats::{
    aggregate_curves, band, best_so_far, best_so_far_series, median, pareto_front_2d, percentile,
    quantile, round_sig, AggregateCurve, Band,
};
pub use svg::{render_svg, render_svg_string};

/// Everything that can go wrong while writing a report file.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("figure data for {what} is inconsistent: {detail}")]
    Shape { what: String, detail: String },
    #[error("drawing failed: {0}")]
    Draw(String),
    #[error("the embedded font could not be loaded")]
    Font,
    #[error("cannot serialise to JSON: {0}")]
    Json(#[from] serde_json::Error),
}

pub(crate) fn write_text(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// `value` as pretty JSON (2-space indent) with every object's keys sorted and a final
/// newline, so equal data always gives equal bytes. Non-finite floats become `null`.
pub fn json_string<T: Serialize + ?Sized>(value: &T) -> Result<String, ReportError> {
    // Going through `Value` sorts keys: serde_json's map is a BTreeMap (the crate is built
    // without `preserve_order`), whatever order the value's own maps iterate in.
    let tree = serde_json::to_value(value)?;
    let mut text = serde_json::to_string_pretty(&sort_keys(tree))?;
    text.push('\n');
    Ok(text)
}

fn sort_keys(v: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(map) => {
            let mut entries: Vec<(String, Value)> = map.into_iter().collect();
            entries.sort_by(|a, b| a.0.cmp(&b.0));
            Value::Object(
                entries
                    .into_iter()
                    .map(|(k, v)| (k, sort_keys(v)))
                    .collect(),
            )
        }
        Value::Array(items) => Value::Array(items.into_iter().map(sort_keys).collect()),
        other => other,
    }
}

/// Writes `value` to `path` as [`json_string`] does.
pub fn write_json<T: Serialize + ?Sized>(value: &T, path: &Path) -> Result<(), ReportError> {
    write_text(path, &json_string(value)?)
}
