//! The simulated hexapod microrobot on rapier3d (paper §III, design.md §3).
//!
//! | file | owns |
//! |---|---|
//! | [`robot`] | model constants ([`RobotModel`]) and the multibody |
//! | [`terrain`] | ground, incline, maze walls |
//! | [`world`] | the rapier world: build, settle, clone, step, motor work |
//! | [`metrics`] | trial metrics in real-robot units, trajectories |
//! | [`trial`] | trial and sequence runners ([`simulate`], [`simulate_sequence`]) |
//! | [`profile`] | a hand-written walking profile (tests, CPG-free checks) |
//! | [`evaluator`] | [`HexapodEvaluator`], the `eval::Evaluator` of the built-in robot |

pub mod evaluator;
pub mod metrics;
pub mod profile;
pub mod robot;
pub mod terrain;
pub mod trial;
pub mod world;

pub use evaluator::HexapodEvaluator;
pub use metrics::{Metrics, PoseSample};
pub use robot::RobotModel;
pub use terrain::TerrainSetup;
pub use trial::{
    cpg_config, simulate, simulate_controller, simulate_controller_sequence, simulate_sequence,
    CpgController, Hexapod, SequenceResult, TrialResult, TrialSetup,
};
pub use world::{Controller, LegSetpoint, Stepping, World};

/// Why a simulation could not be built or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("unknown robot override '{0}' (known: {known})", known = robot::OVERRIDE_NAMES.join(", "))]
    UnknownOverride(String),
    #[error("robot override '{name}' = {value} is not a finite non-negative number")]
    BadOverride { name: String, value: f64 },
    #[error("time step {0} s is not in (0, 0.02]")]
    BadStepping(f64),
    #[error("incline {0} rad is not in (-90°, 90°)")]
    BadSlope(f64),
    #[error("unknown robot model '{0}' (built in: hexapod)")]
    UnknownModel(String),
    #[error("the hexapod has no parameter '{0}' (known: freq, phase, amp_l, amp_r, amp, free-gait leg phases)")]
    UnknownParam(String),
    #[error("the hexapod has no context '{0}' (known: slope, target, target_x, target_y)")]
    UnknownContext(String),
    #[error("trial length {0} s is not a positive number")]
    BadTrialLength(f64),
    #[error("building the robot failed: {0}")]
    Build(&'static str),
    #[error("the simulation diverged: {0}")]
    Diverged(String),
}
