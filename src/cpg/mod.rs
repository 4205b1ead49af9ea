//! The CPG controller: a 12-oscillator network (paper §IV-A, eq. 1–3) whose outputs are shaped
//! into the hexapod's 12 motor set-points (§VI-A; the shaping is in [`shaping`]).
//!
//! Owns: the gait tables ([`gait`]), the network and its integrator ([`network`]), motor
//! shaping ([`shaping`]), and traces for the CPG-output and gait-pattern figures ([`trace`]).
//!
//! # Parameters and how they enter the network
//!
//! The paper optimises θ = [ω, phase, X_l, X_r] and calls X_l, X_r "the amplitudes of the left
//! and right side oscillators". Here [`CpgParams`] holds `freq` = ω (used directly as the
//! phase rate in rad/s, as the original code did), `phase` (horizontal lags vertical by it),
//! `amp_left`, `amp_right` (fractions 0..1 of each leg's travel) and the gait table.
//! A side's travel `A = clamp(amp_side × side_bias, 0, 1)` sets both the amplitude and the
//! offset set-point of all that side's oscillators: `Rᵢ = Xᵢ = A / 2`, so the raw output
//! `xᵢ + rᵢ cos φᵢ` spans `[0, A]` — 0 retracted (spring rest), `A` extended — and the
//! shaping uses exactly that envelope. Amplitude thus scales both the stride and the lift.
//! `side_bias` defaults to the original code's 0.925 (left) / 1.0 (right), which corrected an
//! imbalance of the original V-REP model; a symmetric model should set both to 1.
//!
//! # Duty factor
//!
//! Each leg spends the fraction `duty` of its cycle in stance. The configured
//! [`CpgConfig::duty`] (0.6) is a minimum: [`gait_duty`] raises it for a table where, at that
//! duty, more than three legs would be in the air at once — the swing fraction is capped at
//! the shortest interval from any leg's lift-off to the fourth lift-off after it (itself
//! included), so when a fourth leg lifts the first has landed. The tripod (two groups of
//! three, half a cycle apart), ripple (four lift-offs a quarter apart, at most three legs up
//! at 0.6) and wave (one leg every sixth of a cycle) keep 0.6. The four-two table
//! (front pair 0, middle pair π, back pair 4π/3) lifts the middle and back pairs only a sixth
//! of a cycle apart; at 0.6 they swung together and the robot stood on its front pair
//! alone, so its belly dragged. It runs at 5/6: the middle pair lands before the back pair
//! lifts. This is the classical rule that gaits with more phase groups need higher duty
//! factors (tripod ½, tetrapod ⅔, wave ⅚); it is a property of the table, applied to every
//! gait (a free gait's too), never an experiment setting. [`MAX_GAIT_DUTY`] caps it.
//!
//! # Integration
//!
//! Classical RK4 on a fixed grid of `dt` (default 5 ms; from random phases, commands and
//! phases after 1 s agree with a 4× finer step within 6.2e-8, tests/cpg_network.rs).
//! [`Cpg::advance`] steps the grid and evaluates the state between grid points with one partial RK4 step from the last grid
//! point, so any `seconds` is exact to the integrator's order and the grid itself does not
//! depend on how a caller slices time (up to rounding of the accumulated remainder).
//!
//! That is for an arbitrary start. From the default start, the gait's locked phases with
//! amplitudes and offsets at rest, the network's solution is known in closed form and
//! evaluated directly (`Network::state_from_locked_rest`): every coupling term is `sin 0`, so
//! the phases advance at exactly ω, and amplitudes and offsets follow their linear,
//! critically damped equations. That start is what every trial, maze step and figure uses.
//! The closed form is exact whether or not the locked state is stable (the locked set is
//! invariant); stability decides whether RK4 from there stays on it. Linearised with
//! `ψᵢ = φᵢ + table[i]`, the verticals obey `δ̇ᵢ = w (Σⱼ rⱼ δⱼ − S δᵢ)` with `S = Σⱼ rⱼ`, so
//! every phase difference decays at the rate `w S` for any gait table; it is neutral when
//! `w S = 0` (both amplitudes, or the coupling, 0), as is a horizontal whose leg's amplitude
//! is 0. RK4 follows it while its step is within RK4's stability limit (`w S dt < 2.78` and
//! `a dt < 5.5`; the defaults give 0.3 and 0.1). tests/cpg_network.rs compares the two over
//! the 5 s after the warm-up in 16 cases (default and other settings): 7.8e-13 apart
//! (asserted below 1e-9). Before issue 11's profile the RK4 path ran in every trial, 600
//! steps of warm-up and a partial step per physics step: 18 % of a simulated 1-s trial's
//! instructions (callgrind; 15–16 % of `perf` samples).
//!
//! # Warm-up and locking
//!
//! By default a controller starts on the gait's locked phases with amplitudes and offsets at
//! rest, and [`Cpg::warm_up`] integrates `warmup_seconds` (3 s) while they settle. From an
//! arbitrary start it continues until the phases lock within `lock_tolerance` (1e-3 rad):
//! from 100 random starts across the four gaits (amplitudes 0.05–1, 1–8 Hz) all locked,
//! the slowest after 18.5 s. With an amplitude of exactly 0 a side's oscillators exert no
//! coupling (eq. 1 weights it by rⱼ); its legs then do not move either.

pub mod gait;
pub mod network;
pub mod shaping;

use std::f64::consts::TAU;

pub use gait::{builtin_gait, is_left, BUILTIN_GAITS, LEGS};
use network::{Network, State, OSCILLATORS};

/// Errors of invalid CPG parameters or configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CpgError {
    #[error("CPG parameter '{name}' is not finite ({value})")]
    NonFinite { name: &'static str, value: f64 },
    #[error("CPG setting '{name}' = {value} is out of range ({expected})")]
    OutOfRange {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
}

/// The optimised parameters of one trial.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CpgParams {
    /// Oscillator phase rate ω, rad/s (2π × stepping frequency in Hz).
    pub freq: f64,
    /// Horizontal oscillators lag their leg's vertical one by this, rad.
    pub phase: f64,
    /// Travel of the left legs (FL, ML, BL), 0..1 of the legs' travel.
    pub amp_left: f64,
    /// Travel of the right legs (BR, MR, FR), 0..1 of the legs' travel.
    pub amp_right: f64,
    /// Gait phase-bias table, rad, one per leg (see [`gait`] for its meaning).
    pub leg_phases: [f64; LEGS],
}

impl CpgParams {
    /// Parameters with one amplitude for both sides (the contextual experiments' variant).
    pub fn symmetric(freq: f64, phase: f64, amp: f64, leg_phases: [f64; LEGS]) -> Self {
        CpgParams {
            freq,
            phase,
            amp_left: amp,
            amp_right: amp,
            leg_phases,
        }
    }

    /// Checks that every value is finite (amplitudes outside 0..1 are clamped, not errors).
    pub fn validate(&self) -> Result<(), CpgError> {
        let named = [
            ("freq", self.freq),
            ("phase", self.phase),
            ("amp_left", self.amp_left),
            ("amp_right", self.amp_right),
        ];
        for (name, value) in named {
            if !value.is_finite() {
                return Err(CpgError::NonFinite { name, value });
            }
        }
        for value in self.leg_phases {
            if !value.is_finite() {
                return Err(CpgError::NonFinite {
                    name: "leg_phases",
                    value,
                });
            }
        }
        Ok(())
    }
}

/// Fixed settings of the controller (not optimised).
#[derive(Clone, Debug, PartialEq)]
pub struct CpgConfig {
    /// Coupling weight w of every connection (the original code's 20; the paper says 4).
    pub coupling: f64,
    /// Amplitude convergence gain a_r, 1/s (original code: 20).
    pub a_r: f64,
    /// Offset convergence gain a_x, 1/s (original code: 20).
    pub a_x: f64,
    /// Integration step of RK4, s; from the default (locked) start, which is evaluated in
    /// closed form, only the step of the controller's clock.
    pub dt: f64,
    /// Seconds [`Cpg::warm_up`] integrates at least, so amplitudes and offsets settle
    /// (critically damped at rate a/2: after 3 s at a = 20 they are within 1e-11).
    pub warmup_seconds: f64,
    /// [`Cpg::warm_up`] then continues until [`Cpg::phase_lock_error`] is below this, rad.
    /// Locking from an arbitrary start slows as the amplitudes shrink (eq. 1 weights each
    /// coupling by rⱼ), so a fixed warm-up would not be enough for every start.
    pub lock_tolerance: f64,
    /// ... but for no more than this many seconds in all.
    pub max_warmup_seconds: f64,
    /// Smallest stance fraction of each leg's cycle, in (0, 1); walking needs ≥ 0.6
    /// (design.md §3). A gait whose table needs more to keep three feet down runs at its own
    /// [`gait_duty`] instead (see "Duty factor" above).
    pub duty: f64,
    /// Multiplies the left legs' amplitude (original code: 0.925, a model-imbalance fix).
    pub left_bias: f64,
    /// Multiplies the right legs' amplitude (original code: 1.0).
    pub right_bias: f64,
}

impl Default for CpgConfig {
    fn default() -> Self {
        CpgConfig {
            coupling: 20.0,
            a_r: 20.0,
            a_x: 20.0,
            dt: 0.005,
            warmup_seconds: 3.0,
            lock_tolerance: 1e-3,
            max_warmup_seconds: 60.0,
            duty: 0.6,
            left_bias: 0.925,
            right_bias: 1.0,
        }
    }
}

impl CpgConfig {
    /// Checks every setting's range.
    pub fn validate(&self) -> Result<(), CpgError> {
        let checks: [(&'static str, f64, bool, &'static str); 10] = [
            ("coupling", self.coupling, self.coupling >= 0.0, ">= 0"),
            ("a_r", self.a_r, self.a_r > 0.0, "> 0"),
            ("a_x", self.a_x, self.a_x > 0.0, "> 0"),
            (
                "dt",
                self.dt,
                self.dt > 0.0 && self.dt <= 0.05,
                "0 < dt <= 0.05 s",
            ),
            (
                "warmup_seconds",
                self.warmup_seconds,
                self.warmup_seconds >= 0.0,
                ">= 0",
            ),
            (
                "lock_tolerance",
                self.lock_tolerance,
                self.lock_tolerance > 0.0,
                "> 0",
            ),
            (
                "max_warmup_seconds",
                self.max_warmup_seconds,
                self.max_warmup_seconds >= self.warmup_seconds,
                ">= warmup_seconds",
            ),
            (
                "duty",
                self.duty,
                self.duty > 0.0 && self.duty < 1.0,
                "0 < duty < 1",
            ),
            ("left_bias", self.left_bias, self.left_bias >= 0.0, ">= 0"),
            (
                "right_bias",
                self.right_bias,
                self.right_bias >= 0.0,
                ">= 0",
            ),
        ];
        for (name, value, ok, expected) in checks {
            if !value.is_finite() {
                return Err(CpgError::NonFinite { name, value });
            }
            if !ok {
                return Err(CpgError::OutOfRange {
                    name,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// One leg's motor set-points, fractions of travel: 0 retracted (spring rest), 1 fully
/// extended. Vertical extension pushes the foot down (lifts the body); horizontal extension
/// pushes the foot backward (propels the body forward).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegCommand {
    pub vertical: f64,
    pub horizontal: f64,
}

/// How a [`Cpg`]'s network state is evaluated.
#[derive(Clone, Debug)]
enum Solution {
    /// Started on the gait's locked phases with amplitudes and offsets at rest (the default):
    /// the state at any time is [`Network::state_from_locked_rest`] of these (wrapped) phases.
    /// RK4 from there stays on it too, up to its truncation error, within its stability limit
    /// (module docs, "Integration").
    Locked { start: [f64; OSCILLATORS] },
    /// Any other start: classical RK4 on the grid.
    Grid(Box<Grid>),
}

/// The RK4 solution's grid point.
#[derive(Clone, Debug)]
struct Grid {
    /// State on the integration grid.
    state: State,
    /// The network's slope at `state`: RK4's first stage for every step taken from it.
    slope: State,
}

/// The controller of one trial: network state plus shaping.
#[derive(Clone, Debug)]
pub struct Cpg {
    params: CpgParams,
    network: Network,
    dt: f64,
    duty: f64,
    warmup_seconds: f64,
    lock_tolerance: f64,
    max_warmup_seconds: f64,
    stroke: (f64, f64),
    /// How the state is evaluated: in closed form from the locked start, else by RK4.
    solution: Solution,
    /// Grid steps of `dt` since construction (the clock of both solutions).
    grid_steps: u64,
    /// Time since the last grid point, in `[0, dt)`.
    remainder: f64,
    /// State now, at [`Cpg::elapsed`].
    now: State,
}

impl Cpg {
    /// A controller for `params`. `initial_phases` (vertical 0..6, horizontal 6..12) default to
    /// the gait's locked phases; amplitudes and offsets start at rest (0). `None` is evaluated
    /// in closed form; any `Some` (even the locked phases themselves) by RK4. Invalid values are
    /// sanitised (non-finite parameters → 0, invalid settings → defaults); use
    /// [`Cpg::try_new`] to have them reported instead.
    pub fn new(
        params: CpgParams,
        config: &CpgConfig,
        initial_phases: Option<[f64; OSCILLATORS]>,
    ) -> Self {
        let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
        let params = CpgParams {
            freq: finite(params.freq),
            phase: finite(params.phase),
            amp_left: finite(params.amp_left),
            amp_right: finite(params.amp_right),
            leg_phases: params.leg_phases.map(finite),
        };
        let config = if config.validate().is_ok() {
            config.clone()
        } else {
            CpgConfig::default()
        };
        let initial_phases = initial_phases.map(|p| p.map(finite));
        Self::build(params, &config, initial_phases)
    }

    /// Like [`Cpg::new`] but rejects non-finite parameters and invalid settings.
    pub fn try_new(
        params: CpgParams,
        config: &CpgConfig,
        initial_phases: Option<[f64; OSCILLATORS]>,
    ) -> Result<Self, CpgError> {
        params.validate()?;
        config.validate()?;
        if let Some(phases) = &initial_phases {
            if let Some(&value) = phases.iter().find(|v| !v.is_finite()) {
                return Err(CpgError::NonFinite {
                    name: "initial_phases",
                    value,
                });
            }
        }
        Ok(Self::build(params, config, initial_phases))
    }

    fn build(
        params: CpgParams,
        config: &CpgConfig,
        initial_phases: Option<[f64; OSCILLATORS]>,
    ) -> Self {
        let travel = |amp: f64, bias: f64| (amp * bias).clamp(0.0, 1.0);
        let left = travel(params.amp_left, config.left_bias);
        let right = travel(params.amp_right, config.right_bias);
        let mut targets = [0.0; OSCILLATORS];
        for (k, target) in targets.iter_mut().enumerate() {
            *target = 0.5 * if is_left(k % LEGS) { left } else { right };
        }
        let network = Network::new(
            params.freq,
            config.coupling,
            config.a_r,
            config.a_x,
            &params.leg_phases,
            params.phase,
            targets,
            targets,
        );
        let duty = gait_duty(&params.leg_phases, config.duty);
        let locked = initial_phases.is_none();
        let phases = initial_phases.unwrap_or_else(|| locked_phases(&params));
        let mut grid = Network::initial_state(&phases);
        network::wrap_phases(&mut grid);
        let solution = if locked {
            Solution::Locked {
                start: network::phases(&grid),
            }
        } else {
            Solution::Grid(Box::new(Grid {
                slope: network.slope(&grid),
                state: grid,
            }))
        };
        Cpg {
            params,
            dt: config.dt,
            duty,
            warmup_seconds: config.warmup_seconds,
            lock_tolerance: config.lock_tolerance,
            max_warmup_seconds: config.max_warmup_seconds,
            stroke: shaping::horizontal_stroke(duty),
            network,
            solution,
            grid_steps: 0,
            remainder: 0.0,
            now: grid,
        }
    }

    /// The (sanitised) parameters this controller runs.
    pub fn params(&self) -> &CpgParams {
        &self.params
    }

    /// The stance fraction this controller runs: [`gait_duty`] of its table and the
    /// configured minimum.
    pub fn duty(&self) -> f64 {
        self.duty
    }

    /// Integrates the warm-up so the trial starts on the limit cycle: `warmup_seconds`, then
    /// half-second chunks until the phases are locked within `lock_tolerance` or
    /// `max_warmup_seconds` have passed. Deterministic; from the default (locked) start it
    /// is exactly `warmup_seconds`, evaluated in closed form. Returns the seconds integrated.
    pub fn warm_up(&mut self) -> f64 {
        const CHUNK: f64 = 0.5;
        let start = self.elapsed();
        self.advance(self.warmup_seconds);
        let mut spent = self.warmup_seconds;
        while self.phase_lock_error() > self.lock_tolerance
            && spent + CHUNK <= self.max_warmup_seconds
        {
            self.advance(CHUNK);
            spent += CHUNK;
        }
        self.elapsed() - start
    }

    /// Moves `seconds` forward: the closed form at the new time from the locked start, else
    /// the fixed RK4 grid plus a partial step (deterministic either way).
    /// Non-finite or negative durations do nothing.
    pub fn advance(&mut self, seconds: f64) {
        if !(seconds.is_finite() && seconds > 0.0) {
            return;
        }
        let mut remainder = self.remainder + seconds;
        let steps = (remainder / self.dt).floor();
        remainder -= steps * self.dt;
        let mut steps = steps as u64;
        if remainder >= self.dt {
            steps += 1;
            remainder -= self.dt;
        }
        let remainder = remainder.max(0.0);
        self.grid_steps += steps;
        self.remainder = remainder;
        let t = self.elapsed();
        self.now = match &mut self.solution {
            Solution::Locked { start } => self.network.state_from_locked_rest(start, t),
            Solution::Grid(grid) => {
                for _ in 0..steps {
                    grid.state = self.network.rk4_step(&grid.state, &grid.slope, self.dt);
                    network::wrap_phases(&mut grid.state);
                    grid.slope = self.network.slope(&grid.state);
                }
                if remainder > 0.0 {
                    let mut now = self.network.rk4_step(&grid.state, &grid.slope, remainder);
                    network::wrap_phases(&mut now);
                    now
                } else {
                    grid.state
                }
            }
        };
    }

    /// Seconds integrated since construction (including warm-up).
    pub fn elapsed(&self) -> f64 {
        self.grid_steps as f64 * self.dt + self.remainder
    }

    /// The shaped motor set-points now, each in `[0, 1]`.
    pub fn commands(&self) -> [LegCommand; LEGS] {
        let phases = network::phases(&self.now);
        let amps = network::amplitudes(&self.now);
        let offsets = network::offsets(&self.now);
        std::array::from_fn(|leg| {
            let (v, h) = (leg, leg + LEGS);
            let envelope = |k: usize| {
                let lo = (offsets[k] - amps[k]).clamp(0.0, 1.0);
                let hi = (offsets[k] + amps[k]).clamp(lo, 1.0);
                (lo, hi)
            };
            let (v_lo, v_hi) = envelope(v);
            let (h_lo, h_hi) = envelope(h);
            let s_v = shaping::cycle_position(phases[v]);
            let s_h = shaping::cycle_position(phases[h]);
            LegCommand {
                vertical: shaping::vertical(s_v, v_lo, v_hi, self.duty).clamp(0.0, 1.0),
                horizontal: shaping::horizontal(s_h, h_lo, h_hi, self.duty, self.stroke)
                    .clamp(0.0, 1.0),
            }
        })
    }

    /// Oscillator phases now, rad in `[0, 2π)` (vertical 0..6, horizontal 6..12).
    pub fn phases(&self) -> [f64; OSCILLATORS] {
        network::phases(&self.now)
    }

    /// Oscillator amplitudes rᵢ now.
    pub fn amplitudes(&self) -> [f64; OSCILLATORS] {
        network::amplitudes(&self.now)
    }

    /// Oscillator offsets xᵢ now.
    pub fn offsets(&self) -> [f64; OSCILLATORS] {
        network::offsets(&self.now)
    }

    /// Which legs are in stance now (from their vertical oscillator's cycle position).
    pub fn in_stance(&self) -> [bool; LEGS] {
        let phases = network::phases(&self.now);
        std::array::from_fn(|leg| {
            shaping::is_stance(shaping::cycle_position(phases[leg]), self.duty)
        })
    }

    /// Largest deviation (rad) of the network from its locked state: vertical phase
    /// differences against the gait table and each horizontal's lag against `phase`.
    pub fn phase_lock_error(&self) -> f64 {
        let phases = network::phases(&self.now);
        let table = &self.params.leg_phases;
        let mut worst: f64 = 0.0;
        for i in 0..LEGS {
            for j in 0..LEGS {
                let want = table[i] - table[j];
                worst = worst.max(angle_distance(phases[j] - phases[i], want));
            }
            worst = worst.max(angle_distance(
                phases[i] - phases[i + LEGS],
                self.params.phase,
            ));
        }
        worst
    }
}

/// Legs that may swing at the same time: with at most three in the air the other three carry
/// the body (statically stable support).
pub const MAX_LEGS_IN_SWING: usize = 3;

/// The largest duty [`gait_duty`] raises a gait to: the classical wave gait's 5/6 (one leg in
/// six swinging). A table that would need more (four or more legs nearly in phase) cannot keep
/// three feet down by any duty short of 1 and keeps this one.
pub const MAX_GAIT_DUTY: f64 = 5.0 / 6.0;

/// The stance fraction a gait table needs so that no more than [`MAX_LEGS_IN_SWING`] legs
/// swing at once, and never less than `base` nor more than [`MAX_GAIT_DUTY`] (`base` wins if
/// it is larger still). See "Duty factor" in the module docs.
pub fn gait_duty(leg_phases: &[f64; LEGS], base: f64) -> f64 {
    // Leg i lifts off at cycle offset table[i]/2π (relative to a common reference). With swing
    // fraction σ, the legs in the air just before leg k lands are those lifting off in
    // [offset_k, offset_k + σ); at most MAX_LEGS_IN_SWING of them, counting k, may do so,
    // so σ may not exceed the distance from any lift-off to the fourth one after it.
    let offsets: Vec<f64> = leg_phases
        .iter()
        .map(|p| {
            if p.is_finite() {
                p.rem_euclid(TAU) / TAU
            } else {
                0.0
            }
        })
        .collect();
    let mut swing_max: f64 = 1.0;
    for &from in &offsets {
        let mut ahead: Vec<f64> = offsets
            .iter()
            .map(|&o| {
                let d = (o - from).rem_euclid(1.0);
                // Offsets within rounding of each other are the same lift-off.
                if !(1e-9..=1.0 - 1e-9).contains(&d) {
                    0.0
                } else {
                    d
                }
            })
            .collect();
        ahead.sort_by(f64::total_cmp);
        swing_max = swing_max.min(ahead[MAX_LEGS_IN_SWING]);
    }
    let needed = (1.0 - swing_max).min(MAX_GAIT_DUTY);
    if base.is_finite() {
        needed.max(base)
    } else {
        needed
    }
}

/// The locked phases of a gait: verticals at `−table[i]`, horizontals `phase` behind.
pub fn locked_phases(params: &CpgParams) -> [f64; OSCILLATORS] {
    std::array::from_fn(|k| {
        let vertical = -params.leg_phases[k % LEGS];
        if k < LEGS {
            vertical
        } else {
            vertical - params.phase
        }
    })
}

/// Distance between two angles on the circle, in `[0, π]`.
pub fn angle_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(TAU);
    d.min(TAU - d)
}

/// One sample of a CPG trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceSample {
    /// Seconds since the end of the warm-up.
    pub t: f64,
    pub commands: [LegCommand; LEGS],
    pub stance: [bool; LEGS],
}

/// Warms a controller up and samples its commands and stance pattern every `sample_dt` for
/// `seconds` (both ends included), for the CPG-output and gait-pattern figures. Empty if
/// `sample_dt` is not positive or `seconds` is negative.
pub fn trace(
    params: &CpgParams,
    config: &CpgConfig,
    seconds: f64,
    sample_dt: f64,
) -> Vec<TraceSample> {
    if !(sample_dt.is_finite() && sample_dt > 0.0 && seconds.is_finite() && seconds >= 0.0) {
        return Vec::new();
    }
    let mut cpg = Cpg::new(*params, config, None);
    cpg.warm_up();
    let samples = (seconds / sample_dt + 1e-9).floor() as usize + 1;
    let mut out = Vec::with_capacity(samples);
    for n in 0..samples {
        if n > 0 {
            cpg.advance(sample_dt);
        }
        out.push(TraceSample {
            t: n as f64 * sample_dt,
            commands: cpg.commands(),
            stance: cpg.in_stance(),
        });
    }
    out
}

#[cfg(test)]
mod duty_tests {
    use super::*;

    #[test]
    fn only_four_two_needs_more_than_the_base_duty() {
        let duty = |name: &str| gait_duty(&builtin_gait(name).unwrap(), 0.6);
        assert_eq!(duty("tripod"), 0.6);
        assert_eq!(duty("ripple"), 0.6);
        assert_eq!(duty("wave"), 0.6);
        assert!((duty("four_two") - 5.0 / 6.0).abs() < 1e-12);
        // Four legs in phase cannot keep three down: capped.
        assert_eq!(gait_duty(&[0.0; LEGS], 0.6), MAX_GAIT_DUTY);
        // A larger configured duty wins.
        assert_eq!(gait_duty(&builtin_gait("tripod").unwrap(), 0.9), 0.9);
    }

    #[test]
    fn four_two_never_has_more_than_three_legs_up() {
        let params = CpgParams::symmetric(2.0 * TAU, 0.0, 0.8, builtin_gait("four_two").unwrap());
        let samples = trace(&params, &CpgConfig::default(), 1.0, 0.002);
        for s in &samples {
            assert!(s.stance.iter().filter(|&&down| down).count() >= 3, "{s:?}");
        }
    }
}
