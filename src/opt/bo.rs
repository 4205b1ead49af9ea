//! Bayesian optimisation of one objective (maximised or minimised per `Problem::senses`):
//! an initial design of `init` points, then one acquisition maximisation per ask.
//! Contexts, if the problem has any, are ignored (use [`super::Cbo`] to model them).

use super::model::SingleObjective;
use super::{Observation, OptError, Optimizer, Problem};
use crate::gp::Gp;
use crate::spec::OptimizerSpec;

#[derive(Debug, Clone)]
pub struct Bo {
    inner: SingleObjective,
}

impl Bo {
    /// Fails with [`OptError::Infeasible`] when the constraints leave no point for the design.
    pub fn new(spec: &OptimizerSpec, problem: Problem, seed: u64) -> Result<Self, OptError> {
        Ok(Bo {
            inner: SingleObjective::new(spec, problem, seed, false)?,
        })
    }

    /// The GP on everything told (maximisation form: minimised objectives are negated, then
    /// warped, `opt::warp`); `None` while fewer than two usable values have been told.
    pub fn model(&mut self) -> Result<Option<&Gp>, OptError> {
        self.inner.model()
    }
}

impl Optimizer for Bo {
    fn ask(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        self.inner.ask(context)
    }

    fn tell(&mut self, observation: Observation) {
        self.inner.observations.push(observation);
    }

    fn batch_limit(&self) -> usize {
        self.inner.batch_limit()
    }

    /// Design points, then the Kriging believer (`opt::batch`).
    fn ask_batch(&mut self, contexts: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, OptError> {
        self.inner.ask_batch(contexts)
    }

    fn observations(&self) -> &[Observation] {
        &self.inner.observations
    }

    /// The argmax of the posterior mean.
    fn recommend(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        self.inner.recommend(context)
    }
}
