//! A hand-written walking profile (design §3's "walking, not hopping" recipe): stance legs hold
//! a constant vertical extension, duty ≥ 0.6, swing lift on a smooth (1 − cos)/2 profile, the
//! stride at constant speed in stance and a swing return whose end speeds match the stance.
//! Used by tests and benches as a controller independent of the CPG.

use super::world::{Controller, LegSetpoint};

/// Parameters of the profile. Phases are per leg (radians, leg order FL ML BL BR MR FR).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkProfile {
    /// Step frequency, Hz.
    pub freq_hz: f64,
    /// Fraction of a cycle a foot is on the ground.
    pub duty: f64,
    /// Stance vertical extension (fraction of travel).
    pub stance: f64,
    /// How far a swing foot retracts from `stance` (fraction of travel).
    pub lift: f64,
    /// Stride as a fraction of horizontal travel, left and right side.
    pub amp_left: f64,
    pub amp_right: f64,
    pub phases: [f64; 6],
}

/// The tripod table (FL, ML, BL, BR, MR, FR).
pub const TRIPOD: [f64; 6] = [
    0.0,
    std::f64::consts::PI,
    0.0,
    std::f64::consts::PI,
    0.0,
    std::f64::consts::PI,
];

impl WalkProfile {
    /// A tripod at `freq_hz` with full stride on both sides.
    pub fn tripod(freq_hz: f64) -> Self {
        WalkProfile {
            freq_hz,
            duty: 0.6,
            stance: 0.8,
            lift: 0.7,
            amp_left: 1.0,
            amp_right: 1.0,
            phases: TRIPOD,
        }
    }

    /// Set-points of one leg at cycle phase `psi` in [0, 1).
    pub fn leg(&self, psi: f64, amp: f64) -> LegSetpoint {
        let d = self.duty.clamp(0.05, 0.95);
        if psi < d {
            LegSetpoint {
                vertical: self.stance,
                horizontal: amp * psi / d,
            }
        } else {
            let u = (psi - d) / (1.0 - d);
            let lift = 0.5 * (1.0 - (2.0 * std::f64::consts::PI * u).cos());
            // Cubic Hermite from `amp` back to 0; end slopes equal the stance slope.
            let slope = amp / d * (1.0 - d);
            let (u2, u3) = (u * u, u * u * u);
            let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
            let h10 = u3 - 2.0 * u2 + u;
            let h11 = u3 - u2;
            LegSetpoint {
                vertical: self.stance - self.lift * lift,
                horizontal: (amp * h00 + slope * (h10 + h11)).clamp(0.0, 1.0),
            }
        }
    }
}

/// The profile as a [`Controller`].
#[derive(Debug, Clone)]
pub struct ProfileController {
    pub profile: WalkProfile,
    pub time: f64,
}

impl ProfileController {
    pub fn new(profile: WalkProfile) -> Self {
        ProfileController { profile, time: 0.0 }
    }
}

impl Controller for ProfileController {
    fn advance(&mut self, seconds: f64) {
        self.time += seconds;
    }
    fn setpoints(&self) -> [LegSetpoint; 6] {
        let p = &self.profile;
        std::array::from_fn(|leg| {
            let cycles = p.freq_hz * self.time + p.phases[leg] / (2.0 * std::f64::consts::PI);
            let amp = if leg < 3 { p.amp_left } else { p.amp_right };
            p.leg(cycles.rem_euclid(1.0), amp)
        })
    }
}
