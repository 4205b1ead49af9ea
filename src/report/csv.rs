//! CSV tables, one per figure, holding exactly the numbers the figure draws. Long format with
//! a header row; numbers rounded to 9 significant digits; missing (non-finite) values are empty
//! fields; text fields are quoted when they contain a comma, quote or newline.

use std::path::Path;

use super::figure::Figure;
use super::stats::round_sig;
use super::{write_text, ReportError};

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{}", round_sig(x, 9))
    } else {
        String::new()
    }
}

fn field(s: &str) -> String {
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
        Figure::LearningCurves(f) => {
            row(
                &mut out,
                &["series", "x", "center", "lo", "hi"].map(String::from),
            );
            for s in &f.series {
                for i in 0..s.x.len() {
                    row(
                        &mut out,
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
        Figure::ParetoFronts(f) => {
            row(&mut out, &["set", "role", "x", "y"].map(String::from));
            for s in &f.sets {
                for (role, pts) in [("point", &s.points), ("front", &s.front)] {
                    for &(x, y) in pts {
                        row(
                            &mut out,
                            &[field(&s.label), role.to_string(), num(x), num(y)],
                        );
                    }
                }
            }
        }
        Figure::ContextCurve(f) => {
            row(
                &mut out,
                &["x", "center", "lo", "hi", "trained"].map(String::from),
            );
            for i in 0..f.x.len() {
                let trained = f
                    .train_x
                    .iter()
                    .any(|&t| (t - f.x[i]).abs() <= 1e-9 * t.abs().max(1.0));
                row(
                    &mut out,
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
        Figure::Heatmaps(f) => {
            row(
                &mut out,
                &["panel", "x", "y", "value", "target"].map(String::from),
            );
            for p in &f.panels {
                for (r, values) in p.values.iter().enumerate() {
                    for (c, &v) in values.iter().enumerate() {
                        row(
                            &mut out,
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
                    &mut out,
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
        Figure::Maze(f) => {
            row(
                &mut out,
                &["layer", "index", "x", "y", "sd_x", "sd_y"].map(String::from),
            );
            let mut put = |layer: &str, i: usize, x: f64, y: f64, sx: f64, sy: f64| {
                row(
                    &mut out,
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
        Figure::CpgTrace(f) => {
            row(&mut out, &["t", "vertical", "horizontal"].map(String::from));
            for i in 0..f.t.len() {
                row(
                    &mut out,
                    &[num(f.t[i]), num(f.vertical[i]), num(f.horizontal[i])],
                );
            }
        }
        Figure::GaitPattern(f) => {
            let mut header = vec!["t".to_string()];
            header.extend(f.legs.iter().map(|l| field(l)));
            row(&mut out, &header);
            for i in 0..f.t.len() {
                let mut cells = vec![num(f.t[i])];
                cells.extend(f.stance.iter().map(|r| u8::from(r[i]).to_string()));
                row(&mut out, &cells);
            }
        }
        Figure::GaitPatterns(f) => {
            row(&mut out, &["gait", "leg", "t", "stance"].map(String::from));
            for p in &f.panels {
                for (leg, r) in p.legs.iter().zip(&p.stance) {
                    for (t, &on) in p.t.iter().zip(r) {
                        row(
                            &mut out,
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
    }
    Ok(out)
}

/// Writes the figure's CSV table to `path`.
pub fn write_csv(figure: &Figure, path: &Path) -> Result<(), ReportError> {
    write_text(path, &csv_string(figure)?)
}
