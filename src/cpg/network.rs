//! The 12-oscillator network of paper eq. (1)–(3), its fixed-step RK4 integrator, and the
//! closed form of its solution from the locked start.
//!
//! Oscillators `0..6` drive the legs' vertical motors, `6..12` their horizontal motors (same
//! leg order). Dynamics:
//!
//! ```text
//! φ̇ᵢ = ω + Σⱼ w rⱼ sin(φⱼ − φᵢ − ϕᵢⱼ)
//! r̈ᵢ = a_r (a_r/4 (Rᵢ − rᵢ) − ṙᵢ)
//! ẍᵢ = a_x (a_x/4 (Xᵢ − xᵢ) − ẋᵢ)
//! ```
//!
//! Couplings: the six vertical oscillators are coupled all-to-all with `ϕᵢⱼ = table[i] −
//! table[j]`, whose locked state is `φⱼ − φᵢ = table[i] − table[j]`, i.e. `φᵢ = θ − table[i]`.
//! Each horizontal oscillator is driven one way by its leg's vertical with `ϕ = phase`, so it
//! locks to `φ_h = φ_v − phase` (lags by `phase`) without perturbing the gait. All weights are
//! equal (`w = coupling`).

use super::gait::LEGS;

/// Number of oscillators.
pub const OSCILLATORS: usize = 2 * LEGS;

/// Layout of the flat state vector: phases, amplitudes, amplitude rates, offsets, offset rates.
const PHASE: usize = 0;
const AMP: usize = OSCILLATORS;
const AMP_RATE: usize = 2 * OSCILLATORS;
const OFFSET: usize = 3 * OSCILLATORS;
const OFFSET_RATE: usize = 4 * OSCILLATORS;
pub(crate) const STATE_LEN: usize = 5 * OSCILLATORS;

pub(crate) type State = [f64; STATE_LEN];

/// Everything the right-hand side needs besides the state; fixed for a trial.
#[derive(Clone, Debug)]
pub(crate) struct Network {
    omega: f64,
    coupling: f64,
    a_r: f64,
    a_x: f64,
    /// `cos ϕᵢⱼ`, `sin ϕᵢⱼ` of the vertical couplings (precomputed; `sin(Δ − ϕ)` expands).
    bias_cos: [[f64; LEGS]; LEGS],
    bias_sin: [[f64; LEGS]; LEGS],
    /// `cos`, `sin` of the horizontal lag.
    lag_cos: f64,
    lag_sin: f64,
    amp_target: [f64; OSCILLATORS],
    offset_target: [f64; OSCILLATORS],
}

impl Network {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        omega: f64,
        coupling: f64,
        a_r: f64,
        a_x: f64,
        table: &[f64; LEGS],
        lag: f64,
        amp_target: [f64; OSCILLATORS],
        offset_target: [f64; OSCILLATORS],
    ) -> Self {
        let mut bias_cos = [[0.0; LEGS]; LEGS];
        let mut bias_sin = [[0.0; LEGS]; LEGS];
        for i in 0..LEGS {
            for j in 0..LEGS {
                let bias = table[i] - table[j];
                bias_cos[i][j] = bias.cos();
                bias_sin[i][j] = bias.sin();
            }
        }
        Network {
            omega,
            coupling,
            a_r,
            a_x,
            bias_cos,
            bias_sin,
            lag_cos: lag.cos(),
            lag_sin: lag.sin(),
            amp_target,
            offset_target,
        }
    }

    /// The initial state: the given phases, amplitudes and offsets at rest at zero.
    pub(crate) fn initial_state(phases: &[f64; OSCILLATORS]) -> State {
        let mut state = [0.0; STATE_LEN];
        state[PHASE..PHASE + OSCILLATORS].copy_from_slice(phases);
        state
    }

    /// The network's time derivative at `y`.
    pub(crate) fn slope(&self, y: &State) -> State {
        let mut dy = [0.0; STATE_LEN];
        let mut sin = [0.0; OSCILLATORS];
        let mut cos = [0.0; OSCILLATORS];
        for k in 0..OSCILLATORS {
            (sin[k], cos[k]) = y[PHASE + k].sin_cos();
        }
        for i in 0..LEGS {
            let mut sum = 0.0;
            for j in 0..LEGS {
                if j == i {
                    continue;
                }
                // sin(φⱼ − φᵢ − ϕᵢⱼ) = sin(φⱼ − φᵢ) cos ϕᵢⱼ − cos(φⱼ − φᵢ) sin ϕᵢⱼ
                let sin_d = sin[j] * cos[i] - cos[j] * sin[i];
                let cos_d = cos[j] * cos[i] + sin[j] * sin[i];
                sum += y[AMP + j] * (sin_d * self.bias_cos[i][j] - cos_d * self.bias_sin[i][j]);
            }
            dy[PHASE + i] = self.omega + self.coupling * sum;
        }
        for leg in 0..LEGS {
            let (v, h) = (leg, leg + LEGS);
            let sin_d = sin[v] * cos[h] - cos[v] * sin[h];
            let cos_d = cos[v] * cos[h] + sin[v] * sin[h];
            dy[PHASE + h] = self.omega
                + self.coupling * y[AMP + v] * (sin_d * self.lag_cos - cos_d * self.lag_sin);
        }
        for k in 0..OSCILLATORS {
            dy[AMP + k] = y[AMP_RATE + k];
            dy[AMP_RATE + k] =
                self.a_r * (self.a_r / 4.0 * (self.amp_target[k] - y[AMP + k]) - y[AMP_RATE + k]);
            dy[OFFSET + k] = y[OFFSET_RATE + k];
            dy[OFFSET_RATE + k] = self.a_x
                * (self.a_x / 4.0 * (self.offset_target[k] - y[OFFSET + k]) - y[OFFSET_RATE + k]);
        }
        dy
    }

    /// The state `t` seconds after the locked start at rest ([`Network::initial_state`] of the
    /// gait's locked phases), in closed form. From there every coupling term is
    /// `sin(0) = 0`, so each phase advances at exactly ω, and the amplitudes and offsets
    /// follow their critically damped linear equations:
    /// `r(t) = R (1 − (1 + a t/2) e^(−a t/2))`, `ṙ(t) = R (a/2)² t e^(−a t/2)`. What RK4
    /// integrates from that start is this, up to its truncation and rounding error. Phases
    /// are wrapped as [`wrap_phases`] does.
    pub(crate) fn state_from_locked_rest(&self, phases: &[f64; OSCILLATORS], t: f64) -> State {
        // (fraction of the target reached, rate per unit target) of `ẍ = a (a/4 (X − x) − ẋ)`
        let settle = |a: f64| {
            let decay = (-0.5 * a * t).exp();
            (1.0 - (1.0 + 0.5 * a * t) * decay, 0.25 * a * a * t * decay)
        };
        let (amp, offset) = (settle(self.a_r), settle(self.a_x));
        let mut y = [0.0; STATE_LEN];
        for k in 0..OSCILLATORS {
            y[PHASE + k] = phases[k] + self.omega * t;
            y[AMP + k] = self.amp_target[k] * amp.0;
            y[AMP_RATE + k] = self.amp_target[k] * amp.1;
            y[OFFSET + k] = self.offset_target[k] * offset.0;
            y[OFFSET_RATE + k] = self.offset_target[k] * offset.1;
        }
        wrap_phases(&mut y);
        y
    }

    /// One classical RK4 step of length `h` from `y`, given its first stage
    /// `k1 = slope(y)`: the steps taken from one grid point (the partial step of every physics
    /// step, then the next full one) share it.
    pub(crate) fn rk4_step(&self, y: &State, k1: &State, h: f64) -> State {
        let k2 = self.slope(&axpy(y, 0.5 * h, k1));
        let k3 = self.slope(&axpy(y, 0.5 * h, &k2));
        let k4 = self.slope(&axpy(y, h, &k3));
        let mut out = *y;
        for n in 0..STATE_LEN {
            out[n] += h / 6.0 * (k1[n] + 2.0 * k2[n] + 2.0 * k3[n] + k4[n]);
        }
        out
    }
}

/// Keeps phases in `[0, 2π)` so they never lose precision; the dynamics only see differences
/// and sines, which a whole turn leaves unchanged.
pub(crate) fn wrap_phases(y: &mut State) {
    for k in 0..OSCILLATORS {
        y[PHASE + k] = y[PHASE + k].rem_euclid(std::f64::consts::TAU);
    }
}

fn axpy(y: &State, a: f64, x: &State) -> State {
    let mut out = *y;
    for n in 0..STATE_LEN {
        out[n] += a * x[n];
    }
    out
}

pub(crate) fn phases(y: &State) -> [f64; OSCILLATORS] {
    slice12(y, PHASE)
}

pub(crate) fn amplitudes(y: &State) -> [f64; OSCILLATORS] {
    slice12(y, AMP)
}

pub(crate) fn offsets(y: &State) -> [f64; OSCILLATORS] {
    slice12(y, OFFSET)
}

fn slice12(y: &State, start: usize) -> [f64; OSCILLATORS] {
    let mut out = [0.0; OSCILLATORS];
    out.copy_from_slice(&y[start..start + OSCILLATORS]);
    out
}
