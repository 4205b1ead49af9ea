//! `learning_curve` and `compare_curve`: per study, per trial, the statistic and band over
//! repeats of the best-so-far value (several objectives: the hypervolume so far).

use super::data::{CurveData, CurvePoint, CurveSeriesData, FigureData};
use super::{
    by_repeat, csv_num, file_safe, hypervolume, ok_min, ranges, settings, stat_name, to_min,
    FigureFiles, Input, Role, Settings, StudyFigure,
};
use crate::report::stats::{band, Band};
use crate::report::{self, csv_field, CurveSeries, Figure};
use crate::spec::{FigureKind, Sense};
use crate::trials::TrialRecord;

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
    settings: &Settings,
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

/// Legend text of a study's curve.
fn series_label(input: &Input, index: usize) -> String {
    let study = &input.studies[index];
    let mains = input.names_where(|r| r == Role::Main).len();
    let at = study.name.rsplit('@').next().unwrap_or_default();
    match study.role {
        Role::RandomBaseline { .. } if mains == 1 => "random search".to_string(),
        Role::RandomBaseline { main } => {
            format!("{} (random search)", input.studies[main].name)
        }
        Role::Continued => format!("cBO trained, continued at {at}"),
        Role::Compare => format!("{} from scratch at {at}", study.optimizer.to_uppercase()),
        _ => study.name.clone(),
    }
}

/// The curves of `names`: their JSON series and drawn series; the CSV rows go to `csv`.
fn curves_of(
    input: &Input,
    names: &[&str],
    settings: &Settings,
    csv: &mut String,
) -> (Vec<CurveSeriesData>, Vec<CurveSeries>) {
    let senses = input.senses();
    let mut out = Vec::new();
    let mut drawn = Vec::new();
    for name in names {
        let Some(index) = input.study_index(name) else {
            continue;
        };
        let study = &input.studies[index];
        let rs = input.of_study(name);
        let study_ranges = ranges(&ok_min(&rs, &senses));
        let length = study.trials;
        let curves: Vec<Vec<Option<f64>>> = by_repeat(&rs, study.seeds.len())
            .iter()
            .map(|t| progress_curve(t, length, &senses, &study_ranges))
            .collect();
        let points = curve_bands(&curves, length, settings);
        for (t, b) in &points {
            csv.push_str(&format!(
                "{},{t},{},{},{},{}\n",
                csv_field(name),
                csv_num(b.stat),
                csv_num(b.lo),
                csv_num(b.hi),
                b.n
            ));
        }
        drawn.push(CurveSeries {
            label: series_label(input, index),
            x: points.iter().map(|(t, _)| *t as f64).collect(),
            center: points.iter().map(|(_, b)| b.stat).collect(),
            lo: points.iter().map(|(_, b)| b.lo).collect(),
            hi: points.iter().map(|(_, b)| b.hi).collect(),
        });
        let points = points
            .iter()
            .map(|(t, b)| CurvePoint {
                trial: *t,
                stat: b.stat,
                lo: b.lo,
                hi: b.hi,
                n: b.n,
            })
            .collect();
        out.push(CurveSeriesData {
            study: name.to_string(),
            optimizer: study.optimizer,
            points,
        });
    }
    (out, drawn)
}

/// What the curves' y axis shows.
fn y_label(input: &Input) -> String {
    if input.experiment.objectives.len() > 1 {
        "hypervolume (normalised)".to_string()
    } else {
        format!(
            "best {}",
            input
                .experiment
                .objectives
                .first()
                .map_or("", |o| o.text.as_str())
        )
    }
}

fn curves_figure(
    title: String,
    x_label: &str,
    y_label: &str,
    settings: &Settings,
    series: Vec<CurveSeries>,
) -> Figure {
    Figure::LearningCurves(report::LearningCurves {
        title,
        x_label: x_label.into(),
        y_label: format!(
            "{y_label} ({}, {:.0}% band)",
            stat_name(settings.stat),
            settings.coverage * 100.0
        ),
        series,
    })
}

/// Learning curves: main studies and their baselines. Several main studies: all on one
/// plot, and each beside its random search on its own.
pub fn learning_curve(input: &Input) -> StudyFigure {
    let settings = settings(input.experiment, FigureKind::LearningCurve);
    let names = input.names_where(|r| matches!(r, Role::Main | Role::RandomBaseline { .. }));
    let mut csv = "study,trial,stat,lo,hi,n\n".to_string();
    let (series, drawn) = curves_of(input, &names, &settings, &mut csv);
    let y = y_label(input);
    let name = &input.experiment.name;
    let curves = |title: String, series: Vec<CurveSeries>| {
        curves_figure(title, "trial", &y, &settings, series)
    };
    let role_of = |n: &str| input.study_index(n).map(|i| (i, input.studies[i].role));
    let mut svgs = Vec::new();
    if input.names_where(|r| r == Role::Main).len() > 1 {
        let pick = |keep: &dyn Fn(usize, Role) -> bool| -> Vec<CurveSeries> {
            drawn
                .iter()
                .zip(&names)
                .filter(|(_, n)| role_of(n).is_some_and(|(i, r)| keep(i, r)))
                .map(|(s, _)| s.clone())
                .collect()
        };
        let mains = pick(&|_, r| r == Role::Main);
        svgs.push((
            "learning_curve.svg".to_string(),
            curves(format!("{name}: learning curves"), mains),
        ));
        for (index, study) in input.studies.iter().enumerate() {
            if study.role != Role::Main {
                continue;
            }
            let mine = pick(&|i, r| match r {
                Role::Main => i == index,
                Role::RandomBaseline { main } => main == index,
                _ => false,
            });
            svgs.push((
                format!("learning_curve-{}.svg", file_safe(&study.name)),
                curves(format!("{}: learning curve", study.name), mine),
            ));
        }
    } else {
        svgs.push((
            "learning_curve.svg".to_string(),
            curves(format!("{name}: learning curves"), drawn),
        ));
    }
    StudyFigure {
        kind: "learning_curve",
        data: FigureData::Curves(CurveData {
            stat: stat_name(settings.stat),
            band: settings.coverage,
            x: "trial",
            y,
            series,
        }),
        files: FigureFiles {
            svgs,
            csv: ("learning_curve.csv".to_string(), csv),
        },
    }
}

/// cBO continued vs a fresh optimizer at each compare context; `None` without `compare`.
pub fn compare_curve(input: &Input) -> Option<StudyFigure> {
    let compared = input.names_where(|r| matches!(r, Role::Continued | Role::Compare));
    if compared.is_empty() {
        return None;
    }
    let settings = settings(input.experiment, FigureKind::CompareCurve);
    let mut csv = "study,trial,stat,lo,hi,n\n".to_string();
    let (series, drawn) = curves_of(input, &compared, &settings, &mut csv);
    let y = y_label(input);
    let x = "trial at the compare context";
    let figure = curves_figure(
        format!("{}: trained cBO vs from scratch", input.experiment.name),
        x,
        &y,
        &settings,
        drawn,
    );
    Some(StudyFigure {
        kind: "compare_curve",
        data: FigureData::Curves(CurveData {
            stat: stat_name(settings.stat),
            band: settings.coverage,
            x,
            y,
            series,
        }),
        files: FigureFiles {
            svgs: vec![("compare_curve.svg".to_string(), figure)],
            csv: ("compare_curve.csv".to_string(), csv),
        },
    })
}
