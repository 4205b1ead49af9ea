//! The maze stage: executing a plan in the simulator with the walls, open loop and replanned.

use super::*;

/// One executed sequence.
pub(super) struct Execution {
    pub(super) summary: ExecutionSummary,
    /// World-frame trajectory (mm).
    pub(super) path: Vec<(f64, f64)>,
    /// Executed pose after each step (the start first).
    pub(super) step_poses: Vec<Pose2>,
    pub(super) records: Vec<TrialRecord>,
}

impl Execution {
    /// What the summary reads of it.
    pub(super) fn executed(&self) -> Executed<'_> {
        Executed {
            summary: &self.summary,
            path: &self.path,
            step_poses: &self.step_poses,
        }
    }
}

pub(super) fn goal_distance(maze: &Maze, pose: &Pose2) -> f64 {
    (pose.x - maze.goal.center.x).hypot(pose.y - maze.goal.center.y)
}

/// Executes `steps` from `start` (the maze's start; the origin of open ground for the
/// library's rest-to-rest steps), each followed by re-centring the legs
/// ([`crate::sim::Transition::Recentre`], so every step starts as g's training trials did).
/// Its `step_poses` are the settled start pose, then the pose at rest after each step (so the
/// first step is measured from where the settled robot stands, not from the nominal start
/// ~1 mm behind it).
pub(super) fn simulate_steps(
    setup: &TrialSetup,
    start: Pose2,
    steps: &[Vec<f64>],
    steps_of: &StepMapper,
    seconds: f64,
) -> Result<crate::sim::SequenceResult, MazeError> {
    let cpgs = steps
        .iter()
        .map(|t| steps_of.cpg(t))
        .collect::<Result<Vec<_>, _>>()?;
    let result = crate::sim::simulate_sequence(
        setup,
        start,
        &cpgs,
        seconds,
        crate::sim::Transition::Recentre,
    )
    .map_err(|e| MazeError::Sim(e.to_string()))?;
    Ok(result)
}

#[allow(clippy::too_many_arguments)]
pub(super) fn step_record(
    study: &str,
    k: usize,
    steps_of: &StepMapper,
    theta: &[f64],
    predicted: Option<&Pose2>,
    executed: &Pose2,
    contacts: usize,
    seconds: f64,
) -> TrialRecord {
    let mut metrics = BTreeMap::new();
    metrics.insert("x".to_string(), executed.x);
    metrics.insert("y".to_string(), executed.y);
    metrics.insert("heading".to_string(), executed.heading.to_degrees());
    metrics.insert("wall_contacts".to_string(), contacts as f64);
    if let Some(p) = predicted {
        metrics.insert("predicted_x".to_string(), p.x);
        metrics.insert("predicted_y".to_string(), p.y);
        metrics.insert("predicted_heading".to_string(), p.heading.to_degrees());
        metrics.insert(
            "predicted_error".to_string(),
            (p.x - executed.x).hypot(p.y - executed.y),
        );
    }
    TrialRecord {
        study: study.into(),
        repeat: 0,
        trial: k,
        params: steps_of.values(theta),
        context: BTreeMap::new(),
        metrics,
        objectives: Vec::new(),
        status: Status::Ok,
        error: None,
        seconds: (seconds * 1000.0).round() / 1000.0,
    }
}

pub(super) fn execute_open_loop(
    setup: &TrialSetup,
    maze: &Maze,
    plan: &Plan,
    steps_of: &StepMapper,
    seconds: f64,
) -> Result<Execution, MazeError> {
    let started = Instant::now();
    let result = simulate_steps(setup, maze.start, &plan.steps, steps_of, seconds)?;
    let elapsed = started.elapsed().as_secs_f64() / plan.steps.len().max(1) as f64;
    let end = result.end_pose();
    let planned_end = plan.predicted.last().copied().unwrap_or(maze.start);
    let records = plan
        .steps
        .iter()
        .enumerate()
        .map(|(k, theta)| {
            let last = k + 1 == plan.steps.len();
            step_record(
                "maze/open_loop",
                k,
                steps_of,
                theta,
                plan.predicted.get(k + 1),
                &result.step_poses[k + 1],
                if last { result.wall_contacts } else { 0 },
                elapsed,
            )
        })
        .collect();
    Ok(Execution {
        summary: ExecutionSummary {
            steps: plan.steps.len(),
            reached_goal: goal_distance(maze, &end) <= maze.goal.radius,
            collisions: result.wall_contacts,
            fell: result.fell,
            end,
            end_goal_distance_mm: goal_distance(maze, &end),
            planned_vs_executed_mm: (planned_end.x - end.x).hypot(planned_end.y - end.y),
        },
        path: result.trajectory.iter().map(|s| (s.x_mm, s.y_mm)).collect(),
        step_poses: result.step_poses,
        records,
    })
}

pub(super) struct Replanned {
    pub(super) execution: Execution,
    /// The executed θ with each step's prediction from the pose observed before it.
    pub(super) plan: Plan,
}

/// Closed loop: plan from the observed pose (risk-aware; first the settled `start`), execute
/// the first step, repeat (module docs).
#[allow(clippy::too_many_arguments)]
pub(super) fn execute_replanned<M: PrimitiveModel + ?Sized>(
    setup: &TrialSetup,
    maze: &Maze,
    start: Pose2,
    plan_spec: &PlanSpec,
    g: &M,
    steps_of: &StepMapper,
    seconds: f64,
    seed: u64,
    planner: &RiskOptions,
) -> Result<Replanned, MazeError> {
    let max_steps = 2 * plan_spec.steps.max(1);
    let mut executed: Vec<Vec<f64>> = Vec::new();
    let mut predicted = vec![start];
    let mut sds = vec![0.0];
    let mut pose = start;
    let mut records = Vec::new();
    let mut last: Option<crate::sim::SequenceResult> = None;
    let mut contacts_before = 0;
    while executed.len() < max_steps && goal_distance(maze, &pose) > maze.goal.radius {
        let here = Maze {
            start: pose,
            ..maze.clone()
        };
        let step_seed = run_plan::splitmix64(seed ^ (executed.len() as u64 + 1));
        let Some(next) = replan_from(g, &here, plan_spec, step_seed, planner) else {
            break;
        };
        let Some(theta) = next.steps.first().cloned() else {
            break;
        };
        let prediction = compose(pose, &g.predict(&theta));
        executed.push(theta.clone());
        predicted.push(prediction);
        sds.push(next.predicted_sd_mm.get(1).copied().unwrap_or(0.0));
        let started = Instant::now();
        let result = simulate_steps(setup, maze.start, &executed, steps_of, seconds)?;
        pose = result.end_pose();
        let k = executed.len() - 1;
        records.push(step_record(
            "maze/replanned",
            k,
            steps_of,
            &theta,
            Some(&prediction),
            &pose,
            result.wall_contacts - contacts_before.min(result.wall_contacts),
            started.elapsed().as_secs_f64(),
        ));
        contacts_before = result.wall_contacts;
        last = Some(result);
    }
    let last_prediction = predicted.last().copied().unwrap_or(maze.start);
    let execution = replanned_execution(maze, last, executed.len(), last_prediction, records);
    Ok(Replanned {
        execution,
        plan: executed_plan(maze, executed, predicted, sds),
    })
}

/// The replanned run's execution from its last simulated sequence (all steps so far, from
/// the start; none: the robot stayed at the start).
fn replanned_execution(
    maze: &Maze,
    last: Option<crate::sim::SequenceResult>,
    steps: usize,
    last_prediction: Pose2,
    records: Vec<TrialRecord>,
) -> Execution {
    let (path, end, collisions, fell, step_poses) = match last {
        Some(result) => (
            result.trajectory.iter().map(|s| (s.x_mm, s.y_mm)).collect(),
            result.end_pose(),
            result.wall_contacts,
            result.fell,
            result.step_poses,
        ),
        None => (
            vec![(maze.start.x, maze.start.y)],
            maze.start,
            0,
            false,
            vec![maze.start],
        ),
    };
    Execution {
        summary: ExecutionSummary {
            steps,
            reached_goal: goal_distance(maze, &end) <= maze.goal.radius,
            collisions,
            fell,
            end,
            end_goal_distance_mm: goal_distance(maze, &end),
            planned_vs_executed_mm: (last_prediction.x - end.x).hypot(last_prediction.y - end.y),
        },
        path,
        step_poses,
        records,
    }
}

/// A risk-aware plan from `here` (its start the observed pose); near a wall, where the full
/// clearance may already be violated, the clearance is halved until it plans (down to
/// 0.5 mm) rather than stop. `None`: no plan.
fn replan_from<M: PrimitiveModel + ?Sized>(
    g: &M,
    here: &Maze,
    plan_spec: &PlanSpec,
    seed: u64,
    planner: &RiskOptions,
) -> Option<Plan> {
    let mut options = planner.clone();
    let mut next = plan_risk_aware(g, here, plan_spec, seed, &options);
    while matches!(next, Err(PlanError::StartBlocked { .. })) && options.clearance_mm > 0.5 {
        options.clearance_mm /= 2.0;
        next = plan_risk_aware(g, here, plan_spec, seed, &options);
    }
    next.ok().map(|p| p.plan)
}

/// The replanned run as a plan: the executed θ, each step's prediction from the pose observed
/// before it, and its sd.
fn executed_plan(maze: &Maze, steps: Vec<Vec<f64>>, predicted: Vec<Pose2>, sds: Vec<f64>) -> Plan {
    let last_prediction = predicted.last().copied().unwrap_or(maze.start);
    Plan {
        steps,
        path: predicted
            .iter()
            .map(|p| Point2 { x: p.x, y: p.y })
            .collect(),
        predicted,
        predicted_sd_mm: sds,
        predicted_goal_distance_mm: goal_distance(maze, &last_prediction),
        shooting_goal_distance_mm: goal_distance(maze, &last_prediction),
        reached_goal: goal_distance(maze, &last_prediction) <= maze.goal.radius,
        score: 0.0,
        candidates_tried: 0,
        candidates_clear: 0,
        candidates_reached_goal: 0,
    }
}

/// The trial lines of one `plan { refine }` execution (study `maze/refine`, repeat = round).
pub(super) fn refine_records(
    round: usize,
    steps: &[Vec<f64>],
    steps_of: &StepMapper,
    result: &crate::sim::SequenceResult,
) -> Vec<TrialRecord> {
    steps
        .iter()
        .enumerate()
        .map(|(k, theta)| {
            let last = k + 1 == steps.len();
            let mut record = step_record(
                "maze/refine",
                k,
                steps_of,
                theta,
                None,
                &result.step_poses[k + 1],
                if last { result.wall_contacts } else { 0 },
                0.0,
            );
            record.repeat = round;
            record
        })
        .collect()
}

pub(super) fn refine_error(error: RefineError<MazeError>) -> MazeError {
    match error {
        RefineError::Fit(e) => MazeError::Fit(e),
        RefineError::Plan(e) => MazeError::Plan(e),
        RefineError::Execute(e) => e,
        e @ RefineError::Poses { .. } => MazeError::Sim(e.to_string()),
    }
}
