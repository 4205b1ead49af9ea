//! Gait phase-bias tables (design.md §4) and the leg order they use.
//!
//! A table gives each leg's phase in radians, legs in [`crate::spec::LEG_NAMES`] order
//! (FL, ML, BL, BR, MR, FR). The network locks to vertical phases `φᵢ = θ − table[i]`
//! (see [`super::network`]), so a leg whose table entry is `τ` touches down `τ / ω` seconds
//! after a leg whose entry is 0: a table entry is that leg's delay within the cycle.

/// Number of legs.
pub const LEGS: usize = 6;

/// Legs on the left side (FL, ML, BL); the others (BR, MR, FR) are on the right.
pub const LEFT_LEGS: [usize; 3] = [0, 1, 2];

/// Whether leg `leg` (index in [`crate::spec::LEG_NAMES`] order) is on the left side.
pub fn is_left(leg: usize) -> bool {
    leg < 3
}

/// Names of the built-in gaits, in a stable order (the tables live in `spec`, the one
/// vocabulary).
pub const BUILTIN_GAITS: [&str; 4] = ["tripod", "ripple", "wave", "four_two"];

/// The phase-bias table of a built-in gait (`tripod`, `ripple`, `wave`, `four_two`; the
/// hyphenated `four-two` is accepted too), or `None` for an unknown name.
pub fn builtin_gait(name: &str) -> Option<[f64; LEGS]> {
    let name = if name == "four-two" { "four_two" } else { name };
    crate::spec::builtin_gaits()
        .into_iter()
        .find(|(n, _)| *n == name)
        .map(|(_, phases)| phases)
}
