//! Gaussian-process regression on nalgebra (design.md §5, issue 4): Matérn 5/2 and SE kernels
//! with ARD, inputs scaled to the unit cube, outputs standardised, noise learned, and
//! hyperparameters by maximum log marginal likelihood, or its MAP under a lengthscale prior
//! (analytic gradients, multi-start L-BFGS in a bounded log-space). Predictions come with
//! gradients in the original input coordinates for acquisition maximisation; [`MultiGp`] is
//! one GP per output (learned motor primitives). Owns everything under `src/gp/`.
//!
//! Cost: one likelihood evaluation is a Cholesky, `K⁻¹` (both through faer, `linalg`) and
//! an O(n² d) pass (≈ 1.5 ms at n = 250). A cold fit (`restarts = 2`: three starts) takes
//! tens of evaluations per start; in a BO loop refit with `initial: Some(previous
//! hyperparameters)` and `restarts: 0` (a few evaluations), adding restarts only now and then.
//!
//! | file | owns |
//! |---|---|
//! | `mod.rs` | the public types: [`Gp`], [`GpConfig`], [`Hyperparameters`], [`LogNormalPrior`], [`Prediction`], [`MultiGp`], [`GpError`] |
//! | `training.rs` | a fit's fixed data, its kernel matrix and the log marginal likelihood with its gradient |
//! | `fit.rs` | [`Gp::fit`] (multi-start L-BFGS), [`Gp::condition`], and assembling the posterior |
//! | `predict.rs` | predictions, their gradients, batches of candidates; accessors |
//! | `kernel.rs` | the Matérn 5/2 and SE kernels of `r²`, four points at a time |
//! | `linalg.rs` | Cholesky, solves and inverses through faer |
//! | `lbfgs.rs` | the L-BFGS minimiser (backtracking line search) the fit runs from each start |

mod fit;
mod kernel;
mod lbfgs;
mod linalg;
mod predict;
mod training;

pub use training::log_marginal_likelihood;

use crate::spec::KernelKind;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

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
