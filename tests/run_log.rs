//! The trial log's shape and determinism: keys and order, summary, `--jobs` independence.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod run_support;

use flik::run::{run_file_with, RunOptions};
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

#[test]
fn trials_jsonl_has_the_documented_keys_in_canonical_order() {
    let dir = tempfile::tempdir().unwrap();
    let spec = spec_of(branin(2, 4));
    let report = run_file_with(
        &spec,
        Path::new("x.flik"),
        &options(dir.path(), 1),
        &factories(),
    )
    .unwrap();
    let experiment = &report.experiments[0];
    // 2 repeats of branin + 2 repeats of its random baseline, 4 trials each.
    assert_eq!(experiment.trials, 16);
    assert_eq!(experiment.new_trials, 16);
    assert_eq!(experiment.failed, 0);
    let log = read(&dir.path().join("trials.jsonl"));
    let mut keys_seen = Vec::new();
    let mut order = Vec::new();
    for line in log.lines() {
        let value: serde_json::Value = serde_json::from_str(line).unwrap();
        let object = value.as_object().unwrap();
        keys_seen.push(object.keys().cloned().collect::<Vec<_>>().join(","));
        order.push((
            value["study"].as_str().unwrap().to_string(),
            value["repeat"].as_u64().unwrap(),
            value["trial"].as_u64().unwrap(),
        ));
        assert_eq!(value["status"], "ok");
        let y = value["metrics"]["y"].as_f64().unwrap();
        assert_eq!(value["objectives"], serde_json::json!([y]));
        let x1 = value["params"]["x1"].as_f64().unwrap();
        assert!((-5.0..=10.0).contains(&x1));
        assert!(line.find("\"study\"").unwrap() < line.find("\"seconds\"").unwrap());
    }
    // serde_json's map sorts keys; the order on disk is the struct's (checked above).
    assert!(keys_seen
        .iter()
        .all(|k| k == "context,metrics,objectives,params,repeat,seconds,status,study,trial"));
    let mut expected = Vec::new();
    for study in ["branin", "branin/random"] {
        for repeat in 0..2 {
            for trial in 0..4 {
                expected.push((study.to_string(), repeat, trial));
            }
        }
    }
    assert_eq!(order, expected);
    let first = log.lines().next().unwrap();
    assert!(first.starts_with(r#"{"study":"branin","repeat":0,"trial":0,"params":{"x1":"#));

    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.path().join("summary.json"))).unwrap();
    assert_eq!(summary["experiment"], "branin");
    assert_eq!(summary["trials"], 16);
    assert_eq!(
        summary["studies"][0]["repeats"].as_array().unwrap().len(),
        2
    );
    let curve = &summary["figures"]["learning_curve"]["series"][0]["points"];
    assert_eq!(curve.as_array().unwrap().len(), 4);
    // Best-so-far of a minimisation never rises.
    let stats: Vec<f64> = curve
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["stat"].as_f64().unwrap())
        .collect();
    assert!(stats.windows(2).all(|w| w[1] <= w[0]), "{stats:?}");
    let csv = read(&dir.path().join("learning_curve.csv"));
    assert!(csv.starts_with("study,trial,stat,lo,hi,n\nbranin,1,"));
}

#[test]
fn output_is_independent_of_jobs() {
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    let spec = spec_of(zdt1_sweep(3, 5));
    run_file_with(
        &spec,
        Path::new("x.flik"),
        &options(one.path(), 1),
        &factories(),
    )
    .unwrap();
    let report = run_file_with(
        &spec,
        Path::new("x.flik"),
        &options(two.path(), 2),
        &factories(),
    )
    .unwrap();
    assert_eq!(report.experiments[0].trials, 2 * 2 * 3 * 5);
    let log_one = read(&one.path().join("trials.jsonl"));
    let log_two = read(&two.path().join("trials.jsonl"));
    assert_eq!(without_seconds(&log_one), without_seconds(&log_two));
    for file in [
        "summary.json",
        "learning_curve.csv",
        "pareto_front.csv",
        "learning_curve.svg",
        "pareto_front.svg",
        "pareto_front_combined.svg",
        "run.json",
    ] {
        assert_eq!(
            read(&one.path().join(file)),
            read(&two.path().join(file)),
            "{file} differs between --jobs 1 and --jobs 2"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&read(&one.path().join("summary.json"))).unwrap();
    let series = summary["figures"]["pareto_front"]["series"]
        .as_array()
        .unwrap();
    let names: Vec<&str> = series
        .iter()
        .map(|s| s["study"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["tripod", "ripple", "combined"]);
    let hv = series[0]["hypervolume"].as_f64().unwrap();
    assert!(hv > 0.0 && hv <= 1.21, "{hv}");
}

#[test]
fn seed_override_changes_trials_and_seeds() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let spec = spec_of(branin(1, 3));
    run_file_with(
        &spec,
        Path::new("x.flik"),
        &options(a.path(), 1),
        &factories(),
    )
    .unwrap();
    let mut with_seed = options(b.path(), 1);
    with_seed.seed = Some(99);
    run_file_with(&spec, Path::new("x.flik"), &with_seed, &factories()).unwrap();
    assert_ne!(
        without_seconds(&read(&a.path().join("trials.jsonl"))),
        without_seconds(&read(&b.path().join("trials.jsonl")))
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(&b.path().join("summary.json"))).unwrap();
    assert_eq!(summary["seed"], 99);
}

/// An objective near `f64::MAX` (an evaluator's penalty value) used to hang the learning
/// curve's tick search: the run now ends, every trial and the summary written, with the
/// figure reported as undrawable.
#[test]
fn values_near_f64_max_end_the_run_with_every_file_but_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let spec_path = dir.path().join("huge.flik");
    std::fs::write(
        &spec_path,
        "experiment huge {\n  evaluator benchmark branin\n  param x1 in [-5, 10]\n  \
         param x2 in [0, 15]\n  minimize y - 1.7e308\n  optimizer random { iterations = 3 }\n}\n",
    )
    .unwrap();
    let (spec, _) = flik::load::load(&spec_path, &[]).unwrap();
    let out = dir.path().join("out");
    let err = flik::run::run_file(&spec, &spec_path, &options(&out, 1)).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("cannot be drawn"), "{text}");
    assert_eq!(read(&out.join("trials.jsonl")).lines().count(), 3);
    assert!(out.join("summary.json").exists());
    assert!(out.join("learning_curve.csv").exists());
}
