//! Random search: uniform feasible points, the floor every figure is compared against.

use super::design::uniform_feasible;
use super::{ask_rng, Observation, OptError, Optimizer, Outcome, Problem};
use crate::spec::Sense;

/// Uniform random search over the (constrained) box; contexts are accepted and ignored when
/// proposing.
#[derive(Debug, Clone)]
pub struct RandomSearch {
    problem: Problem,
    seed: u64,
    observations: Vec<Observation>,
}

impl RandomSearch {
    pub fn new(problem: Problem, seed: u64) -> Self {
        RandomSearch {
            problem,
            seed,
            observations: Vec::new(),
        }
    }
}

/// The best told point by the first objective (at `context` when any observation has exactly
/// that context, else over all observations).
/// A model-free recommendation at `context` (checked): the told point best in the first
/// objective, `None` when nothing there succeeded (the caller asks instead).
pub(crate) fn recommend_observed(
    problem: &Problem,
    observations: &[Observation],
    context: &[f64],
) -> Result<Option<Vec<f64>>, OptError> {
    problem.check_context(context)?;
    Ok(best_observed(observations, problem.senses[0], context))
}

pub(crate) fn best_observed(
    observations: &[Observation],
    sense: Sense,
    context: &[f64],
) -> Option<Vec<f64>> {
    let score = |o: &Observation| match &o.outcome {
        Outcome::Values(v) => v
            .first()
            .copied()
            .filter(|x| x.is_finite())
            .map(|x| match sense {
                Sense::Maximize => x,
                Sense::Minimize => -x,
            }),
        Outcome::Failed => None,
    };
    let pick = |only_context: bool| {
        observations
            .iter()
            .filter(|o| !only_context || o.context == context)
            .filter_map(|o| score(o).map(|s| (s, o)))
            .fold(None::<(f64, &Observation)>, |best, (s, o)| match best {
                Some((b, _)) if b >= s => best,
                _ => Some((s, o)),
            })
            .map(|(_, o)| o.x.clone())
    };
    pick(true).or_else(|| pick(false))
}

impl Optimizer for RandomSearch {
    fn ask(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        super::batch::ask_one(|contexts| self.ask_batch(contexts), context)
    }

    fn tell(&mut self, observation: Observation) {
        self.observations.push(observation);
    }

    fn batch_limit(&self) -> usize {
        usize::MAX
    }

    /// What as many sequential asks would propose (random search ignores outcomes).
    fn ask_batch(&mut self, contexts: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, OptError> {
        let told = self.observations.len();
        contexts
            .iter()
            .enumerate()
            .map(|(i, context)| {
                self.problem.check_context(context)?;
                let mut rng = ask_rng(self.seed, told + i);
                let mut points =
                    uniform_feasible(1, &self.problem.bounds, &self.problem.constraints, &mut rng)?;
                points.pop().ok_or(OptError::Infeasible)
            })
            .collect()
    }

    fn observations(&self) -> &[Observation] {
        &self.observations
    }

    fn recommend(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        match recommend_observed(&self.problem, &self.observations, context)? {
            Some(x) => Ok(x),
            None => self.ask(context),
        }
    }
}
