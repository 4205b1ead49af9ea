//! The typed `summary.json` of a maze run: where the training data came from, the accuracy
//! map's figures, the plan and its executions, and g's calibration.

use crate::primitives::Calibration;
use crate::spec::Pose2;
use serde::Serialize;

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
    /// Like for like (paper Fig. 11): the grid targets inside the convex hull of the
    /// displacements seen in g's training data (those one primitive is known to reach), and
    /// both policies' median errors over them.
    pub reachable_targets: usize,
    pub median_error_mm_cbo_reachable: Option<f64>,
    pub median_error_mm_g_reachable: Option<f64>,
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

impl ExecutionSummary {
    /// Ended in the goal without touching a wall.
    pub fn success(&self) -> bool {
        self.reached_goal && self.collisions == 0
    }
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
    /// The risk level the plan was made for (`plan { risk = ... }`) and whether the chosen
    /// plan meets it (predicted P(touches a wall) ≤ risk).
    pub risk: f64,
    pub meets_risk: bool,
    /// The open-loop plan's predicted probabilities (g's posterior sampled through the chained
    /// steps, on fresh particles): ends in the goal and touches no wall; touches no wall;
    /// ends in the goal, walls ignored.
    pub predicted_success_probability: f64,
    pub predicted_clear_probability: f64,
    pub predicted_goal_probability: f64,
    /// The executed outcome the success probability predicts: the open-loop run ended in
    /// the goal with no wall contact.
    pub open_loop_success: bool,
    /// `plan { refine = k }`: the extra executions spent, and the predicted success
    /// probability of the plan of each round (round 0 before refining).
    pub refine: usize,
    pub refine_predicted_success: Vec<f64>,
    pub calibration: MazeCalibration,
    pub open_loop: ExecutionSummary,
    pub replanned: Option<ExecutionSummary>,
}

/// `maze.calibration`: how often what happened falls inside g's predicted 1-sd / 2-sd
/// regions, on steps g was not fitted on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MazeCalibration {
    /// The training trials, each predicted by g fitted without its fold.
    pub held_out_curve: Calibration,
    /// Every accuracy-map execution (the cBO policy's θ and g's), predicted by g.
    pub accuracy_map: Option<Calibration>,
    /// The open-loop plan's steps as executed in a chain (each from the pose the previous
    /// one reached, a walking start).
    pub open_loop_steps: Calibration,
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
