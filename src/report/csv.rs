//! CSV tables, one per figure, holding exactly the numbers the figure draws. Long format with
//! a header row; numbers rounded to 9 significant digits; missing (non-finite) values are empty
//! fields; text fields are quoted when they contain a comma, quote or newline.

use std::path::Path;

use super::figure::{
    ContextCurve, CpgTrace, Figure, GaitPattern, GaitPatterns, Heatmaps, LearningCurves,
    MazeFigure, ParetoFronts,
};
use super::stats::round_sig;
use super::{write_text, ReportError};

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{}", round_sig(x, 9))
    } else {
        String::new()
    }
}

/// A CSV text field: quoted (inner quotes doubled) when it holds a comma, quote or line break.
/// Every CSV a run writes names its studies through this.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn row(out: &mut String, cells: &[String]) {
    out.push_str(&cells.join(","));
    out.push('\n');
}

/// The figure's CSV table as text.
pub fn csv_string(figure: &Figure) -> Result<String, ReportError> {
    figure.validate()?;
    let mut out = String::new();
    match figure {
        Figure::LearningCurves(f) => learning_curves_table(&mut out, f),
        Figure::ParetoFronts(f) => pareto_fronts_table(&mut out, f),
        Figure::ContextCurve(f) => context_curve_table(&mut out, f),
        Figure::Heatmaps(f) => heatmaps_table(&mut out, f),
        Figure::Maze(f) => maze_table(&mut out, f),
        Figure::CpgTrace(f) => cpg_trace_table(&mut out, f),
        Figure::GaitPattern(f) => gait_pattern_table(&mut out, f),
        Figure::GaitPatterns(f) => gait_patterns_table(&mut out, f),
    }
    Ok(out)
}

/// One row per series point: label, x, centre and band.
fn learning_curves_table(out: &mut String, f: &LearningCurves) {
    row(
        out,
        &["series", "x", "center", "lo", "hi"].map(String::from),
    );
    for s in &f.series {
        for i in 0..s.x.len() {
            row(
                out,
                &[
                    field(&s.label),
                    num(s.x[i]),
                    num(s.center[i]),
                    num(s.lo[i]),
                    num(s.hi[i]),
                ],
            );
        }
    }
}

/// One row per point of each set, its trials (`point`) then its front (`front`).
fn pareto_fronts_table(out: &mut String, f: &ParetoFronts) {
    row(out, &["set", "role", "x", "y"].map(String::from));
    for s in &f.sets {
        for (role, pts) in [("point", &s.points), ("front", &s.front)] {
            for &(x, y) in pts {
                row(out, &[field(&s.label), role.to_string(), num(x), num(y)]);
            }
        }
    }
}

/// One row per test context: the statistic, the band and whether it was trained on.
fn context_curve_table(out: &mut String, f: &ContextCurve) {
    row(
        out,
        &["x", "center", "lo", "hi", "trained"].map(String::from),
    );
    for i in 0..f.x.len() {
        let trained = f
            .train_x
            .iter()
            .any(|&t| (t - f.x[i]).abs() <= 1e-9 * t.abs().max(1.0));
        row(
            out,
            &[
                num(f.x[i]),
                num(f.center[i]),
                num(f.lo[i]),
                num(f.hi[i]),
                u8::from(trained).to_string(),
            ],
        );
    }
}

/// One row per grid cell of each panel, then one per marked target (`target` = 1).
fn heatmaps_table(out: &mut String, f: &Heatmaps) {
    row(
        out,
        &["panel", "x", "y", "value", "target"].map(String::from),
    );
    for p in &f.panels {
        for (r, values) in p.values.iter().enumerate() {
            for (c, &v) in values.iter().enumerate() {
                row(
                    out,
                    &[
                        field(&p.title),
                        num(f.x[c]),
                        num(f.y[r]),
                        num(v),
                        String::new(),
                    ],
                );
            }
        }
    }
    for &(x, y) in &f.targets {
        row(
            out,
            &[
                String::new(),
                num(x),
                num(y),
                String::new(),
                "1".to_string(),
            ],
        );
    }
}

/// One row per wall end point, the goal (sd = radius), the start, each planned point (with its sd), each executed trajectory point and each step end.
fn maze_table(out: &mut String, f: &MazeFigure) {
    row(
        out,
        &["layer", "index", "x", "y", "sd_x", "sd_y"].map(String::from),
    );
    let mut put = |layer: &str, i: usize, x: f64, y: f64, sx: f64, sy: f64| {
        row(
            out,
            &[
                layer.to_string(),
                i.to_string(),
                num(x),
                num(y),
                num(sx),
                num(sy),
            ],
        );
    };
    for (i, &(a, b)) in f.walls.iter().enumerate() {
        put("wall", i, a.0, a.1, f64::NAN, f64::NAN);
        put("wall", i, b.0, b.1, f64::NAN, f64::NAN);
    }
    put(
        "goal",
        0,
        f.goal_center.0,
        f.goal_center.1,
        f.goal_radius,
        f.goal_radius,
    );
    put("start", 0, f.start.0, f.start.1, f64::NAN, f64::NAN);
    for (i, p) in f.planned.iter().enumerate() {
        put("planned", i, p.x, p.y, p.sd_x, p.sd_y);
    }
    for (i, &(x, y)) in f.executed.iter().enumerate() {
        put("executed", i, x, y, f64::NAN, f64::NAN);
    }
    for (i, &(x, y)) in f.step_ends.iter().enumerate() {
        put("step_end", i, x, y, f64::NAN, f64::NAN);
    }
    // The start heading has no x/y column; it is in summary.json's figure data.
}

/// One row per sample of the traced leg's commands.
fn cpg_trace_table(out: &mut String, f: &CpgTrace) {
    row(out, &["t", "vertical", "horizontal"].map(String::from));
    for i in 0..f.t.len() {
        row(
            out,
            &[num(f.t[i]), num(f.vertical[i]), num(f.horizontal[i])],
        );
    }
}

/// One column per leg: stance (1) or swing (0) at each sample.
fn gait_pattern_table(out: &mut String, f: &GaitPattern) {
    let mut header = vec!["t".to_string()];
    header.extend(f.legs.iter().map(|l| field(l)));
    row(out, &header);
    for i in 0..f.t.len() {
        let mut cells = vec![num(f.t[i])];
        cells.extend(f.stance.iter().map(|r| u8::from(r[i]).to_string()));
        row(out, &cells);
    }
}

/// One row per (gait, leg, sample): stance (1) or swing (0).
fn gait_patterns_table(out: &mut String, f: &GaitPatterns) {
    row(out, &["gait", "leg", "t", "stance"].map(String::from));
    for p in &f.panels {
        for (leg, r) in p.legs.iter().zip(&p.stance) {
            for (t, &on) in p.t.iter().zip(r) {
                row(
                    out,
                    &[
                        field(&p.title),
                        field(leg),
                        num(*t),
                        u8::from(on).to_string(),
                    ],
                );
            }
        }
    }
}

/// Writes the figure's CSV table to `path`.
pub fn write_csv(figure: &Figure, path: &Path) -> Result<(), ReportError> {
    write_text(path, &csv_string(figure)?)
}
