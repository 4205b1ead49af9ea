//! The run folder, driven through the `flik` binary: every experiment kind (learning study,
//! compare, contextual policy, Pareto, plan/maze) refuses a folder that holds another spec's
//! run, and leaves its bytes as they were.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn flik(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flik"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// Every file under `dir` (recursively) with its bytes.
fn contents(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                files.insert(path.strip_prefix(dir).unwrap().to_path_buf(), bytes);
            }
        }
    }
    files
}

/// A small real run of another spec (Branin through the command evaluator).
fn other_run(out: &Path) {
    let out = out.to_str().unwrap();
    let done = flik(&[
        "run",
        "examples/specs/branin.flik",
        "--out",
        out,
        "--quiet",
        "--set",
        "repeat=1",
        "--set",
        "optimizer.init=3",
        "--set",
        "optimizer.iterations=1",
    ]);
    assert!(done.status.success(), "{done:?}");
}

const KINDS: [&str; 5] = [
    "specs/walk_straight.flik", // learning study
    "specs/incline.flik",       // compare + contextual policy
    "specs/curve.flik",         // contextual policy
    "specs/pareto.flik",        // ParEGO
    "specs/maze.flik",          // data from + plan (the maze stage)
];

fn assert_refused(spec: &str, dir: &Path) {
    let before = contents(dir);
    let done = flik(&["run", spec, "--out", dir.to_str().unwrap(), "--quiet"]);
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(4), "{spec}: {stderr}");
    assert!(
        stderr.contains("refused") && stderr.contains(&dir.display().to_string()),
        "{spec}: {stderr}"
    );
    assert_eq!(contents(dir), before, "{spec} changed the folder");
}

#[test]
fn every_kind_refuses_another_specs_run_and_leaves_its_bytes() {
    let dir = tempfile::tempdir().unwrap();
    other_run(dir.path());
    assert!(dir.path().join("trials.jsonl").exists());
    for spec in KINDS {
        assert_refused(spec, dir.path());
    }
}

#[test]
fn a_trial_log_without_run_json_is_refused_too() {
    let dir = tempfile::tempdir().unwrap();
    other_run(dir.path());
    std::fs::remove_file(dir.path().join("run.json")).unwrap();
    for spec in KINDS {
        assert_refused(spec, dir.path());
    }
}
