//! Accuracy-map helpers (paper §VI-G, Fig. "pathing1"): a grid of target displacements and
//! the parameters the primitive model predicts reach each one.

use super::planner::{checked_bounds, uniform_theta};
use super::{PlanError, PrimitiveModel};
use crate::spec::Point2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Random samples before refinement in [`solve_target`].
const TARGET_SAMPLES: usize = 2000;
/// Local perturbation rounds after sampling.
const TARGET_REFINE_ROUNDS: usize = 300;

/// An `n × n` grid of targets (mm, robot start frame) over the front half-plane:
/// `x` in `[0, extent_mm]`, `y` in `[−extent_mm, extent_mm]`, row-major with `y` outer
/// (ascending) and `x` inner (ascending). `n == 1` gives the single point `(extent_mm, 0)`.
pub fn target_grid(extent_mm: f64, n: usize) -> Vec<Point2> {
    if n == 0 || !extent_mm.is_finite() {
        return Vec::new();
    }
    if n == 1 {
        return vec![Point2 {
            x: extent_mm,
            y: 0.0,
        }];
    }
    let step = 1.0 / (n - 1) as f64;
    let mut points = Vec::with_capacity(n * n);
    for iy in 0..n {
        let y = -extent_mm + 2.0 * extent_mm * iy as f64 * step;
        for ix in 0..n {
            let x = extent_mm * ix as f64 * step;
            points.push(Point2 { x, y });
        }
    }
    points
}

/// Parameters the model predicts reach a target, and how close.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetSolution {
    pub theta: Vec<f64>,
    pub predicted: Point2,
    /// `|g(θ) − target|` under the model's mean (mm).
    pub predicted_error_mm: f64,
}

/// Minimises `|(dx, dy)(θ) − target|` under the model's mean: the best of 2,000 uniform
/// samples, then 300 Gaussian perturbation rounds shrinking from 10% to 0.5% of each
/// parameter's range. Deterministic for a seed.
pub fn solve_target<M: PrimitiveModel + ?Sized>(
    model: &M,
    target: Point2,
    seed: u64,
) -> Result<TargetSolution, PlanError> {
    let bounds = checked_bounds(model)?;
    let error = |theta: &[f64]| -> Option<(f64, Point2)> {
        let p = model.predict(theta);
        let e = (p.dx - target.x).hypot(p.dy - target.y);
        e.is_finite().then_some((e, Point2 { x: p.dx, y: p.dy }))
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut best: Option<(Vec<f64>, f64, Point2)> = None;
    for _ in 0..TARGET_SAMPLES {
        let theta = uniform_theta(&mut rng, &bounds);
        if let Some((e, p)) = error(&theta) {
            if best.as_ref().is_none_or(|b| e < b.1) {
                best = Some((theta, e, p));
            }
        }
    }
    let Some((mut theta, mut err, mut predicted)) = best else {
        return Err(PlanError::NonFiniteModel {
            tried: TARGET_SAMPLES,
        });
    };
    for round in 0..TARGET_REFINE_ROUNDS {
        let fraction = 0.1 - 0.095 * round as f64 / TARGET_REFINE_ROUNDS as f64;
        let trial: Vec<f64> = theta
            .iter()
            .zip(&bounds)
            .map(|(&v, &(lo, hi))| {
                let z: f64 = rng.sample(StandardNormal);
                (v + z * fraction * (hi - lo)).clamp(lo, hi)
            })
            .collect();
        if let Some((e, p)) = error(&trial) {
            if e < err {
                theta = trial;
                err = e;
                predicted = p;
            }
        }
    }
    Ok(TargetSolution {
        theta,
        predicted,
        predicted_error_mm: err,
    })
}
