//! Learned motor primitives and maze planning (paper §V, §VI-F/G; design.md §5).
//!
//! A primitive is one trial's worth of walking with parameters θ (display units, as logged).
//! Its model `g: θ → (dx, dy, dheading)` predicts the displacement in the robot's frame at the
//! step's start, with variances. This module owns:
//! - [`PrimitiveModel`], the model trait the planner needs (a GP fit in [`LearnedPrimitives`],
//!   a hand-made [`SyntheticPrimitives`] for tests and maze design);
//! - [`PrimitiveData`], the training set taken from a curve experiment's trials;
//! - pose composition and uncertainty propagation ([`compose`], [`chain`]);
//! - the wall clearance check ([`path_clear`]);
//! - the random-shooting maze planner ([`plan`]);
//! - the accuracy-map helpers ([`target_grid`], [`solve_target`]).

mod calibration;
mod data;
mod field;
mod geometry;
mod learned;
mod planner;
mod refine;
mod risk;
mod synthetic;
mod targets;

pub use calibration::{
    calibration, cross_validated, cross_validated_with, outcomes, Calibration, OutputCalibration,
    PositionCalibration, StepOutcome, ONE_SD, TWO_SD,
};
pub use data::{DataError, MetricNames, PrimitiveData, PrimitiveTrial};
pub use geometry::{
    arc_sagitta, chain, compose, path_clear, point_segment_distance, position_sd, propagate,
    segment_distance, segments_intersect, step_arc, PoseCov, PredictedChain,
};
pub use learned::{LearnedPrimitives, PrimitiveFitError};
pub use planner::{plan, plan_with, Plan, PlanError, PlanOptions};
pub use refine::{plan_refined, relative_step, RefineError, Refined};
pub use risk::{plan_risk_aware, RiskOptions, RiskPlan};
pub use synthetic::SyntheticPrimitives;
pub use targets::{
    convex_hull, inside_hull, reachable_targets, solve_target, target_grid, TargetSolution,
};

/// The robot's footprint radius at real scale (mm): half the diagonal of its 13 mm × 9.6 mm
/// body, `sqrt(13² + 9.6²) / 2 ≈ 8.08 mm`. A disc of this radius covers the body at any
/// heading, so keeping the body centre this far from every wall keeps the body off it.
pub const FOOTPRINT_RADIUS_MM: f64 = 8.08;

/// One predicted primitive step: displacement and heading change in the robot's frame at the
/// step's start (mm, mm, rad), with the model's predictive variances (mm², mm², rad²).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct StepPrediction {
    pub dx: f64,
    pub dy: f64,
    pub dheading: f64,
    pub var_dx: f64,
    pub var_dy: f64,
    pub var_dheading: f64,
}

impl StepPrediction {
    /// All six numbers finite and the variances non-negative.
    pub fn is_valid(&self) -> bool {
        [self.dx, self.dy, self.dheading]
            .iter()
            .all(|v| v.is_finite())
            && [self.var_dx, self.var_dy, self.var_dheading]
                .iter()
                .all(|v| v.is_finite() && *v >= 0.0)
    }
}

/// What the planner needs from a primitive model. `Sync` so candidates can be scored in
/// parallel.
pub trait PrimitiveModel: Sync {
    /// Number of parameters θ.
    fn dim(&self) -> usize;
    /// `(lo, hi)` per parameter, display units.
    fn bounds(&self) -> &[(f64, f64)];
    /// The predicted step for θ (`theta.len() == dim()`).
    fn predict(&self, theta: &[f64]) -> StepPrediction;
    /// [`PrimitiveModel::predict`] for many θ at once, in order; override when batching is
    /// cheaper (a GP's matrix products). Must equal mapping `predict` up to rounding and be
    /// a pure function of its input.
    fn predict_batch(&self, thetas: &[Vec<f64>]) -> Vec<StepPrediction> {
        thetas.iter().map(|t| self.predict(t)).collect()
    }
}
