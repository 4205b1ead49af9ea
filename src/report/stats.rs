//! Statistics for figures, once for the crate: best-so-far curves, quantiles and percentiles,
//! central bands (median or mean), aggregation of
//! repeats into one curve, 2-D Pareto fronts, and rounding for snapshots.
//!
//! Conventions, once for the whole module:
//! - A non-finite value (NaN, ±inf) is a failed or missing trial: it is skipped, never averaged.
//! - Percentiles use linear interpolation between closest ranks (NumPy's default `linear`
//!   method): for sorted finite values `v[0..n]`, the p-th percentile sits at rank
//!   `h = p/100 · (n−1)` and is `v[⌊h⌋] + (h−⌊h⌋)·(v[⌊h⌋+1] − v[⌊h⌋])`.
//! - A band of central coverage `c` (e.g. 0.65 for the paper's "65th percentile") runs from the
//!   `50·(1−c)`-th to the `50·(1+c)`-th percentile, so p65 is the 17.5th..82.5th percentiles:
//!   the middle 65 % of the repeats.

use crate::spec::{Sense, Stat};
use serde::{Deserialize, Serialize};

use super::figure::CurveSeries;

/// The running best of `values` under `sense`, one entry per trial.
///
/// Non-finite values (failed trials) are skipped: the previous best is carried. Entries before
/// the first finite value are `None` (no successful trial yet).
pub fn best_so_far(values: &[f64], sense: Sense) -> Vec<Option<f64>> {
    let mut best: Option<f64> = None;
    values
        .iter()
        .map(|&v| {
            if v.is_finite() {
                best = Some(match (best, sense) {
                    (None, _) => v,
                    (Some(b), Sense::Maximize) => b.max(v),
                    (Some(b), Sense::Minimize) => b.min(v),
                });
            }
            best
        })
        .collect()
}

fn sorted_finite(values: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The `q`-quantile (`q` in 0..=1, clamped) of sorted values, linearly interpolated between
/// closest ranks; NaN when there are none. The one quantile of the crate.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The `p`-th percentile (`p` in 0..=100, clamped) of the finite values, linearly
/// interpolated between closest ranks. `None` when no value is finite or `p` is NaN.
pub fn percentile(values: &[f64], p: f64) -> Option<f64> {
    let sorted = sorted_finite(values);
    (!sorted.is_empty() && !p.is_nan()).then(|| quantile(&sorted, p / 100.0))
}

/// The median of the finite values (the 50th percentile), `None` when there are none.
pub fn median(values: &[f64]) -> Option<f64> {
    percentile(values, 50.0)
}

/// A summary of several repeats at one point: the statistic and the central band.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// The median or the mean.
    pub stat: f64,
    pub lo: f64,
    pub hi: f64,
    /// How many finite values it summarises.
    pub n: usize,
}

/// The statistic and the band of central coverage `coverage` (0..=1, clamped) of the finite
/// values: `lo` = quantile `(1−coverage)/2`, `hi` = quantile `1 − (1−coverage)/2`. `None`
/// when no value is finite or `coverage` is NaN.
pub fn band(values: &[f64], stat: Stat, coverage: f64) -> Option<Band> {
    let sorted = sorted_finite(values);
    if sorted.is_empty() || coverage.is_nan() {
        return None;
    }
    let tail = (1.0 - coverage.clamp(0.0, 1.0)) / 2.0;
    let center = match stat {
        Stat::Median => quantile(&sorted, 0.5),
        Stat::Mean => sorted.iter().sum::<f64>() / sorted.len() as f64,
    };
    Some(Band {
        stat: center,
        lo: quantile(&sorted, tail),
        hi: quantile(&sorted, 1.0 - tail),
        n: sorted.len(),
    })
}

/// Per-iteration median and band over several repeats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AggregateCurve {
    /// Trial number, counted from 1.
    pub x: Vec<f64>,
    pub center: Vec<f64>,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// How many repeats had a value at that trial.
    pub count: Vec<usize>,
}

impl AggregateCurve {
    /// The curve as a labelled figure series.
    pub fn into_series(self, label: impl Into<String>) -> CurveSeries {
        CurveSeries {
            label: label.into(),
            x: self.x,
            center: self.center,
            lo: self.lo,
            hi: self.hi,
        }
    }
}

/// Aggregates repeats (each a per-trial curve, e.g. from [`best_so_far`]) into one curve: at
/// trial `i` (x = i+1) the median and `coverage` band over the repeats that have a value there.
/// Repeats may have different lengths; a trial at which no repeat has a value is left out.
pub fn aggregate_curves(runs: &[Vec<Option<f64>>], coverage: f64) -> AggregateCurve {
    let len = runs.iter().map(Vec::len).max().unwrap_or(0);
    let mut out = AggregateCurve {
        x: Vec::new(),
        center: Vec::new(),
        lo: Vec::new(),
        hi: Vec::new(),
        count: Vec::new(),
    };
    for i in 0..len {
        let column: Vec<f64> = runs
            .iter()
            .filter_map(|r| r.get(i).copied().flatten())
            .filter(|v| v.is_finite())
            .collect();
        if let Some(b) = band(&column, Stat::Median, coverage) {
            out.x.push((i + 1) as f64);
            out.center.push(b.stat);
            out.lo.push(b.lo);
            out.hi.push(b.hi);
            out.count.push(column.len());
        }
    }
    out
}

/// The paper's learning curve for one study: each repeat's raw objective values (in trial
/// order, non-finite = failed) become a best-so-far curve, aggregated into the median and the
/// `coverage` band per trial.
pub fn best_so_far_series(
    label: impl Into<String>,
    repeats: &[Vec<f64>],
    sense: Sense,
    coverage: f64,
) -> CurveSeries {
    let runs: Vec<Vec<Option<f64>>> = repeats.iter().map(|r| best_so_far(r, sense)).collect();
    aggregate_curves(&runs, coverage).into_series(label)
}

/// The non-dominated points of a 2-objective set, sorted by x ascending. Non-finite points are
/// dropped; duplicates are kept once. Dominance is [`crate::opt::pareto`]'s.
pub fn pareto_front_2d(points: &[(f64, f64)], senses: (Sense, Sense)) -> Vec<(f64, f64)> {
    let vectors: Vec<Vec<f64>> = points.iter().map(|&(x, y)| vec![x, y]).collect();
    let mut front: Vec<(f64, f64)> =
        crate::opt::pareto::non_dominated(&vectors, &[senses.0, senses.1])
            .into_iter()
            .map(|i| points[i])
            .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    front.dedup();
    front
}

/// `x` rounded to `digits` significant digits (for snapshots and CSV). Non-finite and zero
/// values are returned unchanged.
pub fn round_sig(x: f64, digits: u32) -> f64 {
    if !x.is_finite() || x == 0.0 || digits == 0 {
        return x;
    }
    // Formatting in scientific notation rounds the decimal digits exactly (round-half-even on
    // the binary value); parsing back gives the double nearest that decimal, e.g. 0.3 and not
    // 0.30000000000000004.
    format!("{:.*e}", (digits - 1) as usize, x)
        .parse()
        .unwrap_or(x)
}
