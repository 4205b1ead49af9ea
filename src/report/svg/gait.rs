//! The CPG trace and gait patterns (paper Figs. 3, 4).

use super::*;

pub(super) fn cpg_trace(root: &Area<'_>, f: &CpgTrace) -> Result<(), ReportError> {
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

pub(super) fn gait_pattern(root: &Area<'_>, f: &GaitPattern) -> Result<(), ReportError> {
    gait_panel(root, f, false)?;
    Ok(())
}

pub(super) fn gait_patterns(root: &Area<'_>, f: &GaitPatterns) -> Result<(), ReportError> {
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
pub(super) fn draw_stance_key(area: &Area<'_>, at: (i32, i32)) -> Result<(), ReportError> {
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
pub(super) fn gait_panel(
    area: &Area<'_>,
    f: &GaitPattern,
    compact: bool,
) -> Result<(), ReportError> {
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
