//! The maze stage: the accuracy map, cBO policy vs g over a grid of targets (Fig. 11).

use super::*;
use crate::spec::ContextSpec;

pub(super) struct AccuracyMap {
    pub(super) errors: AccuracyErrors,
    pub(super) records: Vec<TrialRecord>,
    /// g's prediction of every accuracy-map execution (cBO's θ and g's own), with what the
    /// simulator did: held-out steps for the calibration.
    pub(super) predictions: Vec<StepPrediction>,
    pub(super) outcomes: Vec<StepOutcome>,
}

/// The executed step of a flat-ground trial record (`dx`, `dy` mm, `heading` deg from a
/// standing start at heading 0); `None` for a failed trial.
pub(super) fn executed_step(record: &TrialRecord) -> Option<StepOutcome> {
    let names = MetricNames::default();
    let get = |k: &str| record.metrics.get(k).copied().filter(|v| v.is_finite());
    (record.is_ok()).then_some(())?;
    Some(StepOutcome {
        dx: get(&names.dx)?,
        dy: get(&names.dy)?,
        dheading: get(&names.heading_deg)?.to_radians(),
    })
}

/// The observation a logged training record tells the rebuilt cBO optimizer.
pub(super) fn observation(experiment: &Experiment, record: &TrialRecord) -> Option<Observation> {
    let x: Option<Vec<f64>> = experiment
        .params
        .iter()
        .map(|p| record.params.get(&p.name).copied())
        .collect();
    let context: Option<Vec<f64>> = experiment
        .context
        .iter()
        .flat_map(|c| c.dims.iter())
        .map(|d| record.context.get(&d.name).copied())
        .collect();
    let outcome = match record.status {
        Status::Ok if record.objectives.len() == experiment.objectives.len() => {
            Outcome::Values(record.objectives.clone())
        }
        Status::Ok => return None,
        Status::Failed => Outcome::Failed,
    };
    Some(Observation {
        x: x?,
        context: context?,
        outcome,
    })
}

/// One accuracy-map execution: study (`accuracy/cbo` or `accuracy/g`), target index, target,
/// θ.
type TargetJob = (String, usize, Point2, Vec<f64>);

#[allow(clippy::too_many_arguments)]
pub(super) fn accuracy_map(
    reused: &Reused,
    main: &run_plan::StudyPlan,
    training: &[TrialRecord],
    g: &LearnedPrimitives,
    data: &PrimitiveData,
    steps_of: &StepMapper,
    plan_spec: &PlanSpec,
    seed: u64,
    pool: &Pool,
) -> Result<AccuracyMap, MazeError> {
    let curve = &reused.experiment;
    let (context, extent) = target_box(curve, main)?;
    let targets = target_grid(extent, plan_spec.grid);
    let jobs = target_jobs(curve, main, training, g, &targets, seed)?;
    let names: Vec<String> = context.dims.iter().map(|d| d.name.clone()).collect();
    let results = pool.map(
        &jobs,
        || steps_of.flat_evaluator(),
        |evaluator, job| execute_target(evaluator, job, &names, steps_of),
    );
    let error_of = |r: &TrialRecord| r.objectives.first().copied().unwrap_or(f64::NAN);
    let (cbo_records, g_records) = results.split_at(targets.len());
    let errors = AccuracyErrors {
        grid: plan_spec.grid,
        extent_mm: extent,
        cbo: cbo_records.iter().map(error_of).collect(),
        g: g_records.iter().map(error_of).collect(),
        reachable: reachable_targets(data, &targets),
        train_targets: context
            .train
            .iter()
            .filter_map(|t| match t.as_slice() {
                [x, y] => Some((*x, *y)),
                _ => None,
            })
            .collect(),
    };
    let (predictions, outcomes): (Vec<StepPrediction>, Vec<StepOutcome>) = jobs
        .iter()
        .zip(&results)
        .filter_map(|((_, _, _, theta), record)| {
            executed_step(record).map(|o| (g.predict(theta), o))
        })
        .unzip();
    Ok(AccuracyMap {
        errors,
        records: results,
        predictions,
        outcomes,
    })
}

/// The data experiment's 2-D target context and the half-width of the largest square round
/// the origin inside it (the map covers `x ∈ [0, e]`, `y ∈ [−e, e]`).
fn target_box<'e>(
    curve: &'e Experiment,
    main: &run_plan::StudyPlan,
) -> Result<(&'e ContextSpec, f64), MazeError> {
    let context = curve
        .context
        .as_ref()
        .filter(|c| c.dims.len() == 2 && main.contextual)
        .ok_or_else(|| {
            MazeError::Unsupported(format!(
                "the accuracy map needs '{}' to be a cBO study over a 2-D target context",
                curve.name
            ))
        })?;
    let extent = context
        .dims
        .iter()
        .map(|d| d.hi.abs().min(d.lo.abs()))
        .fold(f64::INFINITY, f64::min);
    if !(extent.is_finite() && extent > 0.0) {
        return Err(MazeError::Unsupported(
            "the target context box does not contain the origin".into(),
        ));
    }
    Ok((context, extent))
}

/// Every target's θ from the cBO policy (rebuilt and told the training trials), then from g.
fn target_jobs(
    curve: &Experiment,
    main: &run_plan::StudyPlan,
    training: &[TrialRecord],
    g: &LearnedPrimitives,
    targets: &[Point2],
    seed: u64,
) -> Result<Vec<TargetJob>, MazeError> {
    let problem = crate::run::executor::problem(curve, main);
    let seed0 = main.seeds.first().copied().unwrap_or(curve.seed);
    let mut cbo = crate::opt::build(&main.optimizer, problem, seed0)?;
    for record in training {
        if let Some(obs) = observation(curve, record) {
            cbo.tell(obs);
        }
    }
    let mut jobs: Vec<TargetJob> = Vec::new();
    for (i, target) in targets.iter().enumerate() {
        let theta = cbo.recommend(&[target.x, target.y])?;
        jobs.push(("accuracy/cbo".into(), i, *target, theta));
    }
    for (i, target) in targets.iter().enumerate() {
        let solution = solve_target(g, *target, run_plan::splitmix64(seed ^ i as u64))?;
        jobs.push(("accuracy/g".into(), i, *target, solution.theta));
    }
    Ok(jobs)
}

/// One target executed on flat ground: its trial line, the error `|(dx, dy) − target|` (mm)
/// as its objective; a failed or non-finite execution is a failed trial.
fn execute_target(
    evaluator: &mut Result<HexapodEvaluator, MazeError>,
    (study, i, target, theta): &TargetJob,
    names: &[String],
    steps_of: &StepMapper,
) -> TrialRecord {
    let mut record = TrialRecord {
        study: study.clone(),
        repeat: 0,
        trial: *i,
        params: steps_of.values(theta),
        context: names.iter().cloned().zip([target.x, target.y]).collect(),
        metrics: BTreeMap::new(),
        objectives: Vec::new(),
        status: Status::Ok,
        error: None,
        seconds: 0.0,
    };
    let started = Instant::now();
    let outcome = match evaluator {
        Ok(ev) => ev
            .run(&TrialInput {
                trial: *i,
                params: record.params.clone(),
                context: record.context.clone(),
            })
            .map_err(|e| e.to_string()),
        Err(e) => Err(e.to_string()),
    };
    record.seconds = (started.elapsed().as_secs_f64() * 1000.0).round() / 1000.0;
    match outcome {
        Ok(result) => {
            let error = (result.metrics.dx - target.x).hypot(result.metrics.dy - target.y);
            record.metrics = result.metrics.to_values();
            if error.is_finite() {
                record.objectives = vec![error];
            } else {
                record.status = Status::Failed;
                record.error = Some("non-finite error".into());
            }
        }
        Err(e) => {
            record.status = Status::Failed;
            record.error = Some(e);
        }
    }
    record
}
