//! The external-evaluator examples (docs/design.md) (examples/specs/*.flik against the scripts
//! beside them), parsed, checked and run at a reduced budget through `--set` with the real
//! optimizers; the summary's figure data is pinned (rounded) with insta.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::run::{run_file, RunOptions};
use std::path::Path;

fn round(value: &serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() => serde_json::json!((f * 1e4).round() / 1e4),
            _ => value.clone(),
        },
        serde_json::Value::Array(a) => a.iter().map(round).collect(),
        serde_json::Value::Object(o) => o.iter().map(|(k, v)| (k.clone(), round(v))).collect(),
        other => other.clone(),
    }
}

fn run_example(file: &str, sets: &[&str]) -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/specs")
        .join(file);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (spec, _) = flik::load::load(&path, &sets).unwrap_or_else(|d| panic!("{d:?}"));
    let out = tempfile::tempdir().unwrap();
    let options = RunOptions {
        out: Some(out.path().to_path_buf()),
        jobs: 2,
        quiet: true,
        overrides_text: sets,
        ..RunOptions::default()
    };
    let report = run_file(&spec, &path, &options).unwrap();
    assert_eq!(report.experiments[0].failed, 0);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    serde_json::json!({
        "trials": summary["trials"],
        "studies": summary["studies"].as_array().unwrap().iter().map(|s| serde_json::json!({
            "name": s["name"], "role": s["role"], "failed": s["failed"],
            "best": s["repeats"].as_array().unwrap().iter().map(|r| round(&r["best"]["objectives"])).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "figures": round(&summary["figures"]),
    })
}

#[test]
fn branin_example_runs_as_written() {
    let data = run_example(
        "branin.flik",
        &["repeat=2", "optimizer.init=4", "optimizer.iterations=4"],
    );
    insta::assert_json_snapshot!("branin_example", data);
}

#[test]
fn rig_tradeoff_example_runs_as_written() {
    let data = run_example(
        "rig_tradeoff.flik",
        &["repeat=2", "optimizer.init=4", "optimizer.iterations=4"],
    );
    assert!(data["figures"]["pareto_front"]["series"][0]["front"]
        .as_array()
        .is_some_and(|f| !f.is_empty()));
    insta::assert_json_snapshot!("rig_tradeoff_example", data);
}

#[test]
fn builtin_benchmarks_run_each_experiment_into_its_own_folder() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/benchmarks.flik");
    let sets: Vec<String> = ["repeat=1", "optimizer.iterations=5"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let (spec, _) = flik::load::load(&path, &sets).unwrap_or_else(|d| panic!("{d:?}"));
    let out = tempfile::tempdir().unwrap();
    let options = RunOptions {
        out: Some(out.path().to_path_buf()),
        jobs: 1,
        quiet: true,
        overrides_text: sets,
        ..RunOptions::default()
    };
    let report = run_file(&spec, &path, &options).unwrap();
    let names: Vec<&str> = report
        .experiments
        .iter()
        .map(|e| e.experiment.as_str())
        .collect();
    assert_eq!(names, ["branin_builtin", "hartmann_ucb", "zdt1", "floor"]);
    for e in &report.experiments {
        assert_eq!(e.out_dir, out.path().join(&e.experiment));
        assert_eq!(e.failed, 0, "{}", e.experiment);
        assert!(e.out_dir.join("summary.json").exists());
    }
    // branin_builtin asks for a learning curve: BO and its random-search floor, 15 trials each.
    assert_eq!(report.experiments[0].trials, 30);
    assert!(out.path().join("zdt1/pareto_front.svg").exists());
    // The hartmann constraint x1 + x2 <= 1.5 holds in every trial.
    let log = std::fs::read_to_string(out.path().join("hartmann_ucb/trials.jsonl")).unwrap();
    for line in log.lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        let (x1, x2) = (
            r["params"]["x1"].as_f64().unwrap(),
            r["params"]["x2"].as_f64().unwrap(),
        );
        assert!(x1 + x2 <= 1.5 + 1e-9, "{line}");
    }
}
