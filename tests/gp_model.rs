//! GP model and acquisition tests (issue 4): interpolation, analytic-vs-finite-difference
//! gradients, anisotropy recovery, log-EI tails, jitter, determinism, multi-output.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::gp::{log_marginal_likelihood, Gp, GpConfig, GpError, Hyperparameters, MultiGp};
use flik::opt::acquisition::{log_h, log_normal_cdf, normal_cdf, Acquisition};
use flik::spec::KernelKind;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_points(n: usize, bounds: &[(f64, f64)], seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            bounds
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..hi))
                .collect()
        })
        .collect()
}

fn branin(x: &[f64]) -> f64 {
    let (a, b, c) = (
        1.0,
        5.1 / (4.0 * std::f64::consts::PI.powi(2)),
        5.0 / std::f64::consts::PI,
    );
    let (r, s, t) = (6.0, 10.0, 1.0 / (8.0 * std::f64::consts::PI));
    a * (x[1] - b * x[0] * x[0] + c * x[0] - r).powi(2) + s * (1.0 - t) * x[0].cos() + s
}

const BRANIN_BOUNDS: [(f64, f64); 2] = [(-5.0, 10.0), (0.0, 15.0)];

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-8)
}

#[test]
fn posterior_interpolates_noiseless_data() {
    let x = random_points(20, &BRANIN_BOUNDS, 1);
    let y: Vec<f64> = x.iter().map(|p| branin(p)).collect();
    for kernel in [KernelKind::Matern52, KernelKind::Se] {
        let config = GpConfig {
            kernel,
            noise_bounds: (1e-6, 1e-5),
            ..GpConfig::default()
        };
        let gp = Gp::fit(&x, &y, &BRANIN_BOUNDS, &config).unwrap();
        let spread =
            y.iter().cloned().fold(f64::MIN, f64::max) - y.iter().cloned().fold(f64::MAX, f64::min);
        for (p, &v) in x.iter().zip(&y) {
            let pred = gp.predict(p);
            assert!(
                (pred.mean - v).abs() < 1e-2 * spread,
                "{kernel:?}: mean {} vs {v}",
                pred.mean
            );
            assert!(
                pred.variance < 1e-4 * spread * spread,
                "{kernel:?}: variance {}",
                pred.variance
            );
        }
        // Away from the data the model is uncertain.
        let far = gp.predict(&[9.9, 14.9]);
        assert!(far.variance > gp.predict(&x[0]).variance * 100.0);
        // The batch path agrees with the single-point path.
        let batch = gp.predict_batch(&x[..5]);
        for (p, b) in x[..5].iter().zip(&batch) {
            let single = gp.predict(p);
            assert!((single.mean - b.mean).abs() < 1e-9 * spread);
            assert!((single.variance - b.variance).abs() < 1e-9 * spread * spread);
        }
    }
}

#[test]
fn log_marginal_likelihood_gradient_matches_finite_differences() {
    let bounds = [(-1.0, 2.0), (0.0, 5.0), (10.0, 11.0)];
    let x = random_points(15, &bounds, 7);
    let y: Vec<f64> = x
        .iter()
        .map(|p| (2.0 * p[0]).sin() + 0.3 * p[1] - 4.0 * p[2])
        .collect();
    let mut worst = 0.0f64;
    for kernel in [KernelKind::Matern52, KernelKind::Se] {
        let hyper = Hyperparameters {
            lengthscales: vec![0.3, 0.7, 1.5],
            signal_variance: 1.3,
            noise_variance: 0.02,
        };
        let (_, grad) = log_marginal_likelihood(&x, &y, &bounds, kernel, &hyper).unwrap();
        let theta: Vec<f64> = hyper
            .lengthscales
            .iter()
            .map(|l| l.ln())
            .chain([hyper.signal_variance.ln(), hyper.noise_variance.ln()])
            .collect();
        let at = |t: &[f64]| {
            let h = Hyperparameters {
                lengthscales: t[..3].iter().map(|v| v.exp()).collect(),
                signal_variance: t[3].exp(),
                noise_variance: t[4].exp(),
            };
            log_marginal_likelihood(&x, &y, &bounds, kernel, &h)
                .unwrap()
                .0
        };
        for i in 0..theta.len() {
            let h = 1e-5;
            let (mut up, mut down) = (theta.clone(), theta.clone());
            up[i] += h;
            down[i] -= h;
            let fd = (at(&up) - at(&down)) / (2.0 * h);
            let err = rel_err(fd, grad[i]);
            worst = worst.max(err);
            assert!(
                err < 1e-4,
                "{kernel:?} θ{i}: analytic {} vs fd {fd}",
                grad[i]
            );
        }
    }
    println!("worst relative LML gradient error: {worst:.2e}");
}

fn fitted_branin(n: usize, kernel: KernelKind) -> (Gp, Vec<Vec<f64>>) {
    let x = random_points(n, &BRANIN_BOUNDS, 3);
    let y: Vec<f64> = x.iter().map(|p| branin(p)).collect();
    // A noise floor of 1e-4 keeps the SE kernel matrix well conditioned, so the finite
    // differences of the variance are not dominated by round-off.
    let config = GpConfig {
        kernel,
        noise_bounds: (1e-4, 0.5),
        ..GpConfig::default()
    };
    (Gp::fit(&x, &y, &BRANIN_BOUNDS, &config).unwrap(), x)
}

#[test]
fn prediction_and_acquisition_gradients_match_finite_differences() {
    let mut worst_prediction = 0.0f64;
    let mut worst_acquisition = 0.0f64;
    for kernel in [KernelKind::Matern52, KernelKind::Se] {
        let (gp, _) = fitted_branin(25, kernel);
        let probes = random_points(6, &BRANIN_BOUNDS, 11);
        let acquisitions = [
            Acquisition::LogEi { xi: 0.01 },
            Acquisition::Ei { xi: 0.01 },
            Acquisition::Ucb { beta: 2.0 },
            Acquisition::Pi { xi: 0.01 },
        ];
        for probe in &probes {
            let g = gp.predict_with_gradient(probe);
            let p = gp.predict(probe);
            assert!(rel_err(p.mean, g.mean) < 1e-12 && rel_err(p.variance, g.variance) < 1e-9);
            for j in 0..2 {
                let h = 1e-5 * (BRANIN_BOUNDS[j].1 - BRANIN_BOUNDS[j].0);
                let (mut up, mut down) = (probe.clone(), probe.clone());
                up[j] += h;
                down[j] -= h;
                let (pu, pd) = (gp.predict(&up), gp.predict(&down));
                let fd_mean = (pu.mean - pd.mean) / (2.0 * h);
                let fd_var = (pu.variance - pd.variance) / (2.0 * h);
                // Absolute floors relative to the scale of the quantity (components can vanish).
                let e_mean = (fd_mean - g.d_mean[j]).abs()
                    / fd_mean
                        .abs()
                        .max(1e-3 * gp.predict(probe).mean.abs().max(1.0));
                let e_var = (fd_var - g.d_variance[j]).abs()
                    / fd_var.abs().max(1e-3 * g.variance.max(1e-12));
                worst_prediction = worst_prediction.max(e_mean).max(e_var);
                assert!(
                    e_mean < 1e-4,
                    "{kernel:?} d_mean[{j}] {} vs {fd_mean}",
                    g.d_mean[j]
                );
                assert!(
                    e_var < 1e-4,
                    "{kernel:?} d_var[{j}] {} vs {fd_var}",
                    g.d_variance[j]
                );
                // Incumbents from well below to far above the posterior mean (z from 1 to −8).
                for (acq, c) in acquisitions
                    .iter()
                    .flat_map(|a| [(a, -1.0), (a, 0.5), (a, 3.0), (a, 8.0)])
                {
                    let best = g.mean + c * g.variance.sqrt();
                    let (v, grad) = acq.value_and_gradient(&g, best);
                    assert!(rel_err(v, acq.value(g.mean, g.variance, best)) < 1e-12);
                    // A smaller step: z moves fast where σ is small, and the FD truncation
                    // error grows with z's rate cubed.
                    let ha = 0.1 * h;
                    let (mut up, mut down) = (probe.clone(), probe.clone());
                    up[j] += ha;
                    down[j] -= ha;
                    let (qu, qd) = (gp.predict(&up), gp.predict(&down));
                    let fd = (acq.value(qu.mean, qu.variance, best)
                        - acq.value(qd.mean, qd.variance, best))
                        / (2.0 * ha);
                    // Normalise by the size of the chain-rule terms, so cancellation between
                    // the mean and variance paths does not amplify the FD error of either.
                    let mut only_mean = g.clone();
                    only_mean.d_variance = vec![0.0; 2];
                    let mut only_var = g.clone();
                    only_var.d_mean = vec![0.0; 2];
                    let terms = acq.value_and_gradient(&only_mean, best).1[j].abs()
                        + acq.value_and_gradient(&only_var, best).1[j].abs();
                    let e = (fd - grad[j]).abs() / terms.max(1e-3 * v.abs()).max(1e-300);

                    worst_acquisition = worst_acquisition.max(e);
                    assert!(e < 1e-4, "{kernel:?} {acq:?} d[{j}] {} vs {fd}", grad[j]);
                }
            }
        }
    }
    println!("worst relative mean/variance gradient error: {worst_prediction:.2e}");
    println!("worst relative acquisition gradient error: {worst_acquisition:.2e}");
}

#[test]
fn fitted_lengthscales_recover_anisotropy() {
    let bounds = [(0.0, 1.0), (0.0, 1.0)];
    let x = random_points(40, &bounds, 5);
    let y: Vec<f64> = x.iter().map(|p| (6.0 * p[0]).sin() + 0.1 * p[1]).collect();
    let gp = Gp::fit(&x, &y, &bounds, &GpConfig::default()).unwrap();
    let l = &gp.hyperparameters().lengthscales;
    println!("lengthscales {l:?}");
    assert!(l[0] * 5.0 < l[1], "lengthscales {l:?}");
    // Rescaling the box rescales nothing in the unit cube.
    let wide: Vec<(f64, f64)> = vec![(0.0, 100.0), (-3.0, 7.0)];
    let xw: Vec<Vec<f64>> = x
        .iter()
        .map(|p| vec![p[0] * 100.0, p[1] * 10.0 - 3.0])
        .collect();
    let gw = Gp::fit(&xw, &y, &wide, &GpConfig::default()).unwrap();
    for (a, b) in l.iter().zip(&gw.hyperparameters().lengthscales) {
        assert!(rel_err(*a, *b) < 1e-3, "{a} vs {b}");
    }
}

#[test]
fn log_ei_is_finite_and_monotone_where_ei_underflows() {
    let mut previous = f64::NEG_INFINITY;
    let mut z = -60.0;
    while z <= 6.0 {
        let v = log_h(z);
        assert!(v.is_finite(), "log_h({z}) = {v}");
        assert!(v > previous, "not increasing at z = {z}");
        previous = v;
        let ei = flik::opt::acquisition::normal_pdf(z) + z * normal_cdf(z);
        if z > -5.0 {
            assert!(rel_err(v, ei.ln()) < 1e-9, "z = {z}: {v} vs {}", ei.ln());
        }
        z += 0.05;
    }
    // Plain EI is zero far in the tail; log-EI is not, and matches the asymptote.
    let (mean, variance, best) = (0.0, 1.0, 40.0);
    assert_eq!(Acquisition::Ei { xi: 0.0 }.value(mean, variance, best), 0.0);
    let log_ei = Acquisition::LogEi { xi: 0.0 }.value(mean, variance, best);
    // h(z) ≈ φ(z)/z² (1 − 3/z²) for z → −∞.
    let asymptote = -800.0 - 0.5 * (2.0 * std::f64::consts::PI).ln() - 2.0 * 40f64.ln()
        + (1.0 - 3.0 / 1600.0f64).ln();
    assert!((log_ei - asymptote).abs() < 1e-4, "{log_ei} vs {asymptote}");
    assert!(log_normal_cdf(-40.0).is_finite() && log_normal_cdf(-40.0) < -800.0);
    assert!(rel_err(log_normal_cdf(-3.0), normal_cdf(-3.0).ln()) < 1e-12);
    assert!(log_h(-1e9).is_finite());
}

#[test]
fn jitter_rescues_duplicated_points() {
    let bounds = [(0.0, 1.0), (0.0, 1.0)];
    let mut x = random_points(10, &bounds, 9);
    x.extend(x.clone());
    x.push(x[0].clone());
    let y: Vec<f64> = x.iter().map(|p| p[0] * p[0] + p[1]).collect();
    // Noise pinned far below what makes duplicates positive definite.
    let config = GpConfig {
        noise_bounds: (1e-14, 2e-14),
        ..GpConfig::default()
    };
    let gp = Gp::fit(&x, &y, &bounds, &config).unwrap();
    let p = gp.predict(&[0.5, 0.5]);
    assert!(p.mean.is_finite() && p.variance.is_finite());
    assert!((gp.predict(&x[0]).mean - y[0]).abs() < 1e-3);
}

/// Bounds that leave out the random starts' typical ranges (signal variance 0.3–3, noise
/// variance 1e-6–0.1) are searched anyway: the starts fall back to the bounds.
#[test]
fn bounds_outside_the_typical_start_ranges_are_searched() {
    let bounds = [(0.0, 1.0), (0.0, 1.0)];
    let x = random_points(12, &bounds, 5);
    let y: Vec<f64> = x.iter().map(|p| (3.0 * p[0]).sin() + p[1]).collect();
    for (signal, noise) in [((5.0, 10.0), (0.2, 0.4)), ((0.01, 0.1), (1e-12, 1e-9))] {
        let config = GpConfig {
            signal_bounds: signal,
            noise_bounds: noise,
            restarts: 3,
            ..GpConfig::default()
        };
        let gp = Gp::fit(&x, &y, &bounds, &config).unwrap();
        let h = gp.hyperparameters();
        assert!(h.signal_variance >= signal.0 * 0.999 && h.signal_variance <= signal.1 * 1.001);
        assert!(h.noise_variance >= noise.0 * 0.999 && h.noise_variance <= noise.1 * 1.001);
    }
}

#[test]
fn same_seed_gives_identical_hyperparameters() {
    let x = random_points(20, &BRANIN_BOUNDS, 4);
    let y: Vec<f64> = x.iter().map(|p| branin(p)).collect();
    let config = GpConfig {
        seed: 42,
        ..GpConfig::default()
    };
    let a = Gp::fit(&x, &y, &BRANIN_BOUNDS, &config).unwrap();
    let b = Gp::fit(&x, &y, &BRANIN_BOUNDS, &config).unwrap();
    assert_eq!(a.hyperparameters(), b.hyperparameters());
    assert_eq!(
        a.log_marginal_likelihood().to_bits(),
        b.log_marginal_likelihood().to_bits()
    );
    // A warm start from the fit is no worse than the fit.
    let warm = GpConfig {
        initial: Some(a.hyperparameters().clone()),
        restarts: 0,
        ..config
    };
    let c = Gp::fit(&x, &y, &BRANIN_BOUNDS, &warm).unwrap();
    assert!(c.log_marginal_likelihood() >= a.log_marginal_likelihood() - 1e-6);
}

#[test]
fn multi_gp_fits_three_outputs() {
    let bounds = [(0.0, 1.0), (-1.0, 1.0)];
    let x = random_points(30, &bounds, 8);
    let ys: Vec<Vec<f64>> = vec![
        x.iter().map(|p| 3.0 * p[0] + p[1]).collect(),
        x.iter().map(|p| (3.0 * p[1]).sin()).collect(),
        x.iter().map(|p| 100.0 + 20.0 * p[0] * p[1]).collect(),
    ];
    let multi = MultiGp::fit(&x, &ys, &bounds, &GpConfig::default()).unwrap();
    assert_eq!(multi.outputs(), 3);
    assert_eq!(multi.output(2).len(), 30);
    assert_eq!(multi.output(0).dim(), 2);
    let probe = [0.4, 0.2];
    let truth = [3.0 * 0.4 + 0.2, (0.6f64).sin(), 100.0 + 20.0 * 0.08];
    for (pred, want) in multi.predict(&probe).iter().zip(truth) {
        assert!((pred.mean - want).abs() < 0.05, "{} vs {want}", pred.mean);
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let b = [(0.0, 1.0)];
    let c = GpConfig::default();
    assert_eq!(Gp::fit(&[], &[], &b, &c).unwrap_err(), GpError::Empty);
    assert_eq!(
        Gp::fit(&[vec![f64::NAN]], &[1.0], &b, &c).unwrap_err(),
        GpError::NonFinite
    );
    assert_eq!(
        Gp::fit(&[vec![0.5]], &[f64::INFINITY], &b, &c).unwrap_err(),
        GpError::NonFinite
    );
    assert!(matches!(
        Gp::fit(&[vec![0.5, 0.1]], &[1.0], &b, &c),
        Err(GpError::DimensionMismatch {
            expected: 1,
            got: 2
        })
    ));
    assert!(matches!(
        Gp::fit(&[vec![0.5]], &[1.0], &[(1.0, 1.0)], &c),
        Err(GpError::BadBounds { .. })
    ));
    // One point fits (nothing to standardise by).
    let gp = Gp::fit(&[vec![0.5]], &[3.0], &b, &c).unwrap();
    assert!((gp.predict(&[0.5]).mean - 3.0).abs() < 1e-2);
}

/// Acquisition gradients on a synthetic posterior with exact derivatives (isolates the
/// acquisition formulas from the GP).
#[test]
fn acquisition_gradients_on_an_exact_posterior() {
    use flik::gp::PredictionGradient;
    let posterior = |x: &[f64]| PredictionGradient {
        mean: x[0].sin() + x[1] * x[1],
        variance: (-x[0]).exp() * (0.5 + x[1] * x[1]),
        noise: 0.0,
        d_mean: vec![x[0].cos(), 2.0 * x[1]],
        d_variance: vec![
            -(-x[0]).exp() * (0.5 + x[1] * x[1]),
            (-x[0]).exp() * 2.0 * x[1],
        ],
    };
    let mut worst = 0.0f64;
    for acq in [
        Acquisition::LogEi { xi: 0.0 },
        Acquisition::Ei { xi: 0.1 },
        Acquisition::Ucb { beta: 3.0 },
        Acquisition::Pi { xi: 0.0 },
    ] {
        for best in [-2.0, 0.5, 3.0, 6.0] {
            for x in [[0.3, -0.4], [1.2, 0.9], [-0.5, 0.1]] {
                let (_, grad) = acq.value_and_gradient(&posterior(&x), best);
                for j in 0..2 {
                    let h = 1e-6;
                    let (mut up, mut down) = (x, x);
                    up[j] += h;
                    down[j] -= h;
                    let (pu, pd) = (posterior(&up), posterior(&down));
                    let fd = (acq.value(pu.mean, pu.variance, best)
                        - acq.value(pd.mean, pd.variance, best))
                        / (2.0 * h);
                    let v = acq.value(posterior(&x).mean, posterior(&x).variance, best);
                    let e = (fd - grad[j]).abs() / fd.abs().max(1e-4 * v.abs().max(1.0));
                    worst = worst.max(e);
                    assert!(
                        e < 1e-6,
                        "{acq:?} best {best} x {x:?} d{j}: {} vs {fd}",
                        grad[j]
                    );
                }
            }
        }
    }
    println!("worst relative acquisition gradient error (exact posterior): {worst:.2e}");
}

/// The fitted model on a fixed design, rounded: catches silent changes to the fit.
#[test]
fn fitted_branin_model_snapshot() {
    let round = |v: f64| {
        let digits = 4 - v.abs().log10().ceil() as i32;
        let f = 10f64.powi(digits);
        (v * f).round() / f
    };
    let (gp, _) = fitted_branin(30, KernelKind::Matern52);
    let h = gp.hyperparameters();
    let summary = serde_json::json!({
        "lengthscales": h.lengthscales.iter().map(|&v| round(v)).collect::<Vec<_>>(),
        "signal_variance": round(h.signal_variance),
        "noise_variance": round(h.noise_variance),
        "log_marginal_likelihood": round(gp.log_marginal_likelihood()),
        "mean_at_optimum": round(gp.predict(&[std::f64::consts::PI, 2.275]).mean),
    });
    insta::assert_json_snapshot!(summary);
}

/// Conditioning with a fit's own hyperparameters reproduces that fit; with more data it is
/// the posterior at those hyperparameters (what BO uses between refits), and bad
/// hyperparameters are refused, not panicked on.
#[test]
fn conditioning_reuses_hyperparameters_without_a_fit() {
    let x = random_points(40, &BRANIN_BOUNDS, 11);
    let y: Vec<f64> = x.iter().map(|p| branin(p)).collect();
    let fitted = Gp::fit(&x, &y, &BRANIN_BOUNDS, &GpConfig::default()).unwrap();
    let hyper = fitted.hyperparameters().clone();
    let same = Gp::condition(&x, &y, &BRANIN_BOUNDS, KernelKind::Matern52, &hyper).unwrap();
    for p in random_points(25, &BRANIN_BOUNDS, 12) {
        let (a, b) = (fitted.predict(&p), same.predict(&p));
        // The hyperparameters' exp/ln round trip perturbs the kernel in the last bit; the
        // variance `s − ‖L⁻¹k‖²` cancels near the data, so it gets a looser bound (7e-9 seen).
        assert!(rel_err(a.mean, b.mean) < 1e-9 && rel_err(a.variance, b.variance) < 1e-7);
    }
    assert!(
        rel_err(
            fitted.log_marginal_likelihood(),
            same.log_marginal_likelihood()
        ) < 1e-9
    );
    // One more point: conditioned, the posterior passes near it.
    let extra = vec![2.0, 7.0];
    let mut x2 = x.clone();
    x2.push(extra.clone());
    let mut y2 = y.clone();
    y2.push(branin(&extra));
    let more = Gp::condition(&x2, &y2, &BRANIN_BOUNDS, KernelKind::Matern52, &hyper).unwrap();
    assert_eq!(more.len(), 41);
    assert_eq!(more.hyperparameters().lengthscales.len(), 2);
    assert!(more.predict(&extra).variance < fitted.predict(&extra).variance);
    let bad = Hyperparameters {
        noise_variance: f64::NAN,
        ..hyper.clone()
    };
    assert!(Gp::condition(&x, &y, &BRANIN_BOUNDS, KernelKind::Matern52, &bad).is_err());
    let short = Hyperparameters {
        lengthscales: vec![1.0],
        ..hyper
    };
    assert!(matches!(
        Gp::condition(&x, &y, &BRANIN_BOUNDS, KernelKind::Matern52, &short),
        Err(GpError::DimensionMismatch { .. })
    ));
}

/// A kernel matrix of many pairs is computed in blocks on the caller's pool, and candidates
/// are scored in blocks too: the fit and the predictions must be the same bits on one
/// thread and on two (n = 130: 8,385 pairs, above the blocking threshold; n not a multiple
/// of four, so the SIMD kernel's padded tail is used).
#[test]
fn fit_and_predictions_are_the_same_bits_on_one_and_two_threads() {
    let bounds = [(-5.0, 10.0), (0.0, 15.0), (-1.0, 1.0)];
    let x = random_points(130, &bounds, 11);
    let y: Vec<f64> = x.iter().map(|p| branin(p) + 10.0 * p[2].sin()).collect();
    let probes = random_points(700, &bounds, 12);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let gp = Gp::fit(&x, &y, &bounds, &GpConfig::default()).unwrap();
            let batch: Vec<(u64, u64)> = gp
                .predict_batch(&probes)
                .iter()
                .map(|p| (p.mean.to_bits(), p.variance.to_bits()))
                .collect();
            let g = gp.predict_with_gradient(&probes[0]);
            (
                gp.log_marginal_likelihood().to_bits(),
                gp.hyperparameters().clone(),
                batch,
                g.d_mean.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            )
        })
    };
    assert_eq!(run(1), run(2));
}
