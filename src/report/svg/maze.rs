//! The maze: walls, start, goal, the planned steps and the executed path.

use super::*;

/// Points of an axis-aligned ellipse around (cx, cy) with semi-axes (rx, ry).
pub(super) fn ellipse(cx: f64, cy: f64, rx: f64, ry: f64) -> Vec<(f64, f64)> {
    (0..48)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 48.0;
            (cx + rx * a.cos(), cy + ry * a.sin())
        })
        .collect()
}

pub(super) fn maze(root: &Area<'_>, f: &MazeFigure) -> Result<(), ReportError> {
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
pub(super) fn maze_axes<'f>(root: &Area<'_>, f: &'f MazeFigure) -> Result<Axes<'f>, ReportError> {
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
pub(super) fn maze_goal<'a, 'b: 'a>(
    c: &mut Chart<'a, 'b>,
    f: &MazeFigure,
) -> Result<(), ReportError> {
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
pub(super) fn maze_planned<'a, 'b: 'a>(
    c: &mut Chart<'a, 'b>,
    f: &MazeFigure,
) -> Result<(), ReportError> {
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
pub(super) fn maze_executed<'a, 'b: 'a>(
    c: &mut Chart<'a, 'b>,
    f: &MazeFigure,
) -> Result<(), ReportError> {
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
pub(super) fn maze_walls<'a, 'b: 'a>(
    c: &mut Chart<'a, 'b>,
    f: &MazeFigure,
) -> Result<(), ReportError> {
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
pub(super) fn maze_start<'a, 'b: 'a>(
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
