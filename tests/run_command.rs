//! The external evaluator (docs/evaluator-protocol.md) against small python3 scripts: a good
//! one and one that crashes, hangs, prints garbage, returns NaN, reports an error and omits a
//! metric.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod run_support;

use flik::eval::{CommandEvaluator, Evaluator, TrialFailure, TrialInput};
use flik::run::{run_file_with, RunOptions};
use flik::spec::{EvaluatorSpec, FailurePolicy};
use run_support::*;
use std::path::Path;

fn command_experiment(command: &str, trials: usize) -> flik::spec::Experiment {
    let mut experiment = branin(1, trials);
    experiment.name = "faults".into();
    experiment.evaluator = EvaluatorSpec::Command {
        command: command.into(),
    };
    experiment.figures.clear();
    experiment.timeout_seconds = 1.0;
    experiment
}

fn options(out: &Path) -> RunOptions {
    RunOptions {
        out: Some(out.to_path_buf()),
        jobs: 1,
        quiet: true,
        ..RunOptions::default()
    }
}

#[test]
fn every_fault_fails_its_trial_with_the_reason_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_of(command_experiment("python3 faulty.py", 8));
    let spec_path = evaluators_dir().join("faults.flik");
    let report = run_file_with(&spec, &spec_path, &options(dir.path()), &factories()).unwrap();
    let experiment = &report.experiments[0];
    assert_eq!(experiment.trials, 8);
    assert_eq!(experiment.failed, 6);
    assert_eq!(experiment.failed_by_study["faults"], 6);
    assert!(experiment.stops.is_empty());
    let log = read(&dir.path().join("trials.jsonl"));
    let records: Vec<serde_json::Value> = log
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let status: Vec<&str> = records
        .iter()
        .map(|r| r["status"].as_str().unwrap())
        .collect();
    assert_eq!(
        status,
        ["ok", "failed", "failed", "failed", "failed", "failed", "failed", "ok"]
    );
    let error = |t: usize| records[t]["error"].as_str().unwrap().to_string();
    assert!(
        error(1).contains("crashed") && error(1).contains("exit status: 3"),
        "{}",
        error(1)
    );
    assert!(error(1).contains("motor driver fault"), "{}", error(1));
    assert!(error(2).contains("timed out after 1 s"), "{}", error(2));
    assert!(
        error(3).contains("malformed") && error(3).contains("hello"),
        "{}",
        error(3)
    );
    assert!(error(4).contains("'y' is not finite"), "{}", error(4));
    assert!(
        error(5).contains("robot fell off the table"),
        "{}",
        error(5)
    );
    assert!(
        error(6).contains("did not report metric 'y'"),
        "{}",
        error(6)
    );
    // Failed trials carry no objective values; ok ones carry y = x1².
    assert_eq!(records[4]["objectives"], serde_json::json!([]));
    let x1 = records[7]["params"]["x1"].as_f64().unwrap();
    assert_eq!(records[7]["objectives"][0].as_f64().unwrap(), x1 * x1);
    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.path().join("summary.json"))).unwrap();
    assert_eq!(summary["failed"], 6);
}

#[test]
fn abort_stops_the_study_at_the_first_failure() {
    let dir = tempfile::tempdir().unwrap();
    let mut experiment = command_experiment("python3 faulty.py", 5);
    experiment.on_failure = FailurePolicy::Abort;
    let spec = spec_of(experiment);
    let spec_path = evaluators_dir().join("faults.flik");
    let report = run_file_with(&spec, &spec_path, &options(dir.path()), &factories()).unwrap();
    let experiment = &report.experiments[0];
    assert_eq!(experiment.trials, 2);
    assert_eq!(experiment.failed, 1);
    assert_eq!(experiment.stops.len(), 1);
    assert_eq!(experiment.stops[0].trial, 1);
    assert!(
        experiment.stops[0].reason.contains("abort"),
        "{:?}",
        experiment.stops
    );
    // Resuming an aborted study changes nothing.
    let again = run_file_with(&spec, &spec_path, &options(dir.path()), &factories()).unwrap();
    assert_eq!(again.experiments[0].new_trials, 0);
    assert_eq!(again.experiments[0].stops, experiment.stops);
}

#[test]
fn the_command_runs_in_the_spec_folder_and_restarts_after_a_crash() {
    let dir = evaluators_dir();
    let mut evaluator = CommandEvaluator::new("python3 faulty.py", &dir, 5.0);
    let input = |trial: usize| TrialInput {
        trial,
        params: [("x1".to_string(), 3.0)].into_iter().collect(),
        context: Default::default(),
    };
    assert_eq!(evaluator.evaluate(&input(0)).unwrap().metrics["y"], 9.0);
    assert!(matches!(
        evaluator.evaluate(&input(1)),
        Err(TrialFailure::Crashed(_))
    ));
    assert_eq!(evaluator.evaluate(&input(7)).unwrap().metrics["y"], 9.0);
    let mut missing = CommandEvaluator::new("exec ./no-such-evaluator", &dir, 5.0);
    assert!(matches!(
        missing.evaluate(&input(0)),
        Err(TrialFailure::Crashed(_))
    ));
}

#[test]
fn a_reply_over_the_limit_fails_its_trial_and_the_run_goes_on() {
    assert_eq!(flik::eval::command::MAX_REPLY_BYTES, 1 << 20);
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_of(command_experiment("python3 huge.py", 4));
    let spec_path = evaluators_dir().join("huge.flik");
    let report = run_file_with(&spec, &spec_path, &options(dir.path()), &factories()).unwrap();
    assert_eq!(report.experiments[0].trials, 4);
    assert_eq!(report.experiments[0].failed, 1);
    let records = records_of(dir.path());
    let status: Vec<&str> = records
        .iter()
        .map(|r| r["status"].as_str().unwrap())
        .collect();
    assert_eq!(status, ["ok", "failed", "ok", "ok"]);
    let error = records[1]["error"].as_str().unwrap();
    assert!(error.contains("reply too long"), "{error}");
}

#[test]
fn a_reply_is_too_long_as_soon_as_it_passes_the_limit() {
    // Trial 1's reply passes 1 MiB and then stalls, unfinished, for longer than the
    // trial's timeout: it is failed as too long, not left to time out.
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_of(command_experiment("python3 huge.py stall", 3));
    let spec_path = evaluators_dir().join("huge.flik");
    let report = run_file_with(&spec, &spec_path, &options(dir.path()), &factories()).unwrap();
    assert_eq!(report.experiments[0].failed, 1);
    let records = records_of(dir.path());
    let error = records[1]["error"].as_str().unwrap();
    assert!(error.contains("reply too long"), "{error}");
    assert_eq!(records[2]["status"], "ok");
}

fn records_of(dir: &Path) -> Vec<serde_json::Value> {
    read(&dir.join("trials.jsonl"))
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn a_repeated_reply_that_echoes_its_trial_is_not_the_next_trials_answer() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_of(command_experiment("python3 chatty.py twice", 6));
    let spec_path = evaluators_dir().join("chatty.flik");
    let report = run_file_with(&spec, &spec_path, &options(dir.path()), &factories()).unwrap();
    assert_eq!(report.experiments[0].failed, 0);
    for record in records_of(dir.path()) {
        let x = record["params"]["x1"].as_f64().unwrap();
        let y = record["metrics"]["y"].as_f64().unwrap();
        assert_eq!(y, x * x, "trial {} took another's answer", record["trial"]);
    }
}

#[test]
fn an_evaluator_that_never_reads_fails_its_trials_instead_of_blocking_the_run() {
    // It prints answers without reading stdin. Its first requests fit in the pipe's buffer
    // (so flik cannot tell them from read ones); once the buffer is full a request cannot be
    // written, and that trial fails instead of blocking the run on the write.
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_of(command_experiment("python3 chatty.py noread", 1200));
    let spec_path = evaluators_dir().join("chatty.flik");
    let report = run_file_with(&spec, &spec_path, &options(dir.path()), &factories()).unwrap();
    assert_eq!(report.experiments[0].trials, 1200);
    assert!(report.experiments[0].failed >= 1);
    for record in records_of(dir.path()) {
        if let Some(error) = record["error"].as_str() {
            assert!(
                error.contains("before the evaluator read the request"),
                "{error}"
            );
        }
    }
}
