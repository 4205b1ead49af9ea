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
