//! What the legs do between two chained primitives (maze execution, issue 14).
//!
//! g is fitted on trials that start from a settled robot: legs fully down at the centre of
//! their stride, body at rest. A primitive continued straight from a walking robot starts
//! from another state (momentum, legs mid-stride, the previous CPG's phase), and goes
//! measurably elsewhere: on 100 random pairs of curve-trial θ, the second step differed from
//! the same θ from rest by +1.3 ± 1.8 mm in dx, −0.7 ± 2.2 mm in dy and 0.07 rad (sd) in
//! heading, several of g's sds, so open-loop plans ran long. [`Transition::Recentre`] puts
//! the robot back into its training start state after every primitive, without sliding the
//! body:
//! 1. all feet down (vertical to full extension, stride position kept) — 0.15 s;
//! 2. one tripod (FL, BL, MR) lifts, moves to the stride centre and is put down — 0.15 s;
//! 3. the other tripod (ML, BR, FR) the same — 0.15 s;
//! 4. hold the settled posture so the body comes to rest — 0.45 s.
//!
//! Three feet stay down while the others move, so the body is carried and barely shifts.
//! On the same 100 pairs the re-centred step plus its re-centring differs from the step from
//! rest by −0.01 ± 0.30 mm in dx, +0.18 ± 0.28 mm in dy and 0.018 rad (sd) in heading (the
//! simple alternative, ramping all legs to the centre with every foot down, slid the body
//! +0.57 ± 0.40 mm). A primitive's displacement is measured from rest to rest: the walk and
//! the re-centring after it.

use super::trial::SETTLE_SETPOINT;
use super::world::{Controller, LegSetpoint};

/// How a sequence goes from one primitive to the next.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Transition {
    /// Re-centre the legs and come to rest after every primitive (module docs), so each one
    /// starts as its training trials did. The maze's execution.
    #[default]
    Recentre,
    /// Switch controllers at once, the robot still walking (diagnostics).
    Continue,
}

/// Length of one phase of the re-centring (feet down, first tripod, second tripod).
const PHASE_SECONDS: f64 = 0.15;
/// Hold after the legs are centred.
const HOLD_SECONDS: f64 = 0.45;
/// The whole re-centring: three phases and the hold.
pub const RECENTRE_SECONDS: f64 = 3.0 * PHASE_SECONDS + HOLD_SECONDS;

/// Tripod of each leg (order FL, ML, BL, BR, MR, FR): FL, BL, MR move first.
const FIRST_TRIPOD: [bool; 6] = [true, false, true, false, true, false];

/// The re-centring controller, from the set-points the previous primitive last commanded.
#[derive(Debug, Clone)]
pub(super) struct Recentre {
    from: [LegSetpoint; 6],
    t: f64,
}

impl Recentre {
    pub(super) fn new(from: [LegSetpoint; 6]) -> Self {
        let clean = |v: f64| {
            if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        Recentre {
            from: from.map(|s| LegSetpoint {
                vertical: clean(s.vertical),
                horizontal: clean(s.horizontal),
            }),
            t: 0.0,
        }
    }

    fn leg(&self, leg: usize) -> LegSetpoint {
        let lerp = |a: f64, b: f64, u: f64| a + (b - a) * u.clamp(0.0, 1.0);
        let from = self.from[leg];
        let target = SETTLE_SETPOINT;
        let down = lerp(from.vertical, target.vertical, self.t / PHASE_SECONDS);
        let start = if FIRST_TRIPOD[leg] {
            PHASE_SECONDS
        } else {
            2.0 * PHASE_SECONDS
        };
        // 0..1 over this leg's move: up (first third), across (second), down (last).
        let u = (self.t - start) / PHASE_SECONDS;
        let vertical = if u <= 0.0 {
            down
        } else if u < 1.0 / 3.0 {
            lerp(target.vertical, 0.0, 3.0 * u)
        } else if u < 2.0 / 3.0 {
            0.0
        } else {
            lerp(0.0, target.vertical, 3.0 * u - 2.0)
        };
        let horizontal = if u <= 1.0 / 3.0 {
            from.horizontal
        } else {
            lerp(from.horizontal, target.horizontal, 3.0 * u - 1.0)
        };
        LegSetpoint {
            vertical,
            horizontal,
        }
    }
}

impl Controller for Recentre {
    fn advance(&mut self, seconds: f64) {
        self.t += seconds;
    }

    fn setpoints(&self) -> [LegSetpoint; 6] {
        std::array::from_fn(|leg| self.leg(leg))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_tripod_moves_while_the_other_stands() {
        let from = std::array::from_fn(|i| LegSetpoint {
            vertical: if i % 2 == 0 { 0.2 } else { 1.0 },
            horizontal: 0.1 * i as f64,
        });
        let mut r = Recentre::new(from);
        let mut first_lifted = false;
        let steps = (RECENTRE_SECONDS / 1e-3).round() as usize;
        for _ in 0..steps {
            let s = r.setpoints();
            let lifted: Vec<bool> = s.iter().map(|l| l.vertical < 0.99).collect();
            if r.t > PHASE_SECONDS + 1e-9 {
                // Never both tripods off the ground at once.
                let a = (0..6).any(|i| FIRST_TRIPOD[i] && lifted[i]);
                let b = (0..6).any(|i| !FIRST_TRIPOD[i] && lifted[i]);
                assert!(!(a && b), "t {}: {s:?}", r.t);
                first_lifted |= a;
            }
            r.advance(1e-3);
        }
        assert!(first_lifted);
        assert!(r.setpoints().iter().all(|l| *l == SETTLE_SETPOINT));
    }
}
