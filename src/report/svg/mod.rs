//! SVG renderers, one per figure kind, all through plotters' SVG backend at [`SIZE`]: shared
//! axes and legends in `axes`, and one file per family of figures (`curves`, `heatmap`,
//! `maze`, `gait`).
//! Output bytes depend only on the figure data (no timestamps, no randomness, no system
//! fonts), so the same data always gives the same file.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::figure::{
    ContextCurve, CpgTrace, CurveSeries, Figure, GaitPattern, GaitPatterns, Heatmaps,
    LearningCurves, MazeFigure, ParetoFronts,
};
use super::stats::round_sig;
use super::style::{
    densify, ensure_font, finite_extent, fitted, padded, series_color, text, text_right, viridis,
    AXIS, AXIS_DESC_PX, GRID_BOLD, GRID_LIGHT, INK, LEGEND_PX, MISSING, SIZE, TICK_PX, TITLE_PX,
};
use super::{write_text, ReportError};
use crate::spec::Sense;

mod axes;
mod curves;
mod gait;
mod heatmap;
mod maze;

use axes::*;
use curves::*;
use gait::*;
use heatmap::*;
use maze::*;

type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> ReportError {
    ReportError::Draw(e.to_string())
}

/// Renders `figure` as SVG text.
pub fn render_svg_string(figure: &Figure) -> Result<String, ReportError> {
    figure.validate()?;
    ensure_font()?;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        match figure {
            Figure::LearningCurves(f) => learning_curves(&root, f)?,
            Figure::ParetoFronts(f) => pareto_fronts(&root, f)?,
            Figure::ContextCurve(f) => context_curve(&root, f)?,
            Figure::Heatmaps(f) => heatmaps(&root, f)?,
            Figure::Maze(f) => maze(&root, f)?,
            Figure::CpgTrace(f) => cpg_trace(&root, f)?,
            Figure::GaitPattern(f) => gait_pattern(&root, f)?,
            Figure::GaitPatterns(f) => gait_patterns(&root, f)?,
        }
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

/// Renders `figure` into an SVG file at `path` (parent folders must exist).
pub fn render_svg(figure: &Figure, path: &Path) -> Result<(), ReportError> {
    write_text(path, &render_svg_string(figure)?)
}
