//! Units and dimensions, and the built-in names (metrics, parameters, contexts, overrides)
//! with their natural units.

use crate::spec::Unit;

/// Physical dimension of a unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    None,
    Angle,
    Time,
    Rate,
    Length,
    Speed,
}

impl Dim {
    pub fn describe(self) -> &'static str {
        match self {
            Dim::None => "a plain number",
            Dim::Angle => "an angle (deg, rad)",
            Dim::Time => "a time (s, ms)",
            Dim::Rate => "a frequency (Hz, rad/s)",
            Dim::Length => "a length (mm, cm)",
            Dim::Speed => "a speed (cm/s, mm/s)",
        }
    }
}

pub fn unit_from_symbol(symbol: &str) -> Unit {
    match symbol {
        "rad" => Unit::Rad,
        "deg" => Unit::Deg,
        "s" => Unit::Second,
        "ms" => Unit::Millisecond,
        "Hz" => Unit::Hertz,
        "rad/s" => Unit::RadPerSecond,
        "mm" => Unit::Millimetre,
        "cm" => Unit::Centimetre,
        "cm/s" => Unit::CentimetrePerSecond,
        "mm/s" => Unit::MillimetrePerSecond,
        _ => Unit::None,
    }
}

pub fn dim(unit: Unit) -> Dim {
    match unit {
        Unit::None => Dim::None,
        Unit::Rad | Unit::Deg => Dim::Angle,
        Unit::Second | Unit::Millisecond => Dim::Time,
        Unit::Hertz | Unit::RadPerSecond => Dim::Rate,
        Unit::Millimetre | Unit::Centimetre => Dim::Length,
        Unit::CentimetrePerSecond | Unit::MillimetrePerSecond => Dim::Speed,
    }
}

/// Metrics of the built-in hexapod and their units.
pub const HEXAPOD_METRICS: [(&str, Unit); 9] = [
    ("dx", Unit::Millimetre),
    ("dy", Unit::Millimetre),
    ("distance", Unit::Millimetre),
    ("speed", Unit::CentimetrePerSecond),
    ("drift", Unit::Millimetre),
    ("heading", Unit::Deg),
    ("energy", Unit::None),
    ("cot", Unit::None),
    ("fell", Unit::None),
];

/// Parameters of the built-in hexapod: name, dimension, unit when none is written.
pub const HEXAPOD_PARAMS: [(&str, Dim, Unit); 5] = [
    ("freq", Dim::Rate, Unit::RadPerSecond),
    ("phase", Dim::Angle, Unit::Rad),
    ("amp_l", Dim::None, Unit::None),
    ("amp_r", Dim::None, Unit::None),
    ("amp", Dim::None, Unit::None),
];

/// Default names of the free gait's per-leg phase parameters, leg order as `LEG_NAMES`.
pub const FREE_PHASE_PARAMS: [&str; 6] = [
    "phase_fl", "phase_ml", "phase_bl", "phase_br", "phase_mr", "phase_fr",
];

/// Contexts of the built-in hexapod: name, dimension, unit when none is written.
pub const HEXAPOD_CONTEXTS: [(&str, Dim, Unit); 3] = [
    ("slope", Dim::Angle, Unit::Deg),
    ("target_x", Dim::Length, Unit::Millimetre),
    ("target_y", Dim::Length, Unit::Millimetre),
];

/// `robot hexapod { ... }` overrides: name, dimension, unit when none is written.
pub const HEXAPOD_OVERRIDES: [(&str, Dim, Unit); 3] = [
    ("friction", Dim::None, Unit::None),
    ("dt", Dim::Time, Unit::Second),
    ("substeps", Dim::None, Unit::None),
];

/// The range of each robot setting, in canonical units (inclusive unless the name says
/// otherwise), as the simulator accepts it: the checker reports a value outside it.
pub fn hexapod_setting_range(name: &str) -> Option<(f64, f64, &'static str)> {
    match name {
        "dt" => Some((f64::MIN_POSITIVE, 0.02, "(0, 0.02] s")),
        "substeps" => Some((1.0, 64.0, "1..=64")),
        _ => None,
    }
}
