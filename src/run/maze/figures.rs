//! The maze stage: the maze figures and the plan table.

use super::*;

pub(super) fn maze_figure(title: &str, maze: &Maze, plan: &Plan, execution: &Execution) -> Figure {
    Figure::Maze(MazeFigure {
        title: title.into(),
        x_label: "x (mm)".into(),
        y_label: "y (mm)".into(),
        walls: maze
            .walls
            .iter()
            .map(|w| ((w.a.x, w.a.y), (w.b.x, w.b.y)))
            .collect(),
        goal_center: (maze.goal.center.x, maze.goal.center.y),
        goal_radius: maze.goal.radius,
        start: (maze.start.x, maze.start.y, maze.start.heading),
        planned: plan
            .predicted
            .iter()
            .zip(&plan.predicted_sd_mm)
            .map(|(p, sd)| PlannedPoint {
                x: p.x,
                y: p.y,
                sd_x: *sd,
                sd_y: *sd,
            })
            .collect(),
        executed: execution.path.clone(),
        step_ends: execution
            .step_poses
            .iter()
            .skip(1)
            .map(|p| (p.x, p.y))
            .collect(),
    })
}

pub(super) fn write_figure(
    out_dir: &Path,
    name: &str,
    figure: &Figure,
) -> Result<Vec<String>, MazeError> {
    let svg = format!("{name}.svg");
    let csv = format!("{name}.csv");
    report::render_svg(figure, &out_dir.join(&svg))?;
    report::write_csv(figure, &out_dir.join(&csv))?;
    Ok(vec![svg, csv])
}

/// The plan as a table: θ per step, the predicted and the executed pose after it.
pub(super) fn plan_csv(names: &[String], plan: &Plan, open: &Execution) -> String {
    let mut out = String::from("step");
    for n in names {
        out.push(',');
        out.push_str(n);
    }
    out.push_str(
        ",predicted_x_mm,predicted_y_mm,predicted_heading_deg,predicted_sd_mm,\
         executed_x_mm,executed_y_mm,executed_heading_deg,error_mm\n",
    );
    for (k, theta) in plan.steps.iter().enumerate() {
        out.push_str(&(k + 1).to_string());
        for v in theta {
            out.push_str(&format!(",{v}"));
        }
        let p = plan.predicted.get(k + 1);
        let e = open.step_poses.get(k + 1);
        let cell = |v: Option<f64>| {
            v.filter(|x| x.is_finite())
                .map_or(String::new(), |x| x.to_string())
        };
        out.push_str(&format!(
            ",{},{},{},{},{},{},{},{}\n",
            cell(p.map(|p| p.x)),
            cell(p.map(|p| p.y)),
            cell(p.map(|p| p.heading.to_degrees())),
            cell(plan.predicted_sd_mm.get(k + 1).copied()),
            cell(e.map(|e| e.x)),
            cell(e.map(|e| e.y)),
            cell(e.map(|e| e.heading.to_degrees())),
            cell(p.zip(e).map(|(p, e)| (p.x - e.x).hypot(p.y - e.y))),
        ));
    }
    out
}

/// The calibration figure's file stem (`maze_calibration.{svg,csv}`).
pub(super) const CALIBRATION_FIGURE: &str = "maze_calibration";

/// One source of held-out steps as figure points: (predicted position sd, observed position
/// error), both mm; steps without a usable prediction or outcome are left out.
pub(super) fn calibration_points_of(
    label: &str,
    predictions: &[StepPrediction],
    observed: &[StepOutcome],
) -> PointSet {
    let points = predictions
        .iter()
        .zip(observed)
        .filter(|(p, o)| p.is_valid() && o.dx.is_finite() && o.dy.is_finite())
        .map(|(p, o)| {
            (
                (p.var_dx + p.var_dy).sqrt(),
                (o.dx - p.dx).hypot(o.dy - p.dy),
            )
        })
        .collect();
    PointSet {
        label: label.into(),
        points,
        front: Vec::new(),
    }
}

/// Observed vs predicted error of g: a calibrated model's points scatter round
/// `error ≈ 1.18 · sd` (the median of a 2-D Gaussian's radius), an over-confident one's lie
/// above it.
pub(super) fn calibration_figure(sets: Vec<PointSet>) -> Figure {
    Figure::ParetoFronts(ParetoFronts {
        title: "Calibration of g: observed end-point error vs predicted sd (held-out steps)".into(),
        x_label: "predicted position sd (mm)".into(),
        y_label: "observed position error (mm)".into(),
        senses: (crate::spec::Sense::Minimize, crate::spec::Sense::Minimize),
        sets,
    })
}
