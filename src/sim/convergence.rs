//! Step-size convergence of the robot model: the cases the optimizer visits (every built-in
//! gait and a free gait at the corners and centre of the specs' parameter boxes, and at the
//! best parameters the experiments found) and the tolerances a trial at the model's step must
//! meet against a reference at a quarter of it. Used by `examples/convergence.rs` (the full
//! table) and `tests/sim_robot.rs` (a reduced set).

use std::f64::consts::PI;

use crate::cpg::{builtin_gait, CpgParams, LEGS};

use super::metrics::Metrics;
use super::robot::RobotModel;
use super::trial::{Hexapod, TrialSetup};
use super::world::Stepping;
use super::SimError;

/// Relative tolerance on speed, dx, dy and energy.
pub const REL_TOL: f64 = 0.05;
/// Absolute floors for values near zero: speed (cm/s), dx/dy (mm).
pub const SPEED_FLOOR: f64 = 0.02;
pub const DISPLACEMENT_FLOOR: f64 = 0.2;
/// Heading: within 10 % or 2°.
pub const HEADING_REL_TOL: f64 = 0.10;
pub const HEADING_FLOOR_DEG: f64 = 2.0;

/// The free gait of the convergence table: the fastest gait the discovery experiment found
/// (lift-off at FL .16, ML .76, BL .20, BR .62, MR .19, FR .64 of a cycle). The box's own
/// corners (every leg phase 0 or 2π) are all legs in phase, which no walking gait is.
pub const FREE_GAIT_CYCLES: [f64; LEGS] = [0.16, 0.76, 0.20, 0.62, 0.19, 0.64];

/// One convergence case: a gait at one parameter point on one incline.
#[derive(Debug, Clone)]
pub struct Case {
    pub gait: String,
    /// Where the point comes from (`corner`, `centre`, `best ...`).
    pub label: String,
    pub params: CpgParams,
    /// Incline, radians.
    pub slope: f64,
}

/// A gait's phase table by name (`free` = [`FREE_GAIT_CYCLES`]).
pub fn gait_table(name: &str) -> Option<[f64; LEGS]> {
    if name == "free" {
        Some(FREE_GAIT_CYCLES.map(|c| c * std::f64::consts::TAU))
    } else {
        builtin_gait(name)
    }
}

/// Gaits of the table, in order.
pub const GAITS: [&str; 5] = ["tripod", "ripple", "wave", "four_two", "free"];

fn case(gait: &str, label: &str, p: (f64, f64, f64, f64), slope_deg: f64) -> Case {
    let table = gait_table(gait).unwrap_or([0.0; LEGS]);
    Case {
        gait: gait.into(),
        label: label.into(),
        params: CpgParams {
            freq: p.0,
            phase: p.1,
            amp_left: p.2,
            amp_right: p.3,
            leg_phases: table,
        },
        slope: slope_deg.to_radians(),
    }
}

/// Every case: per gait, the corners of the `freq × amp_l × amp_r` box ([1, 60] rad/s ×
/// [0.2, 1]²) at each end of the phase range (−π and π are the same controller, so the
/// corners alternate them), its centre, and the best parameters the experiments found
/// (walk_straight's fast gaits at 53–60 rad/s, curve's turning tripod, incline's climb), on the
/// earlier model and, as "found", where the paper runs on this model (horizontal kd 500)
/// went: per walk_straight gait the best point of the repeat whose best objective is the
/// (lower) median of the 50; at 12°, the median of the continued cBO's and BO's best points
/// (one repeat each); for curve, the median of the continued cBO's and BO's best points at the
/// unseen target (10 repeats each).
pub fn full_cases() -> Vec<Case> {
    let mut out = Vec::new();
    for gait in GAITS {
        for (i, &freq) in [1.0, 60.0].iter().enumerate() {
            for (j, &amp_l) in [0.2, 1.0].iter().enumerate() {
                for (k, &amp_r) in [0.2, 1.0].iter().enumerate() {
                    let phase = if (i + j + k) % 2 == 0 { -PI } else { PI };
                    out.push(case(gait, "corner", (freq, phase, amp_l, amp_r), 0.0));
                }
            }
        }
        out.push(case(gait, "centre", (30.5, 0.0, 0.6, 0.6), 0.0));
        out.push(case(gait, "best walk", (53.0, -1.3, 1.0, 1.0), 0.0));
        out.push(case(gait, "best wave", (60.0, -1.0, 1.0, 1.0), 0.0));
        let found = match gait {
            "tripod" => Some((42.15, -1.32, 1.0, 1.0)),
            "ripple" => Some((36.12, -0.94, 1.0, 1.0)),
            "wave" => Some((36.10, -0.46, 1.0, 1.0)),
            "four_two" => Some((42.89, -1.69, 1.0, 1.0)),
            _ => None,
        };
        if let Some(point) = found {
            out.push(case(gait, "found walk", point, 0.0));
        }
    }
    out.push(case(
        "tripod",
        "found curve",
        (28.75, -0.57, 0.58, 0.81),
        0.0,
    ));
    out.push(case("tripod", "found 12°", (41.48, -1.34, 1.0, 1.0), 12.0));
    out.push(case("tripod", "best turn", (45.0, -0.5, 1.0, 0.6), 0.0));
    out.push(case("tripod", "slow", (20.0, -1.5, 0.5, 0.5), 0.0));
    out.push(case("tripod", "incline 15°", (60.0, -1.0, 1.0, 1.0), 15.0));
    out
}

/// The reduced set the test runs: the fast points of every gait, a turn and a corner.
pub fn reduced_cases() -> Vec<Case> {
    let mut out: Vec<Case> = GAITS
        .iter()
        .map(|g| case(g, "best walk", (53.0, -1.3, 1.0, 1.0), 0.0))
        .collect();
    out.push(case("tripod", "best turn", (45.0, -0.5, 1.0, 0.6), 0.0));
    out.push(case("wave", "corner", (60.0, PI, 0.2, 1.0), 0.0));
    out
}

/// One metric's comparison.
#[derive(Debug, Clone)]
pub struct Check {
    pub name: &'static str,
    pub value: f64,
    pub reference: f64,
    /// |value − reference| / tolerance: ≤ 1 passes.
    pub ratio: f64,
}

fn tolerance(name: &str, reference: f64) -> f64 {
    let r = reference.abs();
    match name {
        "speed" => (REL_TOL * r).max(SPEED_FLOOR),
        "dx" | "dy" => (REL_TOL * r).max(DISPLACEMENT_FLOOR),
        "heading" => (HEADING_REL_TOL * r).max(HEADING_FLOOR_DEG),
        // Energy is never near zero for a moving gait; a floor of 1e-9 J avoids 0/0.
        _ => (REL_TOL * r).max(1e-9),
    }
}

/// Compares `value` against `reference` on the checked metrics.
pub fn compare(value: &Metrics, reference: &Metrics) -> Vec<Check> {
    ["speed", "dx", "dy", "energy", "heading"]
        .into_iter()
        .map(|name| {
            let (v, r) = (
                value.get(name).unwrap_or(f64::NAN),
                reference.get(name).unwrap_or(f64::NAN),
            );
            let ratio = (v - r).abs() / tolerance(name, r);
            Check {
                name,
                value: v,
                reference: r,
                ratio: if ratio.is_finite() {
                    ratio
                } else {
                    f64::INFINITY
                },
            }
        })
        .collect()
}

/// Settled robots of one model at one stepping, cached by incline.
pub struct Robots {
    pub model: RobotModel,
    pub stepping: Stepping,
    robots: Vec<(u64, Hexapod)>,
}

impl Robots {
    pub fn new(model: RobotModel, stepping: Stepping) -> Self {
        Robots {
            model,
            stepping,
            robots: Vec::new(),
        }
    }

    /// The metrics of `case` over `seconds`.
    pub fn run(&mut self, case: &Case, seconds: f64) -> Result<Metrics, SimError> {
        let key = case.slope.to_bits();
        let index = match self.robots.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                let setup = TrialSetup {
                    model: self.model.clone(),
                    stepping: self.stepping,
                    ..TrialSetup::incline(case.slope)
                };
                self.robots.push((key, Hexapod::new(&setup)?));
                self.robots.len() - 1
            }
        };
        self.robots[index]
            .1
            .simulate(&case.params, seconds)
            .map(|r| r.metrics)
            .map_err(|e| SimError::Diverged(e.to_string()))
    }
}

/// Freq spacing (rad/s) of the neighbourhoods [`Robots::run_mean`] averages over: 0.01 rad/s
/// (0.02 % of 53) already moves dy and heading of the symmetric gaits as much as halving dt
/// does (module `sim` docs), so single points cannot judge them.
pub const NEIGHBOUR_SPACING: f64 = 0.01;

impl Robots {
    /// The mean metrics of `case` over `2 half + 1` points with freq shifted by multiples of
    /// [`NEIGHBOUR_SPACING`] (`half` 0 is [`Robots::run`]).
    pub fn run_mean(
        &mut self,
        case: &Case,
        seconds: f64,
        half: usize,
    ) -> Result<Metrics, SimError> {
        let mut sum = Metrics::default();
        let n = 2 * half + 1;
        for k in 0..n {
            let mut shifted = case.clone();
            shifted.params.freq += (k as f64 - half as f64) * NEIGHBOUR_SPACING;
            let m = self.run(&shifted, seconds)?;
            sum.dx += m.dx;
            sum.dy += m.dy;
            sum.distance += m.distance;
            sum.speed += m.speed;
            sum.drift += m.drift;
            sum.heading += m.heading;
            sum.energy += m.energy;
            sum.cot += m.cot;
            sum.fell += m.fell;
        }
        let f = 1.0 / n as f64;
        Ok(Metrics {
            dx: sum.dx * f,
            dy: sum.dy * f,
            distance: sum.distance * f,
            speed: sum.speed * f,
            drift: sum.drift * f,
            heading: sum.heading * f,
            energy: sum.energy * f,
            cot: sum.cot * f,
            fell: sum.fell * f,
        })
    }
}

/// The stepping a reference runs at: a quarter of `stepping`'s dt, same solver settings.
pub fn reference_stepping(stepping: Stepping) -> Stepping {
    Stepping {
        dt: stepping.dt / 4.0,
        ..stepping
    }
}
