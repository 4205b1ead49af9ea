//! The maze experiment end to end at a reduced budget: a tiny curve run (one repeat, 15
//! trials) as the training data, a 3 × 3 accuracy map and a 500-candidate plan through the
//! spec's maze, executed in the simulator. The `maze` and `accuracy` objects of the summary
//! are pinned (rounded); files and trial lines are checked.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::run::maze::{run_maze, MazeOptions};
use flik::run::{run_file, RunOptions};
use std::path::Path;

fn round(value: &serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::Number(n) if n.is_f64() => {
            let f = n.as_f64().unwrap_or_default();
            serde_json::json!((f * 10.0).round() / 10.0)
        }
        serde_json::Value::Array(a) => a.iter().map(round).collect(),
        serde_json::Value::Object(o) => o.iter().map(|(k, v)| (k.clone(), round(v))).collect(),
        other => other.clone(),
    }
}

fn strings(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

#[test]
fn maze_runs_end_to_end_on_a_tiny_curve_run() {
    let specs = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let dir = tempfile::tempdir().unwrap();
    for name in ["curve.flik", "maze.flik"] {
        std::fs::copy(specs.join(name), dir.path().join(name)).unwrap();
    }
    let started = std::time::Instant::now();
    let curve_sets = strings(&["repeat=1", "optimizer.init=6", "optimizer.iterations=9"]);
    let curve_path = dir.path().join("curve.flik");
    let (curve, _) = flik::load::load(&curve_path, &curve_sets).unwrap();
    let curve_out = dir.path().join("curve_run");
    run_file(
        &curve,
        &curve_path,
        &RunOptions {
            out: Some(curve_out.clone()),
            jobs: 2,
            quiet: true,
            overrides_text: curve_sets.clone(),
            ..RunOptions::default()
        },
    )
    .unwrap();
    let curve_seconds = started.elapsed().as_secs_f64();

    let maze_sets = strings(&["plan.grid=3", "plan.candidates=500"]);
    let maze_path = dir.path().join("maze.flik");
    let (maze, _) = flik::load::load(&maze_path, &maze_sets).unwrap();
    let out = dir.path().join("maze_run");
    let options = MazeOptions {
        jobs: 2,
        quiet: true,
        overrides_text: maze_sets,
        data_dir: Some(curve_out.clone()),
        ..MazeOptions::default()
    };
    let outcome = run_maze(&maze.experiments[0], dir.path(), &out, &options).unwrap();
    eprintln!(
        "curve {curve_seconds:.1} s, maze {:.1} s",
        outcome.wall_seconds
    );

    // The data run was found complete and reused as it was (its --set texts recorded).
    let data = &outcome.summary.data;
    assert!(!data.ran_now && data.complete);
    assert_eq!(data.overrides, curve_sets);
    assert_eq!((data.study.as_str(), data.repeat), ("curve", 0));
    assert_eq!(data.trials_used + data.trials_excluded, 15);

    for file in [
        "run.json",
        "trials.jsonl",
        "summary.json",
        "accuracy_map.svg",
        "accuracy_map.csv",
        "maze_path.svg",
        "maze_path.csv",
        "maze_plan.csv",
        "maze_calibration.svg",
        "maze_calibration.csv",
    ] {
        assert!(out.join(file).is_file(), "{file}");
        assert!(outcome.summary.files.iter().any(|f| f == file), "{file}");
    }
    let plan_csv = std::fs::read_to_string(out.join("maze_plan.csv")).unwrap();
    assert!(plan_csv.starts_with("step,freq,phase,amp_l,amp_r,predicted_x_mm"));
    assert_eq!(
        plan_csv.lines().count(),
        1 + outcome.summary.maze.planned_steps
    );

    // Every simulator execution is a trial line: 9 + 9 accuracy targets, one line per
    // executed maze step.
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(out.join("trials.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let count = |study: &str| lines.iter().filter(|l| l["study"] == study).count();
    // g is fitted on the library's rest-to-rest steps: one logged execution per training θ.
    let library_ok = lines
        .iter()
        .filter(|l| l["study"] == "maze/library" && l["status"] == "ok")
        .count();
    assert_eq!(library_ok, data.trials_used);
    assert_eq!(count("accuracy/cbo"), 9);
    assert_eq!(count("accuracy/g"), 9);
    assert_eq!(
        count("maze/open_loop"),
        outcome.summary.maze.open_loop.steps
    );
    assert_eq!(
        count("maze/replanned"),
        outcome
            .summary
            .maze
            .replanned
            .as_ref()
            .map_or(0, |r| r.steps)
    );
    assert_eq!(outcome.records.len(), lines.len());

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let maze_summary = &summary["maze"];
    assert!(maze_summary["reached_goal"].is_boolean());
    assert!(maze_summary["collisions"].is_u64());
    assert!(maze_summary["planned_vs_executed_mm"].as_f64().unwrap() >= 0.0);
    let reached_by = maze_summary["reached_by"].as_str().unwrap();
    assert_eq!(
        maze_summary["reached_goal"].as_bool().unwrap(),
        reached_by != "none"
    );
    // The plan's predicted success probability sits next to the outcome it predicts.
    let p = maze_summary["predicted_success_probability"]
        .as_f64()
        .unwrap();
    assert!((0.0..=1.0).contains(&p));
    assert!(maze_summary["open_loop_success"].is_boolean());
    let held_out = &maze_summary["calibration"]["held_out_curve"];
    assert_eq!(held_out["samples"].as_u64(), Some(data.trials_used as u64));
    insta::assert_json_snapshot!(
        "maze_tiny_run",
        serde_json::json!({"maze": round(maze_summary), "accuracy": round(&summary["accuracy"])})
    );
}

#[test]
fn a_maze_without_its_data_run_is_an_error_not_a_silent_rerun_when_the_folder_is_foreign() {
    // A folder holding a run of another experiment is refused (never overwritten).
    let specs = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(specs.join("curve.flik"), dir.path().join("curve.flik")).unwrap();
    std::fs::copy(specs.join("maze.flik"), dir.path().join("maze.flik")).unwrap();
    let data_dir = dir.path().join("data");
    std::fs::create_dir_all(&data_dir).unwrap();
    std::fs::write(
        data_dir.join("run.json"),
        r#"{"experiment":"walk","fingerprint":"x","seed":0,"overrides":[],"flik_version":"0"}"#,
    )
    .unwrap();
    let (maze, _) = flik::load::load(&dir.path().join("maze.flik"), &[]).unwrap();
    let options = MazeOptions {
        quiet: true,
        data_dir: Some(data_dir.clone()),
        ..MazeOptions::default()
    };
    let error = run_maze(
        &maze.experiments[0],
        dir.path(),
        &dir.path().join("out"),
        &options,
    )
    .unwrap_err()
    .to_string();
    assert!(error.contains("holds a run of 'walk'"), "{error}");
    assert!(data_dir.join("run.json").is_file());
}

#[test]
fn plan_risk_is_checked_inside_zero_one_and_defaults_to_five_percent() {
    let specs = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let text = std::fs::read_to_string(specs.join("maze.flik")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(specs.join("curve.flik"), dir.path().join("curve.flik")).unwrap();
    let load = |plan: &str| {
        let path = dir.path().join("maze.flik");
        let edited = text.replace("plan  { steps = 6, candidates = 10000, grid = 9 }", plan);
        assert_ne!(edited, text);
        std::fs::write(&path, edited).unwrap();
        flik::load::load(&path, &[])
    };
    let (spec, _) = load("plan { steps = 6 }").unwrap();
    let plan = spec.experiments[0].plan.clone().unwrap();
    assert_eq!((plan.risk, plan.refine), (0.05, 0));
    let (spec, _) = load("plan { risk = 0.2, refine = 5 }").unwrap();
    let plan = spec.experiments[0].plan.clone().unwrap();
    assert_eq!((plan.risk, plan.refine), (0.2, 5));
    for bad in ["0", "1", "-0.1", "1.5"] {
        let error = load(&format!("plan {{ risk = {bad} }}")).unwrap_err();
        let message = format!("{error:?}");
        assert!(message.contains("(0, 1)"), "{bad}: {message}");
    }
}
