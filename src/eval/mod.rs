//! The evaluator contract: parameters (+ context) in, trial metrics out.
//!
//! The built-in hexapod simulation, external commands (docs/evaluator-protocol.md) and
//! benchmark functions all implement [`Evaluator`]. A failure is a typed [`TrialFailure`],
//! never a panic and never a NaN metric.

pub mod benchmarks;
pub mod command;

pub use benchmarks::BenchmarkEvaluator;
pub use command::CommandEvaluator;

use std::collections::BTreeMap;

/// Values by name, in the spec's display units.
pub type Values = BTreeMap<String, f64>;

/// One trial to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialInput {
    /// Trial index within its study and repeat, from 0.
    pub trial: usize,
    /// Parameter values in display units (as logged).
    pub params: Values,
    /// Context values in display units (as logged); empty without a context.
    pub context: Values,
}

/// A finished trial's metrics (display units; the hexapod's are documented in `sim`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TrialOutput {
    pub metrics: Values,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrialFailure {
    #[error("metric '{metric}' is not finite")]
    NonFinite { metric: String },
    #[error("the robot fell")]
    Fell,
    #[error("the simulation diverged: {0}")]
    Diverged(String),
    #[error("the evaluator crashed: {0}")]
    Crashed(String),
    #[error("the evaluator timed out after {seconds} s")]
    Timeout { seconds: f64 },
    #[error("the evaluator replied with a malformed line: {0}")]
    Malformed(String),
    #[error("reply too long: the evaluator's reply line exceeds {limit} bytes")]
    ReplyTooLong { limit: usize },
    #[error("the evaluator reported an error: {0}")]
    Reported(String),
    #[error("the evaluator did not report metric '{metric}'")]
    MissingMetric { metric: String },
    #[error("i/o with the evaluator failed: {0}")]
    Io(String),
}

/// Something that runs trials. One instance per study, repeat and batch position; `&mut self`
/// so it may keep a process, a settled simulation world or a connection between trials.
pub trait Evaluator: Send {
    fn evaluate(&mut self, input: &TrialInput) -> Result<TrialOutput, TrialFailure>;
}
