//! A hand-made primitive model shaped like the simulated robot's turning gait, for tests,
//! benches and maze design without a fitted GP.

use super::{PrimitiveModel, StepPrediction};

/// θ = `(amp_l, amp_r)` in `[0.2, 1]` each. One 5-s step at about 1 cm/s walks an arc of
/// `30 + 25 · (mean amplitude − 0.2) / 0.8` mm (30–55 mm) and turns toward the weaker side by
/// `60° · (amp_r − amp_l) / 0.8` (±60°; left weaker → counter-clockwise). The end point is
/// the arc's: `dx = L sin(h)/h`, `dy = L (1 − cos h)/h`. Variances grow with the step length
/// and the asymmetry: sd 5% of L + 0.5 mm on each axis, 2° + 5% of |h| on the heading.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticPrimitives {
    bounds: Vec<(f64, f64)>,
}

impl Default for SyntheticPrimitives {
    fn default() -> Self {
        Self {
            bounds: vec![(0.2, 1.0), (0.2, 1.0)],
        }
    }
}

impl SyntheticPrimitives {
    pub fn new() -> Self {
        Self::default()
    }
}

impl PrimitiveModel for SyntheticPrimitives {
    fn dim(&self) -> usize {
        2
    }

    fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    fn predict(&self, theta: &[f64]) -> StepPrediction {
        let (amp_l, amp_r) = match theta {
            [l, r, ..] => (*l, *r),
            _ => return StepPrediction::default(),
        };
        let length = 30.0 + 25.0 * ((amp_l + amp_r) / 2.0 - 0.2) / 0.8;
        let turn = 60f64.to_radians() * (amp_r - amp_l) / 0.8;
        let (f, g) = if turn.abs() < 1e-9 {
            (1.0, 0.0)
        } else {
            (turn.sin() / turn, (1.0 - turn.cos()) / turn)
        };
        let sd_pos = 0.05 * length + 0.5;
        let sd_turn = 2f64.to_radians() + 0.05 * turn.abs();
        StepPrediction {
            dx: length * f,
            dy: length * g,
            dheading: turn,
            var_dx: sd_pos * sd_pos,
            var_dy: sd_pos * sd_pos,
            var_dheading: sd_turn * sd_turn,
        }
    }
}
