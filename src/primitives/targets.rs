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
/// Local perturbation rounds after sampling, and perturbations per round.
const TARGET_REFINE_ROUNDS: usize = 50;
const TARGET_PERTURBATIONS: usize = 8;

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
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TargetSolution {
    pub theta: Vec<f64>,
    pub predicted: Point2,
    /// `|g(θ) − target|` under the model's mean (mm).
    pub predicted_error_mm: f64,
}

/// Minimises `|(dx, dy)(θ) − target|` under the model's mean: the best of 2,000 uniform
/// samples (one batched prediction), then 50 rounds of 8 Gaussian perturbations of the best
/// (shrinking from 10% to 0.5% of each parameter's range). Deterministic for a seed.
pub fn solve_target<M: PrimitiveModel + ?Sized>(
    model: &M,
    target: Point2,
    seed: u64,
) -> Result<TargetSolution, PlanError> {
    let bounds = checked_bounds(model)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let samples: Vec<Vec<f64>> = (0..TARGET_SAMPLES)
        .map(|_| uniform_theta(&mut rng, &bounds))
        .collect();
    let mut best: Option<TargetSolution> = None;
    let consider = |thetas: Vec<Vec<f64>>, best: &mut Option<TargetSolution>| {
        let predictions = model.predict_batch(&thetas);
        for (theta, p) in thetas.into_iter().zip(predictions) {
            let error = (p.dx - target.x).hypot(p.dy - target.y);
            if error.is_finite() && best.as_ref().is_none_or(|b| error < b.predicted_error_mm) {
                *best = Some(TargetSolution {
                    theta,
                    predicted: Point2 { x: p.dx, y: p.dy },
                    predicted_error_mm: error,
                });
            }
        }
    };
    consider(samples, &mut best);
    if best.is_none() {
        return Err(PlanError::NonFiniteModel {
            tried: TARGET_SAMPLES,
        });
    }
    for round in 0..TARGET_REFINE_ROUNDS {
        let fraction = 0.1 - 0.095 * round as f64 / TARGET_REFINE_ROUNDS as f64;
        let Some(centre) = best.as_ref().map(|b| b.theta.clone()) else {
            break;
        };
        let trials: Vec<Vec<f64>> = (0..TARGET_PERTURBATIONS)
            .map(|_| {
                centre
                    .iter()
                    .zip(&bounds)
                    .map(|(&v, &(lo, hi))| {
                        let z: f64 = rng.sample(StandardNormal);
                        (v + z * fraction * (hi - lo)).clamp(lo, hi)
                    })
                    .collect()
            })
            .collect();
        consider(trials, &mut best);
    }
    best.ok_or(PlanError::NonFiniteModel {
        tried: TARGET_SAMPLES,
    })
}

/// The convex hull of `points` (Andrew's monotone chain), counter-clockwise, without repeated
/// or collinear points; fewer than three distinct points give what there is. Non-finite points
/// are ignored.
pub fn convex_hull(points: &[Point2]) -> Vec<Point2> {
    let mut pts: Vec<Point2> = points
        .iter()
        .copied()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross =
        |o: Point2, a: Point2, b: Point2| (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
    let mut hull: Vec<Point2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Whether `p` lies inside or on the counter-clockwise convex polygon `hull` (three or more
/// points; a smaller hull contains nothing).
pub fn inside_hull(hull: &[Point2], p: Point2) -> bool {
    if hull.len() < 3 {
        return false;
    }
    (0..hull.len()).all(|i| {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x) >= -1e-9
    })
}

/// Indices of the `targets` within the convex hull of the displacements `(dx, dy)` seen in
/// `data`: the targets one primitive is known to reach (paper Fig. 11 compares g and cBO
/// over those).
pub fn reachable_targets(data: &super::PrimitiveData, targets: &[Point2]) -> Vec<usize> {
    let seen: Vec<Point2> = data
        .dx
        .iter()
        .zip(&data.dy)
        .map(|(&x, &y)| Point2 { x, y })
        .collect();
    let hull = convex_hull(&seen);
    (0..targets.len())
        .filter(|&i| inside_hull(&hull, targets[i]))
        .collect()
}
