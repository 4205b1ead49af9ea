//! Exploration of model settings (run by hand:
//! `cargo test --release --test sim_explore -- --ignored --nocapture`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::cpg::{builtin_gait, CpgParams};
use flik::sim::{Hexapod, Stepping, TrialSetup};

fn run(hex: &Hexapod, params: CpgParams, seconds: f64) -> String {
    let t0 = std::time::Instant::now();
    let r = hex.simulate(&params, seconds).unwrap();
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let m = r.metrics;
    format!(
        "speed {:.3} cm/s dy {:.3} heading {:.2} deg energy {:.1} J cot {:.2} feet {:.3} tilt {:.2} fell {} | {:.1} ms",
        m.speed, m.dy, m.heading, m.energy, m.cot, r.feet_down_fraction, r.max_tilt_deg, m.fell, ms
    )
}

fn steppings() -> Vec<(f64, usize)> {
    std::env::var("STEPPINGS")
        .unwrap_or("240:2,480:2".into())
        .split(',')
        .map(|s| {
            let (a, b) = s.split_once(':').unwrap();
            (a.parse().unwrap(), b.parse().unwrap())
        })
        .collect()
}

#[test]
#[ignore]
fn explore() {
    let tripod = builtin_gait("tripod").unwrap();
    let gait = std::env::var("GAIT").unwrap_or("tripod".into());
    let table = builtin_gait(&gait).unwrap();
    for (inv, sub) in steppings() {
        let setup = TrialSetup {
            stepping: Stepping {
                dt: 1.0 / inv,
                substeps: sub,
            },
            ..TrialSetup::flat()
        };
        let hex = Hexapod::new(&setup).unwrap();
        for f in std::env::var("FREQS")
            .unwrap_or("2,4,6".into())
            .split(",")
            .map(|s| s.parse::<f64>().unwrap())
        {
            let p = CpgParams::symmetric(f * std::f64::consts::TAU, 0.0, 1.0, table);
            println!("dt 1/{inv} x{sub} {gait} {f} Hz: {}", run(&hex, p, 1.0));
        }
        let mut turn = CpgParams::symmetric(4.0 * std::f64::consts::TAU, 0.0, 1.0, tripod);
        turn.amp_left = 0.5;
        println!("dt 1/{inv} x{sub} turn L0.5: {}", run(&hex, turn, 5.0));
    }
}

#[test]
#[ignore]
fn feet_histogram() {
    use flik::sim::profile::{ProfileController, WalkProfile};
    use flik::sim::{Controller, CpgController};
    let setup = TrialSetup::flat();
    let hex = Hexapod::new(&setup).unwrap();
    let tripod = builtin_gait("tripod").unwrap();
    let mut prof = WalkProfile::tripod(4.0);
    prof.stance = 1.0;
    prof.lift = 1.0;
    let cpg = CpgController::new(&CpgParams::symmetric(
        4.0 * std::f64::consts::TAU,
        0.0,
        1.0,
        tripod,
    ));
    let mut ctrls: Vec<(&str, Box<dyn Controller>)> = vec![
        ("profile", Box::new(ProfileController::new(prof))),
        ("cpg", Box::new(cpg)),
    ];
    for (name, c) in ctrls.iter_mut() {
        let mut world = hex.world();
        let mut hist = [0usize; 7];
        let mut line = String::new();
        for i in 0..240 {
            let sp = c.setpoints();
            c.advance(1.0 / 240.0);
            let r = world.step(&sp).unwrap();
            hist[r.feet_down] += 1;
            if i % 4 == 0 && i < 120 {
                line += &format!("{}", r.feet_down);
            }
            if i < 60 && i % 6 == 0 {
                println!(
                    "{name} t {:.3} v {:?}",
                    i as f64 / 240.0,
                    sp.iter()
                        .map(|s| format!("{:.2}/{:.2}", s.vertical, s.horizontal))
                        .collect::<Vec<_>>()
                );
            }
        }
        println!("{name}: {hist:?} {line}");
    }
}

#[test]
#[ignore]
fn cost_breakdown() {
    use flik::sim::{Controller, CpgController, LegSetpoint};
    let tripod = builtin_gait("tripod").unwrap();
    let p = CpgParams::symmetric(4.0 * std::f64::consts::TAU, 0.0, 1.0, tripod);
    let n = 20;
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        let mut c = CpgController::new(&p);
        for _ in 0..240 {
            c.advance(1.0 / 240.0);
            std::hint::black_box(c.setpoints());
        }
    }
    println!(
        "cpg warm-up + 240 advances: {:.2} ms",
        t0.elapsed().as_secs_f64() * 1e3 / n as f64
    );
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    let t0 = std::time::Instant::now();
    for _ in 0..n {
        let mut w = hex.world();
        for _ in 0..240 {
            w.step(
                &[LegSetpoint {
                    vertical: 1.0,
                    horizontal: 0.5,
                }; 6],
            )
            .unwrap();
        }
    }
    println!(
        "240 physics steps standing: {:.2} ms",
        t0.elapsed().as_secs_f64() * 1e3 / n as f64
    );
    for (inv, sub) in steppings() {
        let mut setup = TrialSetup {
            stepping: Stepping {
                dt: 1.0 / inv,
                substeps: sub,
            },
            ..TrialSetup::flat()
        };
        if let Ok(k) = std::env::var("LATERAL") {
            setup.model.lateral_stiffness = k.parse().unwrap();
        }
        if let Ok(k) = std::env::var("LATERAL_D") {
            setup.model.lateral_damping = k.parse().unwrap();
        }
        let hex = Hexapod::new(&setup).unwrap();
        let mut best = f64::MAX;
        for _ in 0..10 {
            let t = std::time::Instant::now();
            std::hint::black_box(hex.simulate(&p, 1.0).unwrap());
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
        }
        println!("1-s trial min of 10: {best:.2} ms");
        let t0 = std::time::Instant::now();
        let r = hex.simulate(&p, 1.0).unwrap();
        let mut turn = p;
        turn.amp_left = 0.5;
        let rt = hex.simulate(&turn, 5.0).unwrap();
        println!(
            "1/{inv} x{sub}: {:.1} ms (1 s + 5 s) speed {:.4} energy {:.1} turn {:.2} feet {:.3}",
            t0.elapsed().as_secs_f64() * 1e3,
            r.metrics.speed,
            r.metrics.energy,
            rt.metrics.heading,
            r.feet_down_fraction
        );
    }
}
