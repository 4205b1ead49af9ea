//! Gait phase-bias tables (design.md §4) and the leg order they use.
//!
//! A table gives each leg's phase in radians, legs in [`crate::spec::LEG_NAMES`] order
//! (FL, ML, BL, BR, MR, FR). The network locks to vertical phases `φᵢ = θ − table[i]`
//! (see [`super::network`]), so a leg whose table entry is `τ` touches down `τ / ω` seconds
//! after a leg whose entry is 0: a table entry is that leg's delay within the cycle.

use std::f64::consts::PI;

/// Number of legs.
pub const LEGS: usize = 6;

/// Legs on the left side (FL, ML, BL); the others (BR, MR, FR) are on the right.
pub const LEFT_LEGS: [usize; 3] = [0, 1, 2];

/// Whether leg `leg` (index in [`crate::spec::LEG_NAMES`] order) is on the left side.
pub fn is_left(leg: usize) -> bool {
    leg < 3
}

/// Names of the built-in gaits, in a stable order.
pub const BUILTIN_GAITS: [&str; 4] = ["tripod", "ripple", "wave", "four_two"];

/// The phase-bias table of a built-in gait (`tripod`, `ripple`, `wave`, `four_two`; the
/// hyphenated `four-two` is accepted too), or `None` for an unknown name.
pub fn builtin_gait(name: &str) -> Option<[f64; LEGS]> {
    match name {
        "tripod" => Some([0.0, PI, 0.0, PI, 0.0, PI]),
        "ripple" => Some([0.0, 1.5 * PI, PI, 0.0, 0.5 * PI, PI]),
        "wave" => Some([
            2.0 * PI / 3.0,
            PI / 3.0,
            0.0,
            PI,
            4.0 * PI / 3.0,
            5.0 * PI / 3.0,
        ]),
        "four_two" | "four-two" => Some([0.0, PI, 4.0 * PI / 3.0, 4.0 * PI / 3.0, PI, 0.0]),
        _ => None,
    }
}
