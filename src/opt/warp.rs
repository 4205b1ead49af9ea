//! Output warping for the single-objective GP (BO and cBO): the Yeo–Johnson power transform
//! (Yeo & Johnson 2000) of the standardised training values, with its exponent λ chosen by
//! profile likelihood, as HEBO (Cowen-Rivers et al. 2022) does before fitting its GP.
//!
//! Objectives such as a gait's speed, or Hartmann-6, are a flat plateau with a few narrow
//! peaks. A stationary GP fitted to such values learns long lengthscales from the plateau and
//! is over-confident near the peaks; after the warp the values are closer to Gaussian and the
//! fit is better calibrated. The warp is strictly increasing, so the order of values (and so
//! the incumbent, the argmax of the mean and the sign of an improvement) is unchanged; the GP,
//! its acquisition and the Kriging believer all work in warped units.
//!
//! λ is the best of a fixed grid (`LAMBDA_MIN..=LAMBDA_MAX` in steps of `LAMBDA_STEP`), so the
//! warp is a deterministic function of the values and resumed runs stay bit-identical.

/// Smallest exponent tried (strong compression of the upper tail).
const LAMBDA_MIN: f64 = -1.0;
/// Largest exponent tried (expansion of the upper tail).
const LAMBDA_MAX: f64 = 2.0;
const LAMBDA_STEP: f64 = 0.025;

/// The Yeo–Johnson transform of one value with exponent `lambda`.
fn transform(y: f64, lambda: f64) -> f64 {
    if y >= 0.0 {
        if lambda.abs() < 1e-12 {
            y.ln_1p()
        } else {
            ((y + 1.0).powf(lambda) - 1.0) / lambda
        }
    } else if (lambda - 2.0).abs() < 1e-12 {
        -(-y).ln_1p()
    } else {
        -((1.0 - y).powf(2.0 - lambda) - 1.0) / (2.0 - lambda)
    }
}

/// Profile log likelihood of `lambda` for standardised values `z` (Gaussian after the
/// transform, with the variance at its maximum-likelihood value).
fn profile_log_likelihood(z: &[f64], lambda: f64) -> Option<f64> {
    let n = z.len() as f64;
    let t: Vec<f64> = z.iter().map(|&v| transform(v, lambda)).collect();
    let mean = t.iter().sum::<f64>() / n;
    let variance = t.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    if !(variance > 0.0 && variance.is_finite()) {
        return None;
    }
    let jacobian: f64 = z.iter().map(|v| v.signum() * v.abs().ln_1p()).sum();
    Some(-0.5 * n * variance.ln() + (lambda - 1.0) * jacobian)
}

/// The exponent the warp of `y` uses (1 is the identity, up to an affine map).
#[cfg(test)]
fn yeo_johnson_lambda(y: &[f64]) -> f64 {
    standardised(y).map_or(1.0, |z| best_lambda(&z))
}

fn standardised(y: &[f64]) -> Option<Vec<f64>> {
    if y.len() < 3 {
        return None;
    }
    let n = y.len() as f64;
    let mean = y.iter().sum::<f64>() / n;
    let sd = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    (sd > 0.0 && sd.is_finite()).then(|| y.iter().map(|v| (v - mean) / sd).collect())
}

fn best_lambda(z: &[f64]) -> f64 {
    let steps = ((LAMBDA_MAX - LAMBDA_MIN) / LAMBDA_STEP).round() as usize;
    let mut best = (f64::NEG_INFINITY, 1.0);
    for k in 0..=steps {
        let lambda = LAMBDA_MIN + LAMBDA_STEP * k as f64;
        if let Some(ll) = profile_log_likelihood(z, lambda) {
            if ll > best.0 {
                best = (ll, lambda);
            }
        }
    }
    best.1
}

/// The warped values: standardised, then Yeo–Johnson with the profile-likelihood λ. Fewer
/// than three values, or values that are all equal, are returned unchanged (the GP
/// standardises them itself).
pub(crate) fn yeo_johnson(y: &[f64]) -> Vec<f64> {
    match standardised(y) {
        Some(z) => {
            let lambda = best_lambda(&z);
            z.iter().map(|&v| transform(v, lambda)).collect()
        }
        None => y.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_warp_is_strictly_increasing_and_finite() {
        // A plateau with a few high peaks (the shape the warp is for) and a long lower tail.
        let y = [
            0.0, 0.01, -0.02, 0.03, 3.2, 0.05, 1.1, -0.01, 0.02, -40.0, 0.0,
        ];
        let w = yeo_johnson(&y);
        assert!(w.iter().all(|v| v.is_finite()));
        for i in 0..y.len() {
            for j in 0..y.len() {
                if y[i] < y[j] {
                    assert!(w[i] < w[j], "{} -> {}, {} -> {}", y[i], w[i], y[j], w[j]);
                } else if y[i] == y[j] {
                    assert_eq!(w[i], w[j]);
                }
            }
        }
    }

    #[test]
    fn a_long_upper_tail_is_compressed_and_gaussian_values_are_left_alone() {
        let peaks = [0.0, 0.01, 0.02, 0.0, 0.03, 0.01, 3.0, 0.02, 0.0, 2.5];
        assert!(yeo_johnson_lambda(&peaks) < 0.5);
        // Symmetric, light-tailed values: λ stays near 1 (the identity).
        let sym: Vec<f64> = (0..41).map(|i| (i as f64 - 20.0) / 10.0).collect();
        assert!((yeo_johnson_lambda(&sym) - 1.0).abs() < 0.3);
    }

    #[test]
    fn degenerate_inputs_are_returned_unchanged() {
        assert_eq!(yeo_johnson(&[1.0, 2.0]), vec![1.0, 2.0]);
        assert_eq!(yeo_johnson(&[5.0; 4]), vec![5.0; 4]);
        assert!(yeo_johnson(&[]).is_empty());
    }
}
