//! Dense symmetric-positive-definite algebra for the GP, through faer: the Cholesky factor of
//! a kernel matrix (with jitter retry), solves with it, `K⁻¹` and `L⁻¹`. They run once per
//! likelihood evaluation, so their O(n³) work goes to faer's blocked, vectorised kernels
//! (sequential: `--jobs` already keeps the cores busy). Kernel matrices are built straight
//! into faer's storage ([`symmetric_lower`]); only their lower triangle is read.

use faer::linalg::matmul::triangular::BlockStructure;
use faer::linalg::solvers::{DenseSolveCore, Llt, Solve};
use faer::{Accum, Col, Mat, MatRef, Par, Side};

/// `Σ a_i b_i` with four independent accumulators (lets the compiler vectorise).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        let i = 4 * c;
        acc[0] += a[i] * b[i];
        acc[1] += a[i + 1] * b[i + 1];
        acc[2] += a[i + 2] * b[i + 2];
        acc[3] += a[i + 3] * b[i + 3];
    }
    let mut tail = 0.0;
    for i in 4 * chunks..n {
        tail += a[i] * b[i];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// An `n × n` faer matrix whose lower triangle is `entry(i, j)` for `j ≤ i` (the upper
/// triangle is zero and never read): how kernel matrices are built, straight into the
/// storage the Cholesky factorisation reads.
pub(crate) fn symmetric_lower(n: usize, entry: impl Fn(usize, usize) -> f64) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if j > i { 0.0 } else { entry(i, j) })
}

/// The lower Cholesky factor `L` of a kernel matrix `K = L Lᵀ`.
pub(crate) struct Cholesky {
    llt: Llt<f64>,
}

impl Cholesky {
    /// The factor of the symmetric matrix `a` (only its lower triangle is read; see
    /// [`symmetric_lower`]), with diagonal jitter `0, 1e-10 … 1e-4 × signal` tried in turn;
    /// with the jitter used. `None` when no jitter makes it positive definite, or the factor
    /// is not finite.
    pub(crate) fn with_jitter(a: &Mat<f64>, signal: f64) -> Option<(Self, f64)> {
        const JITTERS: [f64; 7] = [0.0, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-4];
        let n = a.nrows();
        debug_assert_eq!(a.ncols(), n, "kernel matrix is not square");
        let mut jittered: Option<Mat<f64>> = None;
        for jitter in JITTERS {
            let add = jitter * signal;
            let factor = if add == 0.0 {
                Llt::new(a.as_ref(), Side::Lower)
            } else {
                let b = jittered.get_or_insert_with(|| a.clone());
                for i in 0..n {
                    b[(i, i)] = a[(i, i)] + add;
                }
                Llt::new(b.as_ref(), Side::Lower)
            };
            let Ok(llt) = factor else {
                continue;
            };
            let l = llt.L();
            if (0..n).all(|i| l[(i, i)].is_finite() && l[(i, i)] > 0.0) {
                return Some((Cholesky { llt }, add));
            }
        }
        None
    }

    /// `½ ln det K = Σ ln L_ii`.
    pub(crate) fn log_det_half(&self) -> f64 {
        let l = self.llt.L();
        (0..l.nrows()).map(|i| l[(i, i)].ln()).sum()
    }

    /// `K⁻¹ b`.
    pub(crate) fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut x = Col::from_fn(b.len(), |i| b[i]);
        self.llt.solve_in_place(x.as_mat_mut());
        x.iter().copied().collect()
    }

    /// `K⁻¹`, full.
    pub(crate) fn inverse(&self) -> Mat<f64> {
        self.llt.inverse()
    }

    /// `X = L⁻¹` stored column-major (column `k` contiguous at `[k n, (k+1) n)`, zero above
    /// the diagonal), which is also `Xᵀ` row-major.
    pub(crate) fn inverse_factor_columns(&self) -> Vec<f64> {
        let l = self.llt.L();
        let n = l.nrows();
        let mut x = Mat::<f64>::zeros(n, n);
        faer::linalg::triangular_inverse::invert_lower_triangular(x.as_mut(), l, Par::Seq);
        let mut out = vec![0.0; n * n];
        for c in 0..n {
            for r in c..n {
                out[c * n + r] = x[(r, c)];
            }
        }
        out
    }
}

/// `X B` for a lower-triangular column-major `n × n` matrix `X` (its upper triangle is not
/// read) and a column-major `n × m` matrix `B`: half the work of a full product.
pub(crate) fn lower_times(x: &[f64], b: &[f64], n: usize, m: usize) -> Mat<f64> {
    // Copied into faer's own (aligned) storage, so that the kernels' arithmetic cannot
    // depend on where the caller's buffers happen to sit: the same bytes on every run.
    let x = MatRef::from_column_major_slice(x, n, n).to_owned();
    let b = MatRef::from_column_major_slice(b, n, m).to_owned();
    let mut out = Mat::<f64>::zeros(n, m);
    faer::linalg::matmul::triangular::matmul(
        out.as_mut(),
        BlockStructure::Rectangular,
        Accum::Replace,
        x,
        BlockStructure::TriangularLower,
        b,
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small and large (faer blocks from a few dozen rows on), with only the lower triangle
    /// filled, as `kernel_matrix` fills it.
    #[test]
    fn inverse_and_solves_agree() {
        for n in [1, 7, 64, 130, 250] {
            inverse_and_solves_agree_at(n);
        }
    }

    fn inverse_and_solves_agree_at(n: usize) {
        let entry = |i: usize, j: usize| {
            let d = i as f64 - j as f64;
            (-0.1 * d * d).exp() + if i == j { 0.1 } else { 0.0 }
        };
        let k: Vec<f64> = (0..n * n).map(|p| entry(p / n, p % n)).collect();
        let lower: Vec<f64> = (0..n * n)
            .map(|p| if p % n <= p / n { k[p] } else { 0.0 })
            .collect();
        let (chol, jitter) =
            Cholesky::with_jitter(&symmetric_lower(n, |i, j| lower[i * n + j]), 1.0).unwrap();
        assert_eq!(jitter, 0.0);
        let inv = chol.inverse();
        let xt = chol.inverse_factor_columns();
        for i in 0..n {
            for j in 0..n {
                let e: f64 = (0..n).map(|m| k[i * n + m] * inv[(m, j)]).sum();
                assert!((e - if i == j { 1.0 } else { 0.0 }).abs() < 1e-8, "n = {n}");
                // K⁻¹ = Xᵀ X.
                let from_x: f64 = (0..n).map(|m| xt[i * n + m] * xt[j * n + m]).sum();
                assert!((from_x - inv[(i, j)]).abs() < 1e-8, "n = {n}");
            }
        }
        // X times a 3-column block agrees with the dense product.
        let m = 3;
        let block: Vec<f64> = (0..n * m).map(|p| (p % 7) as f64 - 3.0).collect();
        let xb = lower_times(&xt, &block, n, m);
        for c in 0..m {
            for r in 0..n {
                let e: f64 = (0..n).map(|q| xt[q * n + r] * block[c * n + q]).sum();
                assert!((e - xb[(r, c)]).abs() < 1e-9, "n = {n}");
            }
        }
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
        let x = chol.solve(&b);
        for i in 0..n {
            let e: f64 = (0..n).map(|m| k[i * n + m] * x[m]).sum();
            assert!((e - b[i]).abs() < 1e-8, "n = {n}");
        }
        if n == 1 {
            assert!((chol.log_det_half() - 0.5 * 1.1f64.ln()).abs() < 1e-15);
        }
    }

    #[test]
    fn not_positive_definite_is_refused() {
        // [[1, 2], [2, 1]] has eigenvalue −1: no jitter up to 1e-4 helps.
        let indefinite = [1.0, 0.0, 2.0, 1.0];
        let a = symmetric_lower(2, |i, j| indefinite[i * 2 + j]);
        assert!(Cholesky::with_jitter(&a, 1.0).is_none());
        let nan = [f64::NAN, 0.0, 0.0, 1.0];
        let not_finite = symmetric_lower(2, |i, j| nan[i * 2 + j]);
        assert!(Cholesky::with_jitter(&not_finite, 1.0).is_none());
    }
}
