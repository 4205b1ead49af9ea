//! Heatmaps (the accuracy map) and their colour bar.

use super::*;

/// Cell edges for evenly spaced centres (a single centre gets a unit-wide cell).
pub(super) fn cell_edges(centres: &[f64]) -> Vec<f64> {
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

pub(super) fn heatmaps(root: &Area<'_>, f: &Heatmaps) -> Result<(), ReportError> {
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
pub(super) fn colour_bar(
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
