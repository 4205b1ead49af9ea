//! The run's hand-over to [`crate::summarize`], for every experiment kind: the plan and the
//! stops (or the maze stage's measurements) as the summary's plain input, then the summary
//! and figure files written into the run folder by the one writer, [`summarize::write()`].

use super::folder::SUMMARY_FILE;
use super::log::{TrialRecord, RUN_FILE, TRIALS_FILE};
use super::plan::{kind_name, Plan, StudyRole};
use super::{RunError, StudyStop};
use crate::spec::Experiment;
use crate::summarize::{self, Role, Stop, Study, WriteError};
use std::path::Path;

fn role(role: &StudyRole) -> Role {
    match role {
        StudyRole::Main => Role::Main,
        StudyRole::Policy { .. } => Role::Policy,
        StudyRole::Continued { .. } => Role::Continued,
        StudyRole::Compare { .. } => Role::Compare,
        StudyRole::RandomBaseline { main } => Role::RandomBaseline { main: *main },
    }
}

/// Writes summary.json and the figures (CSV, SVG); returns the file names written.
pub fn write_outputs(
    out_dir: &Path,
    experiment: &Experiment,
    plan: &Plan,
    records: &[TrialRecord],
    fingerprint: &str,
    overrides: &[String],
    stops: &[StudyStop],
) -> Result<Vec<String>, RunError> {
    let studies = plan
        .studies
        .iter()
        .map(|s| Study {
            name: s.name.clone(),
            role: role(&s.role),
            optimizer: kind_name(s.optimizer.kind),
            gait: s.gait,
            trials: s.trials,
            seeds: s.seeds.clone(),
        })
        .collect();
    let stops: Vec<Stop> = stops
        .iter()
        .map(|s| Stop {
            study: s.study.clone(),
            repeat: s.repeat,
            trial: s.trial,
            reason: s.reason.clone(),
        })
        .collect();
    let input = summarize::Input {
        experiment,
        seed: plan.seed,
        studies,
        records,
        fingerprint,
        overrides,
        stops: &stops,
    };
    write(out_dir, &summarize::summarize(&input))
}

/// Writes a maze run's summary.json and figures (CSV, SVG); returns the summary.
pub fn write_maze_outputs(
    out_dir: &Path,
    input: &summarize::maze::Input,
) -> Result<summarize::maze::Summary, RunError> {
    let outputs = summarize::maze::summarize(input, &[RUN_FILE, TRIALS_FILE], SUMMARY_FILE)?;
    write(out_dir, &outputs)?;
    Ok(outputs.summary)
}

fn write<S: serde::Serialize>(
    out_dir: &Path,
    outputs: &summarize::Outputs<S>,
) -> Result<Vec<String>, RunError> {
    summarize::write(out_dir, SUMMARY_FILE, outputs).map_err(|e| match e {
        WriteError::Report(e) => RunError::Report(e),
        WriteError::File(e) => RunError::Log(e),
    })
}
