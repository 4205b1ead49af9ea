//! Trial metrics in REAL robot units (sim lengths ÷ 100), and the recorder that accumulates
//! them step by step.
//!
//! | metric | unit | meaning |
//! |---|---|---|
//! | `dx`, `dy` | mm | body displacement in the start frame (x = start heading, y to its left) |
//! | `distance` | mm | net planar displacement `hypot(dx, dy)` (not path length: sway would make that dt-dependent) |
//! | `speed` | cm/s | `dx` / trial time (forward progress) |
//! | `drift` | mm | largest lateral deviation `max |y|` from the start heading line over the trial |
//! | `heading` | deg | yaw change, counter-clockwise positive, unwrapped |
//! | `energy` | J, sim scale | positive motor work on extension, summed over the 12 motors (see `world`) |
//! | `cot` | 1 | cost of transport `energy / (m g distance)`, sim mass and metres: scale-free |
//! | `fell` | 0/1 | 1 when the body tilted past 45° or the chassis touched the ground |
//!
//! Energy is reported at simulation scale (J) rather than rescaled: the ×100 model's masses and
//! forces have no defensible map to the real robot's electrostatic motors, while `cot` is
//! dimensionless and carries over unchanged.

use std::collections::BTreeMap;

use super::terrain::sim_to_mm;

/// Metric names in report order.
pub const METRIC_NAMES: [&str; 9] = [
    "dx", "dy", "distance", "speed", "drift", "heading", "energy", "cot", "fell",
];

/// Tilt beyond which the robot counts as fallen.
pub const FALL_TILT_DEG: f64 = 45.0;

/// The metrics of one trial (units in the module table).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    pub dx: f64,
    pub dy: f64,
    pub distance: f64,
    pub speed: f64,
    pub drift: f64,
    pub heading: f64,
    pub energy: f64,
    pub cot: f64,
    pub fell: f64,
}

impl Metrics {
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "dx" => self.dx,
            "dy" => self.dy,
            "distance" => self.distance,
            "speed" => self.speed,
            "drift" => self.drift,
            "heading" => self.heading,
            "energy" => self.energy,
            "cot" => self.cot,
            "fell" => self.fell,
            _ => return None,
        })
    }

    /// Name → value, for `eval::TrialOutput`.
    pub fn to_values(&self) -> BTreeMap<String, f64> {
        METRIC_NAMES
            .iter()
            .filter_map(|&n| self.get(n).map(|v| (n.to_string(), v)))
            .collect()
    }

    /// The first metric that is not finite.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        METRIC_NAMES
            .iter()
            .copied()
            .find(|&n| self.get(n).is_some_and(|v| !v.is_finite()))
    }
}

/// One body pose sample: time (s from trial start), planar position (real mm), heading (rad,
/// unwrapped), height of the body centre (real mm) and tilt (deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    pub t: f64,
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_rad: f64,
    pub z_mm: f64,
    pub tilt_deg: f64,
}

/// Trajectory sampling rate, Hz: fixed so trajectories do not depend on dt.
pub const SAMPLE_HZ: f64 = 60.0;

/// Accumulates a trial step by step. Positions arrive in sim metres, world frame.
#[derive(Debug, Clone)]
pub struct Recorder {
    origin: (f64, f64),
    yaw0: f64,
    /// Express positions in the start frame (single trials) or leave them in the world frame.
    start_frame: bool,
    last_yaw: f64,
    heading: f64,
    pub energy: f64,
    pub steps: usize,
    pub supported_steps: usize,
    pub three_feet_steps: usize,
    pub feet_down_sum: usize,
    pub max_tilt: f64,
    pub chassis_touched: bool,
    pub wall_contacts: usize,
    max_lateral: f64,
    time: f64,
    next_sample: usize,
    pub trajectory: Vec<PoseSample>,
    last: (f64, f64),
}

impl Recorder {
    /// Starts at world position `(x, y)` (sim m) facing `yaw`, heading counted from `heading0`.
    pub fn new(x: f64, y: f64, yaw: f64, heading0: f64, start_frame: bool) -> Recorder {
        Recorder {
            origin: (x, y),
            yaw0: yaw,
            start_frame,
            last_yaw: yaw,
            heading: heading0,
            energy: 0.0,
            steps: 0,
            supported_steps: 0,
            three_feet_steps: 0,
            feet_down_sum: 0,
            max_tilt: 0.0,
            chassis_touched: false,
            wall_contacts: 0,
            max_lateral: 0.0,
            time: 0.0,
            next_sample: 0,
            trajectory: Vec::new(),
            last: (0.0, 0.0),
        }
    }

    fn local(&self, x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - self.origin.0, y - self.origin.1);
        let (s, c) = self.yaw0.sin_cos();
        (c * dx + s * dy, -s * dx + c * dy)
    }

    /// Records the state at the current time (call once before the first step, then after
    /// every step with that step's length).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        dt: f64,
        state: &super::world::BodyState,
        report: Option<&super::world::StepReport>,
    ) {
        self.time += dt;
        let mut d_yaw = state.yaw - self.last_yaw;
        d_yaw -= (d_yaw / std::f64::consts::TAU).round() * std::f64::consts::TAU;
        self.heading += d_yaw;
        self.last_yaw = state.yaw;
        let (lx, ly) = self.local(state.x, state.y);
        self.last = (lx, ly);
        self.max_lateral = self.max_lateral.max(ly.abs());
        let tilt = state.tilt.to_degrees();
        self.max_tilt = self.max_tilt.max(tilt);
        if let Some(report) = report {
            self.steps += 1;
            self.energy += report.work;
            if report.feet_down >= 1 && !report.chassis_on_ground {
                self.supported_steps += 1;
            }
            if report.feet_down >= 3 {
                self.three_feet_steps += 1;
            }
            self.feet_down_sum += report.feet_down;
            self.chassis_touched |= report.chassis_on_ground;
            self.wall_contacts += report.new_wall_contacts;
        }
        // Sample on a fixed clock; half a step of tolerance so sampling is exact at any dt.
        while (self.next_sample as f64) / SAMPLE_HZ <= self.time + 0.5 * dt.max(1e-9) {
            let (px, py) = if self.start_frame {
                (lx, ly)
            } else {
                (state.x, state.y)
            };
            self.trajectory.push(PoseSample {
                t: self.next_sample as f64 / SAMPLE_HZ,
                x_mm: sim_to_mm(px),
                y_mm: sim_to_mm(py),
                heading_rad: self.heading,
                z_mm: sim_to_mm(state.z),
                tilt_deg: tilt,
            });
            self.next_sample += 1;
            if dt == 0.0 {
                break;
            }
        }
    }

    pub fn heading(&self) -> f64 {
        self.heading
    }

    pub fn fell(&self) -> bool {
        self.chassis_touched || self.max_tilt > FALL_TILT_DEG
    }

    /// The trial's metrics; `mass` kg and `g` m/s² at sim scale, `seconds` trial length.
    pub fn metrics(&self, mass: f64, g: f64, seconds: f64) -> Metrics {
        let (dx, dy) = (sim_to_mm(self.last.0), sim_to_mm(self.last.1));
        let distance = dx.hypot(dy);
        let distance_m = self.last.0.hypot(self.last.1);
        Metrics {
            dx,
            dy,
            distance,
            speed: if seconds > 0.0 {
                dx / 10.0 / seconds
            } else {
                0.0
            },
            drift: sim_to_mm(self.max_lateral),
            heading: self.heading.to_degrees(),
            energy: self.energy,
            // Below 1 µm of real travel the ratio is meaningless; report the energy per µm.
            cot: self.energy / (mass * g * distance_m.max(1e-4)),
            fell: if self.fell() { 1.0 } else { 0.0 },
        }
    }

    fn fraction(&self, count: usize) -> f64 {
        if self.steps == 0 {
            1.0
        } else {
            count as f64 / self.steps as f64
        }
    }

    /// Fraction of steps the chassis is carried by its legs: a foot on the ground and the
    /// belly off it (not airborne, not sitting).
    pub fn feet_down_fraction(&self) -> f64 {
        self.fraction(self.supported_steps)
    }

    /// Fraction of steps with at least three feet on the ground (static support).
    pub fn three_feet_fraction(&self) -> f64 {
        self.fraction(self.three_feet_steps)
    }

    /// Mean number of feet on the ground.
    pub fn mean_feet_down(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.feet_down_sum as f64 / self.steps as f64
        }
    }
}
