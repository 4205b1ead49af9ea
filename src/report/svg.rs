//! SVG renderers, one per figure kind, all through plotters' SVG backend at [`SIZE`].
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

struct Axes<'s> {
    title: &'s str,
    x_label: &'s str,
    y_label: &'s str,
    x: (f64, f64),
    y: (f64, f64),
}

/// A titled cartesian chart with labelled axes and a light grid.
fn chart<'a, 'b>(area: &'a Area<'b>, axes: &Axes<'_>) -> Result<Chart<'a, 'b>, ReportError> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .margin_right(24)
        .x_label_area_size(52)
        .y_label_area_size(76);
    let (w, h) = area.dim_in_pixel();
    if !axes.title.is_empty() {
        builder.caption(
            axes.title,
            fitted(axes.title, TITLE_PX, w.saturating_sub(24)),
        );
    }
    let mut chart = builder
        .build_cartesian_2d(axes.x.0..axes.x.1, axes.y.0..axes.y.1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(axes.x_label)
        .y_desc(axes.y_label)
        .axis_desc_style(fitted(
            longer(axes.x_label, axes.y_label),
            AXIS_DESC_PX,
            (w.min(h)).saturating_sub(110),
        ))
        .label_style(text(TICK_PX))
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT)
        .axis_style(AXIS)
        .max_light_lines(1)
        .x_labels(8)
        .y_labels(7)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

fn longer<'s>(a: &'s str, b: &'s str) -> &'s str {
    if a.chars().count() >= b.chars().count() {
        a
    } else {
        b
    }
}

/// A tick value without float noise or a needless ".0": 10 → "10", 0.30000000000000004 → "0.3".
fn tick_label(v: f64) -> String {
    let r = round_sig(v, 6);
    if r == 0.0 {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

/// Where the legend goes: a corner whose legend box would cover no data, preferring upper
/// right, upper left, lower right, lower left; if none is free, the top right after raising the
/// y range's top so the box clears the data. Box size is estimated from the labels for a plot
/// area of about 690 × 390 px.
fn fit_legend(
    probe: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
    labels: &[&str],
) -> (SeriesLabelPosition, (f64, f64)) {
    const PLOT_W: f64 = 690.0;
    const PLOT_H: f64 = 390.0;
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64;
    let box_w = (20.0 + 26.0 + 8.6 * chars + 10.0) / PLOT_W;
    let box_h = (labels.len() as f64 * 22.0 + 24.0) / PLOT_H;
    let covered = |left: bool, top: bool| {
        probe.iter().any(|p| {
            let u = (p.0 - x.0) / (x.1 - x.0);
            let v = (p.1 - y.0) / (y.1 - y.0);
            let in_x = if left { u <= box_w } else { u >= 1.0 - box_w };
            let in_y = if top { v >= 1.0 - box_h } else { v <= box_h };
            in_x && in_y
        })
    };
    let corners = [
        (false, true, SeriesLabelPosition::UpperRight),
        (true, true, SeriesLabelPosition::UpperLeft),
        (false, false, SeriesLabelPosition::LowerRight),
        (true, false, SeriesLabelPosition::LowerLeft),
    ];
    for (left, top, pos) in corners {
        if !covered(left, top) {
            return (pos, y);
        }
    }
    let f = box_h.min(0.6);
    let span = y.1 - y.0;
    (
        SeriesLabelPosition::UpperRight,
        (y.0, y.1 + span * f / (1.0 - f)),
    )
}

/// The plot area in pixels a chart with these axes would get on an area of `size` (a dry run
/// into a scratch buffer; used to make scales equal).
fn plot_area_px(size: (u32, u32), axes: &Axes<'_>) -> Result<(u32, u32), ReportError> {
    let mut scratch = String::new();
    let area = SVGBackend::with_string(&mut scratch, size).into_drawing_area();
    let c = chart(&area, axes)?;
    Ok(c.plotting_area().dim_in_pixel())
}

fn draw_legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
) -> Result<(), ReportError> {
    chart
        .configure_series_labels()
        .position(position)
        .margin(10)
        .legend_area_size(26)
        .label_font(text(LEGEND_PX))
        .background_style(WHITE.mix(0.88))
        .border_style(GRID_BOLD)
        .draw()
        .map_err(draw_err)
}

/// Maximal runs of indices where every given value is finite.
fn finite_runs(len: usize, ok: impl Fn(usize) -> bool) -> Vec<std::ops::Range<usize>> {
    let mut runs = Vec::new();
    let mut start = None;
    for i in 0..=len {
        let good = i < len && ok(i);
        match (good, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                runs.push(s..i);
                start = None;
            }
            _ => {}
        }
    }
    runs
}

/// Band polygon and centre line for one series; the centre line carries the legend entry.
fn draw_banded<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    s: &CurveSeries,
    color: RGBColor,
    legend: bool,
) -> Result<(), ReportError> {
    let n = s.x.len();
    let runs = finite_runs(n, |i| {
        s.x[i].is_finite() && s.center[i].is_finite() && s.lo[i].is_finite() && s.hi[i].is_finite()
    });
    for r in &runs {
        let mut poly: Vec<(f64, f64)> = r.clone().map(|i| (s.x[i], s.hi[i])).collect();
        poly.extend(r.clone().rev().map(|i| (s.x[i], s.lo[i])));
        chart
            .draw_series(std::iter::once(Polygon::new(
                poly,
                color.mix(0.18).filled(),
            )))
            .map_err(draw_err)?;
    }
    for (k, r) in runs.iter().enumerate() {
        let line = LineSeries::new(
            r.clone().map(|i| (s.x[i], s.center[i])),
            color.stroke_width(3),
        );
        let anno = chart.draw_series(line).map_err(draw_err)?;
        if legend && k == 0 {
            anno.label(s.label.clone()).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Rectangle::new([(0, -6), (22, 6)], color.mix(0.18).filled())
                    + PathElement::new(vec![(0, 0), (22, 0)], color.stroke_width(3))
            });
        }
    }
    Ok(())
}

fn band_probe(s: &CurveSeries) -> Vec<(f64, f64)> {
    let pair =
        |v: &[f64]| -> Vec<(f64, f64)> { s.x.iter().copied().zip(v.iter().copied()).collect() };
    [
        densify(&pair(&s.center), 4),
        densify(&pair(&s.hi), 4),
        densify(&pair(&s.lo), 4),
    ]
    .concat()
}

fn learning_curves(root: &Area<'_>, f: &LearningCurves) -> Result<(), ReportError> {
    let xs = finite_extent(f.series.iter().flat_map(|s| s.x.iter().copied()));
    let ys = finite_extent(
        f.series
            .iter()
            .flat_map(|s| s.center.iter().chain(&s.lo).chain(&s.hi).copied()),
    );
    let probe: Vec<(f64, f64)> = f.series.iter().flat_map(band_probe).collect();
    let (x, y) = (padded(xs, 0.02), padded(ys, 0.06));
    let labels: Vec<&str> = f.series.iter().map(|s| s.label.as_str()).collect();
    let (position, y) = fit_legend(&probe, x, y, &labels);
    let axes = Axes {
        title: &f.title,
        x_label: &f.x_label,
        y_label: &f.y_label,
        x,
        y,
    };
    let mut c = chart(root, &axes)?;
    for (i, s) in f.series.iter().enumerate() {
        draw_banded(&mut c, s, series_color(i), true)?;
    }
    if !f.series.is_empty() {
        draw_legend(&mut c, position)?;
    }
    Ok(())
}

/// The attainment staircase through a front sorted by x: between neighbours it passes the
/// corner that is worse in both objectives.
fn staircase(front: &[(f64, f64)], senses: (Sense, Sense)) -> Vec<(f64, f64)> {
    let worse = |a: f64, b: f64, s: Sense| match s {
        Sense::Maximize => a.min(b),
        Sense::Minimize => a.max(b),
    };
    let mut out = Vec::with_capacity(front.len() * 2);
    for (i, &p) in front.iter().enumerate() {
        if i > 0 {
            let q = front[i - 1];
            out.push((worse(q.0, p.0, senses.0), worse(q.1, p.1, senses.1)));
        }
        out.push(p);
    }
    out
}

fn pareto_fronts(root: &Area<'_>, f: &ParetoFronts) -> Result<(), ReportError> {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let all: Vec<(f64, f64)> = f
        .sets
        .iter()
        .flat_map(|s| s.points.iter().chain(&s.front).copied())
        .filter(finite)
        .collect();
    let fronts: Vec<Vec<(f64, f64)>> = f
        .sets
        .iter()
        .map(|s| s.front.iter().copied().filter(finite).collect())
        .collect();
    let stairs: Vec<Vec<(f64, f64)>> = fronts.iter().map(|fr| staircase(fr, f.senses)).collect();
    let mut probe = all.clone();
    for st in &stairs {
        probe.extend(densify(st, 6));
    }
    let x = padded(finite_extent(all.iter().map(|p| p.0)), 0.05);
    let y = padded(finite_extent(all.iter().map(|p| p.1)), 0.06);
    let labels: Vec<&str> = f.sets.iter().map(|s| s.label.as_str()).collect();
    let (position, y) = fit_legend(&probe, x, y, &labels);
    let axes = Axes {
        title: &f.title,
        x_label: &f.x_label,
        y_label: &f.y_label,
        x,
        y,
    };
    let mut c = chart(root, &axes)?;
    // Scatters under every front, then fronts; legend entries afterwards, in set order.
    for (i, s) in f.sets.iter().enumerate() {
        let color = series_color(i);
        let pts = s.points.iter().copied().filter(finite);
        // A set without a front is a plain scatter of solid dots.
        let (alpha, radius) = if s.front.is_empty() {
            (0.9, 4)
        } else {
            (0.35, 3)
        };
        c.draw_series(pts.map(|p| Circle::new(p, radius, color.mix(alpha).filled())))
            .map_err(draw_err)?;
    }
    for (i, (front, steps)) in fronts.iter().zip(stairs).enumerate() {
        let color = series_color(i);
        c.draw_series(LineSeries::new(steps, color.stroke_width(3)))
            .map_err(draw_err)?;
        c.draw_series(front.iter().map(|&p| {
            EmptyElement::at(p)
                + Circle::new((0, 0), 4, WHITE.filled())
                + Circle::new((0, 0), 4, color.stroke_width(2))
        }))
        .map_err(draw_err)?;
    }
    for (i, s) in f.sets.iter().enumerate() {
        let color = series_color(i);
        let anno = c
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(draw_err)?;
        if s.front.is_empty() {
            anno.label(s.label.clone())
                .legend(move |(x, y)| Circle::new((x + 11, y), 4, color.mix(0.9).filled()));
        } else {
            anno.label(s.label.clone()).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (22, 0)], color.stroke_width(3))
                    + Circle::new((11, 0), 4, WHITE.filled())
                    + Circle::new((11, 0), 4, color.stroke_width(2))
            });
        }
    }
    if !f.sets.is_empty() {
        draw_legend(&mut c, position)?;
    }
    Ok(())
}

/// Linear interpolation of (x, y) samples at `at`; `None` outside the finite samples' span.
fn interpolate(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = x
        .iter()
        .copied()
        .zip(y.iter().copied())
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let w = pts.windows(2).find(|w| w[0].0 <= at && at <= w[1].0)?;
    let span = w[1].0 - w[0].0;
    if span == 0.0 {
        return Some(w[0].1);
    }
    Some(w[0].1 + (at - w[0].0) / span * (w[1].1 - w[0].1))
}

fn context_curve(root: &Area<'_>, f: &ContextCurve) -> Result<(), ReportError> {
    let xs = finite_extent(f.x.iter().chain(&f.train_x).copied());
    let ys = finite_extent(f.center.iter().chain(&f.lo).chain(&f.hi).copied());
    let series = CurveSeries {
        label: "policy (median, band)".to_string(),
        x: f.x.clone(),
        center: f.center.clone(),
        lo: f.lo.clone(),
        hi: f.hi.clone(),
    };
    let (x, y) = (padded(xs, 0.02), padded(ys, 0.08));
    let labels: &[&str] = if f.train_x.is_empty() {
        &["policy (median, band)"]
    } else {
        &["policy (median, band)", "trained contexts"]
    };
    let (position, y) = fit_legend(&band_probe(&series), x, y, labels);
    let axes = Axes {
        title: &f.title,
        x_label: &f.x_label,
        y_label: &f.y_label,
        x,
        y,
    };
    let mut c = chart(root, &axes)?;
    let train = series_color(1);
    for &tx in f.train_x.iter().filter(|v| v.is_finite()) {
        c.draw_series(std::iter::once(PathElement::new(
            vec![(tx, axes.y.0), (tx, axes.y.1)],
            train.mix(0.45).stroke_width(1),
        )))
        .map_err(draw_err)?;
    }
    draw_banded(&mut c, &series, series_color(0), true)?;
    let marks: Vec<(f64, f64)> = f
        .train_x
        .iter()
        .filter_map(|&tx| interpolate(&f.x, &f.center, tx).map(|y| (tx, y)))
        .collect();
    if !f.train_x.is_empty() {
        c.draw_series(
            marks
                .iter()
                .map(|&p| EmptyElement::at(p) + TriangleMarker::new((0, 0), 9, train.filled())),
        )
        .map_err(draw_err)?
        .label("trained contexts")
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(11, -8), (11, 8)], train.mix(0.45).stroke_width(1))
                + TriangleMarker::new((11, 0), 7, train.filled())
        });
    }
    draw_legend(&mut c, position)
}

/// Cell edges for evenly spaced centres (a single centre gets a unit-wide cell).
fn cell_edges(centres: &[f64]) -> Vec<f64> {
    match centres {
        [] => vec![],
        [c] => vec![c - 0.5, c + 0.5],
        _ => {
            let mut e = Vec::with_capacity(centres.len() + 1);
            e.push(centres[0] - (centres[1] - centres[0]) / 2.0);
            for w in centres.windows(2) {
                e.push((w[0] + w[1]) / 2.0);
            }
            let n = centres.len();
            e.push(centres[n - 1] + (centres[n - 1] - centres[n - 2]) / 2.0);
            e
        }
    }
}

fn heatmaps(root: &Area<'_>, f: &Heatmaps) -> Result<(), ReportError> {
    // Leave room on the right for the stance key.
    let body = root
        .titled(&f.title, fitted(&f.title, TITLE_PX, SIZE.0 - 420))
        .map_err(draw_err)?;
    let (w, _) = body.dim_in_pixel();
    let (panels_area, bar_area) = body.split_horizontally(w.saturating_sub(110));
    let xe = cell_edges(&f.x);
    let ye = cell_edges(&f.y);
    let range = finite_extent(
        f.panels
            .iter()
            .flat_map(|p| p.values.iter().flatten().copied()),
    );
    let (vmin, vmax) = match range {
        Some((a, b)) if b > a => (a, b),
        Some((a, _)) => (a, a + 1.0),
        None => (0.0, 1.0),
    };
    let n = f.panels.len().max(1);
    let cells = panels_area.split_evenly((1, n));
    let x_range = match (xe.first(), xe.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => (0.0, 1.0),
    };
    let y_range = match (ye.first(), ye.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => (0.0, 1.0),
    };
    let mut plot_rows = None;
    for (panel, area) in f.panels.iter().zip(cells.iter()) {
        let axes = Axes {
            title: &panel.title,
            x_label: &f.x_label,
            y_label: &f.y_label,
            x: x_range,
            y: y_range,
        };
        // Equal scales: shrink the panel's area until its plot has the grid's aspect.
        let (pw, ph) = plot_area_px(area.dim_in_pixel(), &axes)?;
        let (pw, ph) = (pw.max(1) as f64, ph.max(1) as f64);
        let aspect = (x_range.1 - x_range.0) / (y_range.1 - y_range.0);
        let area = if pw / ph > aspect {
            let extra = ((pw - aspect * ph) / 2.0).floor() as i32;
            area.margin(0, 0, extra, extra)
        } else {
            let extra = ((ph - pw / aspect) / 2.0).floor() as i32;
            area.margin(extra, extra, 0, 0)
        };
        let mut c = chart(&area, &axes)?;
        let rects = panel.values.iter().enumerate().flat_map(|(r, row)| {
            let (xe, ye) = (&xe, &ye);
            row.iter().enumerate().map(move |(col, &v)| {
                let color = if v.is_finite() {
                    viridis((v - vmin) / (vmax - vmin))
                } else {
                    MISSING
                };
                Rectangle::new([(xe[col], ye[r]), (xe[col + 1], ye[r + 1])], color.filled())
            })
        });
        c.draw_series(rects).map_err(draw_err)?;
        let targets = f
            .targets
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        c.draw_series(targets.map(|p| {
            EmptyElement::at(p)
                + Cross::new((0, 0), 6, BLACK.stroke_width(4))
                + Cross::new((0, 0), 6, WHITE.stroke_width(2))
        }))
        .map_err(draw_err)?;
        plot_rows = Some(c.plotting_area().get_pixel_range().1);
    }
    colour_bar(
        &bar_area,
        &f.value_label,
        (vmin, vmax),
        plot_rows,
        !f.targets.is_empty(),
    )
}

/// A vertical colour bar beside the panels, spanning the panels' plot rows when known.
fn colour_bar(
    area: &Area<'_>,
    label: &str,
    (vmin, vmax): (f64, f64),
    rows: Option<std::ops::Range<i32>>,
    targets: bool,
) -> Result<(), ReportError> {
    let (base_y, h) = (area.get_base_pixel().1, area.dim_in_pixel().1 as i32);
    let (top, bottom) = match rows {
        Some(r) => ((r.start - base_y).max(0), (base_y + h - r.end).max(0)),
        None => (40, 64),
    };
    let mut c = ChartBuilder::on(area)
        .margin_top(top)
        .margin_bottom(bottom.max(48))
        .margin_right(72)
        .y_label_area_size(0)
        .right_y_label_area_size(0)
        .build_cartesian_2d(0.0..1.0, vmin..vmax)
        .map_err(draw_err)?;
    c.configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .y_labels(6)
        .label_style(text(TICK_PX))
        .axis_style(AXIS)
        .draw()
        .map_err(draw_err)?;
    let steps = 64;
    c.draw_series((0..steps).map(|k| {
        let a = vmin + (vmax - vmin) * k as f64 / steps as f64;
        let b = vmin + (vmax - vmin) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(draw_err)?;
    let ((x0, y0), (x1, y1)) = {
        let r = c.plotting_area().get_pixel_range();
        ((r.0.start, r.1.start), (r.0.end, r.1.end))
    };
    // Tick labels at round values on the bar's right, the value label rotated beside them.
    let tick = text(TICK_PX).pos(Pos::new(HPos::Left, VPos::Center));
    let (ax, ay) = area.get_base_pixel();
    let to_local = |p: (i32, i32)| (p.0 - ax, p.1 - ay);
    for v in nice_ticks(vmin, vmax, 5) {
        let py = y1 - ((y1 - y0) as f64 * (v - vmin) / (vmax - vmin)).round() as i32;
        area.draw(&Text::new(
            tick_label(v),
            to_local((x1 + 5, py)),
            tick.clone(),
        ))
        .map_err(draw_err)?;
    }
    let side = text(AXIS_DESC_PX)
        .transform(FontTransform::Rotate90)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(
        label.to_string(),
        to_local((x1 + 56, (y0 + y1) / 2)),
        side,
    ))
    .map_err(draw_err)?;
    if targets {
        let base = to_local((x0 - 4, y1 + 22));
        area.draw(
            &(EmptyElement::at(base)
                + Cross::new((6, 0), 5, BLACK.stroke_width(4))
                + Cross::new((6, 0), 5, WHITE.stroke_width(2))
                + Text::new(
                    "training",
                    (16, 0),
                    text(LEGEND_PX - 1.0).pos(Pos::new(HPos::Left, VPos::Center)),
                )
                + Text::new(
                    "targets",
                    (16, 16),
                    text(LEGEND_PX - 1.0).pos(Pos::new(HPos::Left, VPos::Center)),
                )),
        )
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Round tick values (steps of 1, 2 or 5 × 10^k) inside `lo..=hi`, about `target` of them.
fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return vec![lo];
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Points of an axis-aligned ellipse around (cx, cy) with semi-axes (rx, ry).
fn ellipse(cx: f64, cy: f64, rx: f64, ry: f64) -> Vec<(f64, f64)> {
    (0..48)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 48.0;
            (cx + rx * a.cos(), cy + ry * a.sin())
        })
        .collect()
}

fn maze(root: &Area<'_>, f: &MazeFigure) -> Result<(), ReportError> {
    let axes = maze_axes(root, f)?;
    let mut c = chart(root, &axes)?;
    maze_goal(&mut c, f)?;
    maze_planned(&mut c, f)?;
    maze_executed(&mut c, f)?;
    maze_walls(&mut c, f)?;
    maze_start(&mut c, f, &axes)?;
    draw_legend(&mut c, SeriesLabelPosition::UpperRight)
}

/// Axes over everything drawn, at equal scales, with a column on the right kept free for the
/// legend so it never hides a wall or the path.
fn maze_axes<'f>(root: &Area<'_>, f: &'f MazeFigure) -> Result<Axes<'f>, ReportError> {
    let planned_ext = f.planned.iter().flat_map(|p| {
        [
            (p.x - p.sd_x.abs(), p.y - p.sd_y.abs()),
            (p.x + p.sd_x.abs(), p.y + p.sd_y.abs()),
        ]
    });
    let pts: Vec<(f64, f64)> = f
        .walls
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .chain(planned_ext)
        .chain(f.executed.iter().copied())
        .chain(f.step_ends.iter().copied())
        .chain([
            (
                f.goal_center.0 - f.goal_radius,
                f.goal_center.1 - f.goal_radius,
            ),
            (
                f.goal_center.0 + f.goal_radius,
                f.goal_center.1 + f.goal_radius,
            ),
            (f.start.0, f.start.1),
        ])
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let x0 = padded(finite_extent(pts.iter().map(|p| p.0)), 0.05);
    let y0 = padded(finite_extent(pts.iter().map(|p| p.1)), 0.05);
    let probe = Axes {
        title: &f.title,
        x_label: &f.x_label,
        y_label: &f.y_label,
        x: x0,
        y: y0,
    };
    const LEGEND_COLUMN_PX: f64 = 190.0;
    let (pw, ph) = plot_area_px(root.dim_in_pixel(), &probe)?;
    let (pw, ph) = (pw.max(1) as f64, ph.max(1) as f64);
    let data_w = (pw - LEGEND_COLUMN_PX).max(0.5 * pw);
    let scale = ((x0.1 - x0.0) / data_w).max((y0.1 - y0.0) / ph);
    let x_lo = x0.0 - (scale * data_w - (x0.1 - x0.0)) / 2.0;
    let y_lo = y0.0 - (scale * ph - (y0.1 - y0.0)) / 2.0;
    let axes = Axes {
        x: (x_lo, x_lo + scale * pw),
        y: (y_lo, y_lo + scale * ph),
        ..probe
    };
    Ok(axes)
}

/// The goal disc.
fn maze_goal<'a, 'b: 'a>(c: &mut Chart<'a, 'b>, f: &MazeFigure) -> Result<(), ReportError> {
    let goal = series_color(2);
    let (gx, gy, gr) = (f.goal_center.0, f.goal_center.1, f.goal_radius);
    if gx.is_finite() && gy.is_finite() && gr.is_finite() && gr > 0.0 {
        c.draw_series(std::iter::once(Polygon::new(
            ellipse(gx, gy, gr, gr),
            goal.mix(0.25).filled(),
        )))
        .map_err(draw_err)?
        .label("goal")
        .legend(move |(x, y)| Circle::new((x + 11, y), 7, goal.mix(0.4).filled()));
    }
    Ok(())
}

/// The planned path: each step's ±1 sd ellipse, the line and its points.
fn maze_planned<'a, 'b: 'a>(c: &mut Chart<'a, 'b>, f: &MazeFigure) -> Result<(), ReportError> {
    let planned = series_color(0);
    let ellipses: Vec<Polygon<(f64, f64)>> = f
        .planned
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite() && p.sd_x.is_finite() && p.sd_y.is_finite())
        .filter(|p| p.sd_x > 0.0 || p.sd_y > 0.0)
        .map(|p| {
            Polygon::new(
                ellipse(p.x, p.y, p.sd_x.abs(), p.sd_y.abs()),
                planned.mix(0.15).filled(),
            )
        })
        .collect();
    c.draw_series(ellipses).map_err(draw_err)?;
    let path: Vec<(f64, f64)> = f
        .planned
        .iter()
        .map(|p| (p.x, p.y))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    c.draw_series(LineSeries::new(path.clone(), planned.stroke_width(2)))
        .map_err(draw_err)?
        .label("planned (±1 sd)")
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + Rectangle::new([(0, -6), (22, 6)], planned.mix(0.15).filled())
                + PathElement::new(vec![(0, 0), (22, 0)], planned.stroke_width(2))
        });
    c.draw_series(path.iter().map(|&p| Circle::new(p, 3, planned.filled())))
        .map_err(draw_err)?;
    Ok(())
}

/// The executed trajectory and each step's end.
fn maze_executed<'a, 'b: 'a>(c: &mut Chart<'a, 'b>, f: &MazeFigure) -> Result<(), ReportError> {
    let exec = series_color(1);
    let executed: Vec<(f64, f64)> = f
        .executed
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    c.draw_series(LineSeries::new(executed, exec.stroke_width(3)))
        .map_err(draw_err)?
        .label("executed")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], exec.stroke_width(3)));
    c.draw_series(
        f.step_ends
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|p| {
                EmptyElement::at(p)
                    + Circle::new((0, 0), 4, WHITE.filled())
                    + Circle::new((0, 0), 4, exec.stroke_width(2))
            }),
    )
    .map_err(draw_err)?
    .label("step ends")
    .legend(move |(x, y)| {
        EmptyElement::at((x + 11, y)) + Circle::new((0, 0), 4, exec.stroke_width(2))
    });
    Ok(())
}

/// The walls.
fn maze_walls<'a, 'b: 'a>(c: &mut Chart<'a, 'b>, f: &MazeFigure) -> Result<(), ReportError> {
    c.draw_series(
        f.walls
            .iter()
            .map(|&(a, b)| PathElement::new(vec![a, b], INK.stroke_width(4))),
    )
    .map_err(draw_err)?
    .label("walls")
    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], INK.stroke_width(4)));
    Ok(())
}

/// The start pose: a dot and a heading tick.
fn maze_start<'a, 'b: 'a>(
    c: &mut Chart<'a, 'b>,
    f: &MazeFigure,
    axes: &Axes<'_>,
) -> Result<(), ReportError> {
    let (sx, sy, heading) = f.start;
    if sx.is_finite() && sy.is_finite() && heading.is_finite() {
        let len = 0.06 * (axes.x.1 - axes.x.0);
        let tip = (sx + len * heading.cos(), sy + len * heading.sin());
        c.draw_series(std::iter::once(
            EmptyElement::at((sx, sy)) + Circle::new((0, 0), 6, INK.filled()),
        ))
        .map_err(draw_err)?
        .label("start (heading)")
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + Circle::new((4, 0), 5, INK.filled())
                + PathElement::new(vec![(4, 0), (22, 0)], INK.stroke_width(2))
        });
        c.draw_series(std::iter::once(PathElement::new(
            vec![(sx, sy), tip],
            INK.stroke_width(2),
        )))
        .map_err(draw_err)?;
    }
    Ok(())
}

fn cpg_trace(root: &Area<'_>, f: &CpgTrace) -> Result<(), ReportError> {
    let xs = finite_extent(f.t.iter().copied());
    let ys = finite_extent(f.vertical.iter().chain(&f.horizontal).copied());
    let lines = [
        ("vertical motor", &f.vertical),
        ("horizontal motor", &f.horizontal),
    ];
    let pairs: Vec<Vec<(f64, f64)>> = lines
        .iter()
        .map(|(_, v)| f.t.iter().copied().zip(v.iter().copied()).collect())
        .collect();
    let probe: Vec<(f64, f64)> = pairs.iter().flat_map(|p| densify(p, 3)).collect();
    let (x, y) = (padded(xs, 0.0), padded(ys, 0.08));
    let (position, y) = fit_legend(&probe, x, y, &["horizontal motor", "vertical motor"]);
    let axes = Axes {
        title: &f.title,
        x_label: &f.x_label,
        y_label: &f.y_label,
        x,
        y,
    };
    let mut c = chart(root, &axes)?;
    for (i, ((name, _), pts)) in lines.iter().zip(&pairs).enumerate() {
        let color = series_color(i);
        let width = if i == 0 { 3 } else { 2 };
        let runs = finite_runs(pts.len(), |j| pts[j].0.is_finite() && pts[j].1.is_finite());
        for (k, r) in runs.into_iter().enumerate() {
            let anno = c
                .draw_series(LineSeries::new(
                    pts[r].iter().copied(),
                    color.stroke_width(width),
                ))
                .map_err(draw_err)?;
            if k == 0 {
                anno.label(*name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(width))
                });
            }
        }
    }
    draw_legend(&mut c, position)
}

fn gait_pattern(root: &Area<'_>, f: &GaitPattern) -> Result<(), ReportError> {
    gait_panel(root, f, false)?;
    Ok(())
}

fn gait_patterns(root: &Area<'_>, f: &GaitPatterns) -> Result<(), ReportError> {
    // Leave room on the right for the stance key.
    let body = root
        .titled(&f.title, fitted(&f.title, TITLE_PX, SIZE.0 - 420))
        .map_err(draw_err)?;
    let cols = if f.panels.len() > 1 { 2 } else { 1 };
    let rows = f.panels.len().div_ceil(cols).max(1);
    let cells = body.split_evenly((rows, cols));
    for (panel, area) in f.panels.iter().zip(cells.iter()) {
        gait_panel(area, panel, true)?;
    }
    let (w, _) = root.dim_in_pixel();
    draw_stance_key(root, (w as i32 - 190, 16))
}

/// Draws the "what a filled bar means" key on `area`, anchored at its left middle.
fn draw_stance_key(area: &Area<'_>, at: (i32, i32)) -> Result<(), ReportError> {
    let key = EmptyElement::at(at)
        + Rectangle::new([(0, -6), (22, 6)], INK.filled())
        + Text::new(
            "stance (foot on ground)",
            (28, 0),
            text(TICK_PX).pos(Pos::new(HPos::Left, VPos::Center)),
        );
    area.draw(&key).map_err(draw_err)
}

/// One gait's contact bars; `compact` for a panel in a grid (smaller type, no key).
fn gait_panel(area: &Area<'_>, f: &GaitPattern, compact: bool) -> Result<(), ReportError> {
    let n = f.legs.len().max(1);
    let x = padded(finite_extent(f.t.iter().copied()), 0.0);
    // Sample i holds until sample i+1; the last sample closes the time axis. A single sample
    // gets a unit-wide bar.
    let step = if f.t.len() >= 2 { 0.0 } else { 1.0 };
    let x = if f.t.len() >= 2 { x } else { (x.0, x.1 + step) };
    let (title_px, leg_px, x_area, y_area) = if compact {
        (LEGEND_PX + 2.0, TICK_PX - 1.0, 40, 84)
    } else {
        (TITLE_PX, LEGEND_PX, 52, 110)
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(if compact { 6 } else { 12 })
        .margin_right(if compact { 14 } else { 24 })
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .caption(&f.title, text(title_px));
    let mut c = builder
        .build_cartesian_2d(x.0..x.1, 0.0..n as f64)
        .map_err(draw_err)?;
    c.configure_mesh()
        .disable_y_mesh()
        .max_light_lines(0)
        .x_label_formatter(&|v| tick_label(*v))
        .y_labels(0)
        .x_desc(f.x_label.as_str())
        .axis_desc_style(text(if compact { TICK_PX } else { AXIS_DESC_PX }))
        .label_style(text(if compact { TICK_PX - 1.0 } else { TICK_PX }))
        .bold_line_style(GRID_BOLD)
        .light_line_style(GRID_LIGHT)
        .axis_style(AXIS)
        .x_labels(if compact { 5 } else { 8 })
        .draw()
        .map_err(draw_err)?;
    let (bx, by) = area.get_base_pixel();
    for (leg, row) in f.stance.iter().enumerate() {
        // Row 0 on top.
        let top = (n - leg) as f64 - 0.12;
        let bottom = (n - leg - 1) as f64 + 0.12;
        c.draw_series(std::iter::once(Rectangle::new(
            [(x.0, bottom), (x.1, top)],
            GRID_LIGHT.filled(),
        )))
        .map_err(draw_err)?;
        let mut bars = Vec::new();
        for r in finite_runs(row.len(), |i| row[i] && f.t[i].is_finite()) {
            let start = f.t[r.start];
            let end =
                f.t.get(r.end)
                    .copied()
                    .filter(|v| v.is_finite())
                    .unwrap_or(f.t[r.end - 1] + step);
            bars.push(Rectangle::new([(start, bottom), (end, top)], INK.filled()));
        }
        c.draw_series(bars).map_err(draw_err)?;
        let (px, py) = c.backend_coord(&(x.0, (top + bottom) / 2.0));
        area.draw(&Text::new(
            f.legs[leg].clone(),
            (px - bx - 8, py - by),
            text_right(leg_px),
        ))
        .map_err(draw_err)?;
    }
    if !compact {
        let (kx, ky) = c.backend_coord(&(x.1, 0.0));
        draw_stance_key(area, (kx - bx - 200, ky - by + 36))?;
    }
    Ok(())
}
