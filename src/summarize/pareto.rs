//! `pareto_front` (two or more objectives): the non-dominated trials per main study over all
//! repeats and per repeat, plus "combined" over all main studies; drawn for two objectives.

use super::data::{FigureData, FrontTrial, ObjectiveData, ParetoData, ParetoSeries, RepeatFront};
use super::{
    by_repeat, csv_num, hypervolume, pareto_indices, ranges, sense_name, to_min, FigureFiles,
    Input, Role, StudyFigure,
};
use crate::report::{self, csv_field, Figure, PointSet};
use crate::spec::Sense;
use crate::trials::TrialRecord;

/// One group's front: its JSON series and what the figures draw of it.
struct Group<'a> {
    name: String,
    ok: Vec<&'a TrialRecord>,
    front: Vec<&'a TrialRecord>,
}

fn csv_rows(csv: &mut String, name: &str, repeat: &str, front: &[&TrialRecord]) {
    for r in front {
        csv.push_str(&format!("{},{repeat}", csv_field(name)));
        for v in &r.objectives {
            csv.push_str(&format!(",{}", csv_num(*v)));
        }
        csv.push('\n');
    }
}

/// The per-repeat fronts of one study (normalised by the group's ranges).
fn repeat_fronts(
    input: &Input,
    group: &Group,
    group_ranges: &[(f64, f64)],
    csv: &mut String,
) -> Vec<RepeatFront> {
    let senses = input.senses();
    let repeats = input
        .study_index(&group.name)
        .map_or(0, |i| input.studies[i].seeds.len());
    by_repeat(&group.ok, repeats)
        .iter()
        .enumerate()
        .map(|(repeat, trials)| {
            let pts: Vec<Vec<f64>> = trials
                .iter()
                .map(|r| to_min(&r.objectives, &senses))
                .collect();
            let front: Vec<&TrialRecord> = pareto_indices(&pts)
                .into_iter()
                .map(|i| trials[i])
                .collect();
            csv_rows(csv, &group.name, &repeat.to_string(), &front);
            RepeatFront {
                repeat,
                front: front.iter().map(|r| r.objectives.clone()).collect(),
                hypervolume: hypervolume(&pts, group_ranges),
            }
        })
        .collect()
}

fn xy(r: &TrialRecord) -> (f64, f64) {
    (r.objectives[0], r.objectives[1])
}

fn sorted_xy(records: &[&TrialRecord]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = records.iter().map(|r| xy(r)).collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    out
}

/// `None` with one objective.
pub fn pareto_front(input: &Input) -> Option<StudyFigure> {
    let senses = input.senses();
    if senses.len() < 2 {
        return None;
    }
    let mut csv = "study,repeat".to_string();
    for k in 0..senses.len() {
        csv.push_str(&format!(",objective_{}", k + 1));
    }
    csv.push('\n');
    let mains = input.names_where(|r| r == Role::Main);
    let mut groups: Vec<(String, Vec<&TrialRecord>)> = mains
        .iter()
        .map(|n| (n.to_string(), input.of_study(n)))
        .collect();
    if mains.len() > 1 {
        let all = mains.iter().flat_map(|n| input.of_study(n)).collect();
        groups.push(("combined".into(), all));
    }
    let mut series = Vec::new();
    let mut sets = Vec::new();
    let mut combined_sets = Vec::new();
    for (name, rs) in groups {
        let ok: Vec<&TrialRecord> = rs.into_iter().filter(|r| r.is_ok()).collect();
        let points: Vec<Vec<f64>> = ok.iter().map(|r| to_min(&r.objectives, &senses)).collect();
        let group_ranges = ranges(&points);
        let front: Vec<&TrialRecord> = pareto_indices(&points).into_iter().map(|i| ok[i]).collect();
        let group = Group { name, ok, front };
        csv_rows(&mut csv, &group.name, "all", &group.front);
        let combined = group.name == "combined";
        let per_repeat = if combined {
            Vec::new()
        } else {
            repeat_fronts(input, &group, &group_ranges, &mut csv)
        };
        if combined {
            // The combined front, coloured by the study each point comes from.
            for main in &mains {
                let part: Vec<&TrialRecord> = group
                    .front
                    .iter()
                    .copied()
                    .filter(|r| r.study == *main)
                    .collect();
                combined_sets.push(PointSet {
                    label: main.to_string(),
                    points: Vec::new(),
                    front: sorted_xy(&part),
                });
            }
        } else {
            sets.push(PointSet {
                label: group.name.clone(),
                points: group.ok.iter().map(|r| xy(r)).collect(),
                front: sorted_xy(&group.front),
            });
        }
        let hv = hypervolume(&points, &group_ranges);
        series.push(ParetoSeries {
            front: group
                .front
                .iter()
                .map(|r| FrontTrial {
                    objectives: r.objectives.clone(),
                    params: r.params.clone(),
                    repeat: r.repeat,
                    trial: r.trial,
                })
                .collect(),
            study: group.name,
            hypervolume: hv,
            repeats: per_repeat,
        });
    }
    let objectives = input
        .experiment
        .objectives
        .iter()
        .map(|o| ObjectiveData {
            text: o.text.clone(),
            sense: sense_name(o.sense),
        })
        .collect();
    let svgs = if senses.len() == 2 {
        drawings(input, (senses[0], senses[1]), sets, combined_sets)
    } else {
        Vec::new()
    };
    Some(StudyFigure {
        kind: "pareto_front",
        data: FigureData::Pareto(ParetoData { objectives, series }),
        files: FigureFiles {
            svgs,
            csv: ("pareto_front.csv".to_string(), csv),
        },
    })
}

/// The trials-and-fronts figure and, with several main studies, the combined front by study.
fn drawings(
    input: &Input,
    senses: (Sense, Sense),
    sets: Vec<PointSet>,
    combined_sets: Vec<PointSet>,
) -> Vec<(String, Figure)> {
    let experiment = input.experiment;
    let label = |k: usize| {
        let o = &experiment.objectives[k];
        format!("{} ({})", o.text, sense_name(o.sense))
    };
    let fronts = |title: String, sets: Vec<PointSet>| {
        Figure::ParetoFronts(report::ParetoFronts {
            title,
            x_label: label(0),
            y_label: label(1),
            senses,
            sets,
        })
    };
    let (sets, hidden) = clip_outlying_trials(sets, senses);
    let title = if hidden > 0 {
        format!(
            "{}: trials and Pareto fronts ({hidden} outlying trials not drawn)",
            experiment.name
        )
    } else {
        format!("{}: trials and Pareto fronts", experiment.name)
    };
    let mut out = vec![("pareto_front.svg".to_string(), fronts(title, sets))];
    if !combined_sets.is_empty() {
        let title = format!("{}: combined Pareto front by study", experiment.name);
        out.push((
            "pareto_front_combined.svg".to_string(),
            fronts(title, combined_sets),
        ));
    }
    out
}

/// Trial points more than one front span beyond the worst front value (per objective, over
/// all sets) are left out of the drawing — a few failed gaits with huge costs of transport
/// would otherwise flatten every front onto the axis. The fronts themselves, the CSV and
/// `summary.json` keep everything. Returns the sets and how many points were left out.
fn clip_outlying_trials(mut sets: Vec<PointSet>, senses: (Sense, Sense)) -> (Vec<PointSet>, usize) {
    let limit = |pick: fn(&(f64, f64)) -> f64, sense: Sense| -> Option<f64> {
        let values: Vec<f64> = sets
            .iter()
            .flat_map(|s| s.front.iter().map(pick))
            .filter(|v| v.is_finite())
            .collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let span = (hi - lo).max(1e-12);
        Some(match sense {
            Sense::Minimize => hi + span,
            Sense::Maximize => lo - span,
        })
    };
    let x_limit = limit(|p| p.0, senses.0);
    let y_limit = limit(|p| p.1, senses.1);
    let inside = |v: f64, limit: Option<f64>, sense: Sense| match (limit, sense) {
        (None, _) => true,
        (Some(l), Sense::Minimize) => v <= l,
        (Some(l), Sense::Maximize) => v >= l,
    };
    let mut hidden = 0;
    for set in &mut sets {
        let before = set.points.len();
        set.points
            .retain(|p| inside(p.0, x_limit, senses.0) && inside(p.1, y_limit, senses.1));
        hidden += before - set.points.len();
    }
    (sets, hidden)
}
