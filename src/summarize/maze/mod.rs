//! A maze run's summary and figures: the typed `summary.json` ([`Summary`]), the accuracy
//! map's statistics, g's calibration on held-out steps, which execution counts as reaching
//! the goal, and the figure files (accuracy map, open-loop and replanned paths, the plan
//! table, the calibration scatter), written by [`super::write()`] like every other kind's.
//!
//! The input is plain data ([`Input`]): what [`crate::run::maze`] measured in the simulator.

pub mod figures;
pub mod summary;

pub use figures::{
    accuracy_figure, calibration_figure, calibration_points_of, maze_figure, plan_csv,
    ACCURACY_FIGURE, CALIBRATION_FIGURE, PATH_FIGURE, PLAN_TABLE, REPLANNED_FIGURE,
};
pub use summary::{
    AccuracySummary, DataSummary, ExecutionSummary, MazeCalibration, MazeSummary, Summary,
};

use super::{FigureFiles, Outputs};
use crate::primitives::{calibration, Plan, RiskPlan, StepOutcome, StepPrediction};
use crate::report::{self, Figure, ReportError};
use crate::spec::{Maze, Pose2};

/// Steps g did not see: its prediction of each and what the simulator did.
#[derive(Debug, Clone, Copy)]
pub struct Steps<'a> {
    pub predictions: &'a [StepPrediction],
    pub observed: &'a [StepOutcome],
}

/// The accuracy map's target errors (mm; NaN for a failed execution), row by row over the
/// `grid × grid` targets.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyErrors {
    pub grid: usize,
    pub extent_mm: f64,
    pub cbo: Vec<f64>,
    pub g: Vec<f64>,
    /// The targets inside the convex hull of g's training displacements (indices).
    pub reachable: Vec<usize>,
    /// The data experiment's training targets, marked on the map.
    pub train_targets: Vec<(f64, f64)>,
}

/// The accuracy map as measured: the errors and every execution as a held-out step of g.
#[derive(Debug, Clone, Copy)]
pub struct Accuracy<'a> {
    pub errors: &'a AccuracyErrors,
    pub steps: Steps<'a>,
}

/// One executed sequence.
#[derive(Debug, Clone, Copy)]
pub struct Executed<'a> {
    pub summary: &'a ExecutionSummary,
    /// World-frame trajectory (mm).
    pub path: &'a [(f64, f64)],
    /// Executed pose after each step (the start first).
    pub step_poses: &'a [Pose2],
}

/// Everything a maze summary is made from.
pub struct Input<'a> {
    pub experiment: &'a str,
    pub fingerprint: &'a str,
    pub seed: u64,
    pub overrides: &'a [String],
    pub data: &'a DataSummary,
    pub maze: &'a Maze,
    /// The data experiment's parameter names (the plan table's θ columns).
    pub param_names: &'a [String],
    /// g's training trials, each predicted with its fold held out (`folds`-fold).
    pub folds: usize,
    pub held_out: Steps<'a>,
    pub accuracy: Option<Accuracy<'a>>,
    /// The chosen plan and its predicted probabilities.
    pub plan: &'a RiskPlan,
    /// `plan { refine }`, and the predicted success of each round's plan.
    pub refine: usize,
    pub refine_predicted_success: &'a [f64],
    pub open_loop: Executed<'a>,
    /// The open-loop plan's steps as executed in a chain.
    pub open_loop_steps: Steps<'a>,
    /// The replanned run and its executed steps with their predictions.
    pub replanned: Option<(Executed<'a>, &'a Plan)>,
}

/// The accuracy map's figures.
pub fn accuracy_summary(errors: &AccuracyErrors) -> AccuracySummary {
    let mean = |v: &[f64]| -> Option<f64> {
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        (!finite.is_empty()).then(|| finite.iter().sum::<f64>() / finite.len() as f64)
    };
    let median_over = |values: &[f64]| -> Option<f64> {
        let reachable: Vec<f64> = errors
            .reachable
            .iter()
            .filter_map(|&i| values.get(i).copied())
            .collect();
        report::median(&reachable)
    };
    let (cbo, g) = (&errors.cbo, &errors.g);
    AccuracySummary {
        grid: errors.grid,
        extent_mm: errors.extent_mm,
        median_error_mm_cbo: report::median(cbo),
        median_error_mm_g: report::median(g),
        mean_error_mm_cbo: mean(cbo),
        mean_error_mm_g: mean(g),
        g_better_count: cbo.iter().zip(g).filter(|(c, g)| g < c).count(),
        targets: cbo.len(),
        failed_cbo: cbo.iter().filter(|e| !e.is_finite()).count(),
        failed_g: g.iter().filter(|e| !e.is_finite()).count(),
        reachable_targets: errors.reachable.len(),
        median_error_mm_cbo_reachable: median_over(cbo),
        median_error_mm_g_reachable: median_over(g),
    }
}

/// Which run counts: open loop when it reached the goal without touching a wall; else the
/// replanned run when it reached it; else open loop when it reached it touching a wall.
/// Returns (reached the goal, `reached_by`, that run's wall contacts).
fn reached(
    open: &ExecutionSummary,
    replanned: Option<&ExecutionSummary>,
) -> (bool, &'static str, usize) {
    match replanned {
        _ if open.success() => (true, "open_loop", open.collisions),
        Some(r) if r.reached_goal => (true, "replanned", r.collisions),
        _ if open.reached_goal => (true, "open_loop", open.collisions),
        Some(r) => (false, "none", r.collisions),
        None => (false, "none", open.collisions),
    }
}

/// g's calibration on the three kinds of held-out steps, and the same steps as the
/// calibration figure's point sets.
fn calibrations(input: &Input) -> (MazeCalibration, Figure) {
    let of = |source: &str, steps: Steps| calibration(source, steps.predictions, steps.observed);
    let folds = input.folds;
    let calibration = MazeCalibration {
        held_out_curve: of(
            &format!("training steps (each θ rest to rest), {folds}-fold cross-validation"),
            input.held_out,
        ),
        accuracy_map: input.accuracy.map(|a| {
            of(
                "accuracy-map executions (cBO and g parameters), flat ground",
                a.steps,
            )
        }),
        open_loop_steps: of(
            "open-loop maze steps, executed in a chain",
            input.open_loop_steps,
        ),
    };
    let mut sets = vec![calibration_points_of(
        "held-out training steps",
        input.held_out,
    )];
    if let Some(a) = input.accuracy {
        sets.push(calibration_points_of("accuracy-map executions", a.steps));
    }
    sets.push(calibration_points_of(
        "open-loop maze steps",
        input.open_loop_steps,
    ));
    (calibration, calibration_figure(sets))
}

/// A figure's SVG and CSV as `<stem>.svg`, `<stem>.csv`.
fn figure_files(stem: &str, figure: Figure) -> Result<FigureFiles, ReportError> {
    let csv = report::csv_string(&figure)?;
    Ok(FigureFiles {
        svgs: vec![(format!("{stem}.svg"), figure)],
        csv: (format!("{stem}.csv"), csv),
    })
}

/// The figure files in writing order: accuracy map, open-loop path, replanned path, plan
/// table, calibration.
fn figures(input: &Input, calibration: Figure) -> Result<Vec<FigureFiles>, ReportError> {
    let plan = &input.plan.plan;
    let mut files = Vec::new();
    if let Some(a) = input.accuracy {
        files.push(figure_files(ACCURACY_FIGURE, accuracy_figure(a.errors))?);
    }
    let open = maze_figure(
        "Maze: planned and executed (open loop)",
        input.maze,
        plan,
        &input.open_loop,
    );
    files.push(figure_files(PATH_FIGURE, open)?);
    if let Some((executed, replan)) = &input.replanned {
        let figure = maze_figure(
            "Maze: replanned after every step",
            input.maze,
            replan,
            executed,
        );
        files.push(figure_files(REPLANNED_FIGURE, figure)?);
    }
    files.push(FigureFiles {
        svgs: Vec::new(),
        csv: (
            PLAN_TABLE.to_string(),
            plan_csv(input.param_names, plan, &input.open_loop),
        ),
    });
    files.push(figure_files(CALIBRATION_FIGURE, calibration)?);
    Ok(files)
}

/// Builds the maze summary and its figure files; the summary lists the run folder's files:
/// `log_files` (written before it), the figures', then `summary_file`.
pub fn summarize(
    input: &Input,
    log_files: &[&str],
    summary_file: &str,
) -> Result<Outputs<Summary>, ReportError> {
    let (calibration, calibration_figure) = calibrations(input);
    let figures = figures(input, calibration_figure)?;
    let open = input.open_loop.summary;
    let replanned = input.replanned.map(|(r, _)| r.summary);
    let (reached_goal, reached_by, collisions) = reached(open, replanned);
    let risk = input.plan;
    let plan = &risk.plan;
    let mut files: Vec<String> = log_files.iter().map(|f| f.to_string()).collect();
    files.extend(super::write::file_names(&figures));
    files.push(summary_file.to_string());
    let summary = Summary {
        experiment: input.experiment.to_string(),
        fingerprint: input.fingerprint.to_string(),
        seed: input.seed,
        overrides: input.overrides.to_vec(),
        data: input.data.clone(),
        accuracy: input.accuracy.map(|a| accuracy_summary(a.errors)),
        maze: MazeSummary {
            reached_goal,
            reached_by: reached_by.into(),
            collisions,
            planned_vs_executed_mm: open.planned_vs_executed_mm,
            planned_steps: plan.steps.len(),
            plan_reaches_goal: plan.reached_goal,
            plan_goal_distance_mm: plan.predicted_goal_distance_mm,
            candidates_tried: plan.candidates_tried,
            candidates_clear: plan.candidates_clear,
            candidates_reached_goal: plan.candidates_reached_goal,
            risk: risk.risk,
            meets_risk: risk.meets_risk,
            predicted_success_probability: risk.success_probability,
            predicted_clear_probability: risk.clear_probability,
            predicted_goal_probability: risk.goal_probability,
            open_loop_success: open.success(),
            refine: input.refine,
            refine_predicted_success: input.refine_predicted_success.to_vec(),
            calibration,
            open_loop: open.clone(),
            replanned: replanned.cloned(),
        },
        files,
    };
    Ok(Outputs { summary, figures })
}
