//! Motor shaping: one leg's two oscillator outputs → vertical and horizontal set-points.
//!
//! # The rule
//!
//! Each oscillator's cycle position is `s = (φ mod 2π) / 2π`. Its envelope is the oscillator's
//! raw range `[lo, hi] = [x − r, x + r]` (on the limit cycle `[0, amp]`, see [`super`]).
//! The cycle is split into stance `s ∈ [0, duty)` and swing `s ∈ [duty, 1)`:
//!
//! - vertical, stance: `hi` — held fully extended, constant: the leg never partially retracts
//!   while it carries the body;
//! - vertical, swing: `hi − (hi − lo)·(1 − cos 2πu)/2`, `u` the swing progress: a smooth dip
//!   to fully retracted and back, with zero slope where it meets the stance hold;
//! - horizontal, stance: a linear ramp (constant speed) from near `lo` (foot forward) to near
//!   `hi` (foot back): the motor extends and pushes the body forward;
//! - horizontal, swing: the spring return, a cubic Hermite back to the start of the ramp whose
//!   end velocities equal the stance velocity, so the foot speed is continuous at lift-off and
//!   touch-down. The ramp is inset from `lo`/`hi` by exactly the Hermite's overshoot, so the
//!   whole horizontal command spans `[lo, hi]` and never leaves it.
//!
//! # How this relates to the paper's piecewise rule (§VI-A) and why it differs
//!
//! The paper holds each motor at `x + r` for `φ ≤ π` and follows `x + r cos φ` for `φ > π`:
//! the leg is held fully extended for half the cycle, drops to retracted instantly (spring)
//! and is re-extended along the cosine (motor). Our stance hold is the same `x + r` hold, so a
//! loaded leg never partially retracts, and the return stroke is still the quick, spring-driven
//! part (its mean speed is `duty / (1 − duty)` times the stance speed). What differs is how the
//! set-point moves: a set-point that jumps, or a raw sinusoid, made the rapier model hop —
//! its feet were down only 46% of the time and distance became chaotic in the step size
//! (design.md §3). The spike that walked (≥ 3 feet down all the time, tilt ≤ 1°) used exactly
//! this shape: constant stance extension, duty ≥ 0.6, a (1 − cos)/2 lift, constant-speed
//! stride and speed-matched returns. With `duty = 0.5` and an instantaneous swing this rule
//! reduces to the paper's hold-and-drop.

use std::f64::consts::TAU;

/// Cycle position in `[0, 1)` of an oscillator phase (radians, any value).
pub fn cycle_position(phase: f64) -> f64 {
    let s = phase.rem_euclid(TAU) / TAU;
    // rem_euclid may round up to exactly TAU for tiny negative inputs.
    if s >= 1.0 {
        0.0
    } else {
        s
    }
}

/// Whether cycle position `s` is in stance.
pub fn is_stance(s: f64, duty: f64) -> bool {
    s < duty
}

/// Vertical set-point at cycle position `s` for envelope `[lo, hi]`.
pub fn vertical(s: f64, lo: f64, hi: f64, duty: f64) -> f64 {
    if is_stance(s, duty) {
        hi
    } else {
        let u = (s - duty) / (1.0 - duty);
        hi - (hi - lo) * 0.5 * (1.0 - (TAU * u).cos())
    }
}

/// The horizontal stroke's geometry for a duty factor: `(inset, stroke)` as fractions of the
/// envelope, with `2·inset + stroke = 1`. The stance ramp runs from `lo + inset·span` to
/// `hi − inset·span`; `inset` is the swing Hermite's overshoot beyond the ramp's ends.
pub fn horizontal_stroke(duty: f64) -> (f64, f64) {
    // Hermite from b to a (stroke L = b − a) with both end tangents m = k·L per unit swing
    // progress, k = (1 − duty)/duty. Its excursion beyond b is L·g(u) with
    // g(u) = (1 + k)(2u³ − 3u²) + k·u, maximal where g'(u) = 0:
    // u* = (1 − sqrt(1 − 2(1 − duty)/3)) / 2. The curve is point-symmetric, so the excursion
    // below a is the same.
    let k = (1.0 - duty) / duty;
    let u = 0.5 * (1.0 - (1.0 - 2.0 * (1.0 - duty) / 3.0).sqrt());
    let g = (1.0 + k) * (2.0 * u * u * u - 3.0 * u * u) + k * u;
    let stroke = 1.0 / (1.0 + 2.0 * g);
    (g * stroke, stroke)
}

/// Horizontal set-point at cycle position `s` for envelope `[lo, hi]`; `stroke` is
/// [`horizontal_stroke`]`(duty)` (passed in so callers compute it once).
pub fn horizontal(s: f64, lo: f64, hi: f64, duty: f64, stroke: (f64, f64)) -> f64 {
    let span = hi - lo;
    let (inset, length) = stroke;
    let start = lo + inset * span;
    let end = hi - inset * span;
    if is_stance(s, duty) {
        start + (end - start) * (s / duty)
    } else {
        let u = (s - duty) / (1.0 - duty);
        // Stance speed per unit of swing progress.
        let m = length * span * (1.0 - duty) / duty;
        let u2 = u * u;
        let u3 = u2 * u;
        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h10 = u3 - 2.0 * u2 + u;
        let h01 = -2.0 * u3 + 3.0 * u2;
        let h11 = u3 - u2;
        h00 * end + h10 * m + h01 * start + h11 * m
    }
}
