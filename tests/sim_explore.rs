//! Exploration of model settings (run by hand: `cargo test --release --test sim_explore -- --ignored --nocapture`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::sim::profile::{ProfileController, WalkProfile};
use flik::sim::{Hexapod, Stepping, TrialSetup};

fn run(setup: &TrialSetup, profile: WalkProfile, seconds: f64) -> String {
    let hex = Hexapod::new(setup).unwrap();
    let t0 = std::time::Instant::now();
    let r = hex
        .run(&mut ProfileController::new(profile), seconds)
        .unwrap();
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let m = r.metrics;
    format!(
        "speed {:.3} cm/s dy {:.3} heading {:.2} deg energy {:.1} J cot {:.2} feet {:.3} tilt {:.2} fell {} | {:.1} ms",
        m.speed, m.dy, m.heading, m.energy, m.cot, r.feet_down_fraction, r.max_tilt_deg, m.fell, ms
    )
}

#[test]
#[ignore]
fn explore() {
    let steppings = [(240.0, 2), (480.0, 2), (960.0, 2)];
    for &(inv, sub) in &steppings {
        let setup = TrialSetup {
            stepping: Stepping {
                dt: 1.0 / inv,
                substeps: sub,
            },
            ..TrialSetup::flat()
        };
        for f in [2.0, 4.0, 6.0] {
            println!(
                "dt 1/{inv} x{sub} tripod {f} Hz: {}",
                run(&setup, WalkProfile::tripod(f), 1.0)
            );
        }
        let mut turn = WalkProfile::tripod(4.0);
        turn.amp_left = 0.5;
        println!("dt 1/{inv} x{sub} turn L0.5: {}", run(&setup, turn, 5.0));
    }
}
