//! The executor: owns the evaluate ⇄ optimize loop of one unit (a study's repeat, plus the
//! policy and continued studies riding on it).
//!
//! Per trial: the context (the fixed compare context, else the training points in order,
//! cycling — "the environment gives c"), `ask`, evaluate, objectives from the metrics (and
//! context values), append the record to the log and flush, then `tell`. Trials already in
//! the log are told instead of run, so a resumed unit proposes exactly what an uninterrupted
//! one would (the optimizer contract). A failed trial is logged and told as
//! `Outcome::Failed` (Skip, Penalize), or stops the study (Abort); it is never retried.
//!
//! Batches (`optimizer … { batch = q }`): the trials are asked q at a time
//! (`Optimizer::ask_batch`, at most `batch_limit()`, so a batch ends where the initial design
//! does), evaluated together — batch position i always on the i-th evaluator of the study
//! (its own process for `evaluator command`), on the spare slots of `--jobs`
//! ([`super::pool::Spare`]) — each logged as it finishes, then told in trial order. The batch
//! boundaries depend on the told count alone, so a resumed unit tells every complete batch
//! from the log, re-asks a batch the log holds only part of (the same points) and runs just
//! its missing trials. Under Abort, a failure stops the study after its batch (the batch's
//! other trials are logged too). The final log is rewritten in trial order (see
//! `run::Finished`), so its bytes do not depend on `--jobs` or on finishing order.

use super::log::{LogSink, Status, TrialRecord};
use super::plan::{Plan, StudyPlan, StudyRole, Unit};
use super::pool::Spare;
use super::progress::Progress;
use super::{Factories, RunError, StudyStop};
use crate::eval::{Evaluator, TrialFailure, TrialInput, Values};
use crate::opt::{Constraint, Observation, Optimizer, Outcome, Problem};
use crate::spec::{Experiment, Expr, FailurePolicy};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

/// What one worker needs, shared read-only.
pub struct Shared<'a> {
    pub experiment: &'a Experiment,
    pub plan: &'a Plan,
    pub spec_dir: &'a Path,
    pub factories: &'a Factories<'a>,
    pub sink: &'a LogSink,
    pub progress: &'a Progress,
}

/// The result of a unit: every record of its studies (logged before or now), in trial order
/// per study, and why a study stopped early, if one did.
#[derive(Debug, Default)]
pub struct UnitResult {
    pub records: Vec<TrialRecord>,
    pub stops: Vec<StudyStop>,
    pub new_trials: usize,
}

/// The problem an optimizer of `study` solves.
pub fn problem(experiment: &Experiment, study: &StudyPlan) -> Problem {
    let n = experiment.params.len();
    Problem {
        bounds: experiment.params.iter().map(|p| (p.lo, p.hi)).collect(),
        context_bounds: match (&experiment.context, study.contextual) {
            (Some(context), true) => context.dims.iter().map(|d| (d.lo, d.hi)).collect(),
            _ => Vec::new(),
        },
        constraints: experiment
            .constraints
            .iter()
            .map(|c| {
                let mut coefficients = vec![0.0; n];
                for (index, coef) in &c.terms {
                    if let Some(slot) = coefficients.get_mut(*index) {
                        *slot += coef;
                    }
                }
                Constraint {
                    coefficients,
                    rhs: c.rhs,
                }
            })
            .collect(),
        senses: experiment.objectives.iter().map(|o| o.sense).collect(),
        on_failure: experiment.on_failure,
    }
}

/// Runs one unit. `logged` holds the records already in the log for this unit's studies
/// (any order); `spare` is the part of `--jobs` a batch may borrow.
pub fn run_unit(
    shared: &Shared<'_>,
    unit: &Unit,
    logged: &BTreeMap<(usize, usize), Vec<TrialRecord>>,
    spare: &Spare<'_>,
) -> Result<UnitResult, RunError> {
    let mut result = UnitResult::default();
    let study = &shared.plan.studies[unit.study];
    let prior = by_trial(logged.get(&(unit.study, unit.repeat)));
    let mut optimizer = build(shared, study, unit.repeat)?;
    let trained = run_segment(
        Segment {
            shared,
            study_index: unit.study,
            repeat: unit.repeat,
            spare,
        },
        optimizer.as_mut(),
        &prior,
        &mut result,
    )?;
    if !trained {
        return Ok(result);
    }
    let training: Vec<TrialRecord> = result.records.clone();
    for rider in &unit.riders {
        let rider_plan = &shared.plan.studies[*rider];
        match &rider_plan.role {
            StudyRole::Policy { .. } => {
                let prior = prefix_of(logged.get(&(*rider, unit.repeat)));
                run_policy(
                    shared,
                    *rider,
                    unit.repeat,
                    optimizer.as_mut(),
                    &prior,
                    &mut result,
                )?;
            }
            StudyRole::Continued { .. } => {
                let mut continued = build(shared, rider_plan, unit.repeat)?;
                for record in &training {
                    continued.tell(observation(shared.experiment, rider_plan, record)?);
                }
                run_segment(
                    Segment {
                        shared,
                        study_index: *rider,
                        repeat: unit.repeat,
                        spare,
                    },
                    continued.as_mut(),
                    &by_trial(logged.get(&(*rider, unit.repeat))),
                    &mut result,
                )?;
            }
            _ => {}
        }
    }
    Ok(result)
}

fn build(
    shared: &Shared<'_>,
    study: &StudyPlan,
    repeat: usize,
) -> Result<Box<dyn Optimizer>, RunError> {
    let problem = problem(shared.experiment, study);
    (shared.factories.optimizer)(&study.optimizer, problem, study.seeds[repeat]).map_err(|source| {
        RunError::Optimizer {
            study: study.name.clone(),
            source,
        }
    })
}

/// The logged trials 0..k of one (study, repeat), in order; anything after a gap is dropped
/// (it cannot be produced by the writer, but must not be trusted either).
fn prefix_of(records: Option<&Vec<TrialRecord>>) -> Vec<TrialRecord> {
    let mut sorted: Vec<TrialRecord> = records.cloned().unwrap_or_default();
    sorted.sort_by_key(|r| r.trial);
    sorted
        .into_iter()
        .enumerate()
        .take_while(|(i, r)| r.trial == *i)
        .map(|(_, r)| r)
        .collect()
}

/// The logged trials of one (study, repeat) by trial index (the first record of a trial
/// logged twice).
fn by_trial(records: Option<&Vec<TrialRecord>>) -> BTreeMap<usize, TrialRecord> {
    let mut out = BTreeMap::new();
    for record in records.into_iter().flatten() {
        out.entry(record.trial).or_insert_with(|| record.clone());
    }
    out
}

/// The context of trial `trial` of `study`, display units, dimension order.
fn context_of(experiment: &Experiment, study: &StudyPlan, trial: usize) -> Vec<f64> {
    if let Some(fixed) = &study.fixed_context {
        return fixed.clone();
    }
    match &experiment.context {
        Some(context) if !context.train.is_empty() => {
            context.train[trial % context.train.len()].clone()
        }
        _ => Vec::new(),
    }
}

fn named(names: impl Iterator<Item = String>, values: &[f64]) -> Values {
    names.zip(values.iter().copied()).collect()
}

fn context_names(experiment: &Experiment) -> impl Iterator<Item = String> + '_ {
    experiment
        .context
        .iter()
        .flat_map(|c| c.dims.iter().map(|d| d.name.clone()))
}

/// The observation a logged record tells an optimizer of `study`.
fn observation(
    experiment: &Experiment,
    study: &StudyPlan,
    record: &TrialRecord,
) -> Result<Observation, RunError> {
    let mismatch = |what: String| RunError::LogMismatch {
        study: record.study.clone(),
        repeat: record.repeat,
        trial: record.trial,
        message: what,
    };
    let x = experiment
        .params
        .iter()
        .map(|p| {
            record
                .params
                .get(&p.name)
                .copied()
                .ok_or_else(|| mismatch(format!("parameter '{}' missing", p.name)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let context = if study.contextual {
        context_names(experiment)
            .map(|name| {
                record
                    .context
                    .get(&name)
                    .copied()
                    .ok_or_else(|| mismatch(format!("context '{name}' missing")))
            })
            .collect::<Result<Vec<_>, _>>()?
    } else {
        Vec::new()
    };
    let outcome = match record.status {
        Status::Ok if record.objectives.len() == experiment.objectives.len() => {
            Outcome::Values(record.objectives.clone())
        }
        Status::Ok => return Err(mismatch("wrong number of objectives".into())),
        Status::Failed => Outcome::Failed,
    };
    Ok(Observation {
        x,
        context,
        outcome,
    })
}

/// Where a segment runs: the study and repeat, and the run's shared pieces.
#[derive(Clone, Copy)]
struct Segment<'a, 'b> {
    shared: &'a Shared<'b>,
    study_index: usize,
    repeat: usize,
    spare: &'a Spare<'a>,
}

impl<'a> Segment<'a, '_> {
    /// The planned study this segment runs.
    fn study(&self) -> &'a StudyPlan {
        &self.shared.plan.studies[self.study_index]
    }
}

/// Runs (or replays) the optimizer-driven trials of one (study, repeat), a batch at a time
/// (module docs). Returns false when the study stopped early.
fn run_segment(
    segment: Segment<'_, '_>,
    optimizer: &mut dyn Optimizer,
    prior: &BTreeMap<usize, TrialRecord>,
    result: &mut UnitResult,
) -> Result<bool, RunError> {
    let Segment {
        shared,
        study_index,
        repeat,
        ..
    } = segment;
    let (experiment, study) = (shared.experiment, segment.study());
    let q = study.optimizer.batch.max(1);
    let mut evaluators: Vec<Option<Box<dyn Evaluator>>> = (0..q).map(|_| None).collect();
    // Once a batch had to run, later logged trials cannot be this run's (batches are
    // sequential): they are not trusted.
    let mut trust_log = true;
    let mut trial = 0;
    while trial < study.trials {
        let size = q
            .min(optimizer.batch_limit())
            .min(study.trials - trial)
            .max(1);
        let logged: Vec<Option<&TrialRecord>> = (trial..trial + size)
            .map(|t| prior.get(&t).filter(|_| trust_log))
            .collect();
        let records = if logged.iter().all(Option::is_some) {
            let records: Vec<TrialRecord> = logged.into_iter().flatten().cloned().collect();
            for record in &records {
                optimizer.tell(observation(experiment, study, record)?);
                shared.progress.trial_done(study_index, record, true);
            }
            records
        } else {
            trust_log = false;
            match ask_and_run(segment, optimizer, trial, &logged, &mut evaluators, result)? {
                Some(records) => records,
                None => return Ok(false),
            }
        };
        trial += records.len();
        let abort_at = records
            .iter()
            .find(|r| r.status == Status::Failed)
            .filter(|_| experiment.on_failure == FailurePolicy::Abort)
            .cloned();
        result.records.extend(records);
        if let Some(failed) = abort_at {
            result.stops.push(abort_stop(study, repeat, &failed));
            return Ok(false);
        }
    }
    Ok(true)
}

/// Asks the optimizer for the batch starting at `trial` (`logged` holds the log's record of
/// each of its trials, where there is one), runs the trials the log does not hold and tells the
/// optimizer every trial of the batch in trial order. `None` when the optimizer could not
/// propose (the study's stop is recorded in `result`).
fn ask_and_run(
    segment: Segment<'_, '_>,
    optimizer: &mut dyn Optimizer,
    trial: usize,
    logged: &[Option<&TrialRecord>],
    evaluators: &mut [Option<Box<dyn Evaluator>>],
    result: &mut UnitResult,
) -> Result<Option<Vec<TrialRecord>>, RunError> {
    let (experiment, study, repeat) = (segment.shared.experiment, segment.study(), segment.repeat);
    let size = logged.len();
    if super::interrupt::requested() {
        return Err(RunError::Interrupted { trials: 0 });
    }
    let contexts: Vec<Vec<f64>> = (trial..trial + size)
        .map(|t| context_of(experiment, study, t))
        .collect();
    let asked: Vec<Vec<f64>> = if study.contextual {
        contexts.clone()
    } else {
        vec![Vec::new(); size]
    };
    let points = if size == 1 {
        optimizer.ask(&asked[0]).map(|x| vec![x])
    } else {
        optimizer.ask_batch(&asked)
    };
    let points = match points {
        Ok(points) if !points.is_empty() && points.len() <= size => points,
        Ok(points) => {
            let e = crate::opt::OptError::InvalidProblem(format!(
                "asked for {size} points, proposed {}",
                points.len()
            ));
            result.stops.push(stop_reason(study, repeat, trial, &e));
            return Ok(None);
        }
        Err(e) => {
            result.stops.push(stop_reason(study, repeat, trial, &e));
            return Ok(None);
        }
    };
    result.new_trials += logged[..points.len()]
        .iter()
        .filter(|r| r.is_none())
        .count();
    let records = run_batch(
        segment,
        trial,
        &points,
        &contexts,
        &logged[..points.len()],
        evaluators,
    )?;
    for (record, x) in records.iter().zip(points) {
        let outcome = match logged[record.trial - trial] {
            Some(_) => observation(experiment, study, record)?,
            None => Observation {
                x,
                context: asked[record.trial - trial].clone(),
                outcome: if record.is_ok() {
                    Outcome::Values(record.objectives.clone())
                } else {
                    Outcome::Failed
                },
            },
        };
        optimizer.tell(outcome);
    }
    Ok(Some(records))
}

fn stop_reason(
    study: &StudyPlan,
    repeat: usize,
    trial: usize,
    e: &crate::opt::OptError,
) -> StudyStop {
    StudyStop {
        study: study.name.clone(),
        repeat,
        trial,
        reason: format!("the optimizer failed: {e}"),
    }
}

/// Evaluates the trials `first..first + points.len()` of a batch together (the logged ones
/// are taken from the log): position i on `evaluators[i]`, each record logged as it
/// finishes. Returns the records in trial order, or the first error in trial order after
/// every started trial has finished; a trial not started because of Ctrl-C makes it
/// [`RunError::Interrupted`].
fn run_batch(
    segment: Segment<'_, '_>,
    first: usize,
    points: &[Vec<f64>],
    contexts: &[Vec<f64>],
    logged: &[Option<&TrialRecord>],
    evaluators: &mut [Option<Box<dyn Evaluator>>],
) -> Result<Vec<TrialRecord>, RunError> {
    let Segment {
        shared,
        study_index,
        repeat,
        spare,
    } = segment;
    let study = segment.study();
    let pending: Vec<(usize, &mut Option<Box<dyn Evaluator>>)> = evaluators
        .iter_mut()
        .enumerate()
        .take(points.len())
        .filter(|(i, _)| logged[*i].is_none())
        .collect();
    let evaluated = spare.map(pending, |(i, evaluator)| {
        if super::interrupt::requested() {
            return (i, None);
        }
        let trial = first + i;
        let record = evaluate_trial(
            shared,
            study,
            repeat,
            trial,
            &points[i],
            &contexts[i],
            evaluator,
        )
        .and_then(|record| {
            shared.sink.append(&record)?;
            shared.progress.trial_done(study_index, &record, false);
            Ok(record)
        });
        (i, Some(record))
    });
    let mut fresh: BTreeMap<usize, Result<TrialRecord, RunError>> = BTreeMap::new();
    let mut interrupted = false;
    for (i, record) in evaluated {
        match record {
            Some(record) => {
                fresh.insert(i, record);
            }
            None => interrupted = true,
        }
    }
    let mut records = Vec::with_capacity(points.len());
    for (i, logged) in logged.iter().enumerate().take(points.len()) {
        match (logged, fresh.remove(&i)) {
            (Some(record), _) => records.push((*record).clone()),
            (None, Some(record)) => records.push(record?),
            (None, None) => {}
        }
    }
    if interrupted {
        return Err(RunError::Interrupted { trials: 0 });
    }
    Ok(records)
}

fn abort_stop(study: &StudyPlan, repeat: usize, record: &TrialRecord) -> StudyStop {
    StudyStop {
        study: study.name.clone(),
        repeat,
        trial: record.trial,
        reason: format!(
            "on_failure = abort: trial {} failed: {}",
            record.trial,
            record.error.as_deref().unwrap_or("unknown error")
        ),
    }
}

/// Evaluates the trained policy at each test context (nothing is told).
fn run_policy(
    shared: &Shared<'_>,
    study_index: usize,
    repeat: usize,
    optimizer: &mut dyn Optimizer,
    prior: &[TrialRecord],
    result: &mut UnitResult,
) -> Result<(), RunError> {
    let experiment = shared.experiment;
    let study = &shared.plan.studies[study_index];
    let tests = experiment
        .context
        .as_ref()
        .map(|c| c.test.clone())
        .unwrap_or_default();
    let mut evaluator: Option<Box<dyn Evaluator>> = None;
    for (trial, context) in tests.iter().enumerate() {
        if let Some(record) = prior.get(trial) {
            shared.progress.trial_done(study_index, record, true);
            result.records.push(record.clone());
            continue;
        }
        if super::interrupt::requested() {
            return Err(RunError::Interrupted { trials: 0 });
        }
        let x = match optimizer.recommend(context) {
            Ok(x) => x,
            Err(e) => {
                result.stops.push(StudyStop {
                    study: study.name.clone(),
                    repeat,
                    trial,
                    reason: format!("the policy failed: {e}"),
                });
                return Ok(());
            }
        };
        let record = evaluate_trial(shared, study, repeat, trial, &x, context, &mut evaluator)?;
        shared.sink.append(&record)?;
        shared.progress.trial_done(study_index, &record, false);
        result.new_trials += 1;
        result.records.push(record);
    }
    Ok(())
}

/// Evaluates one point and makes its record (ok, or failed with the reason).
fn evaluate_trial(
    shared: &Shared<'_>,
    study: &StudyPlan,
    repeat: usize,
    trial: usize,
    x: &[f64],
    context: &[f64],
    evaluator: &mut Option<Box<dyn Evaluator>>,
) -> Result<TrialRecord, RunError> {
    let experiment = shared.experiment;
    let params = named(experiment.params.iter().map(|p| p.name.clone()), x);
    let context = named(context_names(experiment), context);
    let mut record = TrialRecord {
        study: study.name.clone(),
        repeat,
        trial,
        params: params.clone(),
        context: context.clone(),
        metrics: BTreeMap::new(),
        objectives: Vec::new(),
        status: Status::Ok,
        error: None,
        seconds: 0.0,
    };
    if let Some(name) = experiment
        .params
        .iter()
        .zip(x)
        .find(|(_, v)| !v.is_finite())
        .map(|(p, _)| p.name.clone())
    {
        record.status = Status::Failed;
        record.params.retain(|_, v| v.is_finite());
        record.error = Some(format!("the optimizer proposed a non-finite '{name}'"));
        return Ok(record);
    }
    if evaluator.is_none() {
        *evaluator = Some((shared.factories.evaluator)(
            experiment,
            study,
            shared.spec_dir,
        )?);
    }
    let Some(evaluator) = evaluator.as_mut() else {
        return Err(RunError::EvaluatorSetup {
            study: study.name.clone(),
            message: "no evaluator".into(),
        });
    };
    let input = TrialInput {
        trial,
        params,
        context: context.clone(),
    };
    let started = Instant::now();
    let outcome = evaluator.evaluate(&input);
    record.seconds = (started.elapsed().as_secs_f64() * 1000.0).round() / 1000.0;
    match outcome.and_then(|out| {
        let metrics = out.metrics;
        if let Some((name, _)) = metrics.iter().find(|(_, v)| !v.is_finite()) {
            return Err(TrialFailure::NonFinite {
                metric: name.clone(),
            });
        }
        let objectives = objectives(experiment, &metrics, &context);
        Ok((metrics, objectives))
    }) {
        Ok((metrics, Ok(objectives))) => {
            record.metrics = metrics;
            record.objectives = objectives;
        }
        Ok((metrics, Err(failure))) => {
            record.metrics = metrics;
            record.status = Status::Failed;
            record.error = Some(failure.to_string());
        }
        Err(failure) => {
            record.status = Status::Failed;
            record.error = Some(failure.to_string());
        }
    }
    Ok(record)
}

/// Objective values in spec order from metrics and context values; a missing name or a
/// non-finite value fails the trial.
pub fn objectives(
    experiment: &Experiment,
    metrics: &Values,
    context: &Values,
) -> Result<Vec<f64>, TrialFailure> {
    let lookup = |name: &str| metrics.get(name).or_else(|| context.get(name)).copied();
    experiment
        .objectives
        .iter()
        .map(|objective| match objective.expr.eval(&lookup) {
            Some(v) if v.is_finite() => Ok(v),
            Some(_) => Err(TrialFailure::NonFinite {
                metric: objective.text.clone(),
            }),
            None => Err(TrialFailure::MissingMetric {
                metric: first_unknown(&objective.expr, &lookup).unwrap_or_default(),
            }),
        })
        .collect()
}

fn first_unknown(expr: &Expr, lookup: &dyn Fn(&str) -> Option<f64>) -> Option<String> {
    match expr {
        Expr::Num(_) => None,
        Expr::Var(name) => lookup(name).is_none().then(|| name.clone()),
        Expr::Neg(e) | Expr::Call(_, e) => first_unknown(e, lookup),
        Expr::Bin(_, a, b) => first_unknown(a, lookup).or_else(|| first_unknown(b, lookup)),
    }
}
