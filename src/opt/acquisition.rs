//! Acquisition functions over a GP posterior (issue 4): log-EI (the numerically safe form of
//! Ament et al. 2023, "Unexpected improvements to expected improvement"), EI, UCB and PI,
//! with gradients in x from [`PredictionGradient`]. MAXIMISATION convention: improvement is
//! `mean − best`; the optimizer flips signs for minimisation. Also the standard normal
//! functions they need (erfc after W. J. Cody's rational approximations). Owned by helper `gp`.

use crate::gp::PredictionGradient;
use crate::spec::AcquisitionKind;

/// An acquisition function; larger is better.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Acquisition {
    /// `ln EI`, finite far into the tail where EI underflows.
    LogEi {
        xi: f64,
    },
    Ei {
        xi: f64,
    },
    /// `mean + sqrt(beta · variance)`.
    Ucb {
        beta: f64,
    },
    /// `Φ((mean − best − xi) / σ)`.
    Pi {
        xi: f64,
    },
}

/// Variances below this are treated as this (keeps z and ln σ finite at data points).
const MIN_VARIANCE: f64 = 1e-30;

impl Acquisition {
    /// The acquisition a spec names; EI maps to the numerically safe log-EI.
    pub fn from_spec(kind: AcquisitionKind, beta: f64) -> Self {
        match kind {
            AcquisitionKind::Ei => Acquisition::LogEi { xi: 0.0 },
            AcquisitionKind::Ucb => Acquisition::Ucb { beta },
            AcquisitionKind::Pi => Acquisition::Pi { xi: 0.0 },
        }
    }

    /// Value at a posterior `(mean, variance)` given the incumbent `best`.
    pub fn value(&self, mean: f64, variance: f64, best: f64) -> f64 {
        let sigma = variance.max(MIN_VARIANCE).sqrt();
        match *self {
            Acquisition::LogEi { xi } => {
                let z = (mean - best - xi) / sigma;
                log_h(z) + sigma.ln()
            }
            Acquisition::Ei { xi } => {
                let z = (mean - best - xi) / sigma;
                sigma * (normal_pdf(z) + z * normal_cdf(z))
            }
            Acquisition::Ucb { beta } => mean + (beta * variance.max(0.0)).sqrt(),
            Acquisition::Pi { xi } => normal_cdf((mean - best - xi) / sigma),
        }
    }

    /// Value and gradient in x (the coordinates of `p`'s gradients).
    pub fn value_and_gradient(&self, p: &PredictionGradient, best: f64) -> (f64, Vec<f64>) {
        let clamped = p.variance <= MIN_VARIANCE;
        let variance = p.variance.max(MIN_VARIANCE);
        let sigma = variance.sqrt();
        // dσ/dx = dvar/dx / (2σ); zero where the variance is clamped.
        let d_sigma: Vec<f64> = p
            .d_variance
            .iter()
            .map(|dv| if clamped { 0.0 } else { dv / (2.0 * sigma) })
            .collect();
        let value = self.value(p.mean, p.variance, best);
        let gradient = match *self {
            Acquisition::LogEi { xi } => {
                let z = (p.mean - best - xi) / sigma;
                // d ln h / dz = Φ(z) / h(z), evaluated in log space for the far tail.
                let ratio = (log_normal_cdf(z) - log_h(z)).exp();
                p.d_mean
                    .iter()
                    .zip(&d_sigma)
                    .map(|(dm, ds)| {
                        let dz = (dm - z * ds) / sigma;
                        ratio * dz + ds / sigma
                    })
                    .collect()
            }
            Acquisition::Ei { xi } => {
                let z = (p.mean - best - xi) / sigma;
                let (cdf, pdf) = (normal_cdf(z), normal_pdf(z));
                p.d_mean
                    .iter()
                    .zip(&d_sigma)
                    .map(|(dm, ds)| cdf * dm + pdf * ds)
                    .collect()
            }
            Acquisition::Ucb { beta } => {
                let root_beta = beta.max(0.0).sqrt();
                p.d_mean
                    .iter()
                    .zip(&d_sigma)
                    .map(|(dm, ds)| dm + root_beta * ds)
                    .collect()
            }
            Acquisition::Pi { xi } => {
                let z = (p.mean - best - xi) / sigma;
                let pdf = normal_pdf(z);
                p.d_mean
                    .iter()
                    .zip(&d_sigma)
                    .map(|(dm, ds)| pdf * (dm - z * ds) / sigma)
                    .collect()
            }
        };
        (value, gradient)
    }
}

const FRAC_1_SQRT_2PI: f64 = 0.398_942_280_401_432_7;
const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;
/// `ln(π/2) / 2`.
const HALF_LN_PI_OVER_2: f64 = 0.225_791_352_644_727_4;

/// `ln φ(z)`.
pub(crate) fn log_normal_pdf(z: f64) -> f64 {
    -0.5 * z * z - LN_SQRT_2PI
}

/// Standard normal density.
pub fn normal_pdf(z: f64) -> f64 {
    FRAC_1_SQRT_2PI * (-0.5 * z * z).exp()
}

/// Standard normal distribution function, accurate in both tails.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z * std::f64::consts::FRAC_1_SQRT_2)
}

/// `ln Φ(z)`, finite for every finite z.
pub fn log_normal_cdf(z: f64) -> f64 {
    if z < -1.0 {
        let t = -z * std::f64::consts::FRAC_1_SQRT_2;
        (0.5 * erfcx(t)).ln() - t * t
    } else if z > 0.0 {
        (-0.5 * erfc(z * std::f64::consts::FRAC_1_SQRT_2)).ln_1p()
    } else {
        normal_cdf(z).ln()
    }
}

/// `ln h(z)` with `h(z) = φ(z) + z Φ(z)` (so EI = σ h(z)), after Ament et al. 2023, eq. (9).
pub fn log_h(z: f64) -> f64 {
    if z > -1.0 {
        (normal_pdf(z) + z * normal_cdf(z)).ln()
    } else if z > -1.0 / f64::EPSILON.sqrt() {
        let t = -z * std::f64::consts::FRAC_1_SQRT_2;
        -0.5 * z * z - LN_SQRT_2PI + log1mexp((erfcx(t) * -z).ln() + HALF_LN_PI_OVER_2)
    } else {
        -0.5 * z * z - LN_SQRT_2PI - 2.0 * (-z).ln()
    }
}

/// `ln Σ_i e^{l_i}` of finite terms `logs` and, when `grads` holds one gradient per term
/// (each of `dims` values), the gradient of that logarithm, `Σ_i softmax(l)_i ∇l_i`. `−∞` and
/// a zero gradient when there are no terms. The sum behind log-EHVI's cells and the composite
/// ParEGO's quadrature.
pub(crate) fn log_sum_exp_with_gradient(
    logs: &[f64],
    grads: &[Vec<f64>],
    dims: usize,
) -> (f64, Vec<f64>) {
    let top = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return (f64::NEG_INFINITY, vec![0.0; dims]);
    }
    let weights: Vec<f64> = logs.iter().map(|l| (l - top).exp()).collect();
    let sum: f64 = weights.iter().sum();
    let mut gradient = vec![0.0; dims];
    for (w, g) in weights.iter().zip(grads) {
        for (out, gi) in gradient.iter_mut().zip(g) {
            *out += w / sum * gi;
        }
    }
    (top + sum.ln(), gradient)
}

/// `ln(1 − eˣ)` for `x < 0`, accurate near 0 and far below it; `−∞` for `x ≥ 0`.
pub(crate) fn log1mexp(x: f64) -> f64 {
    if x >= 0.0 {
        f64::NEG_INFINITY
    } else if x > -std::f64::consts::LN_2 {
        (-x.exp_m1()).ln()
    } else {
        (-x.exp()).ln_1p()
    }
}

// W. J. Cody, "Rational Chebyshev approximations for the error function", Math. Comp. 1969.
const A: [f64; 5] = [
    3.161_123_743_870_565_6,
    113.864_154_151_050_16,
    377.485_237_685_302,
    3_209.377_589_138_469_4,
    0.185_777_706_184_603_15,
];
const B: [f64; 4] = [
    23.601_290_952_344_122,
    244.024_637_934_444_17,
    1_282.616_526_077_372_3,
    2_844.236_833_439_171,
];
const C: [f64; 9] = [
    0.564_188_496_988_670_1,
    8.883_149_794_388_376,
    66.119_190_637_141_63,
    298.635_138_197_400_1,
    881.952_221_241_769,
    1_712.047_612_634_070_7,
    2_051.078_377_826_071_6,
    1_230.339_354_797_997_2,
    2.153_115_354_744_038_5e-8,
];
const D: [f64; 8] = [
    15.744_926_110_709_835,
    117.693_950_891_312_5,
    537.181_101_862_009_9,
    1_621.389_574_566_690_2,
    3_290.799_235_733_459_7,
    4_362.619_090_143_247,
    3_439.367_674_143_721_6,
    1_230.339_354_803_749_5,
];
const P: [f64; 6] = [
    0.305_326_634_961_232_36,
    0.360_344_899_949_804_45,
    0.125_781_726_111_229_24,
    0.016_083_785_148_742_275,
    6.587_491_615_298_378e-4,
    0.016_315_387_137_302_097,
];
const Q: [f64; 5] = [
    2.568_520_192_289_822,
    1.872_952_849_923_460_4,
    0.527_905_102_951_428_4,
    0.060_518_341_312_441_32,
    0.002_335_204_976_268_691_8,
];
const FRAC_1_SQRT_PI: f64 = 0.564_189_583_547_756_3;

/// `erf(x)` for `|x| <= 0.46875`.
fn erf_small(x: f64) -> f64 {
    let ysq = x * x;
    let mut num = A[4] * ysq;
    let mut den = ysq;
    for i in 0..3 {
        num = (num + A[i]) * ysq;
        den = (den + B[i]) * ysq;
    }
    x * (num + A[3]) / (den + B[3])
}

/// `exp(y²) erfc(y)` for `y > 0.46875`.
fn erfcx_large(y: f64) -> f64 {
    if y <= 4.0 {
        let mut num = C[8] * y;
        let mut den = y;
        for i in 0..7 {
            num = (num + C[i]) * y;
            den = (den + D[i]) * y;
        }
        (num + C[7]) / (den + D[7])
    } else if y >= 6.71e7 {
        FRAC_1_SQRT_PI / y
    } else {
        let ysq = 1.0 / (y * y);
        let mut num = P[5] * ysq;
        let mut den = ysq;
        for i in 0..4 {
            num = (num + P[i]) * ysq;
            den = (den + Q[i]) * ysq;
        }
        let r = ysq * (num + P[4]) / (den + Q[4]);
        (FRAC_1_SQRT_PI - r) / y
    }
}

/// `exp(-y²)` computed as Cody does, splitting y to keep the product accurate.
fn exp_neg_square(y: f64) -> f64 {
    let ysq = (y * 16.0).trunc() / 16.0;
    let del = (y - ysq) * (y + ysq);
    (-ysq * ysq).exp() * (-del).exp()
}

/// Complementary error function, relative accuracy near machine precision.
pub fn erfc(x: f64) -> f64 {
    let y = x.abs();
    if y <= 0.46875 {
        return 1.0 - erf_small(x);
    }
    let upper = if y >= 26.543 {
        0.0
    } else {
        exp_neg_square(y) * erfcx_large(y)
    };
    if x < 0.0 {
        2.0 - upper
    } else {
        upper
    }
}

/// Scaled complementary error function `exp(x²) erfc(x)`; `+∞` below about −26.6.
pub fn erfcx(x: f64) -> f64 {
    if x.abs() <= 0.46875 {
        return (x * x).exp() * (1.0 - erf_small(x));
    }
    if x > 0.0 {
        erfcx_large(x)
    } else if x < -26.628 {
        f64::INFINITY
    } else {
        let y = -x;
        2.0 / exp_neg_square(y) - erfcx_large(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_reference_values() {
        // Reference values from high-precision tables.
        let cases = [
            (0.0, 1.0),
            (0.3, 0.671_373_240_540_872_6),
            (1.0, 0.157_299_207_050_285_13),
            (-1.0, 1.842_700_792_949_715),
            (3.0, 2.209_049_699_858_544e-5),
            (5.0, 1.537_459_794_428_034_8e-12),
            (10.0, 2.088_487_583_762_545e-45),
        ];
        for (x, want) in cases {
            let got = erfc(x);
            assert!(
                ((got - want) / want).abs() < 1e-14,
                "erfc({x}) = {got}, want {want}"
            );
        }
    }

    #[test]
    fn log_h_is_continuous_across_branches() {
        for z in [-1.0, -1.0 / f64::EPSILON.sqrt()] {
            let (a, b) = (log_h(z - 1e-9 * z.abs()), log_h(z + 1e-9 * z.abs()));
            assert!((a - b).abs() < 1e-6 * a.abs().max(1.0), "{z}: {a} {b}");
        }
    }
}
