//! The per-study part of `summary.json`: per study its failures and per repeat the seed, the
//! best trial (first objective), the early stop if any and, with several objectives, the
//! repeat's Pareto front and hypervolume.

use super::{by_repeat, hypervolume, ok_min, pareto_indices, ranges, Input};
use crate::spec::Sense;
use crate::trials::TrialRecord;
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Debug, Clone, Serialize)]
pub struct StudySummary {
    pub name: String,
    pub role: &'static str,
    pub optimizer: &'static str,
    pub trials_per_repeat: usize,
    pub failed: usize,
    pub repeats: Vec<RepeatSummary>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RepeatSummary {
    pub repeat: usize,
    pub seed: u64,
    pub trials: usize,
    pub failed: usize,
    pub best: Option<Best>,
    /// Why the repeat stopped before its budget.
    pub stopped: Option<String>,
    /// Several objectives only (`null` when not computable).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hypervolume: Option<Option<f64>>,
    /// Several objectives only: the non-dominated objective vectors (raw values).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub front: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Best {
    pub trial: usize,
    pub params: BTreeMap<String, f64>,
    pub context: BTreeMap<String, f64>,
    pub objectives: Vec<f64>,
}

/// One summary per planned study, in plan order.
pub fn summaries(input: &Input) -> Vec<StudySummary> {
    let senses = input.senses();
    input
        .studies
        .iter()
        .map(|study| {
            let rs = input.of_study(&study.name);
            let study_ranges = ranges(&ok_min(&rs, &senses));
            let repeats = by_repeat(&rs, study.seeds.len())
                .iter()
                .enumerate()
                .map(|(repeat, trials)| {
                    let mut summary = RepeatSummary {
                        repeat,
                        seed: study.seeds[repeat],
                        trials: trials.len(),
                        failed: trials.iter().filter(|r| !r.is_ok()).count(),
                        best: best(trials, senses[0]).map(|b| Best {
                            trial: b.trial,
                            params: b.params.clone(),
                            context: b.context.clone(),
                            objectives: b.objectives.clone(),
                        }),
                        stopped: input
                            .stops
                            .iter()
                            .find(|s| s.study == study.name && s.repeat == repeat)
                            .map(|s| s.reason.clone()),
                        hypervolume: None,
                        front: None,
                    };
                    if senses.len() > 1 {
                        let (hv, front) = repeat_front(trials, &senses, &study_ranges);
                        summary.hypervolume = Some(hv);
                        summary.front = Some(front);
                    }
                    summary
                })
                .collect();
            StudySummary {
                name: study.name.clone(),
                role: study.role.name(),
                optimizer: study.optimizer,
                trials_per_repeat: study.trials,
                failed: rs.iter().filter(|r| !r.is_ok()).count(),
                repeats,
            }
        })
        .collect()
}

/// The best ok trial by the first objective; ties keep the earlier.
fn best<'a>(trials: &[&'a TrialRecord], sense: Sense) -> Option<&'a TrialRecord> {
    trials
        .iter()
        .filter(|r| r.is_ok())
        .fold(None::<&TrialRecord>, |best, r| match best {
            None => Some(r),
            Some(b) => {
                let better = match sense {
                    Sense::Maximize => r.objectives[0] > b.objectives[0],
                    Sense::Minimize => r.objectives[0] < b.objectives[0],
                };
                Some(if better { r } else { b })
            }
        })
}

/// A repeat's hypervolume (normalised by the study's ranges) and its front.
fn repeat_front(
    trials: &[&TrialRecord],
    senses: &[Sense],
    study_ranges: &[(f64, f64)],
) -> (Option<f64>, Vec<Vec<f64>>) {
    let points = ok_min(trials, senses);
    let ok: Vec<&&TrialRecord> = trials.iter().filter(|r| r.is_ok()).collect();
    let front = pareto_indices(&points)
        .into_iter()
        .map(|i| ok[i].objectives.clone())
        .collect();
    (
        hypervolume(&points, study_ranges).filter(|v| v.is_finite()),
        front,
    )
}
