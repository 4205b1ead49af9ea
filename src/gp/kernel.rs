//! Stationary ARD kernels as functions of the scaled squared distance
//! `r² = Σ_j (Δ_j / ℓ_j)²`, with their derivative in `r²` (which carries every gradient:
//! lengthscales, inputs).

use crate::spec::KernelKind;

const SQRT5: f64 = 2.236_067_977_499_79;

/// `k(r²)` for unit signal variance.
#[inline]
pub(crate) fn value(kind: KernelKind, r2: f64) -> f64 {
    match kind {
        KernelKind::Matern52 => {
            let r = r2.max(0.0).sqrt();
            (1.0 + SQRT5 * r + 5.0 / 3.0 * r2) * (-SQRT5 * r).exp()
        }
        KernelKind::Se => (-0.5 * r2).exp(),
    }
}

/// `(k(r²), dk/d(r²))` for unit signal variance; finite at `r = 0` for both kernels.
#[inline]
pub(crate) fn value_and_slope(kind: KernelKind, r2: f64) -> (f64, f64) {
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
