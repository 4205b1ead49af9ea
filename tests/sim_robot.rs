//! The simulated hexapod: walking, turning, inclines, energy, dt convergence, determinism,
//! robustness, the evaluator mapping and the maze sequence runner.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};

use flik::cpg::{builtin_gait, CpgParams};
use flik::eval::{Evaluator, TrialInput};
use flik::sim::{
    simulate_sequence, Hexapod, HexapodEvaluator, RobotModel, SimError, Stepping, Transition,
    TrialSetup,
};
use flik::spec;
use rand::{Rng, SeedableRng};

fn tripod(hz: f64, amp_l: f64, amp_r: f64) -> CpgParams {
    CpgParams {
        freq: hz * TAU,
        phase: 0.0,
        amp_left: amp_l,
        amp_right: amp_r,
        leg_phases: builtin_gait("tripod").unwrap(),
    }
}

fn with_dt(inv_dt: f64) -> TrialSetup {
    TrialSetup {
        stepping: Stepping {
            dt: 1.0 / inv_dt,
            substeps: 2,
        },
        ..TrialSetup::flat()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

fn gait_trial(hex: &Hexapod, gait: &str) -> flik::sim::TrialResult {
    let params = CpgParams::symmetric(4.0 * TAU, 0.0, 1.0, builtin_gait(gait).unwrap());
    let r = hex.simulate(&params, 1.0).unwrap();
    eprintln!(
        "{gait}: speed {:.3} cm/s supported {:.3} three feet {:.3} mean feet {:.2} tilt {:.2} fell {}",
        r.metrics.speed,
        r.feet_down_fraction,
        r.three_feet_fraction,
        r.mean_feet_down,
        r.max_tilt_deg,
        r.metrics.fell
    );
    r
}

#[test]
fn gaits_walk_forward_supported_and_level() {
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    for gait in ["tripod", "ripple", "wave"] {
        let r = gait_trial(&hex, gait);
        assert!(r.metrics.speed > 0.2, "{gait} speed {}", r.metrics.speed);
        assert!(
            r.feet_down_fraction >= 0.9,
            "{gait} {}",
            r.feet_down_fraction
        );
        assert!(
            r.three_feet_fraction >= 0.75,
            "{gait} {}",
            r.three_feet_fraction
        );
        assert!(r.max_tilt_deg < 10.0, "{gait} tilt {}", r.max_tilt_deg);
        assert_eq!(r.metrics.fell, 0.0);
        assert_eq!(r.trajectory.len(), 61, "60 Hz samples over 1 s, both ends");
    }
}

/// four-two at the CPG's duty 0.6 has a quarter cycle (0.27–0.5) with both middle and back
/// pairs in swing: only the front pair is down and the belly touches the ground. That is the
/// gait table at that duty, not the simulation; it still walks forward and stays level.
#[test]
fn four_two_walks_on_its_legs_at_its_own_duty() {
    // At the base duty 0.6 the middle and back pairs swung together and the belly dragged
    // (fell = 1); cpg::gait_duty runs four-two at 5/6.
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    let r = gait_trial(&hex, "four_two");
    eprintln!(
        "four_two: speed {:.3} cm/s, fell {}, supported {:.3}",
        r.metrics.speed, r.metrics.fell, r.feet_down_fraction
    );
    assert_eq!(r.metrics.fell, 0.0);
    assert!(r.metrics.speed > 0.2);
    assert!(r.max_tilt_deg < 10.0);
    assert!(r.feet_down_fraction >= 0.8);
}

#[test]
fn hand_set_tripod_speed_is_in_the_papers_range_and_grows_with_frequency() {
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    let speeds: Vec<f64> = [2.0, 4.0, 6.0]
        .iter()
        .map(|&hz| {
            hex.simulate(&tripod(hz, 1.0, 1.0), 1.0)
                .unwrap()
                .metrics
                .speed
        })
        .collect();
    eprintln!("tripod speeds at 2/4/6 Hz: {speeds:?} cm/s");
    for s in &speeds {
        assert!((0.5..=3.0).contains(s), "speed {s} cm/s");
    }
    assert!(speeds[0] < speeds[1] && speeds[1] < speeds[2]);
}

#[test]
fn asymmetric_amplitudes_turn_toward_the_weaker_side() {
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    let left_weak = hex.simulate(&tripod(4.0, 0.5, 1.0), 2.0).unwrap().metrics;
    let right_weak = hex.simulate(&tripod(4.0, 1.0, 0.5), 2.0).unwrap().metrics;
    eprintln!(
        "heading: left weak {:.2}°, right weak {:.2}°",
        left_weak.heading, right_weak.heading
    );
    // Counter-clockwise (toward the left) is positive.
    assert!(left_weak.heading > 10.0, "{}", left_weak.heading);
    assert!(right_weak.heading < -10.0, "{}", right_weak.heading);
    assert!(left_weak.dy > 0.0 && right_weak.dy < 0.0);
}

#[test]
fn speed_falls_as_the_incline_steepens_and_it_climbs_15_degrees() {
    let params = tripod(4.0, 1.0, 1.0);
    let speeds: Vec<f64> = [0.0f64, 10.0, 15.0, 20.0]
        .iter()
        .map(|deg| {
            let hex = Hexapod::new(&TrialSetup::incline(deg.to_radians())).unwrap();
            hex.simulate(&params, 1.0).unwrap().metrics.speed
        })
        .collect();
    eprintln!("speed at 0/10/15/20°: {speeds:?}");
    assert!(speeds.windows(2).all(|w| w[1] < w[0]), "{speeds:?}");
    assert!(speeds[2] > 0.1, "climbs 15°: {}", speeds[2]);
}

#[test]
fn energy_grows_with_amplitude() {
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    let energies: Vec<f64> = [0.4, 0.7, 1.0]
        .iter()
        .map(|&a| {
            hex.simulate(&tripod(4.0, a, a), 1.0)
                .unwrap()
                .metrics
                .energy
        })
        .collect();
    eprintln!("energy at amp 0.4/0.7/1.0: {energies:?} J");
    assert!(energies[0] > 0.0);
    assert!(energies.windows(2).all(|w| w[1] > w[0]), "{energies:?}");
}

#[test]
fn speed_energy_and_turning_converge_when_dt_halves() {
    // The model's step against half of it.
    let coarse = Hexapod::new(&with_dt(480.0)).unwrap();
    let fine = Hexapod::new(&with_dt(960.0)).unwrap();
    let straight = tripod(4.0, 1.0, 1.0);
    let (a, b) = (
        coarse.simulate(&straight, 1.0).unwrap().metrics,
        fine.simulate(&straight, 1.0).unwrap().metrics,
    );
    let turn = tripod(4.0, 0.5, 1.0);
    let (ta, tb) = (
        coarse.simulate(&turn, 5.0).unwrap().metrics,
        fine.simulate(&turn, 5.0).unwrap().metrics,
    );
    eprintln!(
        "dt 1/480 vs 1/960: speed {:.4} / {:.4} ({:.2}%), energy {:.1} / {:.1} ({:.2}%), \
         turn heading (5 s) {:.2} / {:.2} ({:.2}%)",
        a.speed,
        b.speed,
        100.0 * rel(a.speed, b.speed),
        a.energy,
        b.energy,
        100.0 * rel(a.energy, b.energy),
        ta.heading,
        tb.heading,
        100.0 * rel(ta.heading, tb.heading)
    );
    assert!(rel(a.speed, b.speed) < 0.05);
    // Energy converged slowest (issue 11, the `sim` module docs): 7.9 % here at 1/480 vs
    // 1/960 with the earlier motor, 2.4 % with the softer, aimed one.
    assert!(rel(a.energy, b.energy) < 0.05);
    assert!(rel(ta.heading, tb.heading) < 0.10);
}

#[test]
fn same_inputs_give_bit_identical_metrics() {
    let params = tripod(5.0, 0.8, 0.6);
    let one = Hexapod::new(&TrialSetup::flat()).unwrap();
    let two = Hexapod::new(&TrialSetup::flat()).unwrap();
    let a = one.simulate(&params, 0.5).unwrap();
    let b = two.simulate(&params, 0.5).unwrap();
    let c = one.simulate(&params, 0.5).unwrap();
    for name in flik::sim::metrics::METRIC_NAMES {
        let bits = |r: &flik::sim::TrialResult| r.metrics.get(name).unwrap().to_bits();
        assert_eq!(bits(&a), bits(&b), "{name}");
        assert_eq!(bits(&a), bits(&c), "{name}");
    }
    assert_eq!(a.trajectory, b.trajectory);
}

fn random_params(rng: &mut impl Rng) -> CpgParams {
    CpgParams {
        freq: rng.random_range(1.0..=60.0),
        phase: rng.random_range(-PI..=PI),
        amp_left: rng.random_range(0.0..=1.0),
        amp_right: rng.random_range(0.0..=1.0),
        leg_phases: std::array::from_fn(|_| rng.random_range(-PI..=PI)),
    }
}

fn random_vectors_never_give_nan(count: usize, seconds: f64) {
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    let steep = Hexapod::new(&TrialSetup::incline(30f64.to_radians())).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let t0 = std::time::Instant::now();
    for i in 0..count {
        let params = random_params(&mut rng);
        let robot = if i % 4 == 3 { &steep } else { &hex };
        match robot.simulate(&params, seconds) {
            Ok(r) => {
                assert!(r.metrics.first_non_finite().is_none(), "{params:?}");
                assert!(r
                    .trajectory
                    .iter()
                    .all(|p| p.x_mm.is_finite() && p.z_mm.is_finite()));
            }
            Err(failure) => panic!("{params:?} failed: {failure}"),
        }
    }
    eprintln!(
        "{count} random vectors × {seconds} s: {:.2} s",
        t0.elapsed().as_secs_f64()
    );
}

/// 1,000 vectors of 0.25-s trials (every fourth on a 30° incline): about 16 s in the test
/// profile, 11 s in release.
#[test]
fn thousand_random_parameter_vectors_never_give_nan() {
    random_vectors_never_give_nan(1000, 0.25);
}

#[test]
fn tripod_trial_snapshot() {
    // Pins the whole pipeline (CPG + physics + metrics) across processes and commits.
    let r = Hexapod::new(&TrialSetup::flat())
        .unwrap()
        .simulate(&tripod(4.0, 1.0, 0.8), 1.0)
        .unwrap();
    let round = |v: f64| (v * 1e4).round() / 1e4;
    let metrics: BTreeMap<String, f64> = r
        .metrics
        .to_values()
        .into_iter()
        .map(|(k, v)| (k, round(v)))
        .collect();
    let path: Vec<[f64; 4]> = r
        .trajectory
        .iter()
        .step_by(6)
        .map(|p| {
            [
                round(p.t),
                round(p.x_mm),
                round(p.y_mm),
                round(p.heading_rad),
            ]
        })
        .collect();
    insta::assert_json_snapshot!("sim_tripod_trial", (metrics, path));
}

fn param(name: &str, lo: f64, hi: f64, unit: spec::Unit) -> spec::Param {
    spec::Param {
        name: name.into(),
        lo,
        hi,
        unit,
    }
}

fn input(params: &[(&str, f64)], context: &[(&str, f64)]) -> TrialInput {
    let values = |pairs: &[(&str, f64)]| {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect::<BTreeMap<_, _>>()
    };
    TrialInput {
        trial: 0,
        params: values(params),
        context: values(context),
    }
}

fn tripod_gait() -> spec::Gait {
    spec::Gait::Table {
        name: "tripod".into(),
        phases: builtin_gait("tripod").unwrap(),
    }
}

fn robot(terrain: spec::Terrain, overrides: &[(&str, f64)]) -> spec::RobotSpec {
    spec::RobotSpec {
        model: "hexapod".into(),
        terrain,
        overrides: overrides.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
    }
}

#[test]
fn evaluator_maps_names_and_units_and_matches_direct_simulation() {
    let params = [
        param("freq", 1.0, 10.0, spec::Unit::Hertz),
        param("phase", -180.0, 180.0, spec::Unit::Deg),
        param("amp_l", 0.0, 1.0, spec::Unit::None),
        param("amp_r", 0.0, 1.0, spec::Unit::None),
    ];
    let mut eval = HexapodEvaluator::new(
        &robot(spec::Terrain::Flat, &[]),
        &tripod_gait(),
        0.5,
        &params,
        None,
    )
    .unwrap();
    let trial = input(
        &[
            ("freq", 4.0),
            ("phase", 0.0),
            ("amp_l", 0.9),
            ("amp_r", 0.7),
        ],
        &[],
    );
    assert_eq!(eval.cpg_params(&trial).unwrap(), tripod(4.0, 0.9, 0.7));
    let out = eval.evaluate(&trial).unwrap();
    let direct = Hexapod::new(&TrialSetup::flat())
        .unwrap()
        .simulate(&tripod(4.0, 0.9, 0.7), 0.5)
        .unwrap()
        .metrics;
    assert_eq!(out.metrics, direct.to_values());
    let names: Vec<&str> = out.metrics.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        ["cot", "distance", "drift", "dx", "dy", "energy", "fell", "heading", "speed"]
    );
}

#[test]
fn evaluator_slope_context_sets_the_incline_and_free_gait_phases_map() {
    let context = spec::ContextSpec {
        dims: vec![spec::ContextDim {
            name: "slope".into(),
            lo: 0.0,
            hi: 30.0,
            unit: spec::Unit::Deg,
        }],
        train: vec![vec![5.0]],
        test: vec![],
    };
    let terrain = spec::Terrain::Incline(spec::Quantity::Context("slope".into()));
    let params = [param("amp", 0.0, 1.0, spec::Unit::None)];
    let mut eval = HexapodEvaluator::new(
        &robot(terrain, &[]),
        &tripod_gait(),
        0.5,
        &params,
        Some(&context),
    )
    .unwrap();
    let flat = eval
        .evaluate(&input(&[("amp", 1.0)], &[("slope", 0.0)]))
        .unwrap();
    let steep = eval
        .evaluate(&input(&[("amp", 1.0)], &[("slope", 20.0)]))
        .unwrap();
    assert!(steep.metrics["speed"] < flat.metrics["speed"]);
    assert!(
        eval.evaluate(&input(&[("amp", 1.0)], &[])).is_err(),
        "missing context"
    );

    let names: [String; 6] = std::array::from_fn(|i| format!("p{i}"));
    let free = spec::Gait::Free {
        name: "free".into(),
        phase_params: names.clone(),
    };
    let params: Vec<spec::Param> = names
        .iter()
        .map(|n| param(n, -PI, PI, spec::Unit::Rad))
        .collect();
    let eval =
        HexapodEvaluator::new(&robot(spec::Terrain::Flat, &[]), &free, 0.5, &params, None).unwrap();
    let tripod_phases = builtin_gait("tripod").unwrap();
    let pairs: Vec<(&str, f64)> = names
        .iter()
        .map(String::as_str)
        .zip(tripod_phases)
        .collect();
    assert_eq!(
        eval.cpg_params(&input(&pairs, &[])).unwrap().leg_phases,
        tripod_phases
    );
}

#[test]
fn unknown_names_are_errors_and_overrides_apply() {
    let gait = tripod_gait();
    let flat = spec::Terrain::Flat;
    let bad_param = [param("speed", 0.0, 1.0, spec::Unit::None)];
    assert!(matches!(
        HexapodEvaluator::new(&robot(flat.clone(), &[]), &gait, 1.0, &bad_param, None),
        Err(SimError::UnknownParam(_))
    ));
    assert!(matches!(
        HexapodEvaluator::new(
            &robot(flat.clone(), &[("frictoin", 0.5)]),
            &gait,
            1.0,
            &[],
            None
        ),
        Err(SimError::UnknownOverride(_))
    ));
    let overrides: BTreeMap<String, f64> = [("friction".to_string(), 0.5)].into();
    assert_eq!(
        RobotModel::with_overrides(&overrides).unwrap().friction,
        0.5
    );
    assert!(HexapodEvaluator::new(
        &robot(flat, &[("friction", 0.6), ("dt", 1.0 / 480.0)]),
        &gait,
        1.0,
        &[],
        None
    )
    .is_ok());
}

#[test]
fn sequence_carries_state_over_and_counts_wall_contacts() {
    // A wall 8 mm ahead of a robot starting at (0, 0) facing +x.
    let wall = spec::Segment {
        a: spec::Point2 { x: 14.0, y: -20.0 },
        b: spec::Point2 { x: 14.0, y: 20.0 },
    };
    let setup = TrialSetup {
        terrain: flik::sim::TerrainSetup {
            slope: 0.0,
            walls: vec![wall],
        },
        ..TrialSetup::flat()
    };
    let start = spec::Pose2 {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
    };
    let steps = [tripod(6.0, 1.0, 1.0), tripod(6.0, 0.5, 1.0)];
    let open = simulate_sequence(
        &TrialSetup::flat(),
        start,
        &steps,
        1.0,
        Transition::Continue,
    )
    .unwrap();
    assert_eq!(open.wall_contacts, 0);
    assert!(open.end_pose().x > 10.0, "{:?}", open.end_pose());
    assert!(open.end_pose().heading > 0.05, "the second step turns left");
    assert_eq!(open.trajectory.len(), 121);
    let jumps = open
        .trajectory
        .windows(2)
        .map(|w| (w[1].x_mm - w[0].x_mm).abs());
    assert!(
        jumps.fold(0.0, f64::max) < 1.0,
        "continuous across the switch"
    );

    let long = [tripod(6.0, 1.0, 1.0); 4];
    let blocked = simulate_sequence(&setup, start, &long, 1.0, Transition::Continue).unwrap();
    assert!(blocked.wall_contacts >= 1);
    assert!(blocked.end_pose().x < 14.0, "{:?}", blocked.end_pose());
}

/// `b` relative to `a`, in `a`'s frame: (dx, dy, heading change).
fn relative(a: spec::Pose2, b: spec::Pose2) -> [f64; 3] {
    let step = flik::primitives::relative_step(a, b);
    [step.dx, step.dy, step.dheading]
}

#[test]
fn a_recentred_step_goes_where_the_same_step_from_rest_goes() {
    // g is fitted on steps from rest; a maze chains them. Re-centring the legs after each step
    // makes the second step of a chain repeat the same step run alone (rest to rest), where
    // switching straight from the first step's walk does not.
    let (first, second) = (tripod(8.0, 1.0, 0.6), tripod(6.0, 0.9, 1.0));
    let start = spec::Pose2 {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
    };
    let flat = TrialSetup::flat();
    let run = |steps: &[CpgParams], t| simulate_sequence(&flat, start, steps, 1.0, t).unwrap();
    let alone = run(&[second], Transition::Recentre);
    let alone = relative(alone.step_poses[0], alone.step_poses[1]);
    let chained = run(&[first, second], Transition::Recentre);
    assert_eq!(chained.step_poses.len(), 3);
    let recentred = relative(chained.step_poses[1], chained.step_poses[2]);
    let continued = run(&[first, second], Transition::Continue);
    let continued = relative(continued.step_poses[1], continued.step_poses[2]);
    let error = |s: [f64; 3]| (s[0] - alone[0]).hypot(s[1] - alone[1]);
    eprintln!("alone {alone:?} recentred {recentred:?} continued {continued:?}");
    assert!(error(recentred) < 0.5, "{recentred:?} vs alone {alone:?}");
    assert!((recentred[2] - alone[2]).abs() < 0.02);
    assert!(
        error(continued) > 2.0 * error(recentred),
        "continued {continued:?}, recentred {recentred:?}, alone {alone:?}"
    );
}

#[test]
fn a_sequence_step_is_measured_from_the_settled_start_as_a_trial_is() {
    // A one-step sequence from a start away from the origin, turned: its end relative to the
    // settled start pose is the single trial's (dx, dy, heading), which is what the primitive
    // model g is fitted on (up to f32 rounding of the moved, turned world: 0.01 mm, and
    // 0.05° in heading, which amplifies it most: 0.021° with the horizontal kd of 500);
    // the nominal start is not where the settled body stands.
    let start = spec::Pose2 {
        x: 20.0,
        y: -10.0,
        heading: 0.7,
    };
    let params = tripod(4.0, 1.0, 0.8);
    let seq = simulate_sequence(
        &TrialSetup::flat(),
        start,
        &[params],
        1.0,
        Transition::Continue,
    )
    .unwrap();
    let trial = Hexapod::new(&TrialSetup::flat())
        .unwrap()
        .simulate(&params, 1.0)
        .unwrap();
    let (a, b) = (seq.start_pose(), seq.end_pose());
    let [dx, dy, dh] = relative(a, b);
    let dh = dh.to_degrees();
    let m = trial.metrics;
    assert!((dx - m.dx).abs() < 1e-2, "dx {dx} vs trial {}", m.dx);
    assert!((dy - m.dy).abs() < 1e-2, "dy {dy} vs trial {}", m.dy);
    assert!(
        (dh - m.heading).abs() < 5e-2,
        "heading {dh} vs trial {}",
        m.heading
    );
    let offset = (a.x - start.x).hypot(a.y - start.y);
    assert!(offset > 0.1, "settling moves the body {offset} mm");
    let t0 = seq.trajectory[0];
    assert_eq!((t0.x_mm, t0.y_mm, t0.heading_rad), (a.x, a.y, a.heading));
}

#[test]
fn zero_amplitude_stands_still_without_falling() {
    let hex = Hexapod::new(&TrialSetup::flat()).unwrap();
    for amp in [0.0, 0.1] {
        let r = hex.simulate(&tripod(4.0, amp, amp), 1.0).unwrap();
        eprintln!(
            "amp {amp}: speed {:.4} fell {} tilt {:.2}",
            r.metrics.speed, r.metrics.fell, r.max_tilt_deg
        );
        assert_eq!(r.metrics.fell, 0.0, "amp {amp}");
        assert!(
            r.metrics.speed.abs() < 0.2,
            "amp {amp}: {}",
            r.metrics.speed
        );
    }
}

/// Issue 11's convergence criterion on a reduced set (the fast points of every gait, the
/// curve's turning tripod and a wave corner): at the model's stepping, speed, dx, dy and
/// energy within 5 % (floors 0.02 cm/s, 0.2 mm) and heading within 10 % or 2° of a
/// reference at a quarter of the step. The full table is
/// `cargo run --release --example convergence`.
#[test]
fn reduced_set_is_converged_at_the_model_step() {
    use flik::sim::convergence::{compare, reduced_cases, reference_stepping, Robots};
    let stepping = Stepping::default();
    let mut coarse = Robots::new(RobotModel::default(), stepping);
    let mut fine = Robots::new(RobotModel::default(), reference_stepping(stepping));
    let mut failures = Vec::new();
    for case in reduced_cases() {
        let a = coarse.run(&case, 1.0).unwrap();
        let b = fine.run(&case, 1.0).unwrap();
        for check in compare(&a, &b) {
            if check.ratio > 1.0 {
                failures.push(format!(
                    "{} {} {}: {:.3} vs {:.3}",
                    case.gait, case.label, check.name, check.value, check.reference
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// `Robots::run_mean` (the `--average` of examples/convergence) is the plain mean of the
/// neighbouring points, and of one point with `half` 0.
#[test]
fn neighbourhood_mean_is_the_mean_of_shifted_points() {
    use flik::sim::convergence::{reduced_cases, Robots, NEIGHBOUR_SPACING};
    let mut robots = Robots::new(RobotModel::default(), Stepping::default());
    let case = reduced_cases().remove(0);
    let single = robots.run(&case, 0.5).unwrap();
    assert_eq!(robots.run_mean(&case, 0.5, 0).unwrap(), single);
    let mut sum = 0.0;
    for k in [-1.0, 0.0, 1.0] {
        let mut shifted = case.clone();
        shifted.params.freq += k * NEIGHBOUR_SPACING;
        sum += robots.run(&shifted, 0.5).unwrap().dy;
    }
    let mean = robots.run_mean(&case, 0.5, 1).unwrap();
    assert!(
        (mean.dy - sum / 3.0).abs() < 1e-12,
        "{} vs {}",
        mean.dy,
        sum / 3.0
    );
    assert!(mean.speed > 0.0);
}
