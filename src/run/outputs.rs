//! The run's hand-over to [`crate::summarize`]: the plan and the stops as the summary's plain
//! input, then the summary and figure files written into the run folder.

use super::folder::SUMMARY_FILE;
use super::log::TrialRecord;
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
    let outputs = summarize::summarize(&input);
    summarize::write(out_dir, SUMMARY_FILE, &outputs).map_err(|e| match e {
        WriteError::Report(e) => RunError::Report(e),
        WriteError::File(e) => RunError::Log(e),
    })
}
