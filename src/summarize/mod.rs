//! summarize: a finished run's records → the typed [`Summary`] (`summary.json`) and every
//! figure's data, drawn and written by [`crate::report`].
//!
//! | concern | module |
//! |---|---|
//! | per-study best, failures, early stops, per-repeat fronts and hypervolume | [`studies`] |
//! | `learning_curve` and `compare_curve` | [`curves`] |
//! | `pareto_front` | [`pareto`] |
//! | `context_generalisation` | [`context`] |
//! | `cpg_trace`, `gait_pattern` | [`controller`] |
//! | the figure data's types (`summary.json` under `figures`) | [`data`] |
//! | a maze run's `summary.json` and figures (accuracy map, paths, plan, calibration) | [`maze`] |
//! | writing summary.json, the CSVs and the SVGs, for every experiment kind | [`mod@write`] |
//!
//! Figures (data in `summary.json` under `figures`, table in `<kind>.csv`):
//! - `learning_curve`: per main study and its random baseline, per trial (1-based), the
//!   statistic (spec's `stat`, median by default) over repeats of the best-so-far value and
//!   the central band (spec's `band`, 65 % by default). One objective: the raw best value
//!   (sense applied). Several: the hypervolume so far of the normalised front (below).
//! - `pareto_front` (two or more objectives): the non-dominated trials (raw values) per study
//!   over all repeats (`repeat` = "all") and per repeat, plus "combined" over all main
//!   studies (the gait-comparison figure).
//! - `context_generalisation` (cBO with test contexts): per test context, the statistic and
//!   band over repeats of the policy's first objective.
//! - `compare_curve` (`compare`): learning curves of `cbo@…` and `bo@…` at the fixed context.
//! - `cpg_trace`, `gait_pattern` (built-in hexapod): the controller figures (see
//!   [`controller`]).
//!
//! Hypervolume: objectives turned to minimisation, each scaled to [0, 1] by its range over
//! all ok trials of the study's group, reference point 1.1 per objective; exact for two
//! objectives, omitted (null) for more. Dominance and hypervolume are [`crate::opt::pareto`]'s.
//!
//! The input is plain data ([`Input`]), so this stage does not depend on the interpreter.
//! Nothing here depends on wall time, so the files are byte-identical across `--jobs`.

pub mod context;
pub mod controller;
pub mod curves;
pub mod data;
pub mod maze;
pub mod pareto;
pub mod studies;
pub mod write;

use crate::report::Figure;
use crate::spec::{Experiment, FigureKind, Sense, Stat};
use crate::trials::TrialRecord;
use serde::Serialize;
use std::collections::BTreeMap;

pub use data::FigureData;
pub use studies::{Best, RepeatSummary, StudySummary};
pub use write::{write, WriteError};

/// A study's role in the plan, as the summary needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Main,
    /// The trained policy at the test contexts.
    Policy,
    /// The trained contextual optimizer continued at a fixed context.
    Continued,
    /// Another optimizer from scratch at a fixed context.
    Compare,
    /// Random search beside the main study (its index).
    RandomBaseline {
        main: usize,
    },
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Main => "main",
            Role::Policy => "policy",
            Role::Continued => "continued",
            Role::Compare => "compare",
            Role::RandomBaseline { .. } => "random_baseline",
        }
    }
}

/// One planned study, as the summary needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    pub name: String,
    pub role: Role,
    /// The optimizer's keyword (`bo`, `cbo`, ...).
    pub optimizer: &'static str,
    /// Index into `experiment.gaits`.
    pub gait: usize,
    pub trials: usize,
    /// One seed per repeat.
    pub seeds: Vec<u64>,
}

/// A repeat stopped before its budget.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stop {
    pub study: String,
    pub repeat: usize,
    pub trial: usize,
    pub reason: String,
}

/// Everything a summary is made from.
pub struct Input<'a> {
    pub experiment: &'a Experiment,
    pub seed: u64,
    /// In plan order.
    pub studies: Vec<Study>,
    /// In canonical (study, repeat, trial) order.
    pub records: &'a [TrialRecord],
    pub fingerprint: &'a str,
    pub overrides: &'a [String],
    pub stops: &'a [Stop],
}

impl Input<'_> {
    pub fn study_index(&self, name: &str) -> Option<usize> {
        self.studies.iter().position(|s| s.name == name)
    }

    /// Records of one study, in log order.
    pub fn of_study(&self, name: &str) -> Vec<&TrialRecord> {
        self.records.iter().filter(|r| r.study == name).collect()
    }

    pub fn senses(&self) -> Vec<Sense> {
        self.experiment.objectives.iter().map(|o| o.sense).collect()
    }

    pub fn names_where(&self, keep: impl Fn(Role) -> bool) -> Vec<&str> {
        self.studies
            .iter()
            .filter(|s| keep(s.role))
            .map(|s| s.name.as_str())
            .collect()
    }
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary<'a> {
    pub experiment: &'a str,
    pub fingerprint: &'a str,
    pub seed: u64,
    pub overrides: &'a [String],
    pub spec: &'a Experiment,
    pub trials: usize,
    pub failed: usize,
    pub stops: &'a [Stop],
    pub studies: Vec<StudySummary>,
    /// Every figure's data, by kind keyword.
    pub figures: BTreeMap<&'static str, FigureData>,
    /// Figure kinds asked for that this stage does not draw (maze, accuracy map).
    pub figures_not_drawn_here: Vec<String>,
}

/// One figure's files (or a table's, with no SVG): its SVGs (file name, drawing) and its CSV
/// table (file name, text), written by [`write()`].
pub struct FigureFiles {
    pub svgs: Vec<(String, Figure)>,
    pub csv: (String, String),
}

impl FigureFiles {
    /// The file names in writing order: the SVGs, then the CSV.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.svgs
            .iter()
            .map(|(file, _)| file.as_str())
            .chain(std::iter::once(self.csv.0.as_str()))
    }
}

/// A study figure: its data in `summary.json` (under `figures`, by kind) and its files.
pub struct StudyFigure {
    pub kind: &'static str,
    pub data: FigureData,
    pub files: FigureFiles,
}

/// What a run leaves besides the log: the summary (`summary.json`: [`Summary`] for the
/// learning studies, [`maze::Summary`] for a maze) and the figure files.
pub struct Outputs<S> {
    pub summary: S,
    /// In writing order.
    pub figures: Vec<FigureFiles>,
}

/// Builds the summary and every figure's data.
pub fn summarize<'a>(input: &Input<'a>) -> Outputs<Summary<'a>> {
    let studies = studies::summaries(input);
    let mut figures = Vec::new();
    figures.push(curves::learning_curve(input));
    figures.extend(pareto::pareto_front(input));
    figures.extend(context::context_generalisation(input));
    figures.extend(curves::compare_curve(input));
    figures.extend(controller::figures(input));
    let data: BTreeMap<&'static str, FigureData> =
        figures.iter().map(|f| (f.kind, f.data.clone())).collect();
    let not_here = not_drawn_here(input.experiment, &data);
    let experiment = input.experiment;
    Outputs {
        summary: Summary {
            experiment: &experiment.name,
            fingerprint: input.fingerprint,
            seed: input.seed,
            overrides: input.overrides,
            spec: experiment,
            trials: input.records.len(),
            failed: studies.iter().map(|s| s.failed).sum(),
            stops: input.stops,
            studies,
            figures: data,
            figures_not_drawn_here: not_here,
        },
        figures: figures.into_iter().map(|f| f.files).collect(),
    }
}

fn not_drawn_here(
    experiment: &Experiment,
    drawn: &BTreeMap<&'static str, FigureData>,
) -> Vec<String> {
    experiment
        .figures
        .iter()
        .filter(|f| {
            matches!(f.kind, FigureKind::AccuracyMap | FigureKind::MazePath)
                || (matches!(f.kind, FigureKind::CpgTrace | FigureKind::GaitPattern)
                    && !drawn.contains_key(match f.kind {
                        FigureKind::CpgTrace => "cpg_trace",
                        _ => "gait_pattern",
                    }))
        })
        .map(|f| format!("{:?}", f.kind))
        .collect()
}

const REFERENCE: f64 = 1.1;

/// Objective vectors as minimisation.
pub fn to_min(values: &[f64], senses: &[Sense]) -> Vec<f64> {
    values
        .iter()
        .zip(senses)
        .map(|(v, s)| if *s == Sense::Maximize { -v } else { *v })
        .collect()
}

/// The ok records' objective vectors as minimisation.
fn ok_min(records: &[&TrialRecord], senses: &[Sense]) -> Vec<Vec<f64>> {
    records
        .iter()
        .filter(|r| r.is_ok())
        .map(|r| to_min(&r.objectives, senses))
        .collect()
}

/// Indices of the non-dominated points (minimisation), sorted by the first objective; ties
/// between identical points keep the first. Dominance is [`crate::opt::pareto`]'s.
pub fn pareto_indices(points: &[Vec<f64>]) -> Vec<usize> {
    let senses = vec![Sense::Minimize; points.first().map_or(0, Vec::len)];
    let mut front: Vec<usize> = crate::opt::pareto::non_dominated(points, &senses)
        .into_iter()
        .filter(|&i| !points[..i].contains(&points[i]))
        .collect();
    front.sort_by(|&a, &b| {
        points[a]
            .iter()
            .zip(&points[b])
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    front
}

/// Per-objective (min, max) over minimisation vectors.
pub fn ranges(points: &[Vec<f64>]) -> Vec<(f64, f64)> {
    let k = points.first().map_or(0, Vec::len);
    (0..k)
        .map(|d| {
            points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[d]), hi.max(p[d]))
                })
        })
        .collect()
}

/// Hypervolume of minimisation points normalised by `ranges`, reference 1.1 per objective;
/// `None` for other than two objectives.
pub fn hypervolume(points: &[Vec<f64>], ranges: &[(f64, f64)]) -> Option<f64> {
    if ranges.len() != 2 {
        return None;
    }
    let norm: Vec<Vec<f64>> = points
        .iter()
        .map(|p| {
            p.iter()
                .zip(ranges)
                .map(|(v, (lo, hi))| if hi > lo { (v - lo) / (hi - lo) } else { 0.0 })
                .collect()
        })
        .collect();
    Some(crate::opt::pareto::hypervolume(
        &norm,
        &[Sense::Minimize; 2],
        &[REFERENCE; 2],
    ))
}

/// Records of one study, by repeat, in trial order.
pub fn by_repeat<'a>(records: &[&'a TrialRecord], repeats: usize) -> Vec<Vec<&'a TrialRecord>> {
    let mut out = vec![Vec::new(); repeats];
    for r in records {
        if let Some(slot) = out.get_mut(r.repeat) {
            slot.push(*r);
        }
    }
    out
}

/// The statistic and band coverage a figure is drawn with.
pub struct Settings {
    pub stat: Stat,
    pub coverage: f64,
}

pub fn settings(experiment: &Experiment, kind: FigureKind) -> Settings {
    experiment.figures.iter().find(|f| f.kind == kind).map_or(
        Settings {
            stat: Stat::Median,
            coverage: 0.65,
        },
        |f| Settings {
            stat: f.stat,
            coverage: f.band,
        },
    )
}

pub fn stat_name(stat: Stat) -> &'static str {
    match stat {
        Stat::Median => "median",
        Stat::Mean => "mean",
    }
}

pub fn sense_name(sense: Sense) -> &'static str {
    match sense {
        Sense::Maximize => "maximize",
        Sense::Minimize => "minimize",
    }
}

/// A CSV number, empty when not finite.
pub fn csv_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

pub fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fronts_and_hypervolume() {
        let pts = vec![
            vec![0.0, 1.0],
            vec![1.0, 0.0],
            vec![1.0, 1.0],
            vec![0.5, 0.5],
        ];
        assert_eq!(pareto_indices(&pts), vec![0, 3, 1]);
        let hv = hypervolume(&pts, &[(0.0, 1.0), (0.0, 1.0)]).unwrap();
        // Staircase over (0,1), (0.5,0.5), (1,0) with reference 1.1.
        let expected = 1.1 * 0.1 + 0.6 * 0.5 + 0.1 * 0.5;
        assert!((hv - expected).abs() < 1e-12, "{hv}");
    }
}
