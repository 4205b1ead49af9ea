//! Report layer: statistics on hand-computed cases, every renderer's SVG (title, axis labels,
//! element counts, determinism), CSV snapshots, and the JSON writer.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::report::stats::{
    aggregate_curves, band, best_so_far, median, pareto_front_2d, percentile, round_sig,
};
use flik::report::{
    csv_string, json_string, render_svg, render_svg_string, write_csv, write_json, ContextCurve,
    CpgTrace, CurveSeries, Figure, GaitPattern, GaitPatterns, HeatmapPanel, Heatmaps,
    LearningCurves, MazeFigure, ParetoFronts, PlannedPoint, PointSet, ReportError,
};
use flik::spec::{Sense, Stat};

// ---------- sample figures (plausible shapes, deterministic) ----------

fn learning_curves() -> Figure {
    let gaits = [
        ("tripod", 1.1),
        ("ripple", 1.2),
        ("wave", 0.55),
        ("four_two", 0.8),
    ];
    let series = gaits
        .iter()
        .enumerate()
        .map(|(g, &(label, top))| {
            let x: Vec<f64> = (1..=50).map(f64::from).collect();
            let center: Vec<f64> = x
                .iter()
                .map(|&t| top * (1.0 - (-(t + g as f64) / 9.0).exp()))
                .collect();
            let lo = center.iter().map(|c| c * 0.8).collect();
            let hi = center.iter().map(|c| c * 1.08).collect();
            CurveSeries {
                label: label.to_string(),
                x,
                center,
                lo,
                hi,
            }
        })
        .collect();
    Figure::LearningCurves(LearningCurves {
        title: "walk_straight: best so far (median, 65% band, 50 repeats)".into(),
        x_label: "trial".into(),
        y_label: "speed − 0.1·|drift| (cm/s)".into(),
        series,
    })
}

fn pareto() -> Figure {
    let gaits = [("tripod", 0.0), ("ripple", 0.3), ("wave", 0.6)];
    let sets = gaits
        .iter()
        .enumerate()
        .map(|(g, &(label, shift))| {
            let points: Vec<(f64, f64)> = (0..40)
                .map(|k| {
                    let s = 0.05 + 0.03 * k as f64;
                    let noise = ((k * 7 + g * 3) % 11) as f64 / 11.0;
                    (s, 2.0 + shift + 3.0 * s * s + 2.0 * noise)
                })
                .collect();
            let front = pareto_front_2d(&points, (Sense::Maximize, Sense::Minimize));
            PointSet {
                label: label.to_string(),
                points,
                front,
            }
        })
        .collect();
    Figure::ParetoFronts(ParetoFronts {
        title: "pareto: speed vs cost of transport".into(),
        x_label: "speed (cm/s)".into(),
        y_label: "cost of transport".into(),
        senses: (Sense::Maximize, Sense::Minimize),
        sets,
    })
}

/// The discovery figure: the free gait's front against the four gaits' best points.
fn discovery() -> Figure {
    let free: Vec<(f64, f64)> = (0..60)
        .map(|k| {
            let s = 0.1 + 0.03 * k as f64;
            (s, 3.0 + 2.5 * s * s + ((k * 5) % 7) as f64 / 3.0)
        })
        .collect();
    let nature = vec![(0.3, 2.5), (0.6, 3.2), (1.1, 5.0), (1.2, 5.6)];
    Figure::ParetoFronts(ParetoFronts {
        title: "discovery: free gait front vs nature-inspired gaits".into(),
        x_label: "speed (cm/s)".into(),
        y_label: "cost of transport".into(),
        senses: (Sense::Maximize, Sense::Minimize),
        sets: vec![
            PointSet {
                label: "discovered".into(),
                front: pareto_front_2d(&free, (Sense::Maximize, Sense::Minimize)),
                points: free,
            },
            PointSet {
                label: "nature-inspired (best)".into(),
                points: nature,
                front: vec![],
            },
        ],
    })
}

fn context() -> Figure {
    let x: Vec<f64> = (0..=30).map(f64::from).collect();
    let center: Vec<f64> = x.iter().map(|s| 1.0 - 0.025 * s).collect();
    Figure::ContextCurve(ContextCurve {
        title: "incline: trained policy over slope (median, 65% band)".into(),
        x_label: "slope (deg)".into(),
        y_label: "speed (cm/s)".into(),
        lo: center.iter().map(|c| c - 0.1).collect(),
        hi: center.iter().map(|c| c + 0.08).collect(),
        center,
        x,
        train_x: vec![5.0, 10.0, 15.0],
    })
}

fn heatmaps() -> Figure {
    // The front quadrant: targets at 40 mm from -45° to 45°, a 5-mm grid around them.
    let x: Vec<f64> = (0..11).map(|i| 5.0 * i as f64).collect();
    let y: Vec<f64> = (0..17).map(|i| -40.0 + 5.0 * i as f64).collect();
    let targets: Vec<(f64, f64)> = (0..5)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2 * (k as f64 / 4.0 - 0.5);
            (40.0 * a.cos(), 40.0 * a.sin())
        })
        .collect();
    let err = |spread: f64| -> Vec<Vec<f64>> {
        y.iter()
            .map(|&yy| {
                x.iter()
                    .map(|&xx| {
                        let d = targets
                            .iter()
                            .map(|t| ((t.0 - xx).powi(2) + (t.1 - yy).powi(2)).sqrt())
                            .fold(f64::INFINITY, f64::min);
                        2.0 + d * spread
                    })
                    .collect()
            })
            .collect()
    };
    let mut cbo = err(0.8);
    cbo[0][0] = f64::NAN;
    let model = err(0.2);
    Figure::Heatmaps(Heatmaps {
        title: "curve: distance to target".into(),
        x_label: "target Δx (mm)".into(),
        y_label: "target Δy (mm)".into(),
        value_label: "error (mm)".into(),
        x,
        y,
        panels: vec![
            HeatmapPanel {
                title: "cBO policy".into(),
                values: cbo,
            },
            HeatmapPanel {
                title: "learned model g".into(),
                values: model,
            },
        ],
        targets,
    })
}

fn maze() -> Figure {
    let planned: Vec<PlannedPoint> = (0..6)
        .map(|k| {
            let t = k as f64;
            PlannedPoint {
                x: 20.0 * t,
                y: 8.0 * t * t / 5.0,
                sd_x: 1.5 * t,
                sd_y: 1.0 * t,
            }
        })
        .collect();
    let executed: Vec<(f64, f64)> = (0..=50)
        .map(|k| {
            let t = k as f64 / 10.0;
            (
                20.0 * t + (t * 3.0).sin(),
                8.0 * t * t / 5.0 + 2.0 * (t * 2.0).sin(),
            )
        })
        .collect();
    let step_ends = (0..6).map(|k| executed[k * 10]).collect();
    Figure::Maze(MazeFigure {
        title: "maze: planned and executed path".into(),
        x_label: "x (mm)".into(),
        y_label: "y (mm)".into(),
        walls: vec![
            ((-10.0, -15.0), (120.0, -15.0)),
            ((-10.0, -15.0), (-10.0, 60.0)),
            ((40.0, 25.0), (40.0, 60.0)),
            ((70.0, -15.0), (70.0, 10.0)),
        ],
        goal_center: (100.0, 40.0),
        goal_radius: 8.0,
        start: (0.0, 0.0, 0.0),
        planned,
        executed,
        step_ends,
    })
}

fn cpg() -> Figure {
    let t: Vec<f64> = (0..=200).map(|k| k as f64 * 0.005).collect();
    let phase = |t: f64, off: f64| {
        (std::f64::consts::TAU * 2.0 * t + off).rem_euclid(std::f64::consts::TAU)
    };
    let shape = |p: f64| {
        if p > std::f64::consts::PI {
            0.5 + 0.5 * p.cos()
        } else {
            1.0
        }
    };
    Figure::CpgTrace(CpgTrace {
        title: "CPG output of one leg".into(),
        x_label: "time (s)".into(),
        y_label: "motor command (fraction of travel)".into(),
        vertical: t.iter().map(|&s| shape(phase(s, 0.0))).collect(),
        horizontal: t.iter().map(|&s| shape(phase(s, 1.0))).collect(),
        t,
    })
}

fn gait() -> Figure {
    let legs: Vec<String> = flik::spec::LEG_NAMES
        .iter()
        .map(|s| s.replace('_', " "))
        .collect();
    let t: Vec<f64> = (0..120).map(|k| k as f64 / 40.0).collect();
    let stance = (0..6)
        .map(|leg| {
            t.iter()
                .map(|&s| ((s + if leg % 2 == 0 { 0.0 } else { 0.5 }) % 1.0) < 0.5)
                .collect()
        })
        .collect();
    Figure::GaitPattern(GaitPattern {
        title: "tripod: contact/swing pattern".into(),
        x_label: "gait cycle".into(),
        legs,
        t,
        stance,
    })
}

/// Four gaits by leg phase offset (fraction of a cycle) and duty factor.
fn gaits() -> Figure {
    let legs: Vec<String> = flik::spec::LEG_NAMES
        .iter()
        .map(|s| s.replace('_', " "))
        .collect();
    let t: Vec<f64> = (0..96).map(|k| k as f64 / 48.0).collect();
    let specs: [(&str, [f64; 6], f64); 4] = [
        ("tripod", [0.0, 0.5, 0.0, 0.5, 0.0, 0.5], 0.5),
        (
            "ripple",
            [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0 / 6.0, 0.5, 5.0 / 6.0],
            2.0 / 3.0,
        ),
        (
            "wave",
            [0.0, 1.0 / 6.0, 2.0 / 6.0, 3.0 / 6.0, 4.0 / 6.0, 5.0 / 6.0],
            5.0 / 6.0,
        ),
        (
            "four-two",
            [0.0, 1.0 / 3.0, 2.0 / 3.0, 0.0, 1.0 / 3.0, 2.0 / 3.0],
            2.0 / 3.0,
        ),
    ];
    let panels = specs
        .iter()
        .map(|(name, offs, duty)| GaitPattern {
            title: name.to_string(),
            x_label: "gait cycle".into(),
            legs: legs.clone(),
            t: t.clone(),
            stance: offs
                .iter()
                .map(|o| t.iter().map(|&s| (s + o).rem_euclid(1.0) < *duty).collect())
                .collect(),
        })
        .collect();
    Figure::GaitPatterns(GaitPatterns {
        title: "contact/swing patterns".into(),
        panels,
    })
}

fn all_samples() -> Vec<(&'static str, Figure)> {
    vec![
        ("learning_curves", learning_curves()),
        ("pareto_fronts", pareto()),
        ("discovery", discovery()),
        ("context_curve", context()),
        ("heatmaps", heatmaps()),
        ("maze", maze()),
        ("cpg_trace", cpg()),
        ("gait_pattern", gait()),
        ("gait_patterns", gaits()),
    ]
}

// ---------- stats ----------

#[test]
fn percentile_interpolates_linearly_between_ranks() {
    let v = [4.0, 1.0, 3.0, 2.0, f64::NAN];
    assert_eq!(percentile(&v, 0.0), Some(1.0));
    assert_eq!(percentile(&v, 100.0), Some(4.0));
    // rank 0.25 * 3 = 0.75 → 1 + 0.75 * (2 - 1)
    assert_eq!(percentile(&v, 25.0), Some(1.75));
    assert_eq!(median(&v), Some(2.5));
    assert_eq!(median(&[7.0]), Some(7.0));
    assert_eq!(median(&[f64::NAN]), None);
    assert_eq!(percentile(&[], 50.0), None);
}

#[test]
fn band_p65_spans_17_5th_to_82_5th_percentile() {
    // 0..=10: rank h = p/100 * 10, so the percentiles are p/10.
    let v: Vec<f64> = (0..=10).map(f64::from).collect();
    let b = band(&v, Stat::Median, 0.65).unwrap();
    assert!((b.lo - 1.75).abs() < 1e-12, "{b:?}");
    assert!((b.hi - 8.25).abs() < 1e-12, "{b:?}");
    assert_eq!((b.stat, b.n), (5.0, 11));
    assert_eq!(band(&[f64::NAN], Stat::Median, 0.65), None);
    assert_eq!(band(&v, Stat::Mean, 0.65).map(|b| b.stat), Some(5.0));
}

#[test]
fn best_so_far_skips_failures_and_carries_the_best() {
    let v = [f64::NAN, 2.0, 1.0, f64::NAN, 5.0, f64::INFINITY, 3.0];
    assert_eq!(
        best_so_far(&v, Sense::Maximize),
        vec![
            None,
            Some(2.0),
            Some(2.0),
            Some(2.0),
            Some(5.0),
            Some(5.0),
            Some(5.0)
        ]
    );
    assert_eq!(
        best_so_far(&v, Sense::Minimize),
        vec![
            None,
            Some(2.0),
            Some(1.0),
            Some(1.0),
            Some(1.0),
            Some(1.0),
            Some(1.0)
        ]
    );
}

#[test]
fn aggregate_curves_takes_median_and_band_per_trial() {
    let runs = vec![
        vec![None, Some(1.0), Some(3.0)],
        vec![Some(2.0), Some(2.0), Some(4.0)],
        vec![Some(4.0), Some(6.0)],
    ];
    let a = aggregate_curves(&runs, 1.0);
    assert_eq!(a.x, vec![1.0, 2.0, 3.0]);
    assert_eq!(a.center, vec![3.0, 2.0, 3.5]);
    assert_eq!(a.lo, vec![2.0, 1.0, 3.0]);
    assert_eq!(a.hi, vec![4.0, 6.0, 4.0]);
    assert_eq!(a.count, vec![2, 3, 2]);
    let s = flik::report::best_so_far_series(
        "bo",
        &[vec![1.0, f64::NAN, 3.0], vec![2.0, 5.0, 4.0]],
        Sense::Maximize,
        1.0,
    );
    assert_eq!(
        (s.label.as_str(), s.center.clone()),
        ("bo", vec![1.5, 3.0, 4.0])
    );
    assert_eq!((s.lo, s.hi), (vec![1.0, 1.0, 3.0], vec![2.0, 5.0, 5.0]));
    let empty = aggregate_curves(&[vec![None, None]], 0.65);
    assert!(empty.x.is_empty());
}

#[test]
fn pareto_front_2d_keeps_non_dominated_points_sorted_by_x() {
    let pts = [
        (1.0, 1.0),
        (2.0, 3.0),
        (2.0, 2.0),
        (0.5, 2.0),
        (3.0, 5.0),
        (f64::NAN, 0.0),
    ];
    assert_eq!(
        pareto_front_2d(&pts, (Sense::Maximize, Sense::Minimize)),
        vec![(1.0, 1.0), (2.0, 2.0), (3.0, 5.0)]
    );
}

#[test]
fn round_sig_rounds_to_significant_digits() {
    assert_eq!(round_sig(0.1 + 0.2, 6), 0.3);
    assert_eq!(round_sig(123_456_789.0, 6), 123_457_000.0);
    assert_eq!(round_sig(-0.000_123_456_7, 3), -0.000_123);
    assert_eq!(round_sig(0.0, 6), 0.0);
    assert!(round_sig(f64::NAN, 6).is_nan());
}

// ---------- renderers ----------

/// Data lines are 3 px wide; axes and grid are 1 px.
const THICK_LINE: &str = r#"stroke-width="3" points="#;

fn count(svg: &str, needle: &str) -> usize {
    svg.matches(needle).count()
}

fn assert_text(svg: &str, s: &str) {
    let escaped = s
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    assert!(
        svg.contains(&format!(">{escaped}\n")) || svg.contains(&escaped),
        "missing text {s:?}"
    );
}

#[test]
fn every_renderer_writes_title_axis_labels_and_embedded_font_family() {
    for (name, fig) in all_samples() {
        let svg = render_svg_string(&fig).unwrap();
        assert!(svg.starts_with("<svg"), "{name}");
        assert!(svg.contains(r#"width="800" height="500""#), "{name}");
        assert_text(&svg, fig.title());
        assert!(
            svg.contains(r#"font-family="DejaVu Sans, Verdana, sans-serif""#),
            "{name}"
        );
        let labels: Vec<&str> = match &fig {
            Figure::LearningCurves(f) => vec![&f.x_label, &f.y_label],
            Figure::ParetoFronts(f) => vec![&f.x_label, &f.y_label],
            Figure::ContextCurve(f) => vec![&f.x_label, &f.y_label],
            Figure::Heatmaps(f) => vec![&f.x_label, &f.y_label, &f.value_label],
            Figure::Maze(f) => vec![&f.x_label, &f.y_label],
            Figure::CpgTrace(f) => vec![&f.x_label, &f.y_label],
            Figure::GaitPattern(f) => vec![&f.x_label],
            Figure::GaitPatterns(f) => f.panels.iter().map(|p| p.title.as_str()).collect(),
        };
        for l in labels {
            assert_text(&svg, l);
        }
    }
}

#[test]
fn learning_curves_draw_one_band_and_one_line_per_series() {
    let svg = render_svg_string(&learning_curves()).unwrap();
    // Per series: a band polygon and a centre polyline; the legend adds a line per series.
    assert_eq!(count(&svg, "<polygon"), 4);
    assert_eq!(count(&svg, THICK_LINE), 4 + 4);
    for g in ["tripod", "ripple", "wave", "four_two"] {
        assert_text(&svg, g);
    }
}

#[test]
fn pareto_fronts_draw_points_and_one_step_line_per_set() {
    let fig = pareto();
    let svg = render_svg_string(&fig).unwrap();
    let Figure::ParetoFronts(f) = &fig else {
        unreachable!()
    };
    let points: usize = f.sets.iter().map(|s| s.points.len()).sum();
    let front: usize = f.sets.iter().map(|s| s.front.len()).sum();
    // Scatter dots, two circles per front marker, two per legend marker.
    assert_eq!(
        count(&svg, "<circle"),
        points + 2 * front + 2 * f.sets.len()
    );
    // One staircase per set plus its legend line.
    assert_eq!(count(&svg, THICK_LINE), 2 * f.sets.len());
}

#[test]
fn staircase_of_a_front_passes_the_worse_corner() {
    let fig = Figure::ParetoFronts(ParetoFronts {
        title: "t".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        senses: (Sense::Maximize, Sense::Minimize),
        sets: vec![PointSet {
            label: "a".into(),
            points: vec![],
            front: vec![(1.0, 1.0), (2.0, 2.0)],
        }],
    });
    let csv = csv_string(&fig).unwrap();
    assert_eq!(csv, "set,role,x,y\na,front,1,1\na,front,2,2\n");
    // The rendered polyline has three vertices: (1,1), the corner (1,2), (2,2).
    let svg = render_svg_string(&fig).unwrap();
    let line = svg.lines().find(|l| l.contains(THICK_LINE)).unwrap();
    let pts = line
        .split("points=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let v: Vec<(i32, i32)> = pts
        .split_whitespace()
        .map(|p| {
            let (a, b) = p.split_once(',').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect();
    assert_eq!(v.len(), 3);
    assert_eq!(v[1].0, v[0].0, "vertical first for max-x / min-y");
    assert_eq!(v[1].1, v[2].1);
}

#[test]
fn context_curve_marks_each_training_context() {
    let svg = render_svg_string(&context()).unwrap();
    assert_eq!(
        count(&svg, "<polygon"),
        1 + 3 + 1,
        "band, 3 triangles, legend triangle"
    );
    assert_text(&svg, "trained contexts");
}

#[test]
fn heatmaps_draw_every_cell_in_each_panel_and_a_colour_bar() {
    let svg = render_svg_string(&heatmaps()).unwrap();
    assert_text(&svg, "cBO policy");
    assert_text(&svg, "learned model g");
    // 2 panels × 187 cells + 64 colour-bar steps + backgrounds.
    let cells = count(&svg, "<rect");
    assert!(cells >= 2 * 187 + 64, "{cells}");
    // A NaN cell is drawn grey.
    assert!(svg.contains("#C8C8C8"));
}

#[test]
fn maze_uses_equal_scales_on_both_axes() {
    let svg = render_svg_string(&maze()).unwrap();
    assert_text(&svg, "planned (±1 sd)");
    assert_text(&svg, "executed");
    // Grid lines at 20-mm ticks should be the same pixel distance apart on both axes: check
    // via the ellipse of the last planned point (sd_x 7.5, sd_y 5 → width/height = 1.5).
    let poly = svg
        .lines()
        .filter(|l| l.starts_with("<polygon"))
        .nth(5) // goal, then the 5 non-degenerate ellipses (the first planned point has sd 0)
        .unwrap();
    let pts: Vec<(f64, f64)> = poly
        .split("points=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap()
        .split_whitespace()
        .map(|p| {
            let (a, b) = p.split_once(',').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect();
    let w = pts.iter().map(|p| p.0).fold(f64::MIN, f64::max)
        - pts.iter().map(|p| p.0).fold(f64::MAX, f64::min);
    let h = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max)
        - pts.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    assert!((w / h - 1.5).abs() < 0.1, "ellipse {w}×{h} px is not 1.5:1");
}

#[test]
fn cpg_trace_draws_two_motor_lines() {
    let svg = render_svg_string(&cpg()).unwrap();
    // Line and legend swatch per motor, in the first two palette colours.
    assert_eq!(
        count(
            &svg,
            r##"<polyline fill="none" opacity="1" stroke="#0072B2""##
        ),
        2
    );
    assert_eq!(
        count(
            &svg,
            r##"<polyline fill="none" opacity="1" stroke="#D55E00""##
        ),
        2
    );
    assert_text(&svg, "vertical motor");
    assert_text(&svg, "horizontal motor");
}

#[test]
fn gait_pattern_names_every_leg_and_draws_stance_bars() {
    let svg = render_svg_string(&gait()).unwrap();
    for leg in flik::spec::LEG_NAMES {
        assert_text(&svg, &leg.replace('_', " "));
    }
    // 3 cycles × 6 legs, each stance phase one bar (the INK colour).
    assert!(count(&svg, r##"fill="#222222""##) >= 18);
    assert_text(&svg, "stance (foot on ground)");
}

#[test]
fn rendering_is_deterministic() {
    for (name, fig) in all_samples() {
        assert_eq!(
            render_svg_string(&fig).unwrap(),
            render_svg_string(&fig).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn mismatched_lengths_are_an_error_not_a_panic() {
    let fig = Figure::CpgTrace(CpgTrace {
        title: "t".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        t: vec![0.0, 1.0],
        vertical: vec![0.0],
        horizontal: vec![0.0, 1.0],
    });
    assert!(matches!(
        render_svg_string(&fig),
        Err(ReportError::Shape { .. })
    ));
    assert!(matches!(csv_string(&fig), Err(ReportError::Shape { .. })));
}

#[test]
fn empty_figures_render_without_panicking() {
    let figs = [
        Figure::LearningCurves(LearningCurves {
            title: "e".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![],
        }),
        Figure::ParetoFronts(ParetoFronts {
            title: "e".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            senses: (Sense::Maximize, Sense::Maximize),
            sets: vec![],
        }),
        Figure::Heatmaps(Heatmaps {
            title: "e".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            value_label: "v".into(),
            x: vec![],
            y: vec![],
            panels: vec![],
            targets: vec![],
        }),
        Figure::GaitPattern(GaitPattern {
            title: "e".into(),
            x_label: "x".into(),
            legs: vec![],
            t: vec![],
            stance: vec![],
        }),
    ];
    for f in &figs {
        render_svg_string(f).unwrap();
    }
}

/// Writes every sample as SVG + CSV into `$FLIK_REPORT_SAMPLES` (when set), for looking at.
#[test]
fn samples_write_to_files() {
    let dir = match std::env::var_os("FLIK_REPORT_SAMPLES") {
        Some(d) => std::path::PathBuf::from(d),
        None => tempfile::tempdir().unwrap().keep(),
    };
    std::fs::create_dir_all(&dir).unwrap();
    for (name, fig) in all_samples() {
        render_svg(&fig, &dir.join(format!("{name}.svg"))).unwrap();
        write_csv(&fig, &dir.join(format!("{name}.csv"))).unwrap();
        assert!(
            std::fs::metadata(dir.join(format!("{name}.svg")))
                .unwrap()
                .len()
                > 1000
        );
    }
    let err = render_svg(&cpg(), &dir.join("no/such/dir/x.svg")).unwrap_err();
    assert!(matches!(err, ReportError::Io { .. }));
}

// ---------- CSV and JSON ----------

#[test]
fn csv_snapshots() {
    let small_curves = Figure::LearningCurves(LearningCurves {
        title: "t".into(),
        x_label: "trial".into(),
        y_label: "speed (cm/s)".into(),
        series: vec![
            CurveSeries {
                label: "bo".into(),
                x: vec![1.0, 2.0],
                center: vec![0.1 + 0.2, 0.5],
                lo: vec![0.25, f64::NAN],
                hi: vec![1.0 / 3.0, 0.7],
            },
            CurveSeries {
                label: "random, seeded".into(),
                x: vec![1.0],
                center: vec![0.2],
                lo: vec![0.1],
                hi: vec![0.3],
            },
        ],
    });
    insta::assert_snapshot!("csv_learning_curves", csv_string(&small_curves).unwrap());
    insta::assert_snapshot!("csv_context_curve", csv_string(&context()).unwrap());
    let Figure::Heatmaps(mut h) = heatmaps() else {
        unreachable!()
    };
    h.x.truncate(2);
    h.y.truncate(2);
    for p in &mut h.panels {
        p.values.truncate(2);
        for r in &mut p.values {
            r.truncate(2);
        }
    }
    h.targets.truncate(2);
    insta::assert_snapshot!("csv_heatmaps", csv_string(&Figure::Heatmaps(h)).unwrap());
    let Figure::Maze(mut m) = maze() else {
        unreachable!()
    };
    m.executed.truncate(3);
    m.planned.truncate(2);
    m.step_ends.truncate(1);
    insta::assert_snapshot!("csv_maze", csv_string(&Figure::Maze(m)).unwrap());
    let Figure::GaitPattern(mut g) = gait() else {
        unreachable!()
    };
    g.t.truncate(4);
    for r in &mut g.stance {
        r.truncate(4);
    }
    insta::assert_snapshot!(
        "csv_gait_pattern",
        csv_string(&Figure::GaitPattern(g)).unwrap()
    );
    let Figure::CpgTrace(mut c) = cpg() else {
        unreachable!()
    };
    c.t.truncate(3);
    c.vertical.truncate(3);
    c.horizontal.truncate(3);
    insta::assert_snapshot!("csv_cpg_trace", csv_string(&Figure::CpgTrace(c)).unwrap());
}

#[test]
fn json_has_sorted_keys_pretty_and_null_for_nan() {
    let mut m = std::collections::HashMap::new();
    m.insert("zeta", f64::NAN);
    m.insert("alpha", 1.5);
    m.insert("mid", 2.0);
    let text = json_string(&m).unwrap();
    assert_eq!(
        text,
        "{\n  \"alpha\": 1.5,\n  \"mid\": 2.0,\n  \"zeta\": null\n}\n"
    );
    let fig = json_string(&cpg()).unwrap();
    assert!(
        fig.starts_with("{\n  \"horizontal\""),
        "figure JSON sorted: {}",
        &fig[..40]
    );
    assert!(fig.contains("\"kind\": \"cpg_trace\""));
    let dir = tempfile::tempdir().unwrap();
    write_json(&m, &dir.path().join("s.json")).unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.path().join("s.json")).unwrap(),
        text
    );
}

#[test]
fn long_titles_shrink_to_fit_the_canvas() {
    let Figure::LearningCurves(mut f) = learning_curves() else {
        unreachable!()
    };
    let title_size = |svg: &str, title: &str| -> f64 {
        let line = svg.lines().position(|l| l == title).unwrap();
        let tag = svg.lines().nth(line - 1).unwrap();
        tag.split("font-size=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let short = render_svg_string(&Figure::LearningCurves(f.clone())).unwrap();
    assert_eq!(title_size(&short, &f.title), 21.0);
    f.title = "a very long title that names the experiment, the statistic, the band and the number of repeats".into();
    let long = render_svg_string(&Figure::LearningCurves(f.clone())).unwrap();
    let size = title_size(&long, &f.title);
    assert!((12.6..21.0).contains(&size), "{size}");
}

#[test]
fn non_finite_data_is_skipped_not_drawn_and_never_panics() {
    let nan = f64::NAN;
    let figs = [
        Figure::LearningCurves(LearningCurves {
            title: "nan".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                CurveSeries {
                    label: "all nan".into(),
                    x: vec![1.0, 2.0],
                    center: vec![nan, nan],
                    lo: vec![nan, nan],
                    hi: vec![nan, nan],
                },
                CurveSeries {
                    label: "gap".into(),
                    x: vec![1.0, 2.0, 3.0, 4.0],
                    center: vec![1.0, nan, 2.0, 3.0],
                    lo: vec![0.5, 0.5, 1.5, 2.5],
                    hi: vec![1.5, 1.5, f64::INFINITY, 3.5],
                },
            ],
        }),
        Figure::ContextCurve(ContextCurve {
            title: "nan".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            x: vec![nan, 1.0],
            center: vec![1.0, nan],
            lo: vec![nan, nan],
            hi: vec![1.0, 2.0],
            train_x: vec![nan, 5.0],
        }),
        Figure::Maze(MazeFigure {
            title: "nan".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            walls: vec![((nan, 0.0), (1.0, 1.0))],
            goal_center: (nan, nan),
            goal_radius: nan,
            start: (nan, 0.0, 0.0),
            planned: vec![PlannedPoint {
                x: nan,
                y: 1.0,
                sd_x: nan,
                sd_y: -1.0,
            }],
            executed: vec![(nan, nan)],
            step_ends: vec![],
        }),
        Figure::Heatmaps(Heatmaps {
            title: "nan".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            value_label: "v".into(),
            x: vec![0.0],
            y: vec![0.0],
            panels: vec![HeatmapPanel {
                title: "p".into(),
                values: vec![vec![nan]],
            }],
            targets: vec![(nan, 1.0)],
        }),
    ];
    for f in &figs {
        let svg = render_svg_string(f).unwrap();
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "{}",
            f.title()
        );
        csv_string(f).unwrap();
    }
    // The gap splits the second series' line in two: 2 runs, the first a single point.
    let svg = render_svg_string(&figs[0]).unwrap();
    assert_eq!(count(&svg, r#"<polygon"#), 2);
}
