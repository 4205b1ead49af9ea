//! Data-efficient optimizers behind one ask/tell trait: random search, BO, contextual BO,
//! ParEGO (paper §IV-B–D, design.md §5).
//!
//! CONTRACT (the interpreter builds on it; change only with a CHANGELOG entry):
//! - [`Problem`] describes the box, the context box, linear constraints and the objectives'
//!   senses. Optimizers work in the problem's own coordinates (display units).
//! - [`Optimizer::ask`] proposes the next point; for a contextual problem the caller gives the
//!   context. Proposals are a pure function of (seed, everything told so far, the context):
//!   the RNG of each ask is derived from the seed and the number of observations told, so a
//!   resumed run that re-tells its log proposes exactly what an uninterrupted run would.
//! - [`Optimizer::tell`] reports the outcome: raw objective values in spec order (the
//!   optimizer applies the senses), or a failure, handled by the [`FailurePolicy`].

pub mod acquisition;

use crate::spec::{FailurePolicy, Sense};

/// The search space and goals of one study.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Parameter bounds `(lo, hi)`, lo < hi.
    pub bounds: Vec<(f64, f64)>,
    /// Context bounds; empty for a non-contextual problem.
    pub context_bounds: Vec<(f64, f64)>,
    /// `sum(a_i x_i) <= b` over parameters.
    pub constraints: Vec<Constraint>,
    /// One sense per objective, spec order.
    pub senses: Vec<Sense>,
    pub on_failure: FailurePolicy,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    pub coefficients: Vec<f64>,
    pub rhs: f64,
}

/// What a trial gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Raw objective values in spec order, all finite.
    Values(Vec<f64>),
    Failed,
}

/// One evaluated point as told to an optimizer.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    pub x: Vec<f64>,
    pub context: Vec<f64>,
    pub outcome: Outcome,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptError {
    #[error("the constraints leave no feasible point in the box")]
    Infeasible,
    #[error("context has {got} values, the problem has {expected} context dimensions")]
    ContextArity { expected: usize, got: usize },
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Ask/tell optimizer.
pub trait Optimizer: Send {
    /// The next point to evaluate (for contextual problems, at `context`).
    fn ask(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError>;
    /// Reports the outcome of an evaluated point (asked or not: history may be told).
    fn tell(&mut self, observation: Observation);
    /// Everything told so far, in order.
    fn observations(&self) -> &[Observation];
    /// The optimizer's current best answer (at `context` for a contextual problem, including
    /// contexts never trained): the model's best predicted point, or the best observed one
    /// for model-free optimizers. For several objectives: the best of the first.
    fn recommend(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError>;
}
