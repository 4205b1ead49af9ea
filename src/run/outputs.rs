//! What a finished run leaves besides the log: `summary.json` and one CSV per figure.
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
//! - `cpg_trace`, `gait_pattern` (built-in hexapod): the controller figures, computed from
//!   `cpg::trace` with the hexapod's CPG settings over two cycles after the warm-up, at each
//!   main study's representative parameters: the best trial (first objective) of the repeat
//!   whose best is the median over repeats — a typical learned gait, not the luckiest one.
//!   A free gait (gait discovery) also shows the best trial over all repeats. `cpg_trace`
//!   is the first main study's front-left leg (vertical and horizontal command);
//!   `gait_pattern` one stance/swing panel per representative, time in gait cycles.
//!   `summary.json` keeps their parameters, duty and lift-off phases (CSV: the samples).
//!
//! Hypervolume: objectives turned to minimisation, each scaled to [0, 1] by its range over
//! all ok trials of the study's group, reference point 1.1 per objective; exact for two
//! objectives, omitted (null) for more.
//!
//! Nothing here depends on wall time, so the files are byte-identical across `--jobs`.

use super::folder::SUMMARY_FILE;
use super::log::{write_atomic, TrialRecord};
use super::plan::{kind_name, Plan, StudyRole};
use super::{RunError, StudyStop};
use crate::report::{self, CurveSeries, Figure, PointSet};
use crate::spec::{Experiment, FigureKind, Sense, Stat};
use serde_json::{json, Value};
use std::path::Path;

const REFERENCE: f64 = 1.1;

/// A point's summary of several repeats.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub stat: f64,
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
}

/// Linear-interpolation quantile of sorted values.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

pub fn band(values: &[f64], stat: Stat, coverage: f64) -> Option<Band> {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if sorted.is_empty() {
        return None;
    }
    sorted.sort_by(f64::total_cmp);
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

/// Objective vectors as minimisation.
fn to_min(values: &[f64], senses: &[Sense]) -> Vec<f64> {
    values
        .iter()
        .zip(senses)
        .map(|(v, s)| if *s == Sense::Maximize { -v } else { *v })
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
fn ranges(points: &[Vec<f64>]) -> Vec<(f64, f64)> {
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

/// Hypervolume of minimisation points normalised by `ranges`, reference [`REFERENCE`];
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

/// Renders one figure next to its CSV.
fn svg(
    out_dir: &Path,
    file: &str,
    figure: &Figure,
    files: &mut Vec<String>,
) -> Result<(), RunError> {
    report::render_svg(figure, &out_dir.join(file))?;
    files.push(file.to_string());
    Ok(())
}

/// The context dimension to draw the policy against: the first whose values rise or fall
/// strictly along the test list (the slope of `incline`; `target_y` for `curve`'s polar
/// test points, whose `target_x` goes up and down again). `None`: draw against the index.
fn context_axis(tests: &[Vec<f64>]) -> Option<usize> {
    let dims = tests.first().map_or(0, Vec::len);
    (0..dims).find(|&j| {
        let rising = tests.windows(2).all(|w| w[0][j] < w[1][j]);
        let falling = tests.windows(2).all(|w| w[0][j] > w[1][j]);
        rising || falling
    })
}

/// Legend text of a study's curve.
fn series_label(plan: &Plan, index: usize) -> String {
    let study = &plan.studies[index];
    let mains = plan
        .studies
        .iter()
        .filter(|s| s.role == StudyRole::Main)
        .count();
    let at = study.name.rsplit('@').next().unwrap_or_default();
    match &study.role {
        StudyRole::RandomBaseline { .. } if mains == 1 => "random search".to_string(),
        StudyRole::RandomBaseline { main } => {
            format!("{} (random search)", plan.studies[*main].name)
        }
        StudyRole::Continued { .. } => format!("cBO trained, continued at {at}"),
        StudyRole::Compare { .. } => {
            format!(
                "{} from scratch at {at}",
                kind_name(study.optimizer.kind).to_uppercase()
            )
        }
        _ => study.name.clone(),
    }
}

fn file_safe(name: &str) -> String {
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

struct Figures {
    stat: Stat,
    coverage: f64,
}

fn figure_settings(experiment: &Experiment, kind: FigureKind) -> Figures {
    experiment.figures.iter().find(|f| f.kind == kind).map_or(
        Figures {
            stat: Stat::Median,
            coverage: 0.65,
        },
        |f| Figures {
            stat: f.stat,
            coverage: f.band,
        },
    )
}

fn stat_name(stat: Stat) -> &'static str {
    match stat {
        Stat::Median => "median",
        Stat::Mean => "mean",
    }
}

fn role_name(role: &StudyRole) -> &'static str {
    match role {
        StudyRole::Main => "main",
        StudyRole::Policy { .. } => "policy",
        StudyRole::Continued { .. } => "continued",
        StudyRole::Compare { .. } => "compare",
        StudyRole::RandomBaseline { .. } => "random_baseline",
    }
}

fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

fn csv_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// Records of one study, by repeat, in trial order.
fn by_repeat<'a>(records: &[&'a TrialRecord], repeats: usize) -> Vec<Vec<&'a TrialRecord>> {
    let mut out = vec![Vec::new(); repeats];
    for r in records {
        if let Some(slot) = out.get_mut(r.repeat) {
            slot.push(*r);
        }
    }
    out
}

/// Best-so-far curve of one repeat (None before the first ok trial); several objectives:
/// hypervolume so far.
fn progress_curve(
    trials: &[&TrialRecord],
    length: usize,
    senses: &[Sense],
    ranges: &[(f64, f64)],
) -> Vec<Option<f64>> {
    let mut curve = Vec::with_capacity(length);
    let mut best: Option<f64> = None;
    let mut seen: Vec<Vec<f64>> = Vec::new();
    for t in 0..length {
        if let Some(r) = trials.get(t).filter(|r| r.is_ok()) {
            if senses.len() == 1 {
                let v = r.objectives[0];
                best = Some(match (best, senses[0]) {
                    (None, _) => v,
                    (Some(b), Sense::Maximize) => b.max(v),
                    (Some(b), Sense::Minimize) => b.min(v),
                });
            } else {
                seen.push(to_min(&r.objectives, senses));
                best = hypervolume(&seen, ranges);
            }
        }
        curve.push(best);
    }
    curve
}

/// The band curve over repeats: `(trial, band)` for every trial where a repeat has a value.
fn curve_bands(
    curves: &[Vec<Option<f64>>],
    length: usize,
    settings: &Figures,
) -> Vec<(usize, Band)> {
    (0..length)
        .filter_map(|t| {
            let values: Vec<f64> = curves
                .iter()
                .filter_map(|c| c.get(t).copied().flatten())
                .collect();
            band(&values, settings.stat, settings.coverage).map(|b| (t + 1, b))
        })
        .collect()
}

fn band_json(b: &Band) -> Value {
    json!({"stat": num(b.stat), "lo": num(b.lo), "hi": num(b.hi), "n": b.n})
}

/// Writes summary.json and the figure CSVs; returns the file names written.
pub fn write_outputs(
    out_dir: &Path,
    experiment: &Experiment,
    plan: &Plan,
    records: &[TrialRecord],
    fingerprint: &str,
    overrides: &[String],
    stops: &[StudyStop],
) -> Result<Vec<String>, RunError> {
    let senses: Vec<Sense> = experiment.objectives.iter().map(|o| o.sense).collect();
    let multi = senses.len() > 1;
    let mut files = Vec::new();
    let of_study =
        |name: &str| -> Vec<&TrialRecord> { records.iter().filter(|r| r.study == name).collect() };
    let ok_min = |rs: &[&TrialRecord]| -> Vec<Vec<f64>> {
        rs.iter()
            .filter(|r| r.is_ok())
            .map(|r| to_min(&r.objectives, &senses))
            .collect()
    };

    // Per-study summaries.
    let mut studies_json = Vec::new();
    let mut total_failed = 0;
    for study in &plan.studies {
        let rs = of_study(&study.name);
        let repeats = by_repeat(&rs, study.seeds.len());
        let study_ranges = ranges(&ok_min(&rs));
        let failed = rs.iter().filter(|r| !r.is_ok()).count();
        total_failed += failed;
        let mut repeats_json = Vec::new();
        for (repeat, trials) in repeats.iter().enumerate() {
            let best = trials
                .iter()
                .filter(|r| r.is_ok())
                .fold(None::<&TrialRecord>, |best, r| match best {
                    None => Some(r),
                    Some(b) => {
                        let better = match senses[0] {
                            Sense::Maximize => r.objectives[0] > b.objectives[0],
                            Sense::Minimize => r.objectives[0] < b.objectives[0],
                        };
                        Some(if better { r } else { b })
                    }
                });
            let mut entry = json!({
                "repeat": repeat,
                "seed": study.seeds[repeat],
                "trials": trials.len(),
                "failed": trials.iter().filter(|r| !r.is_ok()).count(),
                "best": best.map(|b| json!({
                    "trial": b.trial,
                    "params": b.params,
                    "context": b.context,
                    "objectives": b.objectives,
                })),
                "stopped": stops.iter().find(|s| s.study == study.name && s.repeat == repeat).map(|s| s.reason.clone()),
            });
            if multi {
                let points = ok_min(trials);
                entry["hypervolume"] = hypervolume(&points, &study_ranges).map_or(Value::Null, num);
                let front: Vec<Value> = pareto_indices(&points)
                    .into_iter()
                    .map(|i| {
                        json!(trials
                            .iter()
                            .filter(|r| r.is_ok())
                            .nth(i)
                            .map(|r| r.objectives.clone()))
                    })
                    .collect();
                entry["front"] = Value::Array(front);
            }
            repeats_json.push(entry);
        }
        studies_json.push(json!({
            "name": study.name,
            "role": role_name(&study.role),
            "optimizer": kind_name(study.optimizer.kind),
            "trials_per_repeat": study.trials,
            "failed": failed,
            "repeats": repeats_json,
        }));
    }

    // Figures.
    let mut figures = serde_json::Map::new();
    let length_of = |name: &str| plan.study_index(name).map_or(0, |i| plan.studies[i].trials);
    let curve_for =
        |names: &[&str], settings: &Figures, csv: &mut String| -> (Value, Vec<CurveSeries>) {
            let mut out = Vec::new();
            let mut drawn = Vec::new();
            for name in names {
                let Some(index) = plan.study_index(name) else {
                    continue;
                };
                let study = &plan.studies[index];
                let rs = of_study(name);
                let study_ranges = ranges(&ok_min(&rs));
                let length = length_of(name);
                let curves: Vec<Vec<Option<f64>>> = by_repeat(&rs, study.seeds.len())
                    .iter()
                    .map(|t| progress_curve(t, length, &senses, &study_ranges))
                    .collect();
                let points = curve_bands(&curves, length, settings);
                for (t, b) in &points {
                    csv.push_str(&format!(
                        "{name},{t},{},{},{},{}\n",
                        csv_num(b.stat),
                        csv_num(b.lo),
                        csv_num(b.hi),
                        b.n
                    ));
                }
                drawn.push(CurveSeries {
                    label: series_label(plan, index),
                    x: points.iter().map(|(t, _)| *t as f64).collect(),
                    center: points.iter().map(|(_, b)| b.stat).collect(),
                    lo: points.iter().map(|(_, b)| b.lo).collect(),
                    hi: points.iter().map(|(_, b)| b.hi).collect(),
                });
                out.push(json!({
                    "study": name,
                    "optimizer": kind_name(study.optimizer.kind),
                    "points": points.iter().map(|(t, b)| {
                        let mut v = band_json(b);
                        v["trial"] = json!(t);
                        v
                    }).collect::<Vec<_>>(),
                }));
            }
            (Value::Array(out), drawn)
        };
    let y_label = if multi {
        "hypervolume (normalised)".to_string()
    } else {
        format!(
            "best {}",
            experiment
                .objectives
                .first()
                .map_or("", |o| o.text.as_str())
        )
    };

    // Learning curves: main studies and their baselines.
    {
        let settings = figure_settings(experiment, FigureKind::LearningCurve);
        let names: Vec<&str> = plan
            .studies
            .iter()
            .filter(|s| matches!(s.role, StudyRole::Main | StudyRole::RandomBaseline { .. }))
            .map(|s| s.name.as_str())
            .collect();
        let mut csv = "study,trial,stat,lo,hi,n\n".to_string();
        let (series, drawn) = curve_for(&names, &settings, &mut csv);
        let curves = |title: String, series: Vec<CurveSeries>| {
            Figure::LearningCurves(report::LearningCurves {
                title,
                x_label: "trial".into(),
                y_label: format!(
                    "{y_label} ({}, {:.0}% band)",
                    stat_name(settings.stat),
                    settings.coverage * 100.0
                ),
                series,
            })
        };
        let main_count = plan
            .studies
            .iter()
            .filter(|s| s.role == StudyRole::Main)
            .count();
        if main_count > 1 {
            // All studies on one plot, and each beside its random search on its own.
            let mains: Vec<CurveSeries> = drawn
                .iter()
                .zip(&names)
                .filter(|(_, n)| {
                    plan.study_index(n)
                        .is_some_and(|i| plan.studies[i].role == StudyRole::Main)
                })
                .map(|(s, _)| s.clone())
                .collect();
            let figure = curves(format!("{}: learning curves", experiment.name), mains);
            svg(out_dir, "learning_curve.svg", &figure, &mut files)?;
            for (index, study) in plan.studies.iter().enumerate() {
                if study.role != StudyRole::Main {
                    continue;
                }
                let mine: Vec<CurveSeries> = drawn
                    .iter()
                    .zip(&names)
                    .filter(|(_, n)| {
                        plan.study_index(n)
                            .is_some_and(|i| match plan.studies[i].role {
                                StudyRole::Main => i == index,
                                StudyRole::RandomBaseline { main } => main == index,
                                _ => false,
                            })
                    })
                    .map(|(s, _)| s.clone())
                    .collect();
                let figure = curves(format!("{}: learning curve", study.name), mine);
                let file = format!("learning_curve-{}.svg", file_safe(&study.name));
                svg(out_dir, &file, &figure, &mut files)?;
            }
        } else {
            let figure = curves(format!("{}: learning curves", experiment.name), drawn);
            svg(out_dir, "learning_curve.svg", &figure, &mut files)?;
        }
        figures.insert(
            "learning_curve".into(),
            json!({"stat": stat_name(settings.stat), "band": settings.coverage, "x": "trial", "y": y_label, "series": series}),
        );
        write_atomic(&out_dir.join("learning_curve.csv"), csv.as_bytes())?;
        files.push("learning_curve.csv".to_string());
    }

    // Pareto fronts.
    if multi {
        let mut csv = "study,repeat".to_string();
        for k in 0..senses.len() {
            csv.push_str(&format!(",objective_{}", k + 1));
        }
        csv.push('\n');
        let mut series = Vec::new();
        let mains: Vec<&str> = plan
            .studies
            .iter()
            .filter(|s| s.role == StudyRole::Main)
            .map(|s| s.name.as_str())
            .collect();
        let mut groups: Vec<(String, Vec<&TrialRecord>)> =
            mains.iter().map(|n| (n.to_string(), of_study(n))).collect();
        if mains.len() > 1 {
            groups.push((
                "combined".into(),
                mains.iter().flat_map(|n| of_study(n)).collect(),
            ));
        }
        let mut sets = Vec::new();
        let mut combined_sets = Vec::new();
        for (name, rs) in &groups {
            let ok: Vec<&TrialRecord> = rs.iter().copied().filter(|r| r.is_ok()).collect();
            let points: Vec<Vec<f64>> = ok.iter().map(|r| to_min(&r.objectives, &senses)).collect();
            let group_ranges = ranges(&points);
            let front: Vec<&TrialRecord> =
                pareto_indices(&points).into_iter().map(|i| ok[i]).collect();
            for r in &front {
                csv.push_str(&format!("{name},all"));
                for v in &r.objectives {
                    csv.push_str(&format!(",{}", csv_num(*v)));
                }
                csv.push('\n');
            }
            let per_repeat: Vec<Value> = if name == "combined" {
                Vec::new()
            } else {
                let repeats = plan
                    .study_index(name)
                    .map_or(0, |i| plan.studies[i].seeds.len());
                by_repeat(&ok, repeats)
                    .iter()
                    .enumerate()
                    .map(|(repeat, trials)| {
                        let pts: Vec<Vec<f64>> = trials.iter().map(|r| to_min(&r.objectives, &senses)).collect();
                        let front: Vec<&TrialRecord> = pareto_indices(&pts).into_iter().map(|i| trials[i]).collect();
                        for r in &front {
                            csv.push_str(&format!("{name},{repeat}"));
                            for v in &r.objectives {
                                csv.push_str(&format!(",{}", csv_num(*v)));
                            }
                            csv.push('\n');
                        }
                        json!({
                            "repeat": repeat,
                            "front": front.iter().map(|r| r.objectives.clone()).collect::<Vec<_>>(),
                            "hypervolume": hypervolume(&pts, &group_ranges).map_or(Value::Null, num),
                        })
                    })
                    .collect()
            };
            let xy = |r: &TrialRecord| (r.objectives[0], r.objectives[1]);
            let mut front_xy: Vec<(f64, f64)> = front.iter().map(|r| xy(r)).collect();
            front_xy.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            if name == "combined" {
                // The combined front, coloured by the study each point comes from.
                for main in &mains {
                    let mut part: Vec<(f64, f64)> = front
                        .iter()
                        .filter(|r| r.study == *main)
                        .map(|r| xy(r))
                        .collect();
                    part.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
                    combined_sets.push(PointSet {
                        label: main.to_string(),
                        points: Vec::new(),
                        front: part,
                    });
                }
            } else {
                sets.push(PointSet {
                    label: name.clone(),
                    points: ok.iter().map(|r| xy(r)).collect(),
                    front: front_xy,
                });
            }
            let hv = hypervolume(&points, &group_ranges);
            series.push(json!({
                "study": name,
                "front": front.iter().map(|r| json!({"objectives": r.objectives, "params": r.params, "repeat": r.repeat, "trial": r.trial})).collect::<Vec<_>>(),
                "hypervolume": hv.map_or(Value::Null, num),
                "repeats": per_repeat,
            }));
        }
        figures.insert(
            "pareto_front".into(),
            json!({
                "objectives": experiment.objectives.iter().map(|o| json!({"text": o.text, "sense": match o.sense { Sense::Maximize => "maximize", Sense::Minimize => "minimize" }})).collect::<Vec<_>>(),
                "series": series,
            }),
        );
        if senses.len() == 2 {
            let label = |k: usize| {
                let o = &experiment.objectives[k];
                let sense = match o.sense {
                    Sense::Maximize => "maximize",
                    Sense::Minimize => "minimize",
                };
                format!("{} ({sense})", o.text)
            };
            let fronts = |title: String, sets: Vec<PointSet>| {
                Figure::ParetoFronts(report::ParetoFronts {
                    title,
                    x_label: label(0),
                    y_label: label(1),
                    senses: (senses[0], senses[1]),
                    sets,
                })
            };
            let (sets, hidden) = clip_outlying_trials(sets, (senses[0], senses[1]));
            let title = if hidden > 0 {
                format!(
                    "{}: trials and Pareto fronts ({hidden} outlying trials not drawn)",
                    experiment.name
                )
            } else {
                format!("{}: trials and Pareto fronts", experiment.name)
            };
            let figure = fronts(title, sets);
            svg(out_dir, "pareto_front.svg", &figure, &mut files)?;
            if !combined_sets.is_empty() {
                let figure = fronts(
                    format!("{}: combined Pareto front by study", experiment.name),
                    combined_sets,
                );
                svg(out_dir, "pareto_front_combined.svg", &figure, &mut files)?;
            }
        }
        write_atomic(&out_dir.join("pareto_front.csv"), csv.as_bytes())?;
        files.push("pareto_front.csv".to_string());
    }

    // Context generalisation of the trained policies.
    let policies: Vec<&str> = plan
        .studies
        .iter()
        .filter(|s| matches!(s.role, StudyRole::Policy { .. }))
        .map(|s| s.name.as_str())
        .collect();
    if !policies.is_empty() {
        let settings = figure_settings(experiment, FigureKind::ContextGeneralisation);
        let dims: Vec<String> = experiment
            .context
            .iter()
            .flat_map(|c| c.dims.iter().map(|d| d.name.clone()))
            .collect();
        let tests = experiment
            .context
            .as_ref()
            .map(|c| c.test.clone())
            .unwrap_or_default();
        let mut csv = format!("study,{},stat,lo,hi,n,failed\n", dims.join(","));
        let mut series = Vec::new();
        for name in &policies {
            let rs = of_study(name);
            let mut points = Vec::new();
            for (t, context) in tests.iter().enumerate() {
                let at_t: Vec<&&TrialRecord> = rs.iter().filter(|r| r.trial == t).collect();
                let values: Vec<f64> = at_t
                    .iter()
                    .filter(|r| r.is_ok())
                    .map(|r| r.objectives[0])
                    .collect();
                let failed = at_t.iter().filter(|r| !r.is_ok()).count();
                let b = band(&values, settings.stat, settings.coverage);
                let ctx: Vec<String> = context.iter().map(|v| csv_num(*v)).collect();
                match &b {
                    Some(b) => csv.push_str(&format!(
                        "{name},{},{},{},{},{},{failed}\n",
                        ctx.join(","),
                        csv_num(b.stat),
                        csv_num(b.lo),
                        csv_num(b.hi),
                        b.n
                    )),
                    None => csv.push_str(&format!("{name},{},,,,0,{failed}\n", ctx.join(","))),
                }
                points.push(json!({
                    "context": context,
                    "value": b.as_ref().map(band_json),
                    "failed": failed,
                }));
            }
            series.push(json!({"study": name, "points": points}));
            let first = |b: Option<&Band>, f: fn(&Band) -> f64| b.map_or(f64::NAN, f);
            let bands: Vec<Option<Band>> = tests
                .iter()
                .enumerate()
                .map(|(t, _)| {
                    let values: Vec<f64> = rs
                        .iter()
                        .filter(|r| r.trial == t && r.is_ok())
                        .map(|r| r.objectives[0])
                        .collect();
                    band(&values, settings.stat, settings.coverage)
                })
                .collect();
            let axis = context_axis(&tests);
            let dim = experiment
                .context
                .as_ref()
                .and_then(|c| axis.and_then(|j| c.dims.get(j)));
            let x_label = match dim {
                Some(d) => match d.unit.symbol() {
                    "" => d.name.clone(),
                    unit => format!("{} ({unit})", d.name),
                },
                None => format!("test context (1 = first of {})", tests.len()),
            };
            let coordinate = |c: &[f64], index: usize| match axis {
                Some(j) => c.get(j).copied().unwrap_or(f64::NAN),
                None => (index + 1) as f64,
            };
            let figure = Figure::ContextCurve(report::ContextCurve {
                title: format!("{name}: the trained policy over contexts"),
                x_label,
                y_label: format!(
                    "{} ({}, {:.0}% band)",
                    experiment
                        .objectives
                        .first()
                        .map_or("", |o| o.text.as_str()),
                    stat_name(settings.stat),
                    settings.coverage * 100.0
                ),
                x: tests
                    .iter()
                    .enumerate()
                    .map(|(t, c)| coordinate(c, t))
                    .collect(),
                center: bands
                    .iter()
                    .map(|b| first(b.as_ref(), |b| b.stat))
                    .collect(),
                lo: bands.iter().map(|b| first(b.as_ref(), |b| b.lo)).collect(),
                hi: bands.iter().map(|b| first(b.as_ref(), |b| b.hi)).collect(),
                train_x: match axis {
                    Some(j) => experiment
                        .context
                        .iter()
                        .flat_map(|c| c.train.iter().filter_map(|p| p.get(j).copied()))
                        .collect(),
                    // On the index axis, the test contexts that are training contexts.
                    None => tests
                        .iter()
                        .enumerate()
                        .filter(|(_, c)| {
                            experiment
                                .context
                                .iter()
                                .any(|ctx| ctx.train.iter().any(|p| p == *c))
                        })
                        .map(|(t, _)| (t + 1) as f64)
                        .collect(),
                },
            });
            let file = if policies.len() == 1 {
                "context_generalisation.svg".to_string()
            } else {
                format!("context_generalisation-{}.svg", file_safe(name))
            };
            svg(out_dir, &file, &figure, &mut files)?;
        }
        figures.insert(
            "context_generalisation".into(),
            json!({"stat": stat_name(settings.stat), "band": settings.coverage, "dims": dims, "y": experiment.objectives.first().map(|o| o.text.clone()), "series": series}),
        );
        write_atomic(&out_dir.join("context_generalisation.csv"), csv.as_bytes())?;
        files.push("context_generalisation.csv".to_string());
    }

    // cBO continued vs a fresh optimizer at each compare context.
    let compared: Vec<&str> = plan
        .studies
        .iter()
        .filter(|s| {
            matches!(
                s.role,
                StudyRole::Continued { .. } | StudyRole::Compare { .. }
            )
        })
        .map(|s| s.name.as_str())
        .collect();
    if !compared.is_empty() {
        let settings = figure_settings(experiment, FigureKind::CompareCurve);
        let mut csv = "study,trial,stat,lo,hi,n\n".to_string();
        let (series, drawn) = curve_for(&compared, &settings, &mut csv);
        let figure = Figure::LearningCurves(report::LearningCurves {
            title: format!("{}: trained cBO vs from scratch", experiment.name),
            x_label: "trial at the compare context".into(),
            y_label: format!(
                "{y_label} ({}, {:.0}% band)",
                stat_name(settings.stat),
                settings.coverage * 100.0
            ),
            series: drawn,
        });
        svg(out_dir, "compare_curve.svg", &figure, &mut files)?;
        figures.insert(
            "compare_curve".into(),
            json!({"stat": stat_name(settings.stat), "band": settings.coverage, "x": "trial at the compare context", "y": y_label, "series": series}),
        );
        write_atomic(&out_dir.join("compare_curve.csv"), csv.as_bytes())?;
        files.push("compare_curve.csv".to_string());
    }

    controller_figures(out_dir, experiment, plan, records, &mut figures, &mut files)?;

    // Figure kinds asked for that this module does not draw (maze, accuracy map).
    let not_here: Vec<Value> = experiment
        .figures
        .iter()
        .filter(|f| {
            matches!(f.kind, FigureKind::AccuracyMap | FigureKind::MazePath)
                || (matches!(f.kind, FigureKind::CpgTrace | FigureKind::GaitPattern)
                    && !figures.contains_key(match f.kind {
                        FigureKind::CpgTrace => "cpg_trace",
                        _ => "gait_pattern",
                    }))
        })
        .map(|f| json!(format!("{:?}", f.kind)))
        .collect();

    let summary = json!({
        "experiment": experiment.name,
        "fingerprint": fingerprint,
        "seed": plan.seed,
        "overrides": overrides,
        "spec": experiment,
        "trials": records.len(),
        "failed": total_failed,
        "stops": stops,
        "studies": studies_json,
        "figures": figures,
        "figures_not_drawn_here": not_here,
    });
    let mut text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    text.push('\n');
    write_atomic(&out_dir.join(SUMMARY_FILE), text.as_bytes())?;
    files.push(SUMMARY_FILE.to_string());
    Ok(files)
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

/// Legs of the CPG-output figure: front left, as in the paper's figure.
const TRACE_LEG: usize = 0;
/// Cycles the controller figures span.
const FIGURE_CYCLES: f64 = 2.0;
/// Samples per cycle of the controller figures.
const SAMPLES_PER_CYCLE: f64 = 200.0;

/// One gait's representative parameters for the controller figures.
struct Representative {
    label: String,
    study: String,
    params: crate::cpg::CpgParams,
    display: std::collections::BTreeMap<String, f64>,
}

/// The trial whose parameters stand for a study in the controller figures: per repeat the
/// best trial by the first objective, then the repeat whose best is the median of those
/// (lower median): a typical learned gait, not the luckiest one. With `fastest` also the
/// best trial over all repeats (the discovery figure shows the fastest discovered gait).
fn representative_trials<'a>(
    trials: &[&'a TrialRecord],
    repeats: usize,
    sense: Sense,
    fastest: bool,
) -> Vec<(&'static str, &'a TrialRecord)> {
    let better = |a: &TrialRecord, b: &TrialRecord| match sense {
        Sense::Maximize => a.objectives[0] > b.objectives[0],
        Sense::Minimize => a.objectives[0] < b.objectives[0],
    };
    let mut bests: Vec<&TrialRecord> = by_repeat(trials, repeats)
        .into_iter()
        .filter_map(|rs| {
            rs.into_iter()
                .filter(|r| r.is_ok() && r.objectives.first().is_some_and(|v| v.is_finite()))
                .fold(None::<&TrialRecord>, |best, r| match best {
                    Some(b) if !better(r, b) => Some(b),
                    _ => Some(r),
                })
        })
        .collect();
    if bests.is_empty() {
        return Vec::new();
    }
    // Worst to best, ties by repeat: deterministic.
    bests.sort_by(|a, b| {
        let order = a.objectives[0].total_cmp(&b.objectives[0]);
        let order = if sense == Sense::Maximize {
            order
        } else {
            order.reverse()
        };
        order.then(a.repeat.cmp(&b.repeat))
    });
    let mut out = vec![("median repeat's best", bests[(bests.len() - 1) / 2])];
    if fastest && bests.len() > 1 {
        out.push(("best of all repeats", bests[bests.len() - 1]));
    }
    out
}

/// Representative parameters of every main study with the built-in hexapod, in plan order.
fn representatives(
    experiment: &Experiment,
    plan: &Plan,
    records: &[TrialRecord],
) -> Vec<Representative> {
    let crate::spec::EvaluatorSpec::Hexapod(robot) = &experiment.evaluator else {
        return Vec::new();
    };
    let Some(sense) = experiment.objectives.first().map(|o| o.sense) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for study in plan.studies.iter().filter(|s| s.role == StudyRole::Main) {
        let Some(gait) = experiment.gaits.get(study.gait) else {
            continue;
        };
        let free = matches!(gait, crate::spec::Gait::Free { .. });
        let Ok(evaluator) = crate::sim::HexapodEvaluator::new(
            robot,
            gait,
            experiment.trial_seconds,
            &experiment.params,
            experiment.context.as_ref(),
        ) else {
            continue;
        };
        let rs: Vec<&TrialRecord> = records.iter().filter(|r| r.study == study.name).collect();
        for (which, record) in representative_trials(&rs, study.seeds.len(), sense, free) {
            let input = crate::eval::TrialInput {
                trial: record.trial,
                params: record.params.clone(),
                context: record.context.clone(),
            };
            let Ok(params) = evaluator.cpg_params(&input) else {
                continue;
            };
            if !(params.freq.is_finite() && params.freq.abs() > 1e-9) {
                continue;
            }
            out.push(Representative {
                label: if free {
                    format!(
                        "{} gait, {which}: {} {:.2}",
                        gait.name(),
                        experiment.objectives[0].text,
                        record.objectives[0]
                    )
                } else {
                    gait.name().to_string()
                },
                study: study.name.clone(),
                params,
                display: record.params.clone(),
            });
        }
    }
    out
}

/// The CPG trace of `params` over [`FIGURE_CYCLES`] cycles after the warm-up, and its period.
fn controller_trace(params: &crate::cpg::CpgParams) -> (f64, Vec<crate::cpg::TraceSample>) {
    let period = std::f64::consts::TAU / params.freq.abs();
    let samples = crate::cpg::trace(
        params,
        &crate::sim::trial::cpg_config(),
        FIGURE_CYCLES * period,
        period / SAMPLES_PER_CYCLE,
    );
    (period, samples)
}

fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

/// Cycle fraction (0..1, from the trace's start) of each leg's first lift-off; `None` for a
/// leg that never swings.
fn lift_offs(samples: &[crate::cpg::TraceSample], period: f64) -> Vec<Option<f64>> {
    (0..crate::cpg::LEGS)
        .map(|leg| {
            samples
                .windows(2)
                .find(|w| w[0].stance[leg] && !w[1].stance[leg])
                .map(|w| round6((w[1].t / period).rem_euclid(1.0)))
        })
        .collect()
}

/// `cpg_trace` and `gait_pattern`: the controller figures, drawn from [`crate::cpg::trace`] at
/// each main study's representative parameters ([`representative_trials`]).
fn controller_figures(
    out_dir: &Path,
    experiment: &Experiment,
    plan: &Plan,
    records: &[TrialRecord],
    figures: &mut serde_json::Map<String, Value>,
    files: &mut Vec<String>,
) -> Result<(), RunError> {
    let wants = |kind: FigureKind| experiment.figures.iter().any(|f| f.kind == kind);
    if !wants(FigureKind::CpgTrace) && !wants(FigureKind::GaitPattern) {
        return Ok(());
    }
    let reps = representatives(experiment, plan, records);
    let Some(first) = reps.first() else {
        return Ok(());
    };
    let config = crate::sim::trial::cpg_config();
    if wants(FigureKind::CpgTrace) {
        let (period, samples) = controller_trace(&first.params);
        let leg_name = crate::spec::LEG_NAMES[TRACE_LEG];
        let mut csv = "t,vertical,horizontal\n".to_string();
        for s in &samples {
            let c = s.commands[TRACE_LEG];
            csv.push_str(&format!(
                "{},{},{}\n",
                round6(s.t),
                round6(c.vertical),
                round6(c.horizontal)
            ));
        }
        let figure = Figure::CpgTrace(report::CpgTrace {
            title: format!(
                "CPG output, {leg_name} leg, {} at {:.2} Hz",
                first.label,
                first.params.freq / std::f64::consts::TAU
            ),
            x_label: "time (s)".into(),
            y_label: "motor command (fraction of travel)".into(),
            t: samples.iter().map(|s| s.t).collect(),
            vertical: samples
                .iter()
                .map(|s| s.commands[TRACE_LEG].vertical)
                .collect(),
            horizontal: samples
                .iter()
                .map(|s| s.commands[TRACE_LEG].horizontal)
                .collect(),
        });
        svg(out_dir, "cpg_trace.svg", &figure, files)?;
        write_atomic(&out_dir.join("cpg_trace.csv"), csv.as_bytes())?;
        files.push("cpg_trace.csv".to_string());
        figures.insert(
            "cpg_trace".into(),
            json!({
                "study": first.study,
                "leg": leg_name,
                "params": first.display,
                "duty": round6(crate::cpg::gait_duty(&first.params.leg_phases, config.duty)),
                "period_s": round6(period),
                "samples": samples.len(),
            }),
        );
    }
    if wants(FigureKind::GaitPattern) {
        let mut panels = Vec::new();
        let mut panels_json = Vec::new();
        let mut csv = "gait,cycle,leg,stance\n".to_string();
        for rep in &reps {
            let (period, samples) = controller_trace(&rep.params);
            let t: Vec<f64> = samples.iter().map(|s| s.t / period).collect();
            let stance: Vec<Vec<bool>> = (0..crate::cpg::LEGS)
                .map(|leg| samples.iter().map(|s| s.stance[leg]).collect())
                .collect();
            for (leg, row) in stance.iter().enumerate() {
                for (x, down) in t.iter().zip(row) {
                    csv.push_str(&format!(
                        "{},{},{},{}\n",
                        rep.label.replace(',', ";"),
                        round6(*x),
                        crate::spec::LEG_NAMES[leg],
                        u8::from(*down)
                    ));
                }
            }
            panels_json.push(json!({
                "gait": rep.label,
                "study": rep.study,
                "params": rep.display,
                "duty": round6(crate::cpg::gait_duty(&rep.params.leg_phases, config.duty)),
                "lift_off_cycle": lift_offs(&samples, period),
            }));
            panels.push(report::GaitPattern {
                title: rep.label.clone(),
                x_label: "gait cycle".into(),
                legs: crate::spec::LEG_NAMES
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
                t,
                stance,
            });
        }
        let figure = if panels.len() == 1 {
            let mut one = panels.remove(0);
            one.title = format!("Gait pattern: {}", one.title);
            Figure::GaitPattern(one)
        } else {
            Figure::GaitPatterns(report::GaitPatterns {
                title: "Gait patterns".into(),
                panels,
            })
        };
        svg(out_dir, "gait_pattern.svg", &figure, files)?;
        write_atomic(&out_dir.join("gait_pattern.csv"), csv.as_bytes())?;
        files.push("gait_pattern.csv".to_string());
        figures.insert("gait_pattern".into(), json!({"panels": panels_json}));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policy_is_drawn_against_a_monotonic_context_dimension() {
        let slopes: Vec<Vec<f64>> = [0.0, 5.0, 10.0].iter().map(|&s| vec![s]).collect();
        assert_eq!(context_axis(&slopes), Some(0));
        // Polar test points from -90 to 90 degrees: x rises then falls, y rises.
        let polar: Vec<Vec<f64>> = [-90.0f64, -45.0, 0.0, 45.0, 90.0]
            .iter()
            .map(|a| vec![40.0 * a.to_radians().cos(), 40.0 * a.to_radians().sin()])
            .collect();
        assert_eq!(context_axis(&polar), Some(1));
        let scattered = vec![vec![0.0, 1.0], vec![1.0, 0.0], vec![0.5, 2.0]];
        assert_eq!(context_axis(&scattered), None);
    }

    #[test]
    fn quantiles_and_fronts() {
        let b = band(&[1.0, 2.0, 3.0, 4.0, 5.0], Stat::Median, 0.5).unwrap();
        assert_eq!((b.stat, b.lo, b.hi, b.n), (3.0, 2.0, 4.0, 5));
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
