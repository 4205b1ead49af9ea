//! The maze run's figure data: the accuracy map (Fig. 11), the planned and executed paths
//! (Fig. 12), the plan table and g's calibration scatter.

use super::{AccuracyErrors, Executed, Steps};
use crate::primitives::Plan;
use crate::report::{
    Figure, HeatmapPanel, Heatmaps, MazeFigure, ParetoFronts, PlannedPoint, PointSet,
};
use crate::spec::{Maze, Sense};

/// The accuracy map's file stem (`accuracy_map.{svg,csv}`).
pub const ACCURACY_FIGURE: &str = "accuracy_map";
/// The open-loop path's file stem (`maze_path.{svg,csv}`).
pub const PATH_FIGURE: &str = "maze_path";
/// The replanned path's file stem (`maze_path_replanned.{svg,csv}`).
pub const REPLANNED_FIGURE: &str = "maze_path_replanned";
/// The plan table (`maze_plan.csv`, no drawing).
pub const PLAN_TABLE: &str = "maze_plan.csv";
/// The calibration figure's file stem (`maze_calibration.{svg,csv}`).
pub const CALIBRATION_FIGURE: &str = "maze_calibration";

/// Target error of both policies over the grid: one heatmap panel each, the training
/// targets marked.
pub fn accuracy_figure(errors: &AccuracyErrors) -> Figure {
    let n = errors.grid;
    let extent = errors.extent_mm;
    let grid_of = |errors: &[f64]| -> Vec<Vec<f64>> {
        errors.chunks(n.max(1)).map(|row| row.to_vec()).collect()
    };
    let axis = |lo: f64, hi: f64| -> Vec<f64> {
        if n == 1 {
            vec![hi]
        } else {
            (0..n)
                .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                .collect()
        }
    };
    Figure::Heatmaps(Heatmaps {
        title: "Target error in the simulator: cBO policy vs learned primitives".into(),
        x_label: "target Δx (mm)".into(),
        y_label: "target Δy (mm)".into(),
        value_label: "error (mm)".into(),
        x: axis(0.0, extent),
        y: axis(-extent, extent),
        panels: vec![
            HeatmapPanel {
                title: "cBO policy".into(),
                values: grid_of(&errors.cbo),
            },
            HeatmapPanel {
                title: "learned model g".into(),
                values: grid_of(&errors.g),
            },
        ],
        targets: errors.train_targets.clone(),
    })
}

/// The maze with the planned path (each step's predicted end point and its sd) and the
/// executed trajectory.
pub fn maze_figure(title: &str, maze: &Maze, plan: &Plan, execution: &Executed) -> Figure {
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
        executed: execution.path.to_vec(),
        step_ends: execution
            .step_poses
            .iter()
            .skip(1)
            .map(|p| (p.x, p.y))
            .collect(),
    })
}

/// The plan as a table: θ per step, the predicted and the executed pose after it.
pub fn plan_csv(names: &[String], plan: &Plan, open: &Executed) -> String {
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

/// One source of held-out steps as figure points: (predicted position sd, observed position
/// error), both mm; steps without a usable prediction or outcome are left out.
pub fn calibration_points_of(label: &str, steps: Steps) -> PointSet {
    let points = steps
        .predictions
        .iter()
        .zip(steps.observed)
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
pub fn calibration_figure(sets: Vec<PointSet>) -> Figure {
    Figure::ParetoFronts(ParetoFronts {
        title: "Calibration of g: observed end-point error vs predicted sd (held-out steps)".into(),
        x_label: "predicted position sd (mm)".into(),
        y_label: "observed position error (mm)".into(),
        senses: (Sense::Minimize, Sense::Minimize),
        sets,
    })
}
