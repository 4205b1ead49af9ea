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

/// A spec of `trials` trials of 40 ms each (tests/evaluators/slow.py) in `dir`.
fn slow_spec(dir: &Path, trials: usize) -> PathBuf {
    let evaluator = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/evaluators/slow.py");
    let text = format!(
        "experiment slow {{\n  evaluator command \"python3 {}\"\n  param x1 in [0, 4]\n  \
         minimize y\n  optimizer random {{ iterations = {trials} }}\n}}\n",
        evaluator.display()
    );
    let path = dir.join("slow.flik");
    std::fs::write(&path, text).unwrap();
    path
}

fn lines_in(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count())
}

#[test]
fn a_second_run_on_the_same_folder_is_refused_at_once_with_the_holders_pid() {
    let dir = tempfile::tempdir().unwrap();
    let spec = slow_spec(dir.path(), 60);
    let out = dir.path().join("out");
    let args = |out: &Path| {
        vec![
            "run".to_string(),
            spec.display().to_string(),
            "--out".into(),
            out.display().to_string(),
            "--quiet".into(),
            "--jobs".into(),
            "1".into(),
        ]
    };
    let mut first = Command::new(env!("CARGO_BIN_EXE_flik"))
        .args(args(&out))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while lines_in(&out.join("trials.jsonl")) < 2 && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert_eq!(
        std::fs::read_to_string(out.join("run.lock"))
            .unwrap()
            .trim(),
        first.id().to_string()
    );
    let started = std::time::Instant::now();
    let second = Command::new(env!("CARGO_BIN_EXE_flik"))
        .args(args(&out))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains(&out.display().to_string())
            && stderr.contains(&format!("pid {}", first.id())),
        "{stderr}"
    );
    assert!(started.elapsed().as_secs_f64() < 2.0, "not refused at once");
    assert!(first.wait().unwrap().success());
    assert_eq!(lines_in(&out.join("trials.jsonl")), 60);
    assert!(
        !out.join("run.lock").exists(),
        "a finished run leaves no lock"
    );
}

#[test]
fn a_stale_lock_is_taken_over() {
    let dir = tempfile::tempdir().unwrap();
    let spec = slow_spec(dir.path(), 3);
    let out = dir.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // The pid of a process that has exited.
    let mut gone = Command::new("true").spawn().unwrap();
    gone.wait().unwrap();
    std::fs::write(out.join("run.lock"), format!("{}\n", gone.id())).unwrap();
    let done = flik(&[
        "run",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(done.status.success(), "{done:?}");
    assert_eq!(lines_in(&out.join("trials.jsonl")), 3);
    assert!(!out.join("run.lock").exists());
}
