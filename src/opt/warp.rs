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
//! Before the warp, values far worse than most (below Tukey's "far out" fence, `Q1 − 3·IQR`,
//! in maximisation form) are squeezed into one IQR below the fence. A single made-up penalty
//! (100 among values in [0, 1], or 1e150) would otherwise set the scale of the
//! standardisation, and the values that matter would all look the same to the GP. The
//! squeeze keeps the order too (values hundreds of IQRs out tie at its bound), and it never
//! touches the upper tail, where the optimum is. Bounded objectives such as Hartmann or
//! Ackley did not reach the fence in any of the benchmark runs (BENCHMARKS.md).
//! ParEGO and EHVI use the squeeze alone, per objective ([`squeeze_bad_tails`]), without
//! the warp.
//!
//! λ is the best of a fixed grid (`LAMBDA_MIN..=LAMBDA_MAX` in steps of `LAMBDA_STEP`), so the
//! warp is a deterministic function of the values and resumed runs stay bit-identical.

use rayon::prelude::*;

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

/// The grid's λ of highest profile likelihood (the first of equals). The grid points are
/// scored on the caller's pool and compared in grid order, so the choice does not depend on
/// the thread count.
fn best_lambda(z: &[f64]) -> f64 {
    let steps = ((LAMBDA_MAX - LAMBDA_MIN) / LAMBDA_STEP).round() as usize;
    let scored: Vec<(f64, Option<f64>)> = (0..=steps)
        .into_par_iter()
        .map(|k| {
            let lambda = LAMBDA_MIN + LAMBDA_STEP * k as f64;
            (lambda, profile_log_likelihood(z, lambda))
        })
        .collect();
    let mut best = (f64::NEG_INFINITY, 1.0);
    for (lambda, ll) in scored {
        if let Some(ll) = ll {
            if ll > best.0 {
                best = (ll, lambda);
            }
        }
    }
    best.1
}

/// The warped values: the far lower tail squeezed, standardised, then Yeo–Johnson with the
/// profile-likelihood λ. Fewer than three values, or values that are all equal, are returned
/// unchanged (the GP standardises them itself).
pub(crate) fn yeo_johnson(y: &[f64]) -> Vec<f64> {
    let y = squeeze_far_lower_tail(y);
    match standardised(&y) {
        Some(z) => {
            let lambda = best_lambda(&z);
            z.iter().map(|&v| transform(v, lambda)).collect()
        }
        None => y,
    }
}

/// Tukey's "far out" fence, in interquartile ranges below the first quartile.
const FENCE_IQR: f64 = 3.0;
/// How far below the fence (in interquartile ranges) the squeezed tail may reach.
const TAIL_IQR: f64 = 1.0;

/// Values below `Q1 − 3·IQR` (in maximisation form: far worse than most) are squeezed into
/// one IQR below that fence by `L − s·(1 − e^{−(L − y)/s})`, which is increasing (strictly,
/// until values hundreds of IQRs out all land on `L − s`), continuous with slope 1 at the
/// fence, and bounded. One penalty-like value (100 among values in [0, 1], or 1e150) would
/// otherwise set the scale of the standardisation, and the GP would see the values that
/// matter as flat. The upper tail, where the optimum is, is untouched.
pub(crate) fn squeeze_far_lower_tail(y: &[f64]) -> Vec<f64> {
    let mut sorted = y.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (q1, q3) = (quantile(&sorted, 0.25), quantile(&sorted, 0.75));
    let iqr = q3 - q1;
    if !(iqr > 0.0 && iqr.is_finite()) {
        return y.to_vec();
    }
    let fence = q1 - FENCE_IQR * iqr;
    let s = TAIL_IQR * iqr;
    y.iter()
        .map(|&v| {
            if v < fence {
                fence - s * (-(-(fence - v) / s).exp_m1())
            } else {
                v
            }
        })
        .collect()
}

/// Each objective's far bad tail squeezed in minimisation-form rows (every row the same
/// length): [`squeeze_far_lower_tail`] on the negated column. ParEGO squeezes before it takes
/// the observed ranges, EHVI before its GPs, front and reference point, so that one far-off
/// value cannot stretch an objective's scale and flatten the others' differences.
pub(crate) fn squeeze_bad_tails(mut rows: Vec<&mut Vec<f64>>) {
    let k = rows.first().map_or(0, |r| r.len());
    for j in 0..k {
        let negated: Vec<f64> = rows.iter().map(|r| -r[j]).collect();
        for (r, v) in rows.iter_mut().zip(squeeze_far_lower_tail(&negated)) {
            r[j] = -v;
        }
    }
}

/// The `p`-quantile of sorted values, interpolating linearly between order statistics.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * p;
    let i = h.floor() as usize;
    let j = (i + 1).min(n - 1);
    sorted[i] + (sorted[j] - sorted[i]) * (h - i as f64)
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
    fn a_far_out_bad_value_is_squeezed_below_the_fence_and_the_rest_is_untouched() {
        // Twenty values in [-0.95, 0] (maximisation form), then one far worse.
        let good: Vec<f64> = (0..20).map(|i| -f64::from(i) / 20.0).collect();
        let mut spreads = Vec::new();
        for outlier in [-100.0, -1e150, -f64::MAX] {
            let mut y = good.clone();
            y.push(outlier);
            let mut sorted = y.clone();
            sorted.sort_by(f64::total_cmp);
            let (q1, q3) = (quantile(&sorted, 0.25), quantile(&sorted, 0.75));
            let fence = q1 - FENCE_IQR * (q3 - q1);
            let squeezed = squeeze_far_lower_tail(&y);
            assert_eq!(squeezed[..20], good[..]);
            assert!(squeezed[20] < fence && squeezed[20] >= fence - TAIL_IQR * (q3 - q1));
            // After the warp the values that matter still span most of the range.
            let w = yeo_johnson(&y);
            let spread = (w[0] - w[19]) / (w[0] - w[20]);
            assert!(spread > 0.3, "outlier {outlier}: spread {spread}");
            spreads.push(spread);
        }
        // However far out the value is, the model sees (almost) the same thing.
        assert!((spreads[0] - spreads[2]).abs() < 0.05, "{spreads:?}");
    }

    #[test]
    fn only_values_past_the_fence_move() {
        let y = [0.0, -0.5, -1.0, -1.5, -2.0, -2.5, 3.0, -40.0];
        let squeezed = squeeze_far_lower_tail(&y);
        assert_eq!(squeezed[..7], y[..7]);
        assert!(squeezed[7] > -40.0);
        let plain = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(squeeze_far_lower_tail(&plain), plain.to_vec());
        assert_eq!(squeeze_far_lower_tail(&[2.0; 5]), vec![2.0; 5]);
    }

    #[test]
    fn degenerate_inputs_are_returned_unchanged() {
        assert_eq!(yeo_johnson(&[1.0, 2.0]), vec![1.0, 2.0]);
        assert_eq!(yeo_johnson(&[5.0; 4]), vec![5.0; 4]);
        assert!(yeo_johnson(&[]).is_empty());
    }
}
