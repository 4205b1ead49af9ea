//! Contextual BO (Metzen 2015): one GP over (parameters θ, context c) on the box
//! `bounds × context_bounds`. `ask(c)` maximises the acquisition over θ with c fixed (each
//! local step a clarabel QP with the context held fixed); the trained model is a policy
//! `c ↦ θ*` through [`Optimizer::recommend`], for trained and unseen contexts alike.
//!
//! The EI incumbent at context c is the best posterior mean over the observed parameters
//! evaluated at c, `max_i μ(θ_i, c)`: observed values at other contexts are not comparable,
//! and the plug-in mean transfers what was learned elsewhere. `recommend(c)` is the argmax
//! over θ of the posterior mean μ(θ, c).

use super::model::SingleObjective;
use super::{Observation, OptError, Optimizer, Problem};
use crate::gp::{Gp, Prediction};
use crate::spec::OptimizerSpec;

#[derive(Debug, Clone)]
pub struct Cbo {
    inner: SingleObjective,
}

impl Cbo {
    /// The initial design covers the parameters; the caller's contexts complete each point.
    pub fn new(spec: &OptimizerSpec, problem: Problem, seed: u64) -> Result<Self, OptError> {
        Ok(Cbo {
            inner: SingleObjective::new(spec, problem, seed, true)?,
        })
    }

    /// The GP over (θ, c) on everything told (warped maximisation form, `opt::warp`); `None`
    /// while fewer than two usable values have been told.
    pub fn model(&mut self) -> Result<Option<&Gp>, OptError> {
        self.inner.model()
    }

    /// The model's prediction of the objective (warped maximisation form) at `theta` in
    /// `context`.
    pub fn predict(
        &mut self,
        theta: &[f64],
        context: &[f64],
    ) -> Result<Option<Prediction>, OptError> {
        self.inner.problem.check_context(context)?;
        let mut z = theta.to_vec();
        z.extend_from_slice(context);
        Ok(self.inner.model()?.map(|gp| gp.predict(&z)))
    }
}

impl Optimizer for Cbo {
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

    fn recommend(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        self.inner.recommend(context)
    }
}
