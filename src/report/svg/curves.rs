//! Learning curves, Pareto fronts and context curves.

use super::*;

pub(super) fn learning_curves(root: &Area<'_>, f: &LearningCurves) -> Result<(), ReportError> {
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
pub(super) fn staircase(front: &[(f64, f64)], senses: (Sense, Sense)) -> Vec<(f64, f64)> {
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

pub(super) fn pareto_fronts(root: &Area<'_>, f: &ParetoFronts) -> Result<(), ReportError> {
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
pub(super) fn interpolate(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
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

pub(super) fn context_curve(root: &Area<'_>, f: &ContextCurve) -> Result<(), ReportError> {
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
