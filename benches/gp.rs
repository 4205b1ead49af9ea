//! GP benches (issue 4 performance target: GP fit + one acquisition maximisation ≤ 5 ms at
//! n = 50, d = 4 and ≤ 100 ms at n = 250, d = 8). The maximiser itself belongs to `opt`; here:
//! the fit alone (cold: 3 starts; warm: one start from the fit on n − 1 points, as BO refits each step),
//! and a warm fit plus the GP work of one maximisation (2000-candidate batch prediction and
//! 100 gradient evaluations of log-EI for local refinement).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use flik::gp::{Gp, GpConfig};
use flik::opt::acquisition::Acquisition;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

type Problem = (Vec<Vec<f64>>, Vec<f64>, Vec<(f64, f64)>);

fn problem(n: usize, d: usize) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let bounds: Vec<(f64, f64)> = (0..d).map(|j| (-1.0 - j as f64, 2.0 + j as f64)).collect();
    let x: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            bounds
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..hi))
                .collect()
        })
        .collect();
    let y = x
        .iter()
        .map(|p| {
            p.iter()
                .enumerate()
                .map(|(j, v)| (v * (1.0 + 0.3 * j as f64)).sin() - 0.05 * v * v)
                .sum::<f64>()
                + 0.01 * rng.random::<f64>()
        })
        .collect();
    (x, y, bounds)
}

fn acquisition_work(gp: &Gp, bounds: &[(f64, f64)], best: f64, rng: &mut ChaCha8Rng) -> f64 {
    let acq = Acquisition::LogEi { xi: 0.0 };
    let candidates: Vec<Vec<f64>> = (0..2000)
        .map(|_| {
            bounds
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..hi))
                .collect()
        })
        .collect();
    let preds = gp.predict_batch(&candidates);
    let mut order: Vec<(f64, usize)> = preds
        .iter()
        .enumerate()
        .map(|(i, p)| (acq.value(p.mean, p.variance, best), i))
        .collect();
    order.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut total = 0.0;
    // Five starts × 20 gradient steps stand in for the local refinement.
    for &(_, i) in order.iter().take(5) {
        let mut x = candidates[i].clone();
        for _ in 0..20 {
            let g = gp.predict_with_gradient(&x);
            let (v, grad) = acq.value_and_gradient(&g, best);
            total += v;
            for (j, (xj, gj)) in x.iter_mut().zip(&grad).enumerate() {
                let w = bounds[j].1 - bounds[j].0;
                *xj = (*xj + 1e-3 * w * gj.signum()).clamp(bounds[j].0, bounds[j].1);
            }
        }
    }
    total
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("gp");
    group.sample_size(20);
    for (n, d) in [(50usize, 4usize), (250, 8)] {
        let (x, y, bounds) = problem(n, d);
        let config = GpConfig::default();
        let previous = Gp::fit(&x[..n - 1], &y[..n - 1], &bounds, &config).unwrap();
        let warm = GpConfig {
            initial: Some(previous.hyperparameters().clone()),
            restarts: 0,
            ..config.clone()
        };
        let best = y.iter().cloned().fold(f64::MIN, f64::max);
        let id = format!("n{n}_d{d}");
        group.bench_function(BenchmarkId::new("fit_cold", &id), |b| {
            b.iter(|| Gp::fit(black_box(&x), black_box(&y), &bounds, &config).unwrap())
        });
        group.bench_function(BenchmarkId::new("fit_warm", &id), |b| {
            b.iter(|| Gp::fit(black_box(&x), black_box(&y), &bounds, &warm).unwrap())
        });
        let fitted = Gp::fit(&x, &y, &bounds, &warm).unwrap();
        group.bench_function(BenchmarkId::new("acquisition_work", &id), |b| {
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            b.iter(|| acquisition_work(&fitted, &bounds, best, &mut rng))
        });
        group.bench_function(BenchmarkId::new("fit_warm_plus_acquisition", &id), |b| {
            let mut rng = ChaCha8Rng::seed_from_u64(2);
            b.iter(|| {
                let gp = Gp::fit(black_box(&x), black_box(&y), &bounds, &warm).unwrap();
                acquisition_work(&gp, &bounds, best, &mut rng)
            })
        });
    }
    group.finish();
}

criterion_group!(gp_benches, benches);
criterion_main!(gp_benches);
