//! The simulated hexapod microrobot on rapier3d (paper §III, design.md §3).
//!
//! | file | owns |
//! |---|---|
//! | [`robot`] | model constants ([`RobotModel`], each with its reason) and the multibody |
//! | [`terrain`] | ground, incline (gravity rotated; uphill = +x), maze walls |
//! | [`world`] | the rapier world: build, settle, clone, step, motor work |
//! | [`metrics`] | trial metrics in real-robot units (table there), trajectories |
//! | [`trial`] | [`Hexapod`] (settled world cloned per trial), [`simulate`], [`simulate_sequence`] |
//! | [`profile`] | a hand-written walking profile (CPG-free checks) |
//! | [`evaluator`] | [`HexapodEvaluator`], the `eval::Evaluator` of the built-in robot |
//!
//! # The model and why
//!
//! ×100 scale, 7 bodies: the chassis is a free multibody root, each leg one body on one
//! multibody joint (22 DOFs in all) driven by rapier's implicit force-based motors
//! (`set_motor`, set-points rate-limited 3 m/s extending / 10 m/s retracting). Besides the
//! vertical and horizontal prismatic DOFs, the front and back legs have a passive lateral
//! spring (2e4 N/m, 2e3 N·s/m, implicit in rapier's mass matrix, so it costs no constraint).
//! It is what makes turning physical: a yawing body needs its stance feet to move sideways
//! by `x_hip × Δyaw`; without the spring the only way is foot slip, which rapier resolves
//! differently at each dt. Measured (4 Hz tripod, amp_l 0.5 / amp_r 1, 5-s heading at dt
//! 1/240, 1/480, 1/960; 2 substeps): 60.6°, 56.1°, 61.7° without the spring (8% and 10%
//! apart; an earlier version of this model without it, 31.7°, 43.8°, 40.4°); 95.1°, 94.6°,
//! 97.8° with it (0.6% and 3.4%). It costs about a quarter more per step.
//!
//! Stepping: dt 1/240 s, 2 solver substeps ([`Stepping::default`]). Cost is dominated by
//! rapier's multibody mass matrix and per-constraint LU solves (≈ 65% of a step), which scale
//! with DOFs and constraints, not substeps; so joints have no limit constraints (set-points
//! never leave [0, travel]) and the lateral spring is passive.
//!
//! A trial starts from a settled robot (legs ramped to full extension over 0.3 s, held 0.3 s:
//! extending at the rate limit from rest would launch the body) and the CPG warmed up on its
//! limit cycle; set-points are the CPG's commands sampled at each step's start.
//! Determinism: single-threaded rapier, no randomness; the same inputs give bit-identical
//! metrics (tests/sim_robot.rs pins a snapshot).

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
