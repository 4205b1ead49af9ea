//! Axes, ticks, legends and banded series: the pieces every SVG renderer shares.

use super::*;

/// A chart's title, axis labels and ranges.
pub(super) struct Axes<'s> {
    pub(super) title: &'s str,
    pub(super) x_label: &'s str,
    pub(super) y_label: &'s str,
    pub(super) x: (f64, f64),
    pub(super) y: (f64, f64),
}

/// A titled cartesian chart with labelled axes and a light grid.
pub(super) fn chart<'a, 'b>(
    area: &'a Area<'b>,
    axes: &Axes<'_>,
) -> Result<Chart<'a, 'b>, ReportError> {
    let x = drawable("x", axes.x)?;
    let y = drawable("y", axes.y)?;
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
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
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

/// The largest axis end drawn: plotters' tick search overflows (and never ends) for ranges
/// near `f64::MAX`, such as an evaluator's `1.7976931348623157e308` penalty value.
const AXIS_LIMIT: f64 = 1e200;

/// The axis range drawn: finite and within [`AXIS_LIMIT`] (an error otherwise), and widened
/// about its middle when narrower than the float resolution there (flat data).
fn drawable(axis: &str, (lo, hi): (f64, f64)) -> Result<(f64, f64), ReportError> {
    let magnitude = lo.abs().max(hi.abs());
    if !(lo.is_finite() && hi.is_finite() && hi >= lo && magnitude <= AXIS_LIMIT) {
        return Err(ReportError::Draw(format!(
            "the {axis} axis range [{lo:e}, {hi:e}] cannot be drawn (values beyond \
             ±{AXIS_LIMIT:e}); its CSV has the data"
        )));
    }
    let floor = magnitude * 1e-9;
    if hi - lo > floor && hi > lo {
        return Ok((lo, hi));
    }
    let mid = 0.5 * (lo + hi);
    let half = if floor > 0.0 { floor } else { 1.0 };
    Ok((mid - half, mid + half))
}

pub(super) fn longer<'s>(a: &'s str, b: &'s str) -> &'s str {
    if a.chars().count() >= b.chars().count() {
        a
    } else {
        b
    }
}

/// A tick value without float noise or a needless ".0": 10 → "10", 0.30000000000000004 → "0.3".
pub(super) fn tick_label(v: f64) -> String {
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
pub(super) fn fit_legend(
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
pub(super) fn plot_area_px(size: (u32, u32), axes: &Axes<'_>) -> Result<(u32, u32), ReportError> {
    let mut scratch = String::new();
    let area = SVGBackend::with_string(&mut scratch, size).into_drawing_area();
    let c = chart(&area, axes)?;
    Ok(c.plotting_area().dim_in_pixel())
}

pub(super) fn draw_legend<'a, 'b: 'a>(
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
pub(super) fn finite_runs(len: usize, ok: impl Fn(usize) -> bool) -> Vec<std::ops::Range<usize>> {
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
pub(super) fn draw_banded<'a, 'b: 'a>(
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

pub(super) fn band_probe(s: &CurveSeries) -> Vec<(f64, f64)> {
    let pair =
        |v: &[f64]| -> Vec<(f64, f64)> { s.x.iter().copied().zip(v.iter().copied()).collect() };
    [
        densify(&pair(&s.center), 4),
        densify(&pair(&s.hi), 4),
        densify(&pair(&s.lo), 4),
    ]
    .concat()
}

/// Round tick values (steps of 1, 2 or 5 × 10^k) inside `lo..=hi`, about `target` of them.
pub(super) fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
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
