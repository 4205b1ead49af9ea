//! The CPG network and its motor shaping: phase locking, set-point convergence, shaping
//! invariants, integrator convergence, and snapshots of the CPG-output and gait figures.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::{PI, TAU};

use flik::cpg::{
    angle_distance, builtin_gait, gait_duty, shaping, trace, Cpg, CpgConfig, CpgParams,
    BUILTIN_GAITS, LEGS,
};
use flik::spec::LEG_NAMES;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const HZ: f64 = TAU;

fn params(gait: &str, freq_hz: f64, phase: f64, amp_left: f64, amp_right: f64) -> CpgParams {
    CpgParams {
        freq: freq_hz * HZ,
        phase,
        amp_left,
        amp_right,
        leg_phases: builtin_gait(gait).unwrap(),
    }
}

fn random_phases(rng: &mut ChaCha8Rng) -> [f64; 12] {
    std::array::from_fn(|_| rng.random_range(0.0..TAU))
}

/// Worst lock error measured directly from the phases: leg i touches down table[i]/ω after
/// leg 0, i.e. φ₀ − φᵢ ≡ table[i] − table[0]; horizontals lag by `phase`.
fn lock_errors(cpg: &Cpg, p: &CpgParams) -> (f64, f64) {
    let phi = cpg.phases();
    let mut vertical: f64 = 0.0;
    let mut horizontal: f64 = 0.0;
    for i in 0..LEGS {
        vertical = vertical.max(angle_distance(
            phi[0] - phi[i],
            p.leg_phases[i] - p.leg_phases[0],
        ));
        horizontal = horizontal.max(angle_distance(phi[i] - phi[i + LEGS], p.phase));
    }
    (vertical, horizontal)
}

#[test]
fn locks_to_every_builtin_gait_from_random_phases() {
    let config = CpgConfig::default();
    let mut worst: f64 = 0.0;
    let mut longest: f64 = 0.0;
    for (g, gait) in BUILTIN_GAITS.iter().enumerate() {
        for seed in 0..25u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(100 * g as u64 + seed);
            let p = params(
                gait,
                rng.random_range(1.0..8.0),
                rng.random_range(0.0..TAU),
                rng.random_range(0.05..1.0),
                rng.random_range(0.05..1.0),
            );
            let mut cpg = Cpg::new(p, &config, Some(random_phases(&mut rng)));
            longest = longest.max(cpg.warm_up());
            let (vertical, horizontal) = lock_errors(&cpg, &p);
            assert!(
                vertical < 0.05 && horizontal < 0.05,
                "{gait} seed {seed}: vertical {vertical}, horizontal {horizontal}"
            );
            // The library's own measure agrees with the direct one.
            assert!((cpg.phase_lock_error() - vertical.max(horizontal)).abs() < 1e-9);
            worst = worst.max(vertical).max(horizontal);
        }
    }
    eprintln!("worst lock error after warm-up: {worst:.2e} rad; longest warm-up {longest} s");
}

#[test]
fn warm_up_and_a_trial_of_steps_are_cheap() {
    // Upper bound in the test profile; the simulator calls advance once per physics step.
    let p = params("tripod", 4.0, 0.5, 1.0, 1.0);
    let start = std::time::Instant::now();
    let mut cpg = Cpg::new(p, &CpgConfig::default(), None);
    cpg.warm_up();
    let warm = start.elapsed();
    for _ in 0..240 {
        cpg.advance(1.0 / 240.0);
        std::hint::black_box(cpg.commands());
    }
    let total = start.elapsed();
    eprintln!("warm-up {warm:?}, warm-up + 1 s at 1/240: {total:?}");
    assert!(total.as_secs_f64() < 0.5);
}

#[test]
fn locks_to_a_free_gait_table() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let leg_phases: [f64; LEGS] = std::array::from_fn(|_| rng.random_range(0.0..TAU));
    let p = CpgParams::symmetric(4.0 * HZ, 1.0, 0.7, leg_phases);
    let mut cpg = Cpg::new(p, &CpgConfig::default(), Some(random_phases(&mut rng)));
    cpg.warm_up();
    let (vertical, horizontal) = lock_errors(&cpg, &p);
    assert!(
        vertical < 0.05 && horizontal < 0.05,
        "{vertical} {horizontal}"
    );
}

#[test]
fn amplitudes_and_offsets_converge_to_their_set_points() {
    let config = CpgConfig::default();
    let p = params("ripple", 3.0, 0.5, 0.8, 0.6);
    let mut cpg = Cpg::new(p, &config, None);
    // From the default (locked) start the warm-up is exactly the configured minimum.
    assert!((cpg.warm_up() - config.warmup_seconds).abs() < 1e-9);
    let (r, x) = (cpg.amplitudes(), cpg.offsets());
    for k in 0..12 {
        let leg = k % LEGS;
        let travel = if leg < 3 {
            0.8 * config.left_bias
        } else {
            0.6 * config.right_bias
        };
        assert!((r[k] - travel / 2.0).abs() < 1e-6, "r[{k}] = {}", r[k]);
        assert!((x[k] - travel / 2.0).abs() < 1e-6, "x[{k}] = {}", x[k]);
    }
}

#[test]
fn horizontal_lags_vertical_by_phase_in_the_commands() {
    // At 1 Hz a lag of π/3 is 1/6 s: the lagged run's horizontal command is the unlagged one
    // delayed by 100 samples of 1/600 s, and its vertical command is unchanged.
    let config = CpgConfig::default();
    let lagged = trace(
        &params("tripod", 1.0, PI / 3.0, 1.0, 1.0),
        &config,
        2.0,
        1.0 / 600.0,
    );
    let plain = trace(
        &params("tripod", 1.0, 0.0, 1.0, 1.0),
        &config,
        2.0,
        1.0 / 600.0,
    );
    for n in 100..lagged.len() {
        for leg in 0..LEGS {
            let (a, b) = (lagged[n].commands[leg], plain[n - 100].commands[leg]);
            assert!(
                (a.horizontal - b.horizontal).abs() < 1e-6,
                "n {n} leg {leg}"
            );
            let v = plain[n].commands[leg].vertical;
            assert!((a.vertical - v).abs() < 1e-9);
        }
    }
}

#[test]
fn commands_stay_in_unit_range_for_random_parameters() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20 {
        let leg_phases: [f64; LEGS] = std::array::from_fn(|_| rng.random_range(-10.0..10.0));
        let p = CpgParams {
            freq: rng.random_range(0.0..60.0),
            phase: rng.random_range(-TAU..TAU),
            amp_left: rng.random_range(-0.5..1.5),
            amp_right: rng.random_range(-0.5..1.5),
            leg_phases,
        };
        let config = CpgConfig {
            duty: rng.random_range(0.5..0.9),
            ..CpgConfig::default()
        };
        let mut cpg = Cpg::new(p, &config, Some(random_phases(&mut rng)));
        for _ in 0..300 {
            cpg.advance(0.01);
            for c in cpg.commands() {
                assert!((0.0..=1.0).contains(&c.vertical), "{c:?} for {p:?}");
                assert!((0.0..=1.0).contains(&c.horizontal), "{c:?} for {p:?}");
            }
        }
    }
}

#[test]
fn stance_holds_constant_extension_and_strides_at_constant_speed() {
    let config = CpgConfig::default();
    for gait in BUILTIN_GAITS {
        let p = params(gait, 2.0, 0.0, 1.0, 0.9);
        let dt = 0.0005;
        let samples = trace(&p, &config, 1.0, dt);
        for leg in 0..LEGS {
            let travel = if leg < 3 { config.left_bias } else { 0.9 };
            let mut swing_min = f64::INFINITY;
            for s in &samples {
                let c = s.commands[leg];
                if s.stance[leg] {
                    assert!(
                        (c.vertical - travel).abs() < 1e-6,
                        "{gait} leg {leg}: vertical {} in stance",
                        c.vertical
                    );
                } else {
                    swing_min = swing_min.min(c.vertical);
                }
            }
            assert!(swing_min < 1e-3, "{gait} leg {leg} swing min {swing_min}");
            // Stance speed is constant; the horizontal command never jumps, and its speed is
            // continuous across touch-down and lift-off (second differences stay small).
            // The gait's own duty (four-two runs above the configured 0.6, see gait_duty); its
            // quicker return raises the swing's speed and acceleration bounds by the ratio of
            // return to stance speed, relative to 0.6's.
            let duty = gait_duty(&p.leg_phases, config.duty);
            let stance_speed = travel / (duty / 2.0); // per second at 2 Hz, upper bound
            let quicker = (duty / (1.0 - duty) / 1.5).max(1.0);
            for w in samples.windows(3) {
                let h: Vec<f64> = w.iter().map(|s| s.commands[leg].horizontal).collect();
                assert!((h[1] - h[0]).abs() < 3.0 * quicker * stance_speed * dt);
                assert!(
                    (h[2] - 2.0 * h[1] + h[0]).abs() < 0.05 * quicker * quicker * stance_speed * dt,
                    "{gait} leg {leg}: velocity jump at t = {}",
                    w[1].t
                );
                if w.iter().all(|s| s.stance[leg]) {
                    let (v0, v1) = (h[1] - h[0], h[2] - h[1]);
                    assert!(
                        (v0 - v1).abs() < 1e-9,
                        "{gait} leg {leg}: stance speed varies"
                    );
                    assert!(v0 > 0.0, "stance pushes the foot back");
                }
            }
        }
    }
}

#[test]
fn horizontal_return_spans_exactly_the_envelope() {
    for duty in [0.5, 0.6, 0.75, 0.9] {
        let stroke = shaping::horizontal_stroke(duty);
        let n = 100_000;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..n {
            let h = shaping::horizontal(k as f64 / n as f64, 0.0, 1.0, duty, stroke);
            lo = lo.min(h);
            hi = hi.max(h);
        }
        assert!((-1e-12..1e-6).contains(&lo), "duty {duty}: min {lo}");
        assert!(
            hi <= 1.0 + 1e-12 && hi > 1.0 - 1e-6,
            "duty {duty}: max {hi}"
        );
    }
}

#[test]
fn integration_converges_with_the_step() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut worst: f64 = 0.0;
    for gait in BUILTIN_GAITS {
        let p = params(gait, 6.0, 1.0, 0.9, 0.7);
        let start = random_phases(&mut rng);
        let run = |dt: f64| {
            let config = CpgConfig {
                dt,
                ..CpgConfig::default()
            };
            let mut cpg = Cpg::new(p, &config, Some(start));
            cpg.advance(1.0);
            (cpg.commands(), cpg.phases())
        };
        let default_dt = CpgConfig::default().dt;
        let (coarse, coarse_phi) = run(default_dt);
        let (fine, fine_phi) = run(default_dt / 4.0);
        for leg in 0..LEGS {
            worst = worst
                .max((coarse[leg].vertical - fine[leg].vertical).abs())
                .max((coarse[leg].horizontal - fine[leg].horizontal).abs());
        }
        for k in 0..12 {
            worst = worst.max(angle_distance(coarse_phi[k], fine_phi[k]));
        }
    }
    eprintln!("step convergence (dt vs dt/4 after 1 s from random phases): {worst:.2e}");
    assert!(worst < 1e-3, "{worst}");
}

#[test]
fn advance_is_deterministic_and_independent_of_slicing() {
    let p = params("wave", 5.0, 0.3, 0.8, 0.8);
    let config = CpgConfig::default();
    // The default start (closed form) and an arbitrary one (RK4).
    let random = random_phases(&mut ChaCha8Rng::seed_from_u64(8));
    for start in [None, Some(random)] {
        let mut whole = Cpg::new(p, &config, start);
        whole.advance(1.0);
        let mut sliced = Cpg::new(p, &config, start);
        for _ in 0..240 {
            sliced.advance(1.0 / 240.0);
        }
        let mut again = Cpg::new(p, &config, start);
        again.advance(1.0);
        assert_eq!(whole.commands(), again.commands());
        for (a, b) in whole.commands().iter().zip(sliced.commands()) {
            assert!((a.vertical - b.vertical).abs() < 1e-9);
            assert!((a.horizontal - b.horizontal).abs() < 1e-9);
        }
    }
}

/// The default start is evaluated in closed form; RK4 from the same (locked, at rest) state,
/// forced by passing the locked phases explicitly, must follow it: at the end of the warm-up
/// and over the 5 s of physics steps after it, for every built-in gait and random free
/// tables, one side's amplitude 0, both 0, and a frequency of 0 included, at the default
/// settings and at others (amplitude and offset gains apart, another step).
#[test]
fn closed_form_from_the_locked_start_matches_rk4() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let other = CpgConfig {
        a_r: 30.0,
        a_x: 12.0,
        dt: 1.0 / 240.0,
        ..CpgConfig::default()
    };
    let mut worst: f64 = 0.0;
    for case in 0..16 {
        let config = if case % 2 == 1 {
            other.clone()
        } else {
            CpgConfig::default()
        };
        let mut p = params(
            BUILTIN_GAITS[case % BUILTIN_GAITS.len()],
            if case == 14 {
                0.0
            } else {
                rng.random_range(0.15..9.6)
            },
            rng.random_range(-PI..PI),
            if case == 5 {
                0.0
            } else {
                rng.random_range(0.0..1.0)
            },
            rng.random_range(0.0..1.0),
        );
        if case == 15 {
            (p.amp_left, p.amp_right) = (0.0, 0.0);
        }
        if (8..12).contains(&case) {
            p.leg_phases = std::array::from_fn(|_| rng.random_range(-PI..PI));
        }
        let mut closed = Cpg::new(p, &config, None);
        let mut rk4 = Cpg::new(p, &config, Some(flik::cpg::locked_phases(&p)));
        assert_eq!(closed.warm_up(), rk4.warm_up());
        for _ in 0..5 * 480 {
            for (a, b) in closed.commands().iter().zip(rk4.commands()) {
                worst = worst
                    .max((a.vertical - b.vertical).abs())
                    .max((a.horizontal - b.horizontal).abs());
            }
            for (a, b) in closed.phases().iter().zip(rk4.phases()) {
                worst = worst.max(angle_distance(*a, b));
            }
            for (a, b) in closed.amplitudes().iter().zip(rk4.amplitudes()) {
                worst = worst.max((a - b).abs());
            }
            for (a, b) in closed.offsets().iter().zip(rk4.offsets()) {
                worst = worst.max((a - b).abs());
            }
            closed.advance(1.0 / 480.0);
            rk4.advance(1.0 / 480.0);
        }
    }
    eprintln!("closed form against RK4 from the locked start: {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn invalid_inputs_are_reported_or_sanitised() {
    let mut p = params("tripod", 2.0, 0.0, 1.0, 1.0);
    p.freq = f64::NAN;
    assert!(Cpg::try_new(p, &CpgConfig::default(), None).is_err());
    let bad = CpgConfig {
        duty: 1.5,
        ..CpgConfig::default()
    };
    assert!(bad.validate().is_err());
    let mut cpg = Cpg::new(p, &bad, None);
    cpg.advance(0.5);
    cpg.advance(f64::NAN);
    assert!(cpg
        .commands()
        .iter()
        .all(|c| c.vertical.is_finite() && c.horizontal.is_finite()));
    assert!(builtin_gait("gallop").is_none());
}

#[test]
fn tripod_keeps_three_feet_down() {
    let p = params("tripod", 4.0, 0.0, 1.0, 1.0);
    for s in trace(&p, &CpgConfig::default(), 1.0, 0.001) {
        assert!(s.stance.iter().filter(|&&d| d).count() >= 3, "t = {}", s.t);
    }
}

/// The paper's CPG-output figure: one leg's two motor commands over one cycle.
#[test]
fn snapshot_one_leg_commands_over_a_cycle() {
    let p = params("tripod", 1.0, PI / 4.0, 1.0, 1.0);
    let samples = trace(&p, &CpgConfig::default(), 0.98, 0.02);
    assert_eq!(samples.len(), 50);
    let leg = 5;
    let mut csv = format!(
        "t_over_period,{0}_vertical,{0}_horizontal\n",
        LEG_NAMES[leg]
    );
    for s in &samples {
        let c = s.commands[leg];
        csv += &format!("{:.2},{:.4},{:.4}\n", s.t, c.vertical, c.horizontal);
    }
    insta::assert_snapshot!(csv.replace("-0.0000", "0.0000"));
}

/// The paper's gait figure: each leg's stance ('#') and swing ('.') over one cycle.
#[test]
fn snapshot_stance_patterns() {
    let mut out = String::new();
    for gait in BUILTIN_GAITS {
        let columns = 48;
        let p = params(gait, 1.0, 0.0, 1.0, 1.0);
        // Sample cell centres so no cell sits on a stance boundary.
        let mut cpg = Cpg::new(p, &CpgConfig::default(), None);
        cpg.warm_up();
        cpg.advance(0.5 / columns as f64);
        let mut cells = Vec::with_capacity(columns);
        for _ in 0..columns {
            cells.push(cpg.in_stance());
            cpg.advance(1.0 / columns as f64);
        }
        out += &format!("{gait}\n");
        for (leg, name) in LEG_NAMES.iter().enumerate() {
            let row: String = cells
                .iter()
                .map(|stance| if stance[leg] { '#' } else { '.' })
                .collect();
            out += &format!("{name:>12} {row}\n");
        }
    }
    insta::assert_snapshot!(out);
}
