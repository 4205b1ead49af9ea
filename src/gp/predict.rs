//! Predicting with a fitted GP: posterior mean and variance at a point, with their gradients
//! in the original input coordinates (for acquisition maximisation), and for many points at
//! once (one matrix product per block of candidates); plus the fitted GP's accessors.

use super::{kernel, linalg, Gp, Hyperparameters, Prediction, PredictionGradient};
use crate::spec::KernelKind;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

impl Gp {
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
        let mut u = Vec::with_capacity(self.d);
        self.to_unit_into(x, &mut u);
        u
    }

    /// [`Gp::to_unit`] into a reused buffer.
    fn to_unit_into(&self, x: &[f64], u: &mut Vec<f64>) {
        debug_assert_eq!(x.len(), self.d, "prediction point has the wrong dimension");
        u.clear();
        u.extend(
            self.scale
                .iter()
                .enumerate()
                .map(|(j, (lo, w))| (x.get(j).copied().unwrap_or(lo + 0.5 * w) - lo) / w),
        );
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
        let mut r2 = Vec::new();
        self.scaled_distances_into(u, &mut r2);
        r2
    }

    /// [`Gp::scaled_distances`] into a reused buffer (a candidate block's points share one).
    fn scaled_distances_into(&self, u: &[f64], r2: &mut Vec<f64>) {
        let padded = self.n.div_ceil(4) * 4;
        r2.clear();
        r2.resize(padded, 0.0);
        for (j, (uj, w)) in u.iter().zip(&self.inv_l2).enumerate() {
            let column = &self.inputs_by_dimension[j * padded..(j + 1) * padded];
            for (r, xj) in r2.iter_mut().zip(column) {
                let diff = uj - xj;
                *r += diff * diff * w;
            }
        }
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
        let (mut u, mut r2) = (Vec::with_capacity(self.d), Vec::new());
        for (c, x) in chunk.iter().enumerate() {
            self.to_unit_into(x, &mut u);
            self.scaled_distances_into(&u, &mut r2);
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
