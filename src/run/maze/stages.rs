//! The maze stage's steps, in run order: fit and cross-validate g, the accuracy map, the
//! plan (refined when asked), the open-loop execution and the replanned one; each reports
//! its progress line.

use super::*;

/// g, what it was fitted on, and its cross-validated predictions of its own training trials.
pub(super) struct Fitted {
    pub(super) main: run_plan::StudyPlan,
    pub(super) data: PrimitiveData,
    /// Repeat 0 of the main study (failed trials included: the cBO policy is told them).
    pub(super) training: Vec<TrialRecord>,
    pub(super) g: LearnedPrimitives,
    /// Each training trial predicted by g fitted without its fold, and what happened.
    pub(super) cv: Vec<StepPrediction>,
    pub(super) trained: Vec<StepOutcome>,
    /// The trial line of each library step (`library`), logged before every other stage's.
    pub(super) library: Vec<TrialRecord>,
}

/// Fits g on the rest-to-rest steps of repeat 0 of the data run's main study (recorded in
/// the data summary; each θ executed once more by [`measure_library`]) and cross-validates
/// it on those steps.
pub(super) fn fit_g(
    reused: &mut Reused,
    job: &Job,
    main: run_plan::StudyPlan,
    steps_of: &StepMapper,
    pool: &Pool,
    say: &Progress,
) -> Result<Fitted, MazeError> {
    let options = job.options;
    let training: Vec<TrialRecord> = reused
        .records
        .iter()
        .filter(|r| r.study == main.name && r.repeat == 0)
        .cloned()
        .collect();
    let data = PrimitiveData::from_trials(
        &reused.experiment.params,
        &MetricNames::default(),
        training.iter().map(|r| PrimitiveTrial {
            params: &r.params,
            metrics: &r.metrics,
            ok: r.is_ok(),
        }),
    )?;
    say.line(format!(
        "measuring the {} primitives of {} repeat 0 rest to rest ({} left out)",
        data.len(),
        main.name,
        data.excluded
    ));
    let library = measure_library(
        &data,
        job.robot,
        steps_of,
        reused.experiment.trial_seconds,
        pool,
    )?;
    let data = library.data;
    reused.summary.study = main.name.clone();
    reused.summary.trials_used = data.len();
    reused.summary.trials_excluded = data.excluded;
    say.line(format!(
        "fitting g on {} rest-to-rest steps ({} left out)",
        data.len(),
        data.excluded
    ));
    let g = LearnedPrimitives::fit(&data, &options.gp)?;
    say.line(format!(
        "calibrating g: {}-fold cross-validation on its training trials",
        options.calibration_folds
    ));
    let cv = cross_validated_with(&data, options.calibration_folds, |d| {
        LearnedPrimitives::fit(d, &options.gp)
    })
    .map_err(|e| match e {
        // g itself fitted: it is each fold's smaller training set that falls short.
        PrimitiveFitError::TooFew { got, need } => MazeError::Unsupported(format!(
            "calibrating g: {} training trials leave {got} per cross-validation fold, and \
             each fold's fit needs at least {need}; the data run needs more trials",
            data.len()
        )),
        e => MazeError::Fit(e),
    })?;
    let trained = outcomes(&data);
    Ok(Fitted {
        main,
        data,
        training,
        g,
        cv,
        trained,
        library: library.records,
    })
}

/// The accuracy map (cBO policy vs g over the target grid), reported as a progress line.
pub(super) fn run_accuracy_map(
    job: &Job,
    reused: &Reused,
    fitted: &Fitted,
    steps_of: &StepMapper,
    pool: &Pool,
    say: &Progress,
) -> Result<AccuracyMap, MazeError> {
    say.line(format!(
        "accuracy map: {0}x{0} targets, cBO policy vs g",
        job.plan_spec.grid
    ));
    let map = accuracy_map(
        reused,
        &fitted.main,
        &fitted.training,
        &fitted.g,
        &fitted.data,
        steps_of,
        &job.plan_spec,
        job.seed,
        pool,
    )?;
    let summary = accuracy_summary(&map.errors);
    say.line(format!(
        "median target error: cBO {} mm, g {} mm; over the {} reachable targets: cBO {} mm, g {} mm",
        fmt_mm(summary.median_error_mm_cbo),
        fmt_mm(summary.median_error_mm_g),
        summary.reachable_targets,
        fmt_mm(summary.median_error_mm_cbo_reachable),
        fmt_mm(summary.median_error_mm_g_reachable),
    ));
    Ok(map)
}

/// The maze a step sequence is executed in: its walls, the robot set up with them, θ → CPG
/// and the length of one step.
pub(super) struct World<'a> {
    pub(super) maze: &'a Maze,
    /// The maze with its start moved to where the settled robot stands
    /// ([`crate::sim::settled_pose`]): plans start there.
    pub(super) planning: Maze,
    pub(super) setup: TrialSetup,
    pub(super) steps_of: &'a StepMapper,
    pub(super) seconds: f64,
}

/// The risk-aware planner's settings for this run: the spec's risk, candidate steps drawn
/// round the training θ unless asked otherwise.
pub(super) fn planner_options(
    options: &MazeOptions,
    plan_spec: &PlanSpec,
    data: &PrimitiveData,
) -> RiskOptions {
    let mut planner = options.planner.clone();
    planner.risk = plan_spec.risk;
    if options.propose_from_data && planner.proposals.is_none() {
        planner.proposals = Some(data.theta.clone());
    }
    planner
}

/// The plan to execute, and the model it was made with when `refine` refitted g.
pub(super) struct Planned {
    pub(super) model: Option<LearnedPrimitives>,
    pub(super) risk_plan: RiskPlan,
    /// The predicted success of each refine round's plan (empty without `refine`).
    pub(super) rounds: Vec<f64>,
}

/// Plans the path with g; with `plan { refine = k }` executes the chosen plan k times first
/// (their records appended to `records`) and refits g on them.
pub(super) fn make_plan(
    job: &Job,
    fitted: &Fitted,
    world: &World,
    planner: &RiskOptions,
    records: &mut Vec<TrialRecord>,
    say: &Progress,
) -> Result<Planned, MazeError> {
    let (plan_spec, seed) = (&job.plan_spec, job.seed);
    say.line(format!(
        "planning {} steps from {} candidates, risk {}",
        plan_spec.steps, plan_spec.candidates, plan_spec.risk
    ));
    if plan_spec.refine == 0 {
        let risk_plan = plan_risk_aware(&fitted.g, &world.planning, plan_spec, seed, planner)?;
        return Ok(Planned {
            model: None,
            risk_plan,
            rounds: Vec::new(),
        });
    }
    say.line(format!(
        "refining: {} executions of the chosen plan added to g's data",
        plan_spec.refine
    ));
    let mut round = 0;
    let refined = plan_refined(
        &fitted.data,
        &job.options.gp,
        &world.planning,
        plan_spec,
        seed,
        planner,
        plan_spec.refine,
        |steps: &[Vec<f64>]| {
            let result = simulate_steps(
                &world.setup,
                world.maze.start,
                steps,
                world.steps_of,
                world.seconds,
            )?;
            records.extend(refine_records(round, steps, world.steps_of, &result));
            round += 1;
            Ok::<_, MazeError>(result.step_poses)
        },
    )
    .map_err(refine_error)?;
    Ok(Planned {
        rounds: refined
            .rounds
            .iter()
            .map(|r| r.success_probability)
            .collect(),
        model: Some(refined.model),
        risk_plan: refined.plan,
    })
}

/// The open-loop execution, with its steps as held-out steps of the model that planned it.
pub(super) struct OpenLoop {
    pub(super) execution: Execution,
    /// Each executed step (from the pose the previous one reached) and its prediction.
    pub(super) chained: Vec<StepOutcome>,
    pub(super) predictions: Vec<StepPrediction>,
}

/// Executes the plan open loop in the maze, reported as a progress line.
pub(super) fn run_open_loop(
    world: &World,
    risk_plan: &RiskPlan,
    model: &LearnedPrimitives,
    say: &Progress,
) -> Result<OpenLoop, MazeError> {
    let plan = &risk_plan.plan;
    let open = execute_open_loop(
        &world.setup,
        world.maze,
        plan,
        world.steps_of,
        world.seconds,
    )?;
    let summary = &open.summary;
    say.line(format!(
        "open loop: {} steps, predicted P(success) {:.2}, end ({:.1}, {:.1}) mm, {:.1} mm from the goal, {} wall contacts, planned vs executed {:.1} mm",
        plan.steps.len(),
        risk_plan.success_probability,
        summary.end.x,
        summary.end.y,
        summary.end_goal_distance_mm,
        summary.collisions,
        summary.planned_vs_executed_mm
    ));
    let chained = open
        .step_poses
        .windows(2)
        .map(|w| relative_step(w[0], w[1]))
        .collect();
    Ok(OpenLoop {
        execution: open,
        chained,
        predictions: model.predict_batch(&plan.steps),
    })
}

/// The closed-loop run after an open loop that missed the goal or touched a wall, reported
/// as a progress line.
pub(super) fn run_replanned(
    job: &Job,
    world: &World,
    model: &LearnedPrimitives,
    planner: &RiskOptions,
    say: &Progress,
) -> Result<Replanned, MazeError> {
    say.line("open loop missed the goal or touched a wall: replanning after every step".into());
    let closed = execute_replanned(
        &world.setup,
        world.maze,
        world.planning.start,
        &job.plan_spec,
        model,
        world.steps_of,
        world.seconds,
        job.seed,
        planner,
    )?;
    let summary = &closed.execution.summary;
    say.line(format!(
        "replanned: {} steps, end ({:.1}, {:.1}) mm, {:.1} mm from the goal, {} wall contacts",
        summary.steps,
        summary.end.x,
        summary.end.y,
        summary.end_goal_distance_mm,
        summary.collisions
    ));
    Ok(closed)
}

pub(super) fn fmt_mm(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.1}"))
}
