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
//! | [`convergence`] | the step-size convergence cases and tolerances (issue 11) |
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
//! Collision groups: robot colliders only meet terrain colliders. The feet hang 1 cm (sim)
//! outside the chassis walls, inside rapier's 2 cm prediction distance, so every foot had a
//! speculative contact with the chassis each step, and foot–foot pairs were tested too;
//! filtering them cuts about 8 % of a trial's CPU time (results change in the chaotic way
//! described below, not systematically).
//!
//! # Step-size convergence (issue 11; not yet achieved)
//!
//! `cargo run --release --example convergence` prints the full table of
//! [`convergence::full_cases`] (every gait at the box corners, centre and best points) at the
//! model's step against a quarter of it. Findings so far (1-s trials):
//!
//! - At dt 1/240 × 2, 54 of 58 cases fail; at 1/480 most still do. The error falls roughly
//!   linearly with dt and nothing tried changes its order.
//! - The CPG's RK4 grid is not the cause: with a 1-ms CPG step instead of 5 ms every metric
//!   was bit-identical at 1/240 (the CPG's output is a smooth function of time, evaluated
//!   exactly at each step whatever dt is).
//! - Sampling the set-points at the step's end instead of its start (the implicit motor
//!   targets the end-of-step position) moved the errors but did not shrink them.
//! - Solver iterations are not the cause: 4 or 10 internal PGS iterations, 4 stabilisation
//!   iterations, stiffer or less damped contacts, warm-start off: all within the same error.
//! - Fast strokes are part of it: slowing the rates (retract 3 m/s, extend 2 m/s instead of
//!   10 / 3) cut four-two's worst error at 1/480 from 5.3× to 1.2× its tolerance (its swing
//!   at 53 rad/s is 20 ms, and a 10 m/s retract of the 0.6-mm travel takes 6 ms).
//! - dy and heading of the symmetric gaits are chaotic in the parameters: shifting freq by
//!   0.01 rad/s (0.02 %) at the 1/1920 reference moves the tripod's dy by 0.34 mm and the
//!   turning tripod's heading by 0.5°, as much as halving dt does. A pointwise 0.2-mm / 2°
//!   criterion cannot hold for them at any step until the model is made less sensitive (or
//!   the criterion compares averages over neighbouring points or longer trials).
//!
//! A trial starts from a settled robot (legs ramped to full extension over 0.3 s, held 0.3 s:
//! extending at the rate limit from rest would launch the body) and the CPG warmed up on its
//! limit cycle; set-points are the CPG's commands sampled at each step's start.
//! Determinism: single-threaded rapier, no randomness; the same inputs give bit-identical
//! metrics (tests/sim_robot.rs pins a snapshot).

pub mod convergence;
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
