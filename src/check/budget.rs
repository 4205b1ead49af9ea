//! Run settings: `trial`, `repeat`, `seed`, `timeout` and `on_failure`, with their defaults.

use super::*;

/// The run settings of one experiment, defaults filled in (`--set` may change them).
pub(super) struct RunSettings {
    pub trial_seconds: f64,
    pub repeat: usize,
    pub seed: u64,
    pub timeout_seconds: f64,
    pub on_failure: FailurePolicy,
}

impl Cx {
    /// Defaults ([`defaults`]): trial 5 s, repeat 1, seed 0, timeout 30 s, on_failure penalize.
    pub(super) fn run_settings(&mut self, s: &Slots) -> RunSettings {
        RunSettings {
            trial_seconds: s
                .trial
                .and_then(|q| self.seconds(q, "the trial length", 3600.0))
                .unwrap_or(defaults::TRIAL_SECONDS),
            repeat: s
                .repeat
                .and_then(|q| self.integer(q, "repeat", 1, 100_000))
                .map_or(defaults::REPEAT, |n| n as usize),
            seed: s
                .seed
                .and_then(|q| self.integer(q, "seed", 0, u64::MAX))
                .unwrap_or(defaults::SEED),
            timeout_seconds: s
                .timeout
                .and_then(|q| self.seconds(q, "the timeout", 86_400.0))
                .unwrap_or(defaults::TIMEOUT_SECONDS),
            on_failure: s
                .on_failure
                .and_then(|id| self.choice(id, "on_failure", FailurePolicy::KEYWORDS))
                .unwrap_or(defaults::ON_FAILURE),
        }
    }
}
