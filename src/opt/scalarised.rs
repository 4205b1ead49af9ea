//! ParEGO's composite acquisition (`optimizer parego { model = composite }`): the log
//! expected improvement of the augmented Tchebycheff scalarisation of one GP per objective,
//! instead of EI on one GP fitted to the scalarised values. The scalarisation has a kink
//! wherever two weighted objectives tie, which a stationary GP of its values smooths over;
//! each objective alone is as smooth as the problem. BoTorch's qLogNParEGO takes the same
//! composite form, by Monte Carlo.
//!
//! In minimisation form, with each objective normalised to `ỹ_j = (y_j − low_j) / range_j`
//! and weighted, `a_j = λ_j ỹ_j`, the scalarisation is `s = max_j a_j + ρ Σ_j a_j`, and the
//! acquisition is `ln E[(b − s)⁺]` for the smallest scalarisation `b` seen. Each `a_j` is an
//! independent Gaussian (the objectives' GPs are independent). One objective, the pivot `p`
//! (the largest weight), is integrated in closed form and the others by a fixed lattice of
//! normal quantiles ([`lattice_draws`]). Given the others, `M = max_{j≠p} a_j` and `S = Σ_{j≠p} a_j`,
//! `s` is piecewise linear and increasing in `a_p ~ N(m, σ²)`, slope `ρ` below `M` and
//! `1 + ρ` above, so with `h(z) = φ(z) + zΦ(z)`:
//! - if `a_U = (b − ρS) / (1 + ρ) > M`: `E = (1 + ρ) σ h((a_U − m)/σ) − σ h((M − m)/σ)`;
//! - otherwise: `E = ρ σ h((a_L − m)/σ)` with `a_L = (b − M − ρS) / ρ`.
//!
//! The two agree to first order where they meet, so the quadrature's integrand is smooth and
//! a few dozen to a few hundred lattice points suffice. Everything is computed in log space (`log_h`), so the
//! acquisition stays finite and informative far from any improvement while `ρ > 0`.

use super::acquisition::{
    log1mexp, log_h, log_normal_cdf, log_normal_pdf, log_sum_exp_with_gradient,
};

const MIN_VARIANCE: f64 = 1e-30;

/// The quadrature's standard-normal draws, one row per point, `dims` values each: for one
/// dimension the normal quantiles of the midpoints `(n + ½)/N`, N = 64; for two the
/// Fibonacci lattice of 144 points (generator 89) through the quantile function; beyond,
/// 256 points of the R_d sequence from ½ (as in `parego::simplex_weights`). Against a
/// 300 × 300 product rule the 2-D lattice was within 1 % on the tests' cases, where R_2's
/// first 64 points were 3–4 % off; the 1-D rule within 0.05 %, and 3 % where the pivot is
/// nearly certain and an improvement needs a 2-σ draw of the other objective.
pub(crate) fn lattice_draws(dims: usize) -> Vec<Vec<f64>> {
    match dims {
        0 => vec![Vec::new()],
        1 => (0..64)
            .map(|n| vec![normal_quantile((n as f64 + 0.5) / 64.0)])
            .collect(),
        2 => {
            let (points, generator) = (144_usize, 89_usize);
            (0..points)
                .map(|n| {
                    let u = (n as f64 + 0.5) / points as f64;
                    let v = (((n * generator) % points) as f64 + 0.5) / points as f64;
                    vec![normal_quantile(u), normal_quantile(v)]
                })
                .collect()
        }
        _ => {
            let mut phi = 2.0_f64;
            for _ in 0..64 {
                let pow_d = (0..dims).fold(1.0, |p, _| p * phi);
                phi -= (pow_d * phi - phi - 1.0) / ((dims + 1) as f64 * pow_d - 1.0);
            }
            (0..256)
                .map(|n| {
                    let mut alpha = 1.0;
                    (0..dims)
                        .map(|_| {
                            alpha /= phi;
                            normal_quantile((0.5 + n as f64 * alpha).fract())
                        })
                        .collect()
                })
                .collect()
        }
    }
}

/// The standard normal quantile function (Acklam's rational approximation, relative error
/// below 1.2e-9), for `p` in (0, 1).
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    const LOW: f64 = 0.024_25;
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
}

/// `ln E[(best − s)⁺]` for normalised minimisation-form objectives with independent
/// Gaussian predictions (`mean`, `sd`), weights `λ` and augmentation `ρ`, over the draws of
/// the non-pivot objectives (`draws[n]` holds one value per non-pivot objective, in order),
/// and when
/// `with_gradient` its gradient in `(mean, sd)`, interleaved per objective. `−∞` (and a zero
/// gradient) where no draw can improve (only when `ρ = 0`).
pub(crate) fn log_scalarised_ei(
    mean: &[f64],
    sd: &[f64],
    weights: &[f64],
    rho: f64,
    best: f64,
    draws: &[Vec<f64>],
    with_gradient: bool,
) -> (f64, Vec<f64>) {
    let k = mean.len();
    let pivot = pivot(weights);
    let m = weights[pivot] * mean[pivot];
    let sigma = (weights[pivot] * sd[pivot]).max(MIN_VARIANCE.sqrt());
    let ln_sigma = sigma.ln();
    let ln_up = rho.ln_1p();
    let mut logs = Vec::with_capacity(draws.len());
    let mut grads: Vec<Vec<f64>> = Vec::new();
    for eps in draws {
        let (mut big, mut sum, mut arg) = (f64::NEG_INFINITY, 0.0, None);
        for (slot, j) in (0..k).filter(|&j| j != pivot).enumerate() {
            let a = weights[j] * (mean[j] + sd[j] * eps[slot]);
            sum += a;
            if a > big {
                big = a;
                arg = Some(j);
            }
        }
        let upper = (best - rho * sum) / (1.0 + rho);
        // (ln E, dE/dm, dE/dσ, dE/dM, dE/dS), each derivative over E.
        let (log_e, dm, ds, d_big, d_sum) = if upper > big {
            let zu = (upper - m) / sigma;
            let zm = (big - m) / sigma;
            let lu = log_h(zu);
            let log_e = ln_sigma + ln_up + lu + log1mexp(log_h(zm) - ln_up - lu);
            if !with_gradient || !log_e.is_finite() {
                (log_e, 0.0, 0.0, 0.0, 0.0)
            } else {
                let cdf_u = (log_normal_cdf(zu) - log_e).exp();
                let cdf_m = (log_normal_cdf(zm) - log_e).exp();
                let pdf_u = (log_normal_pdf(zu) - log_e).exp();
                let pdf_m = (log_normal_pdf(zm) - log_e).exp();
                (
                    log_e,
                    -(1.0 + rho) * cdf_u + cdf_m,
                    (1.0 + rho) * pdf_u - pdf_m,
                    -cdf_m,
                    -rho * cdf_u,
                )
            }
        } else if rho > 0.0 {
            let zl = ((best - big - rho * sum) / rho - m) / sigma;
            let log_e = rho.ln() + ln_sigma + log_h(zl);
            if !with_gradient || !log_e.is_finite() {
                (log_e, 0.0, 0.0, 0.0, 0.0)
            } else {
                let cdf = (log_normal_cdf(zl) - log_e).exp();
                let pdf = (log_normal_pdf(zl) - log_e).exp();
                (log_e, -rho * cdf, rho * pdf, -cdf, -rho * cdf)
            }
        } else {
            (f64::NEG_INFINITY, 0.0, 0.0, 0.0, 0.0)
        };
        if !log_e.is_finite() {
            continue;
        }
        logs.push(log_e);
        if with_gradient {
            let mut g = vec![0.0; 2 * k];
            g[2 * pivot] = weights[pivot] * dm;
            g[2 * pivot + 1] = if weights[pivot] * sd[pivot] > MIN_VARIANCE.sqrt() {
                weights[pivot] * ds
            } else {
                0.0
            };
            for (slot, j) in (0..k).filter(|&j| j != pivot).enumerate() {
                let d_a = d_sum + if arg == Some(j) { d_big } else { 0.0 };
                g[2 * j] = weights[j] * d_a;
                g[2 * j + 1] = weights[j] * eps[slot] * d_a;
            }
            grads.push(g);
        }
    }
    // The mean over the draws: the sum less ln N.
    let (sum, gradient) = log_sum_exp_with_gradient(&logs, &grads, 2 * k);
    (sum - (draws.len() as f64).ln(), gradient)
}

/// The objective integrated in closed form: the largest weight (the first of equals). A
/// function of the weights alone, so the acquisition is smooth in the parameters (choosing
/// the largest weighted sd instead switches the rule where two cross).
fn pivot(weights: &[f64]) -> usize {
    (0..weights.len()).fold(0, |p, j| if weights[j] > weights[p] { j } else { p })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::opt::augmented_tchebycheff;

    #[test]
    fn quantiles_match_reference_values() {
        for (p, z) in [
            (0.5, 0.0),
            (0.975, 1.959_963_984_540_054),
            (0.001, -3.090_232_306_167_814),
            (0.9999, 3.719_016_485_455_709),
        ] {
            assert!(
                (normal_quantile(p) - z).abs() < 1e-8,
                "{p}: {}",
                normal_quantile(p)
            );
        }
    }

    /// The closed form plus quadrature matches plain Monte Carlo for two and three
    /// objectives, and the gradient a central difference.
    #[test]
    fn matches_monte_carlo_and_finite_differences() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        type Case<'a> = (&'a [f64], &'a [f64], &'a [f64], f64);
        let cases: [Case; 4] = [
            (&[0.4, 0.5], &[0.2, 0.3], &[0.6, 0.4], 0.3),
            (&[0.35, 0.3], &[0.1, 0.05], &[0.3, 0.7], 0.25),
            (&[0.3, 0.6, 0.5], &[0.2, 0.1, 0.3], &[0.2, 0.5, 0.3], 0.28),
            (&[0.5, 0.2, 0.7], &[0.05, 0.3, 0.2], &[0.4, 0.4, 0.2], 0.2),
        ];
        let rho = 0.05;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (mean, sd, weights, best) in cases {
            let k = mean.len();
            let draws = lattice_draws(k - 1);
            let (value, gradient) = log_scalarised_ei(mean, sd, weights, rho, best, &draws, true);
            let n = 200_000;
            let mut total = 0.0;
            for _ in 0..n {
                let y: Vec<f64> = (0..k)
                    .map(|j| {
                        let e: f64 = StandardNormal.sample(&mut rng);
                        mean[j] + sd[j] * e
                    })
                    .collect();
                total += (best - augmented_tchebycheff(&y, weights, rho)).max(0.0);
            }
            let mc = total / n as f64;
            assert!(
                (value.exp() - mc).abs() < 0.03 * mc,
                "{mean:?}: {} vs {mc}",
                value.exp()
            );
            let h = 1e-6;
            for j in 0..2 * k {
                let (mut m, mut s) = (mean.to_vec(), sd.to_vec());
                let target = if j % 2 == 0 { &mut m } else { &mut s };
                target[j / 2] += h;
                let up = log_scalarised_ei(&m, &s, weights, rho, best, &draws, false).0;
                let target = if j % 2 == 0 { &mut m } else { &mut s };
                target[j / 2] -= 2.0 * h;
                let down = log_scalarised_ei(&m, &s, weights, rho, best, &draws, false).0;
                let fd = (up - down) / (2.0 * h);
                assert!(
                    (fd - gradient[j]).abs() < 1e-4 * (1.0 + fd.abs()),
                    "{mean:?} {j}: {fd} vs {}",
                    gradient[j]
                );
            }
        }
    }

    /// Far from any improvement the logarithm stays finite and still points the way.
    #[test]
    fn stays_finite_far_away() {
        let draws = lattice_draws(1);
        let (far, g) = log_scalarised_ei(
            &[30.0, 30.0],
            &[0.1, 0.1],
            &[0.5, 0.5],
            0.05,
            0.2,
            &draws,
            true,
        );
        assert!(far.is_finite() && far < -1000.0, "{far}");
        assert!(g[0] < 0.0 && g[2] < 0.0, "{g:?}");
    }
}
