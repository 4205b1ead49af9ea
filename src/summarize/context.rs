//! `context_generalisation` (cBO with test contexts): per trained policy and test context,
//! the statistic and band over repeats of the policy's first objective.

use super::data::{BandData, ContextData, ContextPoint, ContextSeries, FigureData};
use super::{
    csv_num, file_safe, settings, stat_name, FigureFiles, Input, Role, Settings, StudyFigure,
};
use crate::report::stats::{band, Band};
use crate::report::{self, csv_field, Figure};
use crate::spec::{ContextSpec, Experiment, FigureKind};
use crate::trials::TrialRecord;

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

/// `None` without a trained policy.
pub fn context_generalisation(input: &Input) -> Option<StudyFigure> {
    let policies = input.names_where(|r| r == Role::Policy);
    if policies.is_empty() {
        return None;
    }
    let experiment = input.experiment;
    let settings = settings(experiment, FigureKind::ContextGeneralisation);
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
    let mut svgs = Vec::new();
    for name in &policies {
        let rs = input.of_study(name);
        let points = policy_points(name, &rs, &tests, &settings, &mut csv);
        series.push(ContextSeries {
            study: name.to_string(),
            points,
        });
        let file = if policies.len() == 1 {
            "context_generalisation.svg".to_string()
        } else {
            format!("context_generalisation-{}.svg", file_safe(name))
        };
        svgs.push((
            file,
            policy_figure(experiment, name, &rs, &tests, &settings),
        ));
    }
    Some(StudyFigure {
        kind: "context_generalisation",
        data: FigureData::Context(ContextData {
            stat: stat_name(settings.stat),
            band: settings.coverage,
            dims,
            y: experiment.objectives.first().map(|o| o.text.clone()),
            series,
        }),
        files: FigureFiles {
            svgs,
            csv: ("context_generalisation.csv".to_string(), csv),
        },
    })
}

/// The ok first-objective values of the policy's trial `t` (test context `t`), over repeats.
fn values_at(rs: &[&TrialRecord], t: usize) -> Vec<f64> {
    rs.iter()
        .filter(|r| r.trial == t && r.is_ok())
        .map(|r| r.objectives[0])
        .collect()
}

/// Per test context: the JSON point; the CSV rows go to `csv`.
fn policy_points(
    name: &str,
    rs: &[&TrialRecord],
    tests: &[Vec<f64>],
    settings: &Settings,
    csv: &mut String,
) -> Vec<ContextPoint> {
    let mut points = Vec::new();
    for (t, context) in tests.iter().enumerate() {
        let failed = rs.iter().filter(|r| r.trial == t && !r.is_ok()).count();
        let b = band(&values_at(rs, t), settings.stat, settings.coverage);
        let ctx: Vec<String> = context.iter().map(|v| csv_num(*v)).collect();
        match &b {
            Some(b) => csv.push_str(&format!(
                "{},{},{},{},{},{},{failed}\n",
                csv_field(name),
                ctx.join(","),
                csv_num(b.stat),
                csv_num(b.lo),
                csv_num(b.hi),
                b.n
            )),
            None => csv.push_str(&format!(
                "{},{},,,,0,{failed}\n",
                csv_field(name),
                ctx.join(",")
            )),
        }
        points.push(ContextPoint {
            context: context.clone(),
            value: b.as_ref().map(BandData::from),
            failed,
        });
    }
    points
}

/// Where the training contexts sit on the figure's x axis.
fn train_x(context: Option<&ContextSpec>, tests: &[Vec<f64>], axis: Option<usize>) -> Vec<f64> {
    match axis {
        Some(j) => context
            .iter()
            .flat_map(|c| c.train.iter().filter_map(|p| p.get(j).copied()))
            .collect(),
        // On the index axis, the test contexts that are training contexts.
        None => tests
            .iter()
            .enumerate()
            .filter(|(_, c)| context.iter().any(|ctx| ctx.train.iter().any(|p| p == *c)))
            .map(|(t, _)| (t + 1) as f64)
            .collect(),
    }
}

fn policy_figure(
    experiment: &Experiment,
    name: &str,
    rs: &[&TrialRecord],
    tests: &[Vec<f64>],
    settings: &Settings,
) -> Figure {
    let bands: Vec<Option<Band>> = (0..tests.len())
        .map(|t| band(&values_at(rs, t), settings.stat, settings.coverage))
        .collect();
    let edge = |f: fn(&Band) -> f64| -> Vec<f64> {
        bands
            .iter()
            .map(|b| b.as_ref().map_or(f64::NAN, f))
            .collect()
    };
    let axis = context_axis(tests);
    let context = experiment.context.as_ref();
    let dim = context.and_then(|c| axis.and_then(|j| c.dims.get(j)));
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
    Figure::ContextCurve(report::ContextCurve {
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
        center: edge(|b| b.stat),
        lo: edge(|b| b.lo),
        hi: edge(|b| b.hi),
        train_x: train_x(context, tests, axis),
    })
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
}
