//! The validated experiment IR (`Spec`): what `check` produces and every later stage reads.
//!
//! Everything here is typed and resolved: units are converted to the canonical unit of their
//! dimension (angles in radians, lengths in millimetres at real robot scale, time in seconds,
//! speeds in cm/s), names are resolved, ranges are non-empty. Values the user sees in logs and
//! figures keep the spec's own unit via [`Unit`], so `display = canonical / unit.scale()`.
//!
//! No spans live here: diagnostics are the checker's business; a `Spec` is known-good.
//!
//! The keywords that name these values (`bo`, `ei`, `sobol`, `learning_curve`, ...) and the
//! defaults live in one place, `spec::vocab`: `OptimizerKind::from_keyword("bo")`,
//! `FigureKind::LearningCurve.keyword()`, `OptimizerSpec::defaults(kind)`, [`defaults`].

mod vocab;

pub use vocab::{builtin_gaits, defaults, COMPARE_BASELINES};

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A checked `.flik` file: one or more experiments, in file order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spec {
    pub experiments: Vec<Experiment>,
}

/// One `experiment NAME { ... }` block, validated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Experiment {
    pub name: String,
    /// Who evaluates a trial.
    pub evaluator: EvaluatorSpec,
    /// The gait(s). More than one only through `gait each [...]`: one study per gait.
    pub gaits: Vec<Gait>,
    pub params: Vec<Param>,
    /// Context dimensions (cBO only). Empty for plain optimisation.
    pub context: Option<ContextSpec>,
    /// Linear inequality constraints over parameters, `sum(coef_i * param_i) <= rhs`
    /// in the parameters' display units.
    pub constraints: Vec<LinearConstraint>,
    /// Objectives in spec order (one for bo/cbo/random, two or more for parego).
    pub objectives: Vec<Objective>,
    pub optimizer: OptimizerSpec,
    /// Simulated trial length in seconds (built-in hexapod only).
    pub trial_seconds: f64,
    pub repeat: usize,
    pub seed: u64,
    /// `compare bo at slope = 12 deg`: extra baseline runs at a fixed context.
    pub compare: Vec<Compare>,
    /// `data from "curve.flik"`: reuse another experiment's trials.
    pub reuse: Option<Reuse>,
    /// Maze planning with learned motor primitives (paper §V, §VI-G).
    pub plan: Option<MazePlan>,
    pub figures: Vec<FigureSpec>,
    pub on_failure: FailurePolicy,
    /// Per-trial timeout for external evaluators, seconds.
    pub timeout_seconds: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum EvaluatorSpec {
    /// The built-in simulated microrobot.
    Hexapod(RobotSpec),
    /// `evaluator command "CMD"`: JSON lines over stdin/stdout (docs/evaluator-protocol.md).
    Command { command: String },
    /// `evaluator benchmark branin`: built-in test functions for checking optimizers.
    Benchmark(Benchmark),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Benchmark {
    Branin,
    Hartmann6,
    Zdt1,
    Hartmann3,
    Ackley,
    Rosenbrock,
    StyblinskiTang,
    Zdt2,
    Zdt3,
    BraninCurrin,
    Dtlz2,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotSpec {
    /// Model name; only `hexapod` is built in.
    pub model: String,
    pub terrain: Terrain,
    /// `robot hexapod { friction = 0.6, ... }`: named overrides of model constants,
    /// canonical units.
    pub overrides: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Terrain {
    Flat,
    /// An incline; the angle (radians) is fixed or taken from a context dimension.
    Incline(Quantity),
    Maze(Maze),
}

/// A number fixed in the spec, or the name of a context dimension supplying it per trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Quantity {
    Fixed(f64),
    Context(String),
}

/// A maze at real robot scale (mm), in the world frame; the robot starts at `start`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Maze {
    pub walls: Vec<Segment>,
    pub start: Pose2,
    pub goal: Goal,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Point2 {
    pub x: f64,
    pub y: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    pub a: Point2,
    pub b: Point2,
}

/// Planar pose: position (mm) and heading (radians, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Goal {
    pub center: Point2,
    pub radius: f64,
}

/// Legs in the original code's order.
pub const LEG_NAMES: [&str; 6] = [
    "front_left",
    "mid_left",
    "back_left",
    "back_right",
    "mid_right",
    "front_right",
];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Gait {
    /// A phase-bias table (radians per leg, leg order as [`LEG_NAMES`]); built-in or declared.
    Table { name: String, phases: [f64; 6] },
    /// A free gait: each leg's phase is the named parameter (radians).
    Free {
        name: String,
        phase_params: [String; 6],
    },
}

impl Gait {
    pub fn name(&self) -> &str {
        match self {
            Gait::Table { name, .. } | Gait::Free { name, .. } => name,
        }
    }
}

/// Units the language knows. `scale()` converts a display value to the canonical unit of its
/// dimension (rad, mm, s, rad/s, cm/s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Unit {
    None,
    Rad,
    Deg,
    Second,
    Millisecond,
    Hertz,
    RadPerSecond,
    Millimetre,
    Centimetre,
    CentimetrePerSecond,
    MillimetrePerSecond,
}

impl Unit {
    /// Factor from this unit to its dimension's canonical unit.
    pub fn scale(self) -> f64 {
        match self {
            Unit::None | Unit::Rad | Unit::Second | Unit::RadPerSecond | Unit::Millimetre => 1.0,
            Unit::Deg => std::f64::consts::PI / 180.0,
            Unit::Millisecond => 1e-3,
            Unit::Hertz => 2.0 * std::f64::consts::PI,
            Unit::Centimetre => 10.0,
            Unit::CentimetrePerSecond => 1.0,
            Unit::MillimetrePerSecond => 0.1,
        }
    }
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::None => "",
            Unit::Rad => "rad",
            Unit::Deg => "deg",
            Unit::Second => "s",
            Unit::Millisecond => "ms",
            Unit::Hertz => "Hz",
            Unit::RadPerSecond => "rad/s",
            Unit::Millimetre => "mm",
            Unit::Centimetre => "cm",
            Unit::CentimetrePerSecond => "cm/s",
            Unit::MillimetrePerSecond => "mm/s",
        }
    }
}

/// `param NAME in [lo, hi]`. Bounds are in the display unit (what the optimizer and the
/// log see); evaluators receive `value * unit.scale()`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Param {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    pub unit: Unit,
}

/// The context space of a contextual experiment. A context point is one value per dimension,
/// display units, dimension order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContextSpec {
    pub dims: Vec<ContextDim>,
    /// Points the optimizer trains on, visited in order, cycling.
    pub train: Vec<Vec<f64>>,
    /// Points the trained policy is evaluated at (generalisation figure).
    pub test: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContextDim {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    pub unit: Unit,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearConstraint {
    /// (parameter index, coefficient)
    pub terms: Vec<(usize, f64)>,
    pub rhs: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sense {
    Maximize,
    Minimize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Objective {
    pub sense: Sense,
    pub expr: Expr,
    /// The expression as written, normalised (for logs and figure labels).
    pub text: String,
}

/// Arithmetic over trial metrics and context values (display units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Expr {
    Num(f64),
    /// A metric name, or a context dimension name.
    Var(String),
    Neg(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    Call(Func, Box<Expr>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Func {
    Abs,
    Sqrt,
}

impl Expr {
    /// Evaluates with `lookup` resolving names; `None` when a name is unknown.
    pub fn eval(&self, lookup: &dyn Fn(&str) -> Option<f64>) -> Option<f64> {
        Some(match self {
            Expr::Num(v) => *v,
            Expr::Var(name) => lookup(name)?,
            Expr::Neg(e) => -e.eval(lookup)?,
            Expr::Bin(op, a, b) => {
                let (a, b) = (a.eval(lookup)?, b.eval(lookup)?);
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                    BinOp::Pow => a.powf(b),
                }
            }
            Expr::Call(Func::Abs, e) => e.eval(lookup)?.abs(),
            Expr::Call(Func::Sqrt, e) => e.eval(lookup)?.sqrt(),
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum OptimizerKind {
    Random,
    Bo,
    Cbo,
    Parego,
    Ehvi,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AcquisitionKind {
    Ei,
    Ucb,
    Pi,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum KernelKind {
    Matern52,
    Se,
}

/// What ParEGO models (`optimizer parego { model = … }`): one GP per objective with the
/// scalarisation applied to their predictions (`opt::scalarised`, the language's default for
/// `parego`), or one GP of the scalarised values (Knowles 2006).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParegoModel {
    Scalarised,
    Composite,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum InitialDesign {
    Sobol,
    Lhs,
    Random,
}

/// `optimizer KIND { ... }` with every option resolved to its default when not given.
/// Trials per repeat = `init + iterations` (random: `iterations`, `init` = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizerSpec {
    pub kind: OptimizerKind,
    pub init: usize,
    pub iterations: usize,
    pub acquisition: AcquisitionKind,
    pub kernel: KernelKind,
    pub design: InitialDesign,
    /// ParEGO's augmented-Tchebycheff weight.
    pub rho: f64,
    /// UCB's exploration weight.
    pub beta: f64,
    /// Random candidates scored per acquisition maximisation.
    pub candidates: usize,
    /// `batch = q`: points proposed together and evaluated concurrently (1: sequential).
    /// Left out of the JSON when 1, so specs without it keep their fingerprint.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub batch: usize,
    /// ParEGO's model: `Composite` for `parego` unless the spec says otherwise, `Scalarised`
    /// (and unused) for the other optimizers. Left out of the JSON when `Scalarised`, which is
    /// what a spec resolved before the option existed meant: other optimizers' fingerprints
    /// are unchanged, and a ParEGO run started before it is not resumed with the new model.
    #[serde(default = "scalarised", skip_serializing_if = "is_scalarised")]
    pub model: ParegoModel,
}

fn scalarised() -> ParegoModel {
    ParegoModel::Scalarised
}

fn is_scalarised(m: &ParegoModel) -> bool {
    *m == ParegoModel::Scalarised
}

fn one() -> usize {
    1
}

fn is_one(v: &usize) -> bool {
    *v == 1
}

impl OptimizerSpec {
    pub fn trials(&self) -> usize {
        self.init + self.iterations
    }
}

/// `compare bo at slope = 12 deg`: run `optimizer` (with the experiment's budget) at the fixed
/// context point, and continue the contextual optimizer at that point for comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Compare {
    pub optimizer: OptimizerKind,
    /// Display units, one per context dimension.
    pub at: Vec<f64>,
}

/// `data from "curve.flik"`: the trials of another experiment (its `trials.jsonl` in its
/// default output folder, or a run of it when none exists).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reuse {
    /// Path as written, relative to the spec file's folder.
    pub path: String,
    /// Experiment name inside that file (its only one when not given).
    pub experiment: Option<String>,
}

/// Former name of [`MazePlan`], kept so callers can move at their pace.
pub type PlanSpec = MazePlan;

/// `plan { steps = 4, candidates = 10000 }`: chain learned primitives through the maze (not
/// to be confused with `run::plan`, the study schedule, or `primitives::plan`, the path).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MazePlan {
    pub steps: usize,
    pub candidates: usize,
    /// Targets grid for the accuracy map: displacements (mm) per axis.
    pub grid: usize,
    /// Acceptable probability that the open-loop plan touches a wall (the risk-aware
    /// planner's chance constraint), in (0, 1).
    pub risk: f64,
    /// Extra simulator executions of the chosen plan added to g's data before replanning
    /// (`plan { refine = k }`; 0: none).
    pub refine: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FigureKind {
    LearningCurve,
    ParetoFront,
    ContextGeneralisation,
    CompareCurve,
    AccuracyMap,
    MazePath,
    CpgTrace,
    GaitPattern,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stat {
    Median,
    Mean,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FigureSpec {
    pub kind: FigureKind,
    pub stat: Stat,
    /// Percentile band as a central coverage, e.g. 0.65 for `band = p65`.
    pub band: f64,
}

/// What happens after a failed trial. Failed trials are always logged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FailurePolicy {
    /// The optimizer never proposes the point again and it is left out of the model.
    Skip,
    /// The optimizer sees the worst value seen so far (minus a margin) instead.
    Penalize,
    /// The study stops at the first failure.
    Abort,
}
