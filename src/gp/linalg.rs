//! Dense symmetric-positive-definite kernels for the GP on flat row-major buffers: Cholesky
//! with jitter retry, triangular inverse, the SPD inverse from it. Written as contiguous dot
//! products and axpys (they vectorise) because they run once per likelihood evaluation.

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

    #[test]
    fn inverse_and_solves_agree() {
        let n = 7;
        let mut k = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let d = i as f64 - j as f64;
                k[i * n + j] = (-0.1 * d * d).exp() + if i == j { 0.1 } else { 0.0 };
            }
        }
        let (l, jitter) = cholesky_with_jitter(&k, n, 1.0).unwrap();
        assert_eq!(jitter, 0.0);
        let inv = spd_inverse(&inverse_lower_columns(&l, n), n);
        for i in 0..n {
            for j in 0..n {
                let e: f64 = (0..n).map(|m| k[i * n + m] * inv[m * n + j]).sum();
                assert!((e - if i == j { 1.0 } else { 0.0 }).abs() < 1e-10);
            }
        }
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
        let x = solve_lower_transpose(&l, n, &solve_lower(&l, n, &b));
        for i in 0..n {
            let e: f64 = (0..n).map(|m| k[i * n + m] * x[m]).sum();
            assert!((e - b[i]).abs() < 1e-10);
        }
    }
}
