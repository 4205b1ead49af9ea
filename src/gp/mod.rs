//! Gaussian-process regression on nalgebra (design.md §5, issue 4): Matérn 5/2 and SE kernels
//! with ARD, inputs scaled to the unit cube, outputs standardised, noise learned, and
//! hyperparameters by maximum log marginal likelihood (analytic gradients, multi-start
//! L-BFGS in a bounded log-space). Predictions come with gradients in the original input
//! coordinates for acquisition maximisation; [`MultiGp`] is one GP per output (learned motor
//! primitives). Owns everything under `src/gp/`.
//!
//! Cost: one likelihood evaluation is a Cholesky, `K⁻¹` (both through faer, `linalg`) and
//! an O(n² d) pass (≈ 1.5 ms at n = 250). A cold fit (`restarts = 2`: three starts) takes
//! tens of evaluations per start; in a BO loop refit with `initial: Some(previous
//! hyperparameters)` and `restarts: 0` (a few evaluations), adding restarts only now and then.

mod kernel;
mod lbfgs;
mod linalg;

use crate::spec::KernelKind;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Why a GP could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpError {
    #[error("no training points")]
    Empty,
    #[error("a training input or output is not finite")]
    NonFinite,
    #[error("dimension mismatch: expected {expected}, got {got}")]
    DimensionMismatch { expected: usize, got: usize },
    #[error("bound {index} is not a finite interval lo < hi")]
    BadBounds { index: usize },
    #[error("invalid GP configuration: {0}")]
    BadConfig(String),
    #[error("the kernel matrix is not positive definite even with jitter")]
    NotPositiveDefinite,
}

/// Kernel hyperparameters. Lengthscales are in unit-cube coordinates; variances in
/// standardised output units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hyperparameters {
    pub lengthscales: Vec<f64>,
    pub signal_variance: f64,
    pub noise_variance: f64,
}

/// How to fit a GP.
#[derive(Debug, Clone, PartialEq)]
pub struct GpConfig {
    pub kernel: KernelKind,
    /// Random starts of the likelihood maximisation, in addition to the first start
    /// (`initial`, or a default guess).
    pub restarts: usize,
    /// Noise variance bounds, standardised units.
    pub noise_bounds: (f64, f64),
    /// Lengthscale bounds, unit-cube units.
    pub lengthscale_bounds: (f64, f64),
    /// Signal variance bounds, standardised units.
    pub signal_bounds: (f64, f64),
    /// L-BFGS iterations per start.
    pub max_iterations: usize,
    pub seed: u64,
    /// Warm start (e.g. the previous fit's hyperparameters); clamped into the bounds.
    pub initial: Option<Hyperparameters>,
    /// A log-normal prior on every lengthscale: the fit maximises the log posterior (MAP)
    /// instead of the likelihood. `None`: maximum likelihood.
    pub lengthscale_prior: Option<LogNormalPrior>,
}

/// A log-normal density on a positive hyperparameter `ℓ`: `ln ℓ ~ N(mu, sigma²)`, with the
/// density taken in `ℓ` (so its mode is `exp(mu − sigma²)`), as GPyTorch priors are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogNormalPrior {
    pub mu: f64,
    pub sigma: f64,
}

impl LogNormalPrior {
    /// The dimension-scaled lengthscale prior of Hvarfner et al. 2024 ("Vanilla Bayesian
    /// Optimization Performs Great in High Dimensions"; BoTorch's default since 0.12):
    /// `mu = √2 + ½ ln d`, `sigma = √3`, for inputs in the unit cube. Lengthscales grow with
    /// `√d`, so the prior complexity of the function stays the same as `d` grows.
    pub fn dimension_scaled(d: usize) -> Self {
        LogNormalPrior {
            mu: std::f64::consts::SQRT_2 + 0.5 * (d.max(1) as f64).ln(),
            sigma: 3f64.sqrt(),
        }
    }

    /// `ln p(ℓ)` up to a constant, and its derivative in `ln ℓ`, at `t = ln ℓ`.
    fn log_density(&self, t: f64) -> (f64, f64) {
        let s2 = self.sigma * self.sigma;
        let z = t - self.mu;
        (-0.5 * z * z / s2 - t, -z / s2 - 1.0)
    }

    /// The mode in `ln ℓ`.
    fn log_mode(&self) -> f64 {
        self.mu - self.sigma * self.sigma
    }
}

impl Default for GpConfig {
    fn default() -> Self {
        Self {
            kernel: KernelKind::Matern52,
            restarts: 2,
            noise_bounds: (1e-6, 0.5),
            lengthscale_bounds: (0.01, 10.0),
            signal_bounds: (0.05, 20.0),
            max_iterations: 50,
            seed: 0,
            initial: None,
            lengthscale_prior: None,
        }
    }
}

/// Posterior at one point, original output units. `variance` is that of the latent `f`
/// (no observation noise); `noise` is the learned observation-noise variance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    pub mean: f64,
    pub variance: f64,
    pub noise: f64,
}

/// [`Prediction`] plus gradients with respect to the ORIGINAL input coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionGradient {
    pub mean: f64,
    pub variance: f64,
    pub noise: f64,
    pub d_mean: Vec<f64>,
    pub d_variance: Vec<f64>,
}

/// A fitted GP.
#[derive(Debug, Clone)]
pub struct Gp {
    kind: KernelKind,
    hyper: Hyperparameters,
    /// Per-dimension `(lo, hi - lo)` of the scaling box.
    scale: Vec<(f64, f64)>,
    /// Training inputs in the unit cube, row-major `n × d`.
    inputs: Vec<f64>,
    /// The same, dimension-major (`d` runs of `n` rounded up to a multiple of four, zero
    /// padded), for distances to all training points at once.
    inputs_by_dimension: Vec<f64>,
    n: usize,
    d: usize,
    y_mean: f64,
    y_std: f64,
    /// `1 / ℓ_j²`.
    inv_l2: Vec<f64>,
    /// `(K + σ_n² I + jitter)⁻¹ y`, standardised.
    alpha: DVector<f64>,
    /// Inverse of the lower Cholesky factor, column-major, zero above the diagonal
    /// (predictive variances by matrix products).
    chol_inv: DMatrix<f64>,
    lml: f64,
    evaluations: usize,
}

/// The fixed data of one fit: scaled inputs, standardised outputs, pairwise squared
/// differences per dimension (pairs `a < b`, `b` major, one run of all pairs per dimension).
struct Training {
    kind: KernelKind,
    n: usize,
    d: usize,
    y: DVector<f64>,
    sqdiff: Vec<f64>,
}

/// One likelihood evaluation at log-hyperparameters `θ = [ln ℓ.., ln σ_f², ln σ_n²]`.
struct Evaluation {
    lml: f64,
    gradient: Vec<f64>,
}

/// Pairs from which a kernel matrix's entries are computed in blocks on the caller's pool:
/// below it (n ≲ 90) one thread is faster than the tasks' overhead.
const PARALLEL_PAIRS: usize = 4096;
/// Pairs per block.
const PAIR_BLOCK: usize = 2048;

impl Training {
    /// Number of pairs `a < b`.
    fn pairs(&self) -> usize {
        self.n * self.n.saturating_sub(1) / 2
    }

    /// The kernel matrix with noise (lower triangle, in the faer storage the Cholesky reads),
    /// the per-pair kernel values and slopes `dk/d(r²)` (pairs `a < b`, `b` major).
    ///
    /// Every entry is a function of its own pair only, so the work is split any way without
    /// changing a bit: `r²` is summed over dimensions in dimension order for all pairs at once
    /// (vectorised across pairs), and the kernel (four pairs at a time) runs in blocks of
    /// pairs on the caller's pool when there are many.
    fn kernel_matrix(&self, theta: &[f64]) -> (faer::Mat<f64>, Vec<f64>, Vec<f64>) {
        let (n, d) = (self.n, self.d);
        let inv_l2: Vec<f64> = theta[..d].iter().map(|t| (-2.0 * t).exp()).collect();
        let signal = theta[d].exp();
        let noise = theta[d + 1].exp();
        let pairs = self.pairs();
        let mut r2 = vec![0.0; pairs];
        for (j, w) in inv_l2.iter().enumerate() {
            let sq = &self.sqdiff[j * pairs..(j + 1) * pairs];
            for (r, s) in r2.iter_mut().zip(sq) {
                *r += s * w;
            }
        }
        let mut values = vec![0.0; pairs];
        let mut slopes = vec![0.0; pairs];
        let kind = self.kind;
        let block = |(r2, (values, slopes)): (&[f64], (&mut [f64], &mut [f64]))| {
            kernel::values_and_slopes(kind, r2, values, slopes);
        };
        if pairs >= PARALLEL_PAIRS {
            r2.par_chunks(PAIR_BLOCK)
                .zip(
                    values
                        .par_chunks_mut(PAIR_BLOCK)
                        .zip(slopes.par_chunks_mut(PAIR_BLOCK)),
                )
                .for_each(block);
        } else {
            block((&r2, (&mut values, &mut slopes)));
        }
        // Pair (a, b), a < b, is at b (b − 1) / 2 + a.
        let k = linalg::symmetric_lower(n, |i, j| {
            if i == j {
                signal + noise
            } else {
                signal * values[i * (i - 1) / 2 + j]
            }
        });
        (k, values, slopes)
    }

    /// Log marginal likelihood and its gradient in `θ`; `None` when no jitter helps.
    fn evaluate(&self, theta: &[f64]) -> Option<Evaluation> {
        let (n, d) = (self.n, self.d);
        let signal = theta[d].exp();
        let noise = theta[d + 1].exp();
        let (k, values, slopes) = self.kernel_matrix(theta);
        let (chol, _) = linalg::Cholesky::with_jitter(&k, signal)?;
        drop(k);
        let alpha = chol.solve(self.y.as_slice());
        let lml = -0.5 * linalg::dot(self.y.as_slice(), &alpha)
            - chol.log_det_half()
            - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
        // W = α αᵀ − K⁻¹; dLML/dθ = ½ tr(W dK/dθ).
        let k_inv = chol.inverse();
        let inv_l2: Vec<f64> = theta[..d].iter().map(|t| (-2.0 * t).exp()).collect();
        let pairs = self.pairs();
        // Per pair, the weight of its squared differences in the lengthscale gradients.
        let mut weights = Vec::with_capacity(pairs);
        let mut signal_sum = 0.0;
        let mut p = 0;
        for b in 0..n {
            // Column b of the symmetric K⁻¹ is contiguous: rows a < b are its upper part.
            let k_inv_b = k_inv.col(b);
            for a in 0..b {
                let w = alpha[a] * alpha[b] - k_inv_b[a];
                // Off-diagonal pairs count twice in the trace; the ½ cancels one.
                signal_sum += w * values[p];
                weights.push(-2.0 * w * slopes[p] * signal);
                p += 1;
            }
        }
        // Per dimension, a dot product over the pairs (four running sums, vectorised).
        let mut gradient = vec![0.0; d + 2];
        for (j, g) in gradient[..d].iter_mut().enumerate() {
            *g = linalg::dot(&weights, &self.sqdiff[j * pairs..(j + 1) * pairs]) * inv_l2[j];
        }
        let trace_w: f64 = (0..n).map(|i| alpha[i] * alpha[i] - k_inv[(i, i)]).sum();
        gradient[d] = signal * (signal_sum + 0.5 * trace_w);
        gradient[d + 1] = 0.5 * noise * trace_w;
        Some(Evaluation { lml, gradient })
    }
}

/// Box bounds of the log-hyperparameters, mapped to unconstrained `z` by a logistic.
struct LogBounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl LogBounds {
    fn theta(&self, z: &[f64]) -> Vec<f64> {
        z.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(z, (lo, hi))| lo + (hi - lo) * sigmoid(*z))
            .collect()
    }
    /// `dθ/dz` per coordinate.
    fn jacobian(&self, z: &[f64]) -> Vec<f64> {
        z.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(z, (lo, hi))| {
                let s = sigmoid(*z);
                (hi - lo) * s * (1.0 - s)
            })
            .collect()
    }
    fn z(&self, theta: &[f64]) -> Vec<f64> {
        theta
            .iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(t, (lo, hi))| {
                let u = ((t - lo) / (hi - lo)).clamp(1e-10, 1.0 - 1e-10);
                (u / (1.0 - u)).ln()
            })
            .collect()
    }
}

/// Hyperparameters given by a caller: finite, positive, one lengthscale per input dimension.
fn check_hyperparameters(h: &Hyperparameters, dims: usize, what: &str) -> Result<(), GpError> {
    let positive = |v: &f64| v.is_finite() && *v > 0.0;
    if !(h.lengthscales.iter().all(positive)
        && positive(&h.signal_variance)
        && positive(&h.noise_variance))
    {
        return Err(GpError::BadConfig(format!(
            "{what} must be finite and positive"
        )));
    }
    if h.lengthscales.len() != dims {
        return Err(GpError::DimensionMismatch {
            expected: dims,
            got: h.lengthscales.len(),
        });
    }
    Ok(())
}

/// `[ln ℓ.., ln σ_f², ln σ_n²]`, the likelihood's coordinates.
fn log_theta(h: &Hyperparameters) -> Vec<f64> {
    h.lengthscales
        .iter()
        .map(|l| l.ln())
        .chain([h.signal_variance.ln(), h.noise_variance.ln()])
        .collect()
}

fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

fn check_interval(b: (f64, f64), what: &str) -> Result<(), GpError> {
    if b.0.is_finite() && b.1.is_finite() && b.0 > 0.0 && b.0 < b.1 {
        Ok(())
    } else {
        Err(GpError::BadConfig(format!(
            "{what} bounds must satisfy 0 < lo < hi"
        )))
    }
}

/// Validated, scaled training data.
struct Prepared {
    training: Training,
    scale: Vec<(f64, f64)>,
    inputs: Vec<f64>,
    y_mean: f64,
    y_std: f64,
}

/// Training points from this index on are noise-free (see [`Gp::condition_keeping_scale`]).
#[derive(Debug, Clone, Copy)]
struct Exact(usize);

fn prepare(
    x: &[Vec<f64>],
    y: &[f64],
    bounds: &[(f64, f64)],
    kernel: KernelKind,
) -> Result<Prepared, GpError> {
    let n = x.len();
    if n == 0 {
        return Err(GpError::Empty);
    }
    if y.len() != n {
        return Err(GpError::DimensionMismatch {
            expected: n,
            got: y.len(),
        });
    }
    let d = bounds.len();
    for (index, &(lo, hi)) in bounds.iter().enumerate() {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(GpError::BadBounds { index });
        }
    }
    for point in x {
        if point.len() != d {
            return Err(GpError::DimensionMismatch {
                expected: d,
                got: point.len(),
            });
        }
        if point.iter().any(|v| !v.is_finite()) {
            return Err(GpError::NonFinite);
        }
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Err(GpError::NonFinite);
    }
    let scale: Vec<(f64, f64)> = bounds.iter().map(|&(lo, hi)| (lo, hi - lo)).collect();
    let inputs: Vec<f64> = x
        .iter()
        .flat_map(|p| p.iter().zip(&scale).map(|(v, (lo, w))| (v - lo) / w))
        .collect();
    let y_mean = y.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        y.iter().map(|v| (v - y_mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    let y_std = if var.sqrt() > 1e-12 * y_mean.abs().max(1e-300) && var > 0.0 {
        var.sqrt()
    } else {
        1.0
    };
    let ys = DVector::from_iterator(n, y.iter().map(|v| (v - y_mean) / y_std));
    let pairs = n * n.saturating_sub(1) / 2;
    let mut sqdiff = Vec::with_capacity(pairs * d);
    for j in 0..d {
        for b in 0..n {
            for a in 0..b {
                let diff = inputs[a * d + j] - inputs[b * d + j];
                sqdiff.push(diff * diff);
            }
        }
    }
    let training = Training {
        kind: kernel,
        n,
        d,
        y: ys,
        sqdiff,
    };
    Ok(Prepared {
        training,
        scale,
        inputs,
        y_mean,
        y_std,
    })
}

impl Gp {
    /// Fits a GP. `x`: n points of dimension d in ORIGINAL coordinates; `bounds`: the box
    /// used to scale inputs to the unit cube; `y`: n finite values (standardised internally).
    pub fn fit(
        x: &[Vec<f64>],
        y: &[f64],
        bounds: &[(f64, f64)],
        config: &GpConfig,
    ) -> Result<Gp, GpError> {
        check_interval(config.noise_bounds, "noise")?;
        check_interval(config.lengthscale_bounds, "lengthscale")?;
        check_interval(config.signal_bounds, "signal")?;
        if let Some(h) = &config.initial {
            check_hyperparameters(h, bounds.len(), "initial hyperparameters")?;
        }
        let Prepared {
            training,
            scale,
            inputs,
            y_mean,
            y_std,
        } = prepare(x, y, bounds, config.kernel)?;
        let d = training.d;

        let (ll, lh) = config.lengthscale_bounds;
        let (sl, sh) = config.signal_bounds;
        let (nl, nh) = config.noise_bounds;
        let mut lo = vec![ll.ln(); d];
        let mut hi = vec![lh.ln(); d];
        lo.extend([sl.ln(), nl.ln()]);
        hi.extend([sh.ln(), nh.ln()]);
        let log_bounds = LogBounds { lo, hi };

        let first: Vec<f64> = match &config.initial {
            Some(h) => log_theta(h),
            None => {
                let l0 = match config.lengthscale_prior {
                    Some(prior) => prior.log_mode(),
                    None => (0.5f64 * (d as f64).sqrt().max(1.0) * 0.5).ln(),
                };
                let mut t = vec![l0.clamp(ll.ln(), lh.ln()); d];
                t.extend([1.0f64.ln(), 1e-3f64.ln()]);
                t
            }
        };
        let mut starts = vec![first];
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        for _ in 0..config.restarts {
            // Around the prior's mode when there is a prior, else over typical lengthscales.
            let (a, b) = match config.lengthscale_prior {
                Some(prior) => (prior.log_mode() - 1.5, prior.log_mode() + 1.5),
                None => (0.05f64.ln(), 2.0f64.ln()),
            };
            let (a, b) = (a.max(ll.ln()), b.min(lh.ln()));
            let mut t: Vec<f64> = (0..d)
                .map(|_| if a < b { rng.random_range(a..b) } else { a })
                .collect();
            t.push(rng.random_range(0.3f64.ln().max(sl.ln())..3.0f64.ln().min(sh.ln())));
            t.push(rng.random_range(nl.ln()..0.1f64.ln().min(nh.ln())));
            starts.push(t);
        }

        let options = lbfgs::LbfgsOptions {
            max_iterations: config.max_iterations,
            ..lbfgs::LbfgsOptions::default()
        };
        let evaluations = AtomicUsize::new(0);
        let objective = |z: &[f64], g: &mut [f64]| {
            evaluations.fetch_add(1, Ordering::Relaxed);
            let theta = log_bounds.theta(z);
            let mut e = training.evaluate(&theta)?;
            if let Some(prior) = config.lengthscale_prior {
                for (t, gj) in theta[..d].iter().zip(e.gradient.iter_mut()) {
                    let (lp, dlp) = prior.log_density(*t);
                    e.lml += lp;
                    *gj += dlp;
                }
            }
            let jac = log_bounds.jacobian(z);
            for ((gi, ei), ji) in g.iter_mut().zip(&e.gradient).zip(&jac) {
                *gi = -ei * ji;
            }
            Some(-e.lml)
        };
        // The starts are independent: they run on the threads of the pool the caller is in
        // (a run's `--jobs` pool), and the best is chosen in start order, so the fit is the
        // same whatever the number of threads.
        let minima: Vec<Option<lbfgs::Minimum>> = starts
            .par_iter()
            .map(|start| lbfgs::minimize(objective, log_bounds.z(start), options))
            .collect();
        let mut best: Option<lbfgs::Minimum> = None;
        for m in minima.into_iter().flatten() {
            if best.as_ref().is_none_or(|b| m.value < b.value) {
                best = Some(m);
            }
        }
        let best = best.ok_or(GpError::NotPositiveDefinite)?;
        let theta = log_bounds.theta(&best.x);
        let mut gp = Self::assemble(training, theta, scale, inputs, y_mean, y_std)?;
        gp.evaluations = evaluations.into_inner();
        Ok(gp)
    }

    /// Conditions a GP on `x`, `y` with the given hyperparameters, without fitting them: one
    /// Cholesky instead of the tens of likelihood evaluations of [`Gp::fit`]. BO uses it
    /// between hyperparameter refits, as Limbo (the paper's library) does with `hp_period`.
    pub fn condition(
        x: &[Vec<f64>],
        y: &[f64],
        bounds: &[(f64, f64)],
        kernel: KernelKind,
        hyper: &Hyperparameters,
    ) -> Result<Gp, GpError> {
        check_hyperparameters(hyper, bounds.len(), "hyperparameters")?;
        let Prepared {
            training,
            scale,
            inputs,
            y_mean,
            y_std,
        } = prepare(x, y, bounds, kernel)?;
        Self::assemble(training, log_theta(hyper), scale, inputs, y_mean, y_std)
    }

    /// [`Gp::condition`] with this GP's kernel, hyperparameters and output standardisation
    /// (`bounds`: the box it was fitted on), the points from index `exact_from` on taken as
    /// exact values of the latent function (no observation noise, a 1e-6 · signal floor).
    /// Batch proposals condition on believed values this way (`opt::batch`): they must not
    /// move the prior mean and scale, and must remove the latent variance where they are.
    pub fn condition_keeping_scale(
        &self,
        x: &[Vec<f64>],
        y: &[f64],
        bounds: &[(f64, f64)],
        exact_from: usize,
    ) -> Result<Gp, GpError> {
        let Prepared {
            mut training,
            scale,
            inputs,
            ..
        } = prepare(x, y, bounds, self.kind)?;
        training.y =
            DVector::from_iterator(training.n, y.iter().map(|v| (v - self.y_mean) / self.y_std));
        let exact = Exact(exact_from);
        Self::assemble_with(
            training,
            log_theta(&self.hyper),
            (scale, inputs),
            self.y_mean,
            self.y_std,
            exact,
        )
    }

    fn assemble(
        training: Training,
        theta: Vec<f64>,
        scale: Vec<(f64, f64)>,
        inputs: Vec<f64>,
        y_mean: f64,
        y_std: f64,
    ) -> Result<Gp, GpError> {
        let none = Exact(usize::MAX);
        Self::assemble_with(training, theta, (scale, inputs), y_mean, y_std, none)
    }

    fn assemble_with(
        training: Training,
        theta: Vec<f64>,
        (scale, inputs): (Vec<(f64, f64)>, Vec<f64>),
        y_mean: f64,
        y_std: f64,
        exact: Exact,
    ) -> Result<Gp, GpError> {
        let (n, d) = (training.n, training.d);
        let signal = theta[d].exp();
        let (mut k, _, _) = training.kernel_matrix(&theta);
        let noise = theta[d + 1].exp();
        for i in exact.0..n {
            k[(i, i)] = signal + noise.min(1e-6 * signal);
        }
        let (chol, _) =
            linalg::Cholesky::with_jitter(&k, signal).ok_or(GpError::NotPositiveDefinite)?;
        let alpha = chol.solve(training.y.as_slice());
        let lml = -0.5 * linalg::dot(training.y.as_slice(), &alpha)
            - chol.log_det_half()
            - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
        let chol_inv = DMatrix::from_column_slice(n, n, &chol.inverse_factor_columns());
        let hyper = Hyperparameters {
            lengthscales: theta[..d].iter().map(|t| t.exp()).collect(),
            signal_variance: signal,
            noise_variance: theta[d + 1].exp(),
        };
        let inv_l2 = hyper.lengthscales.iter().map(|l| 1.0 / (l * l)).collect();
        let padded = n.div_ceil(4) * 4;
        let mut inputs_by_dimension = vec![0.0; d * padded];
        for i in 0..n {
            for j in 0..d {
                inputs_by_dimension[j * padded + i] = inputs[i * d + j];
            }
        }
        Ok(Gp {
            kind: training.kind,
            hyper,
            scale,
            inputs,
            inputs_by_dimension,
            n,
            d,
            y_mean,
            y_std,
            inv_l2,
            alpha: DVector::from_vec(alpha),
            chol_inv,
            lml,
            evaluations: 0,
        })
    }

    /// `v = L⁻¹ k` using the triangular structure of the stored inverse.
    fn whiten(&self, k: &DVector<f64>) -> Vec<f64> {
        let n = self.n;
        let xt = self.chol_inv.as_slice();
        let mut v = vec![0.0; n];
        for m in 0..n {
            let km = k[m];
            for (vi, xi) in v[m..].iter_mut().zip(&xt[m * n + m..(m + 1) * n]) {
                *vi += km * xi;
            }
        }
        v
    }

    fn to_unit(&self, x: &[f64]) -> Vec<f64> {
        debug_assert_eq!(x.len(), self.d, "prediction point has the wrong dimension");
        self.scale
            .iter()
            .enumerate()
            .map(|(j, (lo, w))| (x.get(j).copied().unwrap_or(lo + 0.5 * w) - lo) / w)
            .collect()
    }

    /// `k(u, u_i)` for all training points, with the per-point kernel slope when asked.
    fn cross_kernel(&self, u: &[f64], slopes: Option<&mut Vec<f64>>) -> DVector<f64> {
        let n = self.n;
        let s = self.hyper.signal_variance;
        let r2 = self.scaled_distances(u);
        let mut k = vec![0.0; n];
        let mut sl = vec![0.0; n];
        kernel::values_and_slopes(self.kind, &r2[..n], &mut k, &mut sl);
        if let Some(out) = slopes {
            out.clear();
            out.extend(sl.iter().map(|v| s * v));
        }
        DVector::from_iterator(n, k.into_iter().map(|v| s * v))
    }

    /// `r²` from the unit-cube point `u` to every training input (padded to a multiple of
    /// four with the distances to the padding), summed over dimensions in order.
    fn scaled_distances(&self, u: &[f64]) -> Vec<f64> {
        let padded = self.n.div_ceil(4) * 4;
        let mut r2 = vec![0.0; padded];
        for (j, (uj, w)) in u.iter().zip(&self.inv_l2).enumerate() {
            let column = &self.inputs_by_dimension[j * padded..(j + 1) * padded];
            for (r, xj) in r2.iter_mut().zip(column) {
                let diff = uj - xj;
                *r += diff * diff * w;
            }
        }
        r2
    }

    /// Posterior mean and latent variance at `x` (original coordinates, `dim()` values).
    pub fn predict(&self, x: &[f64]) -> Prediction {
        let u = self.to_unit(x);
        let k = self.cross_kernel(&u, None);
        let mean_s = k.dot(&self.alpha);
        let v = self.whiten(&k);
        let var_s = (self.hyper.signal_variance - linalg::dot(&v, &v)).max(0.0);
        self.unstandardise(mean_s, var_s)
    }

    fn unstandardise(&self, mean_s: f64, var_s: f64) -> Prediction {
        Prediction {
            mean: self.y_mean + self.y_std * mean_s,
            variance: self.y_std * self.y_std * var_s,
            noise: self.y_std * self.y_std * self.hyper.noise_variance,
        }
    }

    /// Mean, variance and their gradients w.r.t. the ORIGINAL coordinates of `x`.
    pub fn predict_with_gradient(&self, x: &[f64]) -> PredictionGradient {
        let d = self.d;
        let u = self.to_unit(x);
        let mut slopes = Vec::with_capacity(self.n);
        let k = self.cross_kernel(&u, Some(&mut slopes));
        let mean_s = k.dot(&self.alpha);
        let v = self.whiten(&k);
        let var_s = self.hyper.signal_variance - linalg::dot(&v, &v);
        // K⁻¹ k = L⁻ᵀ v.
        let n = self.n;
        let xt = self.chol_inv.as_slice();
        let w: Vec<f64> = (0..n)
            .map(|m| linalg::dot(&xt[m * n + m..(m + 1) * n], &v[m..]))
            .collect();
        let mut d_mean = vec![0.0; d];
        let mut d_variance = vec![0.0; d];
        for i in 0..self.n {
            let row = &self.inputs[i * d..(i + 1) * d];
            // dk/du_j = dk/d(r²) · 2 (u_j − u_ij) / ℓ_j².
            let a = slopes[i] * self.alpha[i];
            let b = slopes[i] * w[i];
            for j in 0..d {
                let dr2 = 2.0 * (u[j] - row[j]) * self.inv_l2[j];
                d_mean[j] += a * dr2;
                d_variance[j] -= 2.0 * b * dr2;
            }
        }
        let clamped = var_s <= 0.0;
        let ys2 = self.y_std * self.y_std;
        for j in 0..d {
            let du = 1.0 / self.scale[j].1;
            d_mean[j] *= self.y_std * du;
            d_variance[j] = if clamped {
                0.0
            } else {
                d_variance[j] * ys2 * du
            };
        }
        let p = self.unstandardise(mean_s, var_s.max(0.0));
        PredictionGradient {
            mean: p.mean,
            variance: p.variance,
            noise: p.noise,
            d_mean,
            d_variance,
        }
    }

    /// [`Gp::predict`] for many points: one matrix product per block of candidates.
    /// Blocks run on the threads of the caller's pool; each point's arithmetic is the same
    /// whatever the number of threads.
    pub fn predict_batch(&self, xs: &[Vec<f64>]) -> Vec<Prediction> {
        const BLOCK: usize = 512;
        xs.par_chunks(BLOCK)
            .flat_map_iter(|chunk| self.predict_block(chunk))
            .collect()
    }

    /// [`Gp::predict_batch`] of one block: one matrix product for its cross-covariances.
    fn predict_block(&self, chunk: &[Vec<f64>]) -> Vec<Prediction> {
        let (n, m) = (self.n, chunk.len());
        let s = self.hyper.signal_variance;
        let mut kstar = DMatrix::zeros(n, m);
        let mut slopes = vec![0.0; n];
        for (c, x) in chunk.iter().enumerate() {
            let r2 = self.scaled_distances(&self.to_unit(x));
            // Column c of the column-major kstar.
            let col = &mut kstar.as_mut_slice()[c * n..(c + 1) * n];
            kernel::values_and_slopes(self.kind, &r2[..n], col, &mut slopes);
            for v in col.iter_mut() {
                *v *= s;
            }
        }
        let means = kstar.tr_mul(&self.alpha);
        let v = linalg::lower_times(self.chol_inv.as_slice(), kstar.as_slice(), self.n, m);
        (0..m)
            .map(|c| {
                let var_s = (s - v.col(c).squared_norm_l2()).max(0.0);
                self.unstandardise(means[c], var_s)
            })
            .collect()
    }

    pub fn hyperparameters(&self) -> &Hyperparameters {
        &self.hyper
    }

    /// Log marginal likelihood of the standardised training outputs at the fitted
    /// hyperparameters.
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.lml
    }

    /// Likelihood evaluations the fit used (all starts).
    pub fn likelihood_evaluations(&self) -> usize {
        self.evaluations
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    pub fn dim(&self) -> usize {
        self.d
    }

    pub fn kernel(&self) -> KernelKind {
        self.kind
    }
}

/// Log marginal likelihood and its gradient w.r.t. `[ln ℓ_1.., ln σ_f², ln σ_n²]` for given
/// hyperparameters (standardised outputs, unit-cube inputs as in [`Gp::fit`]); exposed for
/// gradient checks and diagnostics.
pub fn log_marginal_likelihood(
    x: &[Vec<f64>],
    y: &[f64],
    bounds: &[(f64, f64)],
    kernel: KernelKind,
    hyper: &Hyperparameters,
) -> Result<(f64, Vec<f64>), GpError> {
    let prepared = prepare(x, y, bounds, kernel)?;
    if hyper.lengthscales.len() != prepared.training.d {
        return Err(GpError::DimensionMismatch {
            expected: prepared.training.d,
            got: hyper.lengthscales.len(),
        });
    }
    let training = prepared.training;
    let theta = log_theta(hyper);
    let e = training
        .evaluate(&theta)
        .ok_or(GpError::NotPositiveDefinite)?;
    Ok((e.lml, e.gradient))
}

/// One independent GP per output, sharing inputs (learned motor primitives
/// g: θ → (dx, dy, heading)).
#[derive(Debug, Clone)]
pub struct MultiGp {
    outputs: Vec<Gp>,
}

impl MultiGp {
    /// `ys[k][i]` is output `k` of point `i`. Output `k` is fitted with seed `seed + k`.
    pub fn fit(
        x: &[Vec<f64>],
        ys: &[Vec<f64>],
        bounds: &[(f64, f64)],
        config: &GpConfig,
    ) -> Result<Self, GpError> {
        if ys.is_empty() {
            return Err(GpError::Empty);
        }
        let outputs = ys
            .iter()
            .enumerate()
            .map(|(k, y)| {
                let cfg = GpConfig {
                    seed: config.seed.wrapping_add(k as u64),
                    ..config.clone()
                };
                Gp::fit(x, y, bounds, &cfg)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { outputs })
    }

    pub fn predict(&self, x: &[f64]) -> Vec<Prediction> {
        self.outputs.iter().map(|g| g.predict(x)).collect()
    }

    pub fn outputs(&self) -> usize {
        self.outputs.len()
    }

    pub fn output(&self, k: usize) -> &Gp {
        &self.outputs[k]
    }
}
