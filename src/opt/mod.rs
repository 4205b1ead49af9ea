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
//! - [`Optimizer::ask_batch`] proposes up to [`Optimizer::batch_limit`] distinct points to
//!   evaluate together (`optimizer … { batch = q }`), one per given context; the caller
//!   tells their outcomes in order before the next ask. The i-th point is a pure function of
//!   (seed, everything told, the contexts, i), and the first is what `ask` would propose, so a
//!   batch of one is a plain ask and a run killed mid-batch re-asks the same batch. The
//!   limit is a function of the told count alone (model-based optimizers end a batch where
//!   their initial design ends), so a resumed run finds the same batch boundaries without
//!   asking. Optimizers that do not override them propose one point at a time.
//!
//! Implementation notes:
//! - [`build`] turns an [`OptimizerSpec`] into [`RandomSearch`], [`Bo`], [`Cbo`] or
//!   [`Parego`]. The model-based ones propose their initial design (`init` points from the
//!   seed alone, [`design`]) first, then one acquisition maximisation per ask ([`maximize`]).
//! - Internally every objective is maximised (minimised ones are negated). BO and cBO fit
//!   their GP to those values after a Yeo–Johnson output warp (`warp`), so the GP models
//!   exposed by `Bo::model` / `Cbo::model` / `Cbo::predict` are in warped, maximisation units
//!   (the same order as the values, not their scale).
//! - Every optimizer's GP takes MAP hyperparameters under the dimension-scaled log-normal
//!   lengthscale prior of Hvarfner et al. 2024 ([`crate::gp::LogNormalPrior::dimension_scaled`]).
//!   Both were measured in BENCHMARKS.md ("How the model was chosen").
//! - Failures (and non-finite values, which are treated as failures): `Skip` and `Abort`
//!   keep them out of the GP and never propose a point within 1e-6 (unit-scaled) of one
//!   again; `Penalize` gives the GP the worst value seen minus 10% of the observed range
//!   there. Stopping on `Abort` is the interpreter's business.
//! - GP hyperparameters: a cold multi-start fit at told counts 0, 5, 10, … (sparser beyond
//!   50), warm-started single-start fits in between, so a resumed run refits identically.
//! - Batches ([`batch`]): the Kriging believer. After each pick the model is conditioned
//!   on its own posterior mean there, noise-free (each objective's, for EHVI), with the
//!   hyperparameters of the fit at the batch's told count, and the acquisition is maximised
//!   again; ParEGO gives each point its own scalarisation, whose model (each objective's
//!   GP, or the scalarisation's) believes the batch's earlier points. Random search draws
//!   what q sequential asks would.
//! - Several objectives: [`Ehvi`] and [`Parego`]. Both (ParEGO by default) model each
//!   objective with its own GP (`objectives`); ParEGO's composite acquisition is
//!   `scalarised` (its `model = scalarised` fits one GP to the scalarised values instead),
//!   EHVI's is in `ehvi`; the dominance and hypervolume code is [`pareto`].

pub mod acquisition;
pub mod batch;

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
    /// The problem or the optimizer settings cannot work (e.g. ParEGO with one objective).
    #[error("invalid problem: {0}")]
    InvalidProblem(String),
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

    /// The most points the next [`Optimizer::ask_batch`] proposes (at least 1); a function of
    /// the told count alone. Default 1: the optimizer proposes one point at a time.
    fn batch_limit(&self) -> usize {
        1
    }

    /// `min(contexts.len(), batch_limit())` distinct points to evaluate together, the i-th at
    /// `contexts[i]` (empty slices for a non-contextual problem); nothing is told. The first
    /// is what [`Optimizer::ask`] proposes at `contexts[0]`. Default: that one point.
    fn ask_batch(&mut self, contexts: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, OptError> {
        match contexts.first() {
            Some(context) => Ok(vec![self.ask(context)?]),
            None => Ok(Vec::new()),
        }
    }
}

mod bo;
mod cbo;
pub mod design;
pub mod ehvi;
pub mod maximize;
mod model;
mod objectives;
mod parego;
pub mod pareto;
pub(crate) mod qp;
mod random;
mod scalarised;
mod warp;

pub use bo::Bo;
pub use cbo::Cbo;
pub use ehvi::Ehvi;
pub use parego::{augmented_tchebycheff, simplex_weights, Parego};
pub use random::RandomSearch;

use crate::spec::{OptimizerKind, OptimizerSpec};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// SplitMix64 finaliser: decorrelates nearby seeds.
pub(crate) fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The RNG of the ask made after `told` observations: a pure function of (seed, told).
pub(crate) fn ask_rng(seed: u64, told: usize) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ splitmix64(told as u64 ^ 0xA5A5_5A5A_0F0F_F0F0))
}

/// The RNG of the `index`-th point of the batch asked after `told` observations; index 0 is
/// [`ask_rng`]'s, so a batch of one draws what a plain ask does.
pub(crate) fn batch_rng(seed: u64, told: usize, index: usize) -> ChaCha8Rng {
    if index == 0 {
        ask_rng(seed, told)
    } else {
        ask_rng(
            seed ^ splitmix64(index as u64 ^ 0xBA7C_4B0B_5EED_0001),
            told,
        )
    }
}

impl Problem {
    /// A box-constrained problem with one objective of the given sense, skipping failures.
    pub fn new(bounds: Vec<(f64, f64)>, senses: Vec<Sense>) -> Self {
        Problem {
            bounds,
            context_bounds: Vec::new(),
            constraints: Vec::new(),
            senses,
            on_failure: FailurePolicy::Skip,
        }
    }

    pub(crate) fn check_context(&self, context: &[f64]) -> Result<(), OptError> {
        if context.len() != self.context_bounds.len() {
            return Err(OptError::ContextArity {
                expected: self.context_bounds.len(),
                got: context.len(),
            });
        }
        Ok(())
    }
}

/// The optimizer a spec asks for, on `problem`, seeded with `seed`.
///
/// - `random`: [`RandomSearch`] (`init` ignored).
/// - `bo`: [`Bo`]; needs one objective.
/// - `cbo`: [`Cbo`]; needs one objective (contexts may be empty, then it is BO).
/// - `parego`: [`Parego`]; needs two or more objectives.
/// - `ehvi`: [`Ehvi`]; needs two or three objectives.
pub fn build(
    spec: &OptimizerSpec,
    problem: Problem,
    seed: u64,
) -> Result<Box<dyn Optimizer>, OptError> {
    validate(&problem)?;
    Ok(match spec.kind {
        OptimizerKind::Random => Box::new(RandomSearch::new(problem, seed)),
        OptimizerKind::Bo => Box::new(Bo::new(spec, problem, seed)?),
        OptimizerKind::Cbo => Box::new(Cbo::new(spec, problem, seed)?),
        OptimizerKind::Parego => Box::new(Parego::new(spec, problem, seed)?),
        OptimizerKind::Ehvi => Box::new(Ehvi::new(spec, problem, seed)?),
    })
}

/// Problem sanity checks shared by every optimizer.
pub(crate) fn validate(problem: &Problem) -> Result<(), OptError> {
    let bad_box = problem
        .bounds
        .iter()
        .chain(&problem.context_bounds)
        .any(|&(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo < hi));
    if bad_box || problem.bounds.is_empty() {
        return Err(OptError::InvalidProblem(
            "bounds must be finite with lo < hi, and at least one parameter".into(),
        ));
    }
    let bad_constraint = problem.constraints.iter().any(|c| {
        c.coefficients.len() != problem.bounds.len()
            || !c.rhs.is_finite()
            || c.coefficients.iter().any(|a| !a.is_finite())
    });
    if bad_constraint {
        return Err(OptError::InvalidProblem(
            "each constraint needs one finite coefficient per parameter and a finite bound".into(),
        ));
    }
    if problem.senses.is_empty() {
        return Err(OptError::InvalidProblem("no objective".into()));
    }
    Ok(())
}

/// An [`OptimizerSpec`] with the language's defaults ([`OptimizerSpec::defaults`]) and the
/// given budget, for library users and tests.
pub fn default_spec(kind: OptimizerKind, init: usize, iterations: usize) -> OptimizerSpec {
    OptimizerSpec {
        init,
        iterations,
        ..OptimizerSpec::defaults(kind)
    }
}

/// [`run_loop`] in batches of `q` ([`Optimizer::ask_batch`]): each batch is evaluated, then
/// told in order. Returns everything told.
pub fn run_batch_loop(
    optimizer: &mut dyn Optimizer,
    trials: usize,
    q: usize,
    mut objective: impl FnMut(&[f64]) -> Option<Vec<f64>>,
) -> Result<Vec<Observation>, OptError> {
    let mut done = 0;
    while done < trials {
        let size = q.max(1).min(optimizer.batch_limit()).min(trials - done);
        let points = optimizer.ask_batch(&vec![Vec::new(); size])?;
        if points.is_empty() {
            return Err(OptError::InvalidProblem(
                "ask_batch proposed nothing".into(),
            ));
        }
        for x in points {
            let outcome = match objective(&x) {
                Some(v) if v.iter().all(|f| f.is_finite()) => Outcome::Values(v),
                _ => Outcome::Failed,
            };
            optimizer.tell(Observation {
                x,
                context: Vec::new(),
                outcome,
            });
            done += 1;
        }
    }
    Ok(optimizer.observations().to_vec())
}

/// Runs the ask/tell loop `trials` times on a context-free single- or multi-objective
/// function (failures as `None`), returning everything told. A convenience for examples,
/// tests and benches.
pub fn run_loop(
    optimizer: &mut dyn Optimizer,
    trials: usize,
    objective: impl FnMut(&[f64]) -> Option<Vec<f64>>,
) -> Result<Vec<Observation>, OptError> {
    // One point per ask: point 0 of a batch is the plain ask.
    run_batch_loop(optimizer, trials, 1, objective)
}
