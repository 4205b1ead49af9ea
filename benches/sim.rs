//! Simulation cost: one 1-s hexapod trial at the default stepping, and trial throughput on two
//! threads (rayon), each trial cloning the settled world.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::TAU;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use flik::cpg::{builtin_gait, CpgParams};
use flik::sim::{Hexapod, Stepping, TrialSetup};
use rayon::prelude::*;

fn params() -> CpgParams {
    CpgParams::symmetric(4.0 * TAU, 0.0, 1.0, builtin_gait("tripod").unwrap())
}

fn one_trial(c: &mut Criterion) {
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    let p = params();
    let mut group = c.benchmark_group("sim");
    group.sample_size(20);
    // The model's step (dt 1/480 x 2).
    group.bench_function("trial_1s_dt480x2", |b| {
        b.iter(|| hex.simulate(&p, 1.0).unwrap().metrics.speed)
    });
    // The fast gait the optimizer finds (53 rad/s, amplitude 1), at the model's step and at
    // the coarser 1/240 x 2 of the earlier model.
    let fast = CpgParams::symmetric(53.0, -1.3, 1.0, builtin_gait("tripod").unwrap());
    group.bench_function("trial_1s_fast_tripod_dt480x2", |b| {
        b.iter(|| hex.simulate(&fast, 1.0).unwrap().metrics.speed)
    });
    let coarse = Hexapod::new(&TrialSetup {
        stepping: Stepping {
            dt: 1.0 / 240.0,
            substeps: 2,
        },
        ..TrialSetup::flat()
    })
    .unwrap();
    group.bench_function("trial_1s_fast_tripod_dt240x2", |b| {
        b.iter(|| coarse.simulate(&fast, 1.0).unwrap().metrics.speed)
    });
    group.bench_function("build_and_settle", |b| {
        b.iter(|| Hexapod::new(&TrialSetup::flat()).unwrap())
    });
    group.bench_function("clone_settled_world", |b| b.iter(|| hex.world()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    const BATCH: usize = 8;
    group.throughput(Throughput::Elements(BATCH as u64));
    group.bench_function("trials_1s_on_2_threads_x8", |b| {
        b.iter(|| {
            pool.install(|| {
                (0..BATCH)
                    .into_par_iter()
                    .map(|i| {
                        let mut q = p;
                        q.amp_left = 0.5 + 0.05 * i as f64;
                        hex.simulate(&q, 1.0).unwrap().metrics.speed
                    })
                    .sum::<f64>()
            })
        })
    });
    group.finish();
}

criterion_group!(benches, one_trial);
criterion_main!(benches);
