//! The maze stage: the primitive library measured as the maze executes it.
//!
//! g learns what one primitive does to the robot when it is chained: from rest, walk one trial
//! length, re-centre the legs and come to rest ([`crate::sim::Transition::Recentre`]). The
//! data run's trials end mid-stride instead, the body still moving; the distance it coasts
//! before it rests is small for most θ (0.3 mm sd in dx, 1° in heading over a curve run's
//! repeat 0), but it is up to 2.3 mm and 6° at the fast backward corners of the box, which
//! g then predicted to within 0.1 mm. So each θ of repeat 0 is executed once more, from rest
//! on open ground with the maze robot's settings, as a rest-to-rest step (study
//! `maze/library`), and g is fitted on those steps. The data run's own outcomes still feed
//! the cBO policy the accuracy map compares g with.

use super::*;

/// The training θ with their rest-to-rest steps, and the trial line of each execution.
pub(super) struct Library {
    pub(super) data: PrimitiveData,
    pub(super) records: Vec<TrialRecord>,
}

/// The study name of the library's executions in `trials.jsonl`.
pub(super) const LIBRARY_STUDY: &str = "maze/library";

/// Executes every θ of `trained` as one rest-to-rest step on open ground (the maze robot's
/// settings, no walls), in parallel on `pool`; the result keeps `trained`'s order. A step the
/// simulator fails is logged failed and left out of the data (counted in `excluded`).
pub(super) fn measure_library(
    trained: &PrimitiveData,
    robot: &RobotSpec,
    steps_of: &StepMapper,
    seconds: f64,
    pool: &Pool,
) -> Result<Library, MazeError> {
    let setup = trial_setup(robot, Vec::new())?;
    let indices: Vec<usize> = (0..trained.len()).collect();
    let outcomes = pool.map(
        &indices,
        || (),
        |_, &i| execute_from_rest(&setup, steps_of, &trained.theta[i], seconds),
    );
    let mut data = PrimitiveData {
        param_names: trained.param_names.clone(),
        bounds: trained.bounds.clone(),
        theta: Vec::new(),
        dx: Vec::new(),
        dy: Vec::new(),
        heading: Vec::new(),
        excluded: trained.excluded,
    };
    let mut records = Vec::with_capacity(indices.len());
    for (i, (outcome, elapsed)) in outcomes.into_iter().enumerate() {
        let theta = &trained.theta[i];
        let mut record = TrialRecord {
            study: LIBRARY_STUDY.into(),
            repeat: 0,
            trial: i,
            params: steps_of.values(theta),
            context: BTreeMap::new(),
            metrics: BTreeMap::new(),
            objectives: Vec::new(),
            status: Status::Ok,
            error: None,
            seconds: (elapsed * 1000.0).round() / 1000.0,
        };
        match outcome {
            Ok(step) => {
                let names = MetricNames::default();
                record.metrics.insert(names.dx.clone(), step.dx);
                record.metrics.insert(names.dy.clone(), step.dy);
                record
                    .metrics
                    .insert(names.heading_deg.clone(), step.dheading.to_degrees());
                data.theta.push(theta.clone());
                data.dx.push(step.dx);
                data.dy.push(step.dy);
                data.heading.push(step.dheading);
            }
            Err(why) => {
                record.status = Status::Failed;
                record.error = Some(why);
                data.excluded += 1;
            }
        }
        records.push(record);
    }
    if data.theta.is_empty() {
        return Err(MazeError::Data(DataError::Empty {
            excluded: data.excluded,
        }));
    }
    Ok(Library { data, records })
}

/// One θ from rest at the origin, heading 0: its rest-to-rest step and the wall time.
fn execute_from_rest(
    setup: &TrialSetup,
    steps_of: &StepMapper,
    theta: &[f64],
    seconds: f64,
) -> (Result<StepOutcome, String>, f64) {
    let started = Instant::now();
    let origin = Pose2 {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
    };
    let step = simulate_steps(setup, origin, &[theta.to_vec()], steps_of, seconds)
        .map_err(|e| e.to_string())
        .and_then(|result| match result.step_poses.as_slice() {
            [start, end, ..] => Ok(relative_step(*start, *end)),
            _ => Err("the simulator returned no step".to_string()),
        });
    (step, started.elapsed().as_secs_f64())
}
