//! Stationary ARD kernels as functions of the scaled squared distance
//! `r² = Σ_j (Δ_j / ℓ_j)²`, with their derivative in `r²` (which carries every gradient:
//! lengthscales, inputs). The GP evaluates them four points at a time (SIMD `sqrt`, `exp`).

use crate::spec::KernelKind;
use wide::f64x4;

const SQRT5: f64 = 2.236_067_977_499_79;

/// `k(r²)` for unit signal variance, scalar, with libm's `exp` (the reference the SIMD
/// kernel is tested against).
#[cfg(test)]
fn value(kind: KernelKind, r2: f64) -> f64 {
    match kind {
        KernelKind::Matern52 => {
            let r = r2.max(0.0).sqrt();
            (1.0 + SQRT5 * r + 5.0 / 3.0 * r2) * (-SQRT5 * r).exp()
        }
        KernelKind::Se => (-0.5 * r2).exp(),
    }
}

/// [`value_and_slope`] at four points at once: SIMD `sqrt` and `exp` (the `wide` crate's,
/// within an ulp or two of libm's; the same bytes on every x86-64 machine, since the
/// instructions are fixed at compile time). Every kernel matrix and cross-kernel vector of
/// the GP goes through it: the kernel's `exp` was the largest single cost of a fit and of
/// scoring candidates.
#[inline]
pub(crate) fn values_and_slopes_x4(kind: KernelKind, r2: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    let r2 = f64x4::from(r2).max(f64x4::ZERO);
    let (k, slope) = match kind {
        KernelKind::Matern52 => {
            let r = r2.sqrt();
            let e = (r * -SQRT5).exp();
            let k = (f64x4::ONE + r * SQRT5 + r2 * (5.0 / 3.0)) * e;
            (k, (f64x4::ONE + r * SQRT5) * e * (-5.0 / 6.0))
        }
        KernelKind::Se => {
            let k = (r2 * -0.5).exp();
            (k, k * -0.5)
        }
    };
    (k.to_array(), slope.to_array())
}

/// [`values_and_slopes_x4`] over a whole slice: `values[i], slopes[i]` of `r2[i]`.
pub(crate) fn values_and_slopes(
    kind: KernelKind,
    r2: &[f64],
    values: &mut [f64],
    slopes: &mut [f64],
) {
    debug_assert!(r2.len() == values.len() && r2.len() == slopes.len());
    // Whole chunks of four as fixed-size arrays (a variable-length copy is a `memcpy` call
    // per chunk, which cost about as much as the kernel at n = 50), then the tail padded.
    let mut r2s = r2.chunks_exact(4);
    let mut vs = values.chunks_exact_mut(4);
    let mut ss = slopes.chunks_exact_mut(4);
    for ((r, v), s) in (&mut r2s).zip(&mut vs).zip(&mut ss) {
        let (v4, s4) = values_and_slopes_x4(kind, [r[0], r[1], r[2], r[3]]);
        v.copy_from_slice(&v4);
        s.copy_from_slice(&s4);
    }
    let (r, v, s) = (r2s.remainder(), vs.into_remainder(), ss.into_remainder());
    if !r.is_empty() {
        let mut four = [0.0; 4];
        four[..r.len()].copy_from_slice(r);
        let (v4, s4) = values_and_slopes_x4(kind, four);
        v.copy_from_slice(&v4[..r.len()]);
        s.copy_from_slice(&s4[..r.len()]);
    }
}

/// `(k(r²), dk/d(r²))` for unit signal variance; finite at `r = 0` for both kernels. Scalar,
/// with libm's `exp`: the reference of [`values_and_slopes_x4`].
#[cfg(test)]
fn value_and_slope(kind: KernelKind, r2: f64) -> (f64, f64) {
    match kind {
        KernelKind::Matern52 => {
            let r = r2.max(0.0).sqrt();
            let e = (-SQRT5 * r).exp();
            let k = (1.0 + SQRT5 * r + 5.0 / 3.0 * r2) * e;
            (k, -5.0 / 6.0 * (1.0 + SQRT5 * r) * e)
        }
        KernelKind::Se => {
            let k = (-0.5 * r2).exp();
            (k, -0.5 * k)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_at_once_match_the_scalar_kernel() {
        for kind in [KernelKind::Matern52, KernelKind::Se] {
            let r2 = [0.0, 1e-12, 0.3, 1.0, 4.0, 25.0, 400.0];
            let (mut values, mut slopes) = ([0.0; 7], [0.0; 7]);
            values_and_slopes(kind, &r2, &mut values, &mut slopes);
            for ((v, s), r2) in values.iter().zip(&slopes).zip(r2) {
                let (ev, es) = value_and_slope(kind, r2);
                assert!(
                    (v - ev).abs() <= 1e-14 * ev.abs().max(1e-300),
                    "{kind:?} {r2}"
                );
                assert!(
                    (s - es).abs() <= 1e-14 * es.abs().max(1e-300),
                    "{kind:?} {r2}"
                );
            }
        }
    }

    #[test]
    fn slope_matches_finite_difference() {
        for kind in [KernelKind::Matern52, KernelKind::Se] {
            for r2 in [0.01, 0.3, 1.0, 4.0] {
                let h = 1e-6;
                let fd = (value(kind, r2 + h) - value(kind, r2 - h)) / (2.0 * h);
                let (k, slope) = value_and_slope(kind, r2);
                assert!((k - value(kind, r2)).abs() < 1e-15);
                assert!((fd - slope).abs() < 1e-7, "{kind:?} {r2}: {fd} vs {slope}");
            }
        }
    }
}
