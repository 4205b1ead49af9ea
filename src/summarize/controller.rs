//! `cpg_trace` and `gait_pattern` (built-in hexapod): the controller figures, computed from
//! `cpg::trace` with the hexapod's CPG settings over two cycles after the warm-up, at each
//! main study's representative parameters: the best trial (first objective) of the repeat
//! whose best is the median over repeats — a typical learned gait, not the luckiest one.
//! A free gait (gait discovery) also shows the best trial over all repeats. `cpg_trace`
//! is the first main study's front-left leg (vertical and horizontal command);
//! `gait_pattern` one stance/swing panel per representative, time in gait cycles.
//! `summary.json` keeps their parameters, duty and lift-off phases (CSV: the samples).

use super::data::{CpgTraceData, FigureData, GaitPanelData, GaitPatternData};
use super::{by_repeat, FigureFiles, Input, Role, StudyFigure};
use crate::report::{self, csv_field, Figure};
use crate::spec::{FigureKind, Sense};
use crate::trials::TrialRecord;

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
fn representatives(input: &Input) -> Vec<Representative> {
    let experiment = input.experiment;
    let crate::spec::EvaluatorSpec::Hexapod(robot) = &experiment.evaluator else {
        return Vec::new();
    };
    let Some(sense) = experiment.objectives.first().map(|o| o.sense) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for study in input.studies.iter().filter(|s| s.role == Role::Main) {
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
        let rs = input.of_study(&study.name);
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

/// The controller figures asked for, at the representatives' parameters.
pub fn figures(input: &Input) -> Vec<StudyFigure> {
    let wants = |kind: FigureKind| input.experiment.figures.iter().any(|f| f.kind == kind);
    if !wants(FigureKind::CpgTrace) && !wants(FigureKind::GaitPattern) {
        return Vec::new();
    }
    let reps = representatives(input);
    let Some(first) = reps.first() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    if wants(FigureKind::CpgTrace) {
        out.push(cpg_trace(first));
    }
    if wants(FigureKind::GaitPattern) {
        out.push(gait_pattern(&reps));
    }
    out
}

/// The first representative's front-left leg commands.
fn cpg_trace(first: &Representative) -> StudyFigure {
    let config = crate::sim::trial::cpg_config();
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
    StudyFigure {
        kind: "cpg_trace",
        data: FigureData::CpgTrace(CpgTraceData {
            study: first.study.clone(),
            leg: leg_name,
            params: first.display.clone(),
            duty: round6(crate::cpg::gait_duty(&first.params.leg_phases, config.duty)),
            period_s: round6(period),
            samples: samples.len(),
        }),
        files: FigureFiles {
            svgs: vec![("cpg_trace.svg".to_string(), figure)],
            csv: ("cpg_trace.csv".to_string(), csv),
        },
    }
}

/// One stance/swing panel per representative.
fn gait_pattern(reps: &[Representative]) -> StudyFigure {
    let config = crate::sim::trial::cpg_config();
    let mut panels = Vec::new();
    let mut panels_data = Vec::new();
    let mut csv = "gait,cycle,leg,stance\n".to_string();
    for rep in reps {
        let (period, samples) = controller_trace(&rep.params);
        let t: Vec<f64> = samples.iter().map(|s| s.t / period).collect();
        let stance: Vec<Vec<bool>> = (0..crate::cpg::LEGS)
            .map(|leg| samples.iter().map(|s| s.stance[leg]).collect())
            .collect();
        for (leg, row) in stance.iter().enumerate() {
            for (x, down) in t.iter().zip(row) {
                csv.push_str(&format!(
                    "{},{},{},{}\n",
                    csv_field(&rep.label),
                    round6(*x),
                    crate::spec::LEG_NAMES[leg],
                    u8::from(*down)
                ));
            }
        }
        panels_data.push(GaitPanelData {
            gait: rep.label.clone(),
            study: rep.study.clone(),
            params: rep.display.clone(),
            duty: round6(crate::cpg::gait_duty(&rep.params.leg_phases, config.duty)),
            lift_off_cycle: lift_offs(&samples, period),
        });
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
    StudyFigure {
        kind: "gait_pattern",
        data: FigureData::GaitPattern(GaitPatternData {
            panels: panels_data,
        }),
        files: FigureFiles {
            svgs: vec![("gait_pattern.svg".to_string(), figure)],
            csv: ("gait_pattern.csv".to_string(), csv),
        },
    }
}
