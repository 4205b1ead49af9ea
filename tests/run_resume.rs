//! Resume: a run cut short at any point (including a torn last line) and rerun ends with the
//! same log as an uninterrupted run, except `seconds`; a different spec's log is refused.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod run_support;

use flik::run::{run_file_with, RunError, RunOptions};
use run_support::*;
use std::path::Path;

fn options(out: &Path, jobs: usize) -> RunOptions {
    RunOptions {
        out: Some(out.to_path_buf()),
        jobs,
        quiet: true,
        ..RunOptions::default()
    }
}

/// Runs `spec` once uninterrupted, then for each cut point: a fresh folder holding the
/// run.json and the first `cut` bytes of the log, rerun, compare.
fn check_resume(spec: &flik::spec::Spec, spec_path: &Path, cuts_per_line: &[f64]) {
    let reference = tempfile::tempdir().unwrap();
    run_file_with(spec, spec_path, &options(reference.path(), 1), &factories()).unwrap();
    let log = read(&reference.path().join("trials.jsonl"));
    let meta = read(&reference.path().join("run.json"));
    let line_ends: Vec<usize> = log.match_indices('\n').map(|(i, _)| i + 1).collect();
    let total_lines = line_ends.len();
    for fraction in cuts_per_line {
        // A cut at a fractional line: whole lines, then part of the next (a torn write).
        let whole = (fraction * total_lines as f64).floor() as usize;
        let start = if whole == 0 { 0 } else { line_ends[whole - 1] };
        let end = line_ends.get(whole).copied().unwrap_or(log.len());
        let torn = ((end - start) as f64 * fraction.fract()) as usize;
        let cut = start + torn;
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("run.json"), &meta).unwrap();
        std::fs::write(dir.path().join("trials.jsonl"), &log[..cut]).unwrap();
        let report = run_file_with(spec, spec_path, &options(dir.path(), 1), &factories()).unwrap();
        assert_eq!(
            report.experiments[0].new_trials,
            total_lines - whole,
            "cut {fraction}"
        );
        let resumed = read(&dir.path().join("trials.jsonl"));
        assert_eq!(
            without_seconds(&resumed),
            without_seconds(&log),
            "cut {fraction}"
        );
        assert_eq!(
            read(&dir.path().join("summary.json")),
            read(&reference.path().join("summary.json")),
            "cut {fraction}"
        );
    }
}

#[test]
fn resume_after_truncation_matches_an_uninterrupted_run() {
    let spec = spec_of(branin(2, 5));
    check_resume(
        &spec,
        Path::new("x.flik"),
        &[0.0, 0.1, 0.25, 0.5, 0.55, 0.8, 0.999],
    );
}

#[test]
fn resume_of_a_contextual_run_with_policy_and_compare_studies() {
    let spec = spec_of(contextual("python3 smooth.py", 2, 4));
    let spec_path = evaluators_dir().join("ctx.flik");
    check_resume(&spec, &spec_path, &[0.3, 0.45, 0.75]);
    let dir = tempfile::tempdir().unwrap();
    run_file_with(&spec, &spec_path, &options(dir.path(), 2), &factories()).unwrap();
    let log = read(&dir.path().join("trials.jsonl"));
    let studies: std::collections::BTreeSet<String> = log
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["study"]
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect();
    let expected: std::collections::BTreeSet<String> = [
        "ctx",
        "ctx/policy",
        "cbo@slope=12",
        "bo@slope=12",
        "ctx/random",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    assert_eq!(studies, expected);
    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.path().join("summary.json"))).unwrap();
    let generalisation = &summary["figures"]["context_generalisation"]["series"][0]["points"];
    assert_eq!(generalisation.as_array().unwrap().len(), 3);
    let compare = summary["figures"]["compare_curve"]["series"]
        .as_array()
        .unwrap();
    assert_eq!(compare.len(), 2);
    // Policy trials are at the test contexts; the compare studies at slope 12.
    for line in log.lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        let slope = r["context"]["slope"].as_f64().unwrap();
        match r["study"].as_str().unwrap() {
            "ctx/policy" => assert_eq!(
                slope,
                [0.0, 10.0, 20.0][r["trial"].as_u64().unwrap() as usize]
            ),
            "cbo@slope=12" | "bo@slope=12" => assert_eq!(slope, 12.0),
            _ => assert!([5.0, 10.0, 15.0].contains(&slope)),
        }
    }
}

/// With `--jobs 2` the live log is in completion order: units' records interleave. Any
/// interleaving of per-unit prefixes, torn at the end, resumes to the same final log.
#[test]
fn resume_from_an_interleaved_log_of_a_parallel_run() {
    let spec = spec_of(zdt1_sweep(2, 4));
    let reference = tempfile::tempdir().unwrap();
    run_file_with(
        &spec,
        Path::new("x.flik"),
        &options(reference.path(), 2),
        &factories(),
    )
    .unwrap();
    let log = read(&reference.path().join("trials.jsonl"));
    let lines: Vec<&str> = log.lines().collect();
    // 8 units (2 studies + 2 baselines, 2 repeats) of 4 trials: keep 0..=3 of each, round-robin.
    let units: Vec<&[&str]> = lines.chunks(4).collect();
    let mut interleaved = String::new();
    for trial in 0..4 {
        for (u, unit) in units.iter().enumerate() {
            if trial < u % 4 {
                interleaved.push_str(unit[trial]);
                interleaved.push('\n');
            }
        }
    }
    interleaved.push_str(&units[7][3][..20]);
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        reference.path().join("run.json"),
        dir.path().join("run.json"),
    )
    .unwrap();
    std::fs::write(dir.path().join("trials.jsonl"), interleaved).unwrap();
    run_file_with(
        &spec,
        Path::new("x.flik"),
        &options(dir.path(), 2),
        &factories(),
    )
    .unwrap();
    assert_eq!(
        without_seconds(&read(&dir.path().join("trials.jsonl"))),
        without_seconds(&log)
    );
}

#[test]
fn a_different_spec_is_refused_unless_fresh() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_of(branin(1, 3));
    run_file_with(
        &spec,
        Path::new("x.flik"),
        &options(dir.path(), 1),
        &factories(),
    )
    .unwrap();
    // Same spec: nothing left to do.
    let again = run_file_with(
        &spec,
        Path::new("x.flik"),
        &options(dir.path(), 1),
        &factories(),
    )
    .unwrap();
    assert_eq!(again.experiments[0].new_trials, 0);
    let other = spec_of(branin(1, 4));
    let refused = run_file_with(
        &other,
        Path::new("x.flik"),
        &options(dir.path(), 1),
        &factories(),
    );
    match refused {
        Err(e @ RunError::ResumeRefused { .. }) => {
            assert!(e
                .to_string()
                .contains("holds a run of a different spec; use --fresh"));
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let mut overrides = options(dir.path(), 1);
    overrides.overrides_text = vec!["repeat=1".into()];
    assert!(matches!(
        run_file_with(&spec, Path::new("x.flik"), &overrides, &factories()),
        Err(RunError::ResumeRefused { .. })
    ));
    let mut fresh = options(dir.path(), 1);
    fresh.fresh = true;
    let report = run_file_with(&other, Path::new("x.flik"), &fresh, &factories()).unwrap();
    assert_eq!(report.experiments[0].new_trials, 8);
}

/// The same with the real optimizers (BO, cBO with policy and compare studies): a resumed
/// run that only re-tells its log proposes what the uninterrupted run proposed.
#[test]
fn resume_with_the_real_optimizers() {
    let mut experiment = contextual("python3 smooth.py", 1, 6);
    experiment.optimizer.init = 3;
    experiment.optimizer.candidates = 200;
    let spec = spec_of(experiment);
    let spec_path = evaluators_dir().join("ctx.flik");
    let reference = tempfile::tempdir().unwrap();
    let real = |out: &Path| {
        flik::run::run_file(&spec, &spec_path, &options(out, 1)).unwrap();
    };
    real(reference.path());
    let log = read(&reference.path().join("trials.jsonl"));
    let lines: Vec<&str> = log.lines().collect();
    // Cut inside training, inside the policy, inside the continued cBO, inside the BO.
    for keep in [4, 7, 11, 17] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(
            reference.path().join("run.json"),
            dir.path().join("run.json"),
        )
        .unwrap();
        let mut text: String = lines[..keep].iter().map(|l| format!("{l}\n")).collect();
        text.push_str(&lines[keep][..10]);
        std::fs::write(dir.path().join("trials.jsonl"), text).unwrap();
        real(dir.path());
        assert_eq!(
            without_seconds(&read(&dir.path().join("trials.jsonl"))),
            without_seconds(&log),
            "keep {keep}"
        );
    }
}
