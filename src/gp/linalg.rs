//! Dense symmetric-positive-definite kernels for the GP on flat row-major buffers: Cholesky
//! with jitter retry, triangular inverse, the SPD inverse from it. They run once per
//! likelihood evaluation. Below [`BLOCKED_FROM`] points they are contiguous dot products
//! (they vectorise); from there on they are blocked, so that their O(n³) work is matrix
//! products through nalgebra's `gemm` (matrixmultiply's kernels) and only the
//! [`BLOCK`]-wide diagonal blocks and panels are done here.

use nalgebra::{DMatrix, DMatrixView, DMatrixViewMut};

/// Width of the diagonal blocks of the blocked factorisations.
const BLOCK: usize = 48;

/// From this many points on the factorisations are blocked (below it the `gemm` calls'
/// packing and allocation cost more than they save).
pub(crate) const BLOCKED_FROM: usize = 2 * BLOCK;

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

/// In-place lower Cholesky of the row-major `n × n` matrix `a` (upper triangle ignored and
/// zeroed). `false` when a pivot is not positive.
pub(crate) fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    if n < BLOCKED_FROM {
        return cholesky_rows(a, n);
    }
    // The buffer read column-major is the same symmetric matrix; the factor is formed
    // column-major (lower), then moved into the row-major lower triangle (the transpose).
    if !cholesky_col_major(a, n) {
        return false;
    }
    for c in 0..n {
        for r in c + 1..n {
            // Column-major (r, c), r > c, is row-major (c, r): move it to row-major (r, c).
            a[r * n + c] = a[c * n + r];
            a[c * n + r] = 0.0;
        }
    }
    true
}

/// [`cholesky_in_place`] below [`BLOCKED_FROM`]: row by row, each entry one contiguous dot.
fn cholesky_rows(a: &mut [f64], n: usize) -> bool {
    for i in 0..n {
        for j in 0..=i {
            let (head, row_i) = a.split_at_mut(i * n);
            let row_i = &mut row_i[..n];
            let s = if j < i {
                let row_j = &head[j * n..j * n + j];
                row_i[j] - dot(&row_i[..j], row_j)
            } else {
                row_i[i] - dot(&row_i[..i], &row_i[..i])
            };
            if j == i {
                if s <= 0.0 || !s.is_finite() {
                    return false;
                }
                row_i[i] = s.sqrt();
            } else {
                row_i[j] = s / head[j * n + j];
            }
        }
        for v in &mut a[i * n + i + 1..(i + 1) * n] {
            *v = 0.0;
        }
    }
    true
}

/// Lower Cholesky in place of the column-major `n × n` buffer `a` (only its lower triangle
/// is read), right-looking by blocks of [`BLOCK`] columns: each block's columns are formed
/// left-looking from the block's earlier columns (axpys down contiguous columns), then the
/// trailing matrix takes the block's outer product by `gemm`.
fn cholesky_col_major(a: &mut [f64], n: usize) -> bool {
    let mut k0 = 0;
    while k0 < n {
        let k1 = (k0 + BLOCK).min(n);
        for j in k0..k1 {
            let (left, right) = a.split_at_mut(j * n);
            let col_j = &mut right[j..n];
            for m in k0..j {
                let col_m = &left[m * n + j..m * n + n];
                let ljm = col_m[0];
                if ljm != 0.0 {
                    for (d, s) in col_j.iter_mut().zip(col_m) {
                        *d -= ljm * s;
                    }
                }
            }
            let pivot = col_j[0];
            if pivot <= 0.0 || !pivot.is_finite() {
                return false;
            }
            let root = pivot.sqrt();
            for v in col_j.iter_mut() {
                *v /= root;
            }
        }
        if k1 < n {
            // A22 -= L21 L21ᵀ, its lower part: per block of trailing columns [c0, c1), rows
            // c0..n take L21[c0..n] · L21[c0..c1]ᵀ.
            let l21 = DMatrixView::from_slice(a, n, n)
                .view((k1, k0), (n - k1, k1 - k0))
                .clone_owned();
            let l21t = l21.transpose();
            let mut full = DMatrixViewMut::from_slice(a, n, n);
            let mut c0 = k1;
            while c0 < n {
                let c1 = (c0 + BLOCK).min(n);
                full.view_mut((c0, c0), (n - c0, c1 - c0)).gemm(
                    -1.0,
                    &l21.rows(c0 - k1, n - c0),
                    &l21t.columns(c0 - k1, c1 - c0),
                    1.0,
                );
                c0 = c1;
            }
        }
        k0 = k1;
    }
    true
}

/// Cholesky of `k` with diagonal jitter `0, 1e-10 … 1e-4 × signal` tried in turn.
/// Returns the factor and the jitter used.
pub(crate) fn cholesky_with_jitter(k: &[f64], n: usize, signal: f64) -> Option<(Vec<f64>, f64)> {
    const JITTERS: [f64; 7] = [0.0, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-4];
    let mut l = k.to_vec();
    for jitter in JITTERS {
        if jitter > 0.0 {
            l.copy_from_slice(k);
            for i in 0..n {
                l[i * n + i] += jitter * signal;
            }
        }
        if cholesky_in_place(&mut l, n) {
            return Some((l, jitter * signal));
        }
    }
    None
}

/// Solves `L x = b` (forward substitution), `L` row-major lower.
pub(crate) fn solve_lower(l: &[f64], n: usize, b: &[f64]) -> Vec<f64> {
    let mut x = vec![0.0; n];
    for i in 0..n {
        let row = &l[i * n..i * n + i];
        x[i] = (b[i] - dot(row, &x[..i])) / l[i * n + i];
    }
    x
}

/// Solves `Lᵀ x = b` (back substitution), `L` row-major lower.
pub(crate) fn solve_lower_transpose(l: &[f64], n: usize, b: &[f64]) -> Vec<f64> {
    let mut x = b.to_vec();
    for i in (0..n).rev() {
        x[i] /= l[i * n + i];
        let xi = x[i];
        for (xm, lim) in x[..i].iter_mut().zip(&l[i * n..i * n + i]) {
            *xm -= lim * xi;
        }
    }
    x
}

/// `X = L⁻¹` stored column-major (column `k` contiguous at `[k n, (k+1) n)`, zero above the
/// diagonal), which is also `Xᵀ` row-major.
pub(crate) fn inverse_lower_columns(l: &[f64], n: usize) -> Vec<f64> {
    if n < BLOCKED_FROM {
        return inverse_rows(l, n);
    }
    // Row-major lower `l` read column-major is `Lᵀ`.
    let lower = DMatrixView::from_slice(l, n, n).transpose();
    lower_inverse(&lower.as_view()).data.into()
}

/// The inverse of a lower-triangular column-major matrix: recursive halves,
/// `[[A, 0], [B, C]]⁻¹ = [[A⁻¹, 0], [−C⁻¹ B A⁻¹, C⁻¹]]`, the products by `gemm`.
fn lower_inverse(l: &DMatrixView<f64>) -> DMatrix<f64> {
    let n = l.nrows();
    if n <= BLOCK {
        // Column k of X solves L x = e_k by forward substitution from row k on.
        let mut x = DMatrix::zeros(n, n);
        for k in 0..n {
            let mut col = x.column_mut(k);
            col[k] = 1.0 / l[(k, k)];
            for i in k + 1..n {
                let mut s = 0.0;
                for m in k..i {
                    s += l[(i, m)] * col[m];
                }
                col[i] = -s / l[(i, i)];
            }
        }
        return x;
    }
    let h = n / 2;
    let a_inv = lower_inverse(&l.view((0, 0), (h, h)));
    let c_inv = lower_inverse(&l.view((h, h), (n - h, n - h)));
    let b_a_inv = l.view((h, 0), (n - h, h)) * &a_inv;
    let mut x = DMatrix::zeros(n, n);
    x.view_mut((0, 0), (h, h)).copy_from(&a_inv);
    x.view_mut((h, h), (n - h, n - h)).copy_from(&c_inv);
    x.view_mut((h, 0), (n - h, h))
        .gemm(-1.0, &c_inv, &b_a_inv, 0.0);
    x
}

/// The entries `(K⁻¹)_{ab}`, `a ≤ b`, of `K⁻¹ = Xᵀ X` from [`inverse_lower_columns`]
/// (column-major `X`), as a column-major buffer: column `b` holds rows `0..=b`; the rest is
/// not filled. Dots below [`BLOCKED_FROM`]; above, per block of columns `J = [j0, j1)`,
/// rows `0..j1` are `Xᵀ[0..j1, j0..n] · X[j0..n, J]` (X is zero above its diagonal).
pub(crate) fn spd_inverse_upper(xt: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * n];
    if n < BLOCKED_FROM {
        for b in 0..n {
            let col_b = &xt[b * n + b..(b + 1) * n];
            for a in 0..=b {
                out[b * n + a] = dot(&xt[a * n + b..(a + 1) * n], col_b);
            }
        }
        return out;
    }
    let x = DMatrixView::from_slice(xt, n, n);
    // Owned, not a view with swapped strides: nalgebra's small-matrix `gemm` path indexes
    // past the buffer of a view whose row stride is not 1.
    let x_t = x.transpose();
    let mut k_inv = DMatrixViewMut::from_slice(&mut out, n, n);
    let mut j0 = 0;
    while j0 < n {
        let j1 = (j0 + BLOCK).min(n);
        k_inv.view_mut((0, j0), (j1, j1 - j0)).gemm(
            1.0,
            &x_t.view((0, j0), (j1, n - j0)),
            &x.view((j0, j0), (n - j0, j1 - j0)),
            0.0,
        );
        j0 = j1;
    }
    out
}

/// [`inverse_lower_columns`] below [`BLOCKED_FROM`]: column by column, each entry one dot.
fn inverse_rows(l: &[f64], n: usize) -> Vec<f64> {
    let mut xt = vec![0.0; n * n];
    for k in 0..n {
        let col = &mut xt[k * n..(k + 1) * n];
        col[k] = 1.0 / l[k * n + k];
        for i in k + 1..n {
            let s = dot(&l[i * n + k..i * n + i], &col[k..i]);
            col[i] = -s / l[i * n + i];
        }
    }
    xt
}

/// `K⁻¹ = Xᵀ X` from [`inverse_lower_columns`], full row-major (the fit forms its entries
/// on the fly; this is the reference for tests).
#[cfg(test)]
pub(crate) fn spd_inverse(xt: &[f64], n: usize) -> Vec<f64> {
    let mut inv = vec![0.0; n * n];
    for a in 0..n {
        for b in 0..=a {
            let v = dot(&xt[a * n + a..(a + 1) * n], &xt[b * n + a..(b + 1) * n]);
            inv[a * n + b] = v;
            inv[b * n + a] = v;
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unblocked and blocked (whole blocks, a ragged last one, two levels of the triangular
    /// inverse's recursion).
    #[test]
    fn inverse_and_solves_agree() {
        for n in [7, BLOCK, BLOCKED_FROM, BLOCKED_FROM + 5, 130, 250] {
            inverse_and_solves_agree_at(n);
        }
    }

    fn inverse_and_solves_agree_at(n: usize) {
        let mut k = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let d = i as f64 - j as f64;
                k[i * n + j] = (-0.1 * d * d).exp() + if i == j { 0.1 } else { 0.0 };
            }
        }
        let (l, jitter) = cholesky_with_jitter(&k, n, 1.0).unwrap();
        assert_eq!(jitter, 0.0);
        for i in 0..n {
            for j in i + 1..n {
                assert_eq!(l[i * n + j], 0.0, "n = {n}: the factor is lower");
            }
        }
        let xt = inverse_lower_columns(&l, n);
        let inv = spd_inverse(&xt, n);
        let upper = spd_inverse_upper(&xt, n);
        for b in 0..n {
            for a in 0..=b {
                assert!((upper[b * n + a] - inv[a * n + b]).abs() < 1e-8, "n = {n}");
            }
        }
        for i in 0..n {
            for j in 0..n {
                let e: f64 = (0..n).map(|m| k[i * n + m] * inv[m * n + j]).sum();
                assert!((e - if i == j { 1.0 } else { 0.0 }).abs() < 1e-8, "n = {n}");
            }
        }
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
        let x = solve_lower_transpose(&l, n, &solve_lower(&l, n, &b));
        for i in 0..n {
            let e: f64 = (0..n).map(|m| k[i * n + m] * x[m]).sum();
            assert!((e - b[i]).abs() < 1e-8, "n = {n}");
        }
    }
}
