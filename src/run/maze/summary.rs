//! The maze stage: the typed `summary.json` of a maze run.

use super::*;

/// Where the training data came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSummary {
    pub spec: String,
    pub experiment: String,
    pub dir: String,
    pub fingerprint: String,
    /// The `--set` texts of that run (empty: the file's own budget).
    pub overrides: Vec<String>,
    /// The data run was made (or resumed) by this invocation.
    pub ran_now: bool,
    /// The data run's log holds every trial of its plan (else only what the maze uses is
    /// guaranteed: repeat 0 of the main study, e.g. while that run is still going).
    pub complete: bool,
    pub study: String,
    pub repeat: usize,
    pub trials_used: usize,
    pub trials_excluded: usize,
}

/// The accuracy map's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracySummary {
    pub grid: usize,
    pub extent_mm: f64,
    pub median_error_mm_cbo: Option<f64>,
    pub median_error_mm_g: Option<f64>,
    pub mean_error_mm_cbo: Option<f64>,
    pub mean_error_mm_g: Option<f64>,
    /// Targets where the executed g parameters came closer than the cBO policy's.
    pub g_better_count: usize,
    pub targets: usize,
    pub failed_cbo: usize,
    pub failed_g: usize,
}

/// One executed maze run (open loop or replanned).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExecutionSummary {
    pub steps: usize,
    pub reached_goal: bool,
    pub collisions: usize,
    pub fell: bool,
    pub end: Pose2,
    pub end_goal_distance_mm: f64,
    /// Distance between the planned and executed end points (mm); for the replanned run,
    /// between the last step's prediction (from the observed pose before it) and its result.
    pub planned_vs_executed_mm: f64,
}

/// The `maze` object of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MazeSummary {
    /// The run named by `reached_by` reached the goal in the simulator.
    pub reached_goal: bool,
    /// `"open_loop"`, `"replanned"` or `"none"`.
    pub reached_by: String,
    /// Wall contacts of the run reported in `reached_goal` (the replanned one when used).
    pub collisions: usize,
    /// Open-loop planned vs executed end point (mm).
    pub planned_vs_executed_mm: f64,
    pub planned_steps: usize,
    pub plan_reaches_goal: bool,
    pub plan_goal_distance_mm: f64,
    pub candidates_tried: usize,
    pub candidates_clear: usize,
    pub candidates_reached_goal: usize,
    pub open_loop: ExecutionSummary,
    pub replanned: Option<ExecutionSummary>,
}

/// `summary.json` of a maze experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub experiment: String,
    pub fingerprint: String,
    pub seed: u64,
    pub overrides: Vec<String>,
    pub data: DataSummary,
    pub accuracy: Option<AccuracySummary>,
    pub maze: MazeSummary,
    pub files: Vec<String>,
}

/// What [`run_maze`] did.
#[derive(Debug, Clone)]
pub struct MazeOutcome {
    pub summary: Summary,
    pub records: Vec<TrialRecord>,
    pub wall_seconds: f64,
}
