//! The fixed data of one fit and the function it maximises: [`Training`] (validated inputs
//! scaled to the unit cube, standardised outputs, per-dimension squared differences of every
//! pair), its kernel matrix, and the log marginal likelihood with its analytic gradient in
//! the log-hyperparameters ([`Training::evaluate`]). The bounded log-space the fit searches
//! is [`LogBounds`]. Fitting itself is `fit.rs`; predicting is `predict.rs`.

use super::{kernel, linalg, GpError, Hyperparameters};
use crate::spec::KernelKind;
use nalgebra::DVector;
use rayon::prelude::*;

/// Validated, scaled training data.
pub(super) struct Prepared {
    pub(super) training: Training,
    pub(super) scale: Vec<(f64, f64)>,
    pub(super) inputs: Vec<f64>,
    pub(super) y_mean: f64,
    pub(super) y_std: f64,
}

pub(super) fn prepare(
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

/// The fixed data of one fit: scaled inputs, standardised outputs, pairwise squared
/// differences per dimension (pairs `a < b`, `b` major, one run of all pairs per dimension).
pub(super) struct Training {
    pub(super) kind: KernelKind,
    pub(super) n: usize,
    pub(super) d: usize,
    pub(super) y: DVector<f64>,
    pub(super) sqdiff: Vec<f64>,
}

/// One likelihood evaluation at log-hyperparameters `θ = [ln ℓ.., ln σ_f², ln σ_n²]`.
pub(super) struct Evaluation {
    pub(super) lml: f64,
    pub(super) gradient: Vec<f64>,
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
    pub(super) fn kernel_matrix(&self, theta: &[f64]) -> (faer::Mat<f64>, Vec<f64>, Vec<f64>) {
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
    pub(super) fn evaluate(&self, theta: &[f64]) -> Option<Evaluation> {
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
pub(super) struct LogBounds {
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
}

impl LogBounds {
    pub(super) fn theta(&self, z: &[f64]) -> Vec<f64> {
        z.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(z, (lo, hi))| lo + (hi - lo) * sigmoid(*z))
            .collect()
    }
    /// `dθ/dz` per coordinate.
    pub(super) fn jacobian(&self, z: &[f64]) -> Vec<f64> {
        z.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(z, (lo, hi))| {
                let s = sigmoid(*z);
                (hi - lo) * s * (1.0 - s)
            })
            .collect()
    }
    pub(super) fn z(&self, theta: &[f64]) -> Vec<f64> {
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

/// `[ln ℓ.., ln σ_f², ln σ_n²]`, the likelihood's coordinates.
pub(super) fn log_theta(h: &Hyperparameters) -> Vec<f64> {
    h.lengthscales
        .iter()
        .map(|l| l.ln())
        .chain([h.signal_variance.ln(), h.noise_variance.ln()])
        .collect()
}

fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// Log marginal likelihood and its gradient w.r.t. `[ln ℓ_1.., ln σ_f², ln σ_n²]` for given
/// hyperparameters (standardised outputs, unit-cube inputs as in [`crate::gp::Gp::fit`]); exposed for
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
