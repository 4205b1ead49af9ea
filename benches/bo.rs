#![allow(clippy::unwrap_used, clippy::expect_used)]
//! One BO step (GP fit + acquisition maximisation, i.e. one `ask`) at the gait-discovery and
//! curve sizes, and one ParEGO step. From 100 told on, BO refits hyperparameters only every 5
//! told (cold every 50) and conditions the GP in between (`opt::model::single_objective_fit`):
//! the `conditioned` and `warm` steps at n = 251 / 255 and 501 / 505 (a cBO continued at a new
//! context reaches n = 500) measure the two kinds of step.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use flik::eval::benchmarks::functions::{hartmann6, zdt1};
use flik::opt::{default_spec, Bo, Ehvi, Observation, Optimizer, Outcome, Parego, Problem};
use flik::spec::{OptimizerKind, OptimizerSpec, ParegoModel, Sense};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn history(n: usize, d: usize, f: impl Fn(&[f64]) -> Vec<f64>) -> Vec<Observation> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..n)
        .map(|_| {
            let x: Vec<f64> = (0..d).map(|_| rng.random::<f64>()).collect();
            let outcome = Outcome::Values(f(&x));
            Observation {
                x,
                context: vec![],
                outcome,
            }
        })
        .collect()
}

/// A smooth d-dimensional test function (Hartmann-6 on the first six coordinates, plus a
/// quadratic in the rest).
fn objective(x: &[f64]) -> Vec<f64> {
    let mut padded = [0.5; 6];
    for (p, v) in padded.iter_mut().zip(x) {
        *p = *v;
    }
    let extra: f64 = x.iter().skip(6).map(|v| (v - 0.3).powi(2)).sum();
    vec![hartmann6(&padded) + extra]
}

fn bo_step(c: &mut Criterion, n: usize, d: usize) {
    let problem = Problem::new(vec![(0.0, 1.0); d], vec![Sense::Minimize]);
    let spec = default_spec(OptimizerKind::Bo, 10, 100);
    let told = history(n, d, objective);
    let mut fresh = Bo::new(&spec, problem, 0).unwrap();
    for o in &told {
        fresh.tell(o.clone());
    }
    c.bench_function(&format!("bo_step_n{n}_d{d}"), |b| {
        // Clone the optimizer each time so every ask refits the GP from scratch (a cold fit
        // at multiples of 5 told, a warm one otherwise: n = 50 and 250 are cold fits).
        b.iter_batched(
            || fresh.clone(),
            |mut bo| bo.ask(&[]).unwrap(),
            BatchSize::SmallInput,
        )
    });
}

/// The ask after `n` told, on an optimizer that asked (and so fitted) after `n - 1`: the
/// step of a running BO loop, whose caches hold the last cold and warm fits.
fn bo_step_after(c: &mut Criterion, n: usize, d: usize, kind: &str) {
    let problem = Problem::new(vec![(0.0, 1.0); d], vec![Sense::Minimize]);
    let spec = default_spec(OptimizerKind::Bo, 10, 1000);
    let told = history(n, d, objective);
    let mut fresh = Bo::new(&spec, problem, 0).unwrap();
    for o in &told[..n - 1] {
        fresh.tell(o.clone());
    }
    fresh.ask(&[]).unwrap();
    fresh.tell(told[n - 1].clone());
    c.bench_function(&format!("bo_step_{kind}_n{n}_d{d}"), |b| {
        b.iter_batched(
            || fresh.clone(),
            |mut bo| bo.ask(&[]).unwrap(),
            BatchSize::SmallInput,
        )
    });
}

/// One ParEGO step at n = 50 on 6-D ZDT1, with each model (`composite`, the default, fits
/// one GP per objective; `scalarised` one GP of the scalarised values).
fn parego_step(c: &mut Criterion) {
    for (name, model) in [
        ("parego_step_n50_d6", ParegoModel::Composite),
        ("parego_scalarised_step_n50_d6", ParegoModel::Scalarised),
    ] {
        let problem = Problem::new(vec![(0.0, 1.0); 6], vec![Sense::Minimize, Sense::Minimize]);
        let spec = OptimizerSpec {
            model,
            ..default_spec(OptimizerKind::Parego, 10, 90)
        };
        let mut fresh = Parego::new(&spec, problem, 0).unwrap();
        for o in history(50, 6, |x| zdt1(x).to_vec()) {
            fresh.tell(o);
        }
        c.bench_function(name, |b| {
            b.iter_batched(
                || fresh.clone(),
                |mut p| p.ask(&[]).unwrap(),
                BatchSize::SmallInput,
            )
        });
    }
}

/// One ehvi step at n = 100 (two GPs, cold fits at this told count) on 6-D ZDT1.
fn ehvi_step(c: &mut Criterion) {
    let problem = Problem::new(vec![(0.0, 1.0); 6], vec![Sense::Minimize, Sense::Minimize]);
    let spec = default_spec(OptimizerKind::Ehvi, 10, 90);
    let mut fresh = Ehvi::new(&spec, problem, 0).unwrap();
    for o in history(100, 6, |x| zdt1(x).to_vec()) {
        fresh.tell(o);
    }
    c.bench_function("ehvi_step_n100_d6", |b| {
        b.iter_batched(
            || fresh.clone(),
            |mut p| p.ask(&[]).unwrap(),
            BatchSize::SmallInput,
        )
    });
}

/// The ehvi ask at n = 101 after one at n = 100: the step of a running loop, warm-starting
/// both GPs from the cold fits the ask at 100 made.
fn ehvi_step_warm(c: &mut Criterion) {
    let problem = Problem::new(vec![(0.0, 1.0); 6], vec![Sense::Minimize, Sense::Minimize]);
    let spec = default_spec(OptimizerKind::Ehvi, 10, 90);
    let told = history(101, 6, |x| zdt1(x).to_vec());
    let mut fresh = Ehvi::new(&spec, problem, 0).unwrap();
    for o in &told[..100] {
        fresh.tell(o.clone());
    }
    fresh.ask(&[]).unwrap();
    fresh.tell(told[100].clone());
    c.bench_function("ehvi_step_warm_n101_d6", |b| {
        b.iter_batched(
            || fresh.clone(),
            |mut p| p.ask(&[]).unwrap(),
            BatchSize::SmallInput,
        )
    });
}

fn benches(c: &mut Criterion) {
    bo_step(c, 50, 4);
    bo_step_after(c, 51, 4, "warm");
    bo_step(c, 250, 8);
    bo_step_after(c, 251, 8, "conditioned");
    bo_step_after(c, 255, 8, "warm");
    bo_step_after(c, 501, 6, "conditioned");
    bo_step_after(c, 505, 6, "warm");
    parego_step(c);
    ehvi_step(c);
    ehvi_step_warm(c);
}

criterion_group! {
    name = group;
    config = Criterion::default().sample_size(10);
    targets = benches
}
criterion_main!(group);
