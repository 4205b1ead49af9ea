//! Maximisation of a GP-derived score (an acquisition, or the posterior mean) over the
//! parameters, with optional fixed trailing coordinates (contexts) and linear constraints.
//!
//! 1. Score `candidates` points: a scrambled Sobol set over the box plus Gaussian
//!    perturbations of the incumbents (the best training points), all feasible and away from
//!    failed points, with one `predict_batch`.
//! 2. Refine the best few (`local_starts`) by trust-region gradient steps in unit-scaled
//!    coordinates. Each step solves `max hᵀu - (|h|/2Δ)|u|²` subject to the box, the
//!    box-shaped trust region `|u_i| ≤ Δ` and the linear inequalities; fixed coordinates are
//!    not variables of the QP (the same as `u_i = 0`). With no linear constraints this QP
//!    is separable and has a closed form (the normalised gradient step clipped to the box),
//!    used directly, also when contexts are fixed; with constraints, clarabel solves it.
//!    A step is accepted only if it improves the true score (then Δ grows), else Δ shrinks.
//!    Accepted points are kept exactly feasible (the step is shortened to the constraint
//!    boundary when round-off would cross it), so a proposal never violates a constraint.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use super::acquisition::Acquisition;
use super::design::{constraint_value, is_feasible, project};
use super::qp::{self, QpError, Row};
use super::{Constraint, OptError};
use crate::gp::Gp;

/// What to maximise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Score {
    /// An acquisition (maximisation convention) against the incumbent value `best`.
    Acquisition { acquisition: Acquisition, best: f64 },
    /// The posterior mean.
    Mean,
}

/// A differentiable function of the full GP input (parameters ++ fixed coordinates) to
/// maximise: a [`Score`] on one GP, or a multi-GP acquisition such as log-EHVI.
pub trait Objective: Sync {
    fn value(&self, z: &[f64]) -> f64;
    fn values(&self, zs: &[Vec<f64>]) -> Vec<f64>;
    /// Value and gradient in the full input; both finite (worst value, zero gradient where
    /// not).
    fn value_and_gradient(&self, z: &[f64]) -> (f64, Vec<f64>);
}

/// A [`Score`] on one GP.
struct GpScore<'a> {
    gp: &'a Gp,
    score: &'a Score,
}

impl Objective for GpScore<'_> {
    fn value(&self, z: &[f64]) -> f64 {
        self.score.value(self.gp, z)
    }
    fn values(&self, zs: &[Vec<f64>]) -> Vec<f64> {
        self.score.values(self.gp, zs)
    }
    fn value_and_gradient(&self, z: &[f64]) -> (f64, Vec<f64>) {
        self.score.value_and_gradient(self.gp, z)
    }
}

impl Score {
    fn value(&self, gp: &Gp, z: &[f64]) -> f64 {
        let p = gp.predict(z);
        let v = match self {
            Score::Acquisition { acquisition, best } => {
                acquisition.value(p.mean, p.variance, *best)
            }
            Score::Mean => p.mean,
        };
        finite_or_worst(v)
    }

    fn values(&self, gp: &Gp, zs: &[Vec<f64>]) -> Vec<f64> {
        gp.predict_batch(zs)
            .iter()
            .map(|p| {
                finite_or_worst(match self {
                    Score::Acquisition { acquisition, best } => {
                        acquisition.value(p.mean, p.variance, *best)
                    }
                    Score::Mean => p.mean,
                })
            })
            .collect()
    }

    fn value_and_gradient(&self, gp: &Gp, z: &[f64]) -> (f64, Vec<f64>) {
        let p = gp.predict_with_gradient(z);
        let (v, g) = match self {
            Score::Acquisition { acquisition, best } => acquisition.value_and_gradient(&p, *best),
            Score::Mean => (p.mean, p.d_mean.clone()),
        };
        if v.is_finite() && g.iter().all(|x| x.is_finite()) {
            (v, g)
        } else {
            (finite_or_worst(v), vec![0.0; z.len()])
        }
    }
}

pub(crate) fn finite_or_worst(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else if v == f64::INFINITY {
        f64::MAX
    } else {
        f64::MIN
    }
}

/// Where to search: the parameter box and constraints, plus fixed trailing coordinates.
#[derive(Debug, Clone, Copy)]
pub struct Space<'a> {
    /// Parameter bounds (the free coordinates).
    pub bounds: &'a [(f64, f64)],
    /// Linear constraints over the parameters.
    pub constraints: &'a [Constraint],
    /// Values of the fixed coordinates appended after the parameters (contexts).
    pub fixed: &'a [f64],
    /// Full points (parameters ++ fixed) never to propose again, in the GP's coordinates.
    pub avoid: &'a [Vec<f64>],
    /// Parameters of good training points, centres of local candidates.
    pub incumbents: &'a [Vec<f64>],
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaximizeConfig {
    pub candidates: usize,
    pub local_starts: usize,
    pub max_steps: usize,
}

impl Default for MaximizeConfig {
    fn default() -> Self {
        MaximizeConfig {
            candidates: 2000,
            local_starts: 5,
            max_steps: 40,
        }
    }
}

/// Closer than this (sup-norm, unit-scaled parameters) to a failed point counts as the same.
const AVOID_RADIUS: f64 = 1e-6;
const MAX_TRUST: f64 = 0.25;
const MIN_TRUST: f64 = 1e-7;

impl Space<'_> {
    fn full(&self, theta: &[f64]) -> Vec<f64> {
        let mut z = theta.to_vec();
        z.extend_from_slice(self.fixed);
        z
    }

    fn too_close_to_failure(&self, theta: &[f64]) -> bool {
        self.avoid.iter().any(|f| {
            theta
                .iter()
                .zip(f)
                .zip(self.bounds)
                .all(|((a, b), (lo, hi))| ((a - b) / (hi - lo)).abs() < AVOID_RADIUS)
                && f[theta.len()..]
                    .iter()
                    .zip(self.fixed)
                    .all(|(a, b)| (a - b).abs() <= AVOID_RADIUS * (1.0 + b.abs()))
        })
    }

    fn admissible(&self, theta: &[f64]) -> bool {
        is_feasible(theta, self.bounds, self.constraints) && !self.too_close_to_failure(theta)
    }
}

/// The best parameters found for `score` (parameters only) and their score.
pub fn maximize(
    gp: &Gp,
    score: &Score,
    space: &Space<'_>,
    config: &MaximizeConfig,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<f64>, f64), OptError> {
    maximize_objective(&GpScore { gp, score }, space, config, rng)
}

/// [`maximize`] for any [`Objective`].
pub fn maximize_objective(
    objective: &dyn Objective,
    space: &Space<'_>,
    config: &MaximizeConfig,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<f64>, f64), OptError> {
    let candidates = candidates(space, config.candidates.max(1), rng)?;
    let full: Vec<Vec<f64>> = candidates.iter().map(|t| space.full(t)).collect();
    let values = objective.values(&full);
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
    let mut best = (candidates[order[0]].clone(), values[order[0]]);
    // The local refinements are independent: they run on the threads of the caller's pool
    // and are compared in start order, so the result does not depend on the thread count.
    let refined: Vec<Result<(Vec<f64>, f64), OptError>> = order
        .par_iter()
        .take(config.local_starts)
        .map(|&i| refine(objective, space, &candidates[i], config.max_steps))
        .collect();
    for r in refined {
        let (theta, v) = r?;
        if v > best.1 {
            best = (theta, v);
        }
    }
    Ok(best)
}

/// Quasi-random plus local candidates, all admissible.
fn candidates(
    space: &Space<'_>,
    count: usize,
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Vec<f64>>, OptError> {
    let dims = space.bounds.len();
    let local = if space.incumbents.is_empty() {
        0
    } else {
        count / 5
    };
    let global = count - local;
    let sobol_seed: u32 = rng.random();
    let to_box = |u: f64, (lo, hi): (f64, f64)| (lo + u * (hi - lo)).clamp(lo, hi);
    // The Sobol points are a function of their index alone: made and checked on the caller's
    // pool, kept in index order. Past what the sequence covers, uniform draws from `rng`.
    let sobol = if dims <= 256 { global.min(1 << 16) } else { 0 };
    let mut out: Vec<Vec<f64>> = (0..sobol)
        .into_par_iter()
        .map(|i| {
            (0..dims)
                .map(|d| {
                    to_box(
                        f64::from(sobol_burley::sample(i as u32, d as u32, sobol_seed)),
                        space.bounds[d],
                    )
                })
                .collect::<Vec<f64>>()
        })
        .filter(|theta| space.admissible(theta))
        .collect();
    for _ in sobol..global {
        let theta: Vec<f64> = (0..dims)
            .map(|d| to_box(rng.random::<f64>(), space.bounds[d]))
            .collect();
        if space.admissible(&theta) {
            out.push(theta);
        }
    }
    for k in 0..local {
        let centre = &space.incumbents[k % space.incumbents.len()];
        // Scales from 10% down to 0.1% of the range, so both basins and fine detail are seen.
        let scale = [0.1, 0.01, 0.001][k % 3];
        let theta: Vec<f64> = centre
            .iter()
            .zip(space.bounds)
            .map(|(&c, &(lo, hi))| {
                let n: f64 = StandardNormal.sample(rng);
                (c + n * scale * (hi - lo)).clamp(lo, hi)
            })
            .collect();
        if space.admissible(&theta) {
            out.push(theta);
        }
    }
    if out.is_empty() {
        // Rejection found nothing: project a few samples onto the feasible set (this is also
        // where an empty feasible set is detected and reported).
        for _ in 0..16 {
            let raw: Vec<f64> = space
                .bounds
                .iter()
                .map(|&b| to_box(rng.random::<f64>(), b))
                .collect();
            let theta = project(&raw, space.bounds, space.constraints)?;
            if space.admissible(&theta) {
                out.push(theta);
            }
        }
    }
    if out.is_empty() {
        return Err(OptError::Infeasible);
    }
    Ok(out)
}

/// Trust-region ascent from an admissible `start`.
fn refine(
    objective: &dyn Objective,
    space: &Space<'_>,
    start: &[f64],
    max_steps: usize,
) -> Result<(Vec<f64>, f64), OptError> {
    let dims = space.bounds.len();
    let ranges: Vec<f64> = space.bounds.iter().map(|(lo, hi)| hi - lo).collect();
    let use_qp = !space.constraints.is_empty();
    let mut theta = start.to_vec();
    let (mut value, mut gradient) = objective.value_and_gradient(&space.full(&theta));
    let mut trust = 0.05;
    for _ in 0..max_steps {
        if trust < MIN_TRUST {
            break;
        }
        // Gradient in unit-scaled parameters.
        let h: Vec<f64> = gradient[..dims]
            .iter()
            .zip(&ranges)
            .map(|(g, r)| g * r)
            .collect();
        let norm = h.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 || !norm.is_finite() {
            break;
        }
        let upper: Vec<f64> = (0..dims)
            .map(|i| {
                trust
                    .min((space.bounds[i].1 - theta[i]) / ranges[i])
                    .max(0.0)
            })
            .collect();
        let lower: Vec<f64> = (0..dims)
            .map(|i| {
                trust
                    .min((theta[i] - space.bounds[i].0) / ranges[i])
                    .max(0.0)
            })
            .collect();
        let step_unit: Vec<f64> = if use_qp {
            match qp_step(space, &theta, &ranges, &h, norm, trust, &upper, &lower) {
                Ok(u) => u,
                Err(QpError::Infeasible) => return Err(OptError::Infeasible),
                Err(QpError::Solver(_)) => {
                    trust *= 0.5;
                    continue;
                }
            }
        } else {
            (0..dims)
                .map(|i| (trust * h[i] / norm).clamp(-lower[i], upper[i]))
                .collect()
        };
        let step: Vec<f64> = step_unit.iter().zip(&ranges).map(|(u, r)| u * r).collect();
        let next = match feasible_along(space, &theta, &step) {
            Some(next) => next,
            None => {
                trust *= 0.5;
                continue;
            }
        };
        let (next_value, next_gradient) = objective.value_and_gradient(&space.full(&next));
        if next_value > value {
            theta = next;
            value = next_value;
            gradient = next_gradient;
            trust = (trust * 2.0).min(MAX_TRUST);
        } else {
            trust *= 0.5;
        }
    }
    // The candidate-scoring value and the gradient-path value agree up to round-off; report
    // the plain prediction so the comparison across starts is consistent.
    let final_value = objective.value(&space.full(&theta));
    Ok((theta, final_value))
}

/// The QP of one trust-region step (module header), in unit-scaled step variables.
#[allow(clippy::too_many_arguments)]
fn qp_step(
    space: &Space<'_>,
    theta: &[f64],
    ranges: &[f64],
    h: &[f64],
    norm: f64,
    trust: f64,
    upper: &[f64],
    lower: &[f64],
) -> Result<Vec<f64>, QpError> {
    let dims = theta.len();
    let mut rows = Vec::with_capacity(2 * dims + space.constraints.len());
    for i in 0..dims {
        let mut up = vec![0.0; dims];
        up[i] = 1.0;
        rows.push(Row {
            coefficients: up,
            rhs: upper[i],
        });
        let mut down = vec![0.0; dims];
        down[i] = -1.0;
        rows.push(Row {
            coefficients: down,
            rhs: lower[i],
        });
    }
    for c in space.constraints {
        let slack = (c.rhs - constraint_value(c, theta)).max(0.0);
        rows.push(Row {
            coefficients: c
                .coefficients
                .iter()
                .zip(ranges)
                .map(|(a, r)| a * r)
                .collect(),
            rhs: slack,
        });
    }
    let q: Vec<f64> = h.iter().map(|v| -v).collect();
    qp::solve(&vec![norm / trust; dims], &q, &[], &rows)
}

/// `theta + t·step` for the largest `t ≤ 1` that stays exactly feasible and admissible.
fn feasible_along(space: &Space<'_>, theta: &[f64], step: &[f64]) -> Option<Vec<f64>> {
    let mut t: f64 = 1.0;
    for c in space.constraints {
        let rate: f64 = c.coefficients.iter().zip(step).map(|(a, s)| a * s).sum();
        if rate > 0.0 {
            let room = (c.rhs - constraint_value(c, theta)).max(0.0);
            t = t.min(room / rate);
        }
    }
    for _ in 0..4 {
        let next: Vec<f64> = theta
            .iter()
            .zip(step)
            .zip(space.bounds)
            .map(|((x, s), &(lo, hi))| (x + t * s).clamp(lo, hi))
            .collect();
        if space.admissible(&next) && next.as_slice() != theta {
            return Some(next);
        }
        t *= 0.999;
    }
    None
}
