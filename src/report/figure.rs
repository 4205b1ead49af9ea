//! The plain data of every figure kind flik draws. The interpreter fills these from trial logs;
//! [`super::render_svg`] and [`super::write_csv`] turn them into files. Values are in the units
//! the axis labels name (the labels should carry the unit, e.g. `"speed (cm/s)"`). Non-finite
//! values are treated as missing: they are not drawn and are written as empty CSV fields.

use serde::{Deserialize, Serialize};

use super::ReportError;
use crate::spec::Sense;

/// Any figure. Serialised with a `"kind"` tag (`"learning_curves"`, `"pareto_fronts"`, ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Figure {
    LearningCurves(LearningCurves),
    ParetoFronts(ParetoFronts),
    ContextCurve(ContextCurve),
    Heatmaps(Heatmaps),
    Maze(MazeFigure),
    CpgTrace(CpgTrace),
    GaitPattern(GaitPattern),
    GaitPatterns(GaitPatterns),
}

impl Figure {
    /// The serde tag of this kind, e.g. `"learning_curves"` (handy for file names).
    pub fn kind(&self) -> &'static str {
        match self {
            Figure::LearningCurves(_) => "learning_curves",
            Figure::ParetoFronts(_) => "pareto_fronts",
            Figure::ContextCurve(_) => "context_curve",
            Figure::Heatmaps(_) => "heatmaps",
            Figure::Maze(_) => "maze",
            Figure::CpgTrace(_) => "cpg_trace",
            Figure::GaitPattern(_) => "gait_pattern",
            Figure::GaitPatterns(_) => "gait_patterns",
        }
    }

    pub fn title(&self) -> &str {
        match self {
            Figure::LearningCurves(f) => &f.title,
            Figure::ParetoFronts(f) => &f.title,
            Figure::ContextCurve(f) => &f.title,
            Figure::Heatmaps(f) => &f.title,
            Figure::Maze(f) => &f.title,
            Figure::CpgTrace(f) => &f.title,
            Figure::GaitPattern(f) => &f.title,
            Figure::GaitPatterns(f) => &f.title,
        }
    }

    /// Checks that parallel vectors have equal lengths (and grids their shape).
    pub fn validate(&self) -> Result<(), ReportError> {
        match self {
            Figure::LearningCurves(f) => f.series.iter().try_for_each(CurveSeries::validate),
            Figure::ParetoFronts(_) => Ok(()),
            Figure::ContextCurve(f) => same_len(
                "context curve",
                &[f.x.len(), f.center.len(), f.lo.len(), f.hi.len()],
            ),
            Figure::Heatmaps(f) => f.validate(),
            Figure::Maze(_) => Ok(()),
            Figure::CpgTrace(f) => same_len(
                "CPG trace",
                &[f.t.len(), f.vertical.len(), f.horizontal.len()],
            ),
            Figure::GaitPattern(f) => f.validate(),
            Figure::GaitPatterns(f) => f.panels.iter().try_for_each(GaitPattern::validate),
        }
    }
}

fn same_len(what: &str, lens: &[usize]) -> Result<(), ReportError> {
    if lens.windows(2).all(|w| w[0] == w[1]) {
        Ok(())
    } else {
        Err(ReportError::Shape {
            what: what.to_string(),
            detail: format!("lengths {lens:?} differ"),
        })
    }
}

/// One curve with a band: `center[i]` at `x[i]`, shaded from `lo[i]` to `hi[i]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveSeries {
    /// Legend text, e.g. `"tripod"` or `"cBO"`.
    pub label: String,
    pub x: Vec<f64>,
    pub center: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl CurveSeries {
    fn validate(&self) -> Result<(), ReportError> {
        same_len(
            &format!("series '{}'", self.label),
            &[
                self.x.len(),
                self.center.len(),
                self.lo.len(),
                self.hi.len(),
            ],
        )
    }
}

/// Several banded curves on one plot: the paper's learning curves (median and 65th-percentile
/// band of the best so far), BO vs random search, cBO vs BO.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearningCurves {
    pub title: String,
    /// e.g. `"trial"`.
    pub x_label: String,
    /// With the unit, e.g. `"best speed so far (cm/s)"`.
    pub y_label: String,
    pub series: Vec<CurveSeries>,
}

/// Evaluated points and their Pareto front (already computed, sorted by x).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointSet {
    pub label: String,
    /// Every evaluated point, drawn as a scatter. May be empty (fronts-only plots).
    pub points: Vec<(f64, f64)>,
    /// The non-dominated points, drawn as a step line with markers.
    pub front: Vec<(f64, f64)>,
}

/// Scatter + front step line per set, one colour per set: per-gait fronts, the combined
/// fronts, and the discovered front vs the nature-inspired gaits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParetoFronts {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Whether each axis is maximised or minimised; sets the direction of the front's steps.
    pub senses: (Sense, Sense),
    pub sets: Vec<PointSet>,
}

/// A trained contextual policy evaluated over a range of contexts (median and band over
/// repeats), with the training contexts marked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContextCurve {
    pub title: String,
    /// The context with its unit, e.g. `"slope (deg)"`.
    pub x_label: String,
    pub y_label: String,
    pub x: Vec<f64>,
    pub center: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// Contexts the policy was trained at, in x units.
    pub train_x: Vec<f64>,
}

/// One heat-map panel: `values[row][col]` is the value at `(x[col], y[row])`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatmapPanel {
    /// e.g. `"cBO policy"` or `"learned model g"`.
    pub title: String,
    pub values: Vec<Vec<f64>>,
}

/// Two or more heat maps side by side on one grid and one shared colour scale (the paper's
/// target-error comparison). Low values are dark (viridis), so "darker is better" for errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Heatmaps {
    pub title: String,
    /// e.g. `"target Δx (mm)"`.
    pub x_label: String,
    pub y_label: String,
    /// The colour bar's label, e.g. `"error (mm)"`.
    pub value_label: String,
    /// Cell centres along x, ascending and evenly spaced.
    pub x: Vec<f64>,
    /// Cell centres along y, ascending and evenly spaced.
    pub y: Vec<f64>,
    pub panels: Vec<HeatmapPanel>,
    /// Training targets, marked on every panel.
    pub targets: Vec<(f64, f64)>,
}

impl Heatmaps {
    fn validate(&self) -> Result<(), ReportError> {
        for p in &self.panels {
            same_len(
                &format!("heat map '{}' rows vs y", p.title),
                &[p.values.len(), self.y.len()],
            )?;
            for row in &p.values {
                same_len(
                    &format!("heat map '{}' row vs x", p.title),
                    &[row.len(), self.x.len()],
                )?;
            }
        }
        Ok(())
    }
}

/// A planned position with its ±1 standard deviation (axis-aligned, world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlannedPoint {
    pub x: f64,
    pub y: f64,
    pub sd_x: f64,
    pub sd_y: f64,
}

/// A maze run in the world frame (mm): walls, goal, start, the planned primitive sequence
/// with its uncertainty, and the executed trajectory. Drawn with equal axis scales.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MazeFigure {
    pub title: String,
    /// e.g. `"x (mm)"`.
    pub x_label: String,
    pub y_label: String,
    pub walls: Vec<((f64, f64), (f64, f64))>,
    pub goal_center: (f64, f64),
    pub goal_radius: f64,
    /// Start pose: x, y (mm) and heading (rad, counter-clockwise from +x).
    pub start: (f64, f64, f64),
    /// Predicted position after each primitive, the start first.
    pub planned: Vec<PlannedPoint>,
    /// The body's executed path, densely sampled.
    pub executed: Vec<(f64, f64)>,
    /// Executed positions where each primitive ended.
    pub step_ends: Vec<(f64, f64)>,
}

/// One leg's two motor commands over time (the paper's CPG output figure).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CpgTrace {
    pub title: String,
    /// e.g. `"time (s)"`.
    pub x_label: String,
    /// e.g. `"motor command (fraction of travel)"`.
    pub y_label: String,
    pub t: Vec<f64>,
    pub vertical: Vec<f64>,
    pub horizontal: Vec<f64>,
}

/// Contact/swing bars per leg over time (the paper's gait figure). `stance[leg][i]` is true
/// when that leg is on the ground at `t[i]`; a sample's state holds until the next sample, and
/// the last sample ends the time axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitPattern {
    pub title: String,
    /// e.g. `"time (s)"` or `"gait cycle"`.
    pub x_label: String,
    /// Row names, drawn top to bottom.
    pub legs: Vec<String>,
    pub t: Vec<f64>,
    pub stance: Vec<Vec<bool>>,
}

impl GaitPattern {
    fn validate(&self) -> Result<(), ReportError> {
        same_len(
            &format!("gait pattern '{}' legs vs stance rows", self.title),
            &[self.legs.len(), self.stance.len()],
        )?;
        self.stance.iter().try_for_each(|row| {
            same_len(
                &format!("gait pattern '{}' stance row vs t", self.title),
                &[row.len(), self.t.len()],
            )
        })
    }
}

/// Several gaits' contact/swing patterns in a grid of panels (two columns), like the paper's
/// gait figure; each panel's title names its gait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitPatterns {
    pub title: String,
    pub panels: Vec<GaitPattern>,
}
