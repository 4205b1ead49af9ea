//! A real `kill -9` of a running interpreter, twice, part-way: the resumed run's log equals an
//! uninterrupted run's except `seconds`. The run being killed is this test binary re-executed
//! on the ignored test `child_run` (so no `flik` binary is needed).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod run_support;

use flik::run::{run_file_with, RunOptions};
use run_support::*;
use std::path::Path;
use std::time::{Duration, Instant};

const CHILD_OUT: &str = "FLIK_TEST_CHILD_OUT";

fn spec() -> flik::spec::Spec {
    spec_of(contextual("python3 slow.py", 2, 6))
}

fn run_into(out: &Path, jobs: usize) {
    let options = RunOptions {
        out: Some(out.to_path_buf()),
        jobs,
        quiet: true,
        ..RunOptions::default()
    };
    run_file_with(
        &spec(),
        &evaluators_dir().join("ctx.flik"),
        &options,
        &factories(),
    )
    .unwrap();
}

#[test]
#[ignore = "run by killed_runs_resume_to_the_same_log as a child process"]
fn child_run() {
    if let Ok(out) = std::env::var(CHILD_OUT) {
        run_into(Path::new(&out), 2);
    }
}

fn lines_in(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count())
}

#[test]
fn killed_runs_resume_to_the_same_log() {
    let reference = tempfile::tempdir().unwrap();
    run_into(reference.path(), 1);
    let expected = read(&reference.path().join("trials.jsonl"));
    let total = expected.lines().count();

    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("trials.jsonl");
    for kill_at in [total / 4, total / 2] {
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "child_run", "--ignored", "--quiet"])
            .env(CHILD_OUT, dir.path())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(60);
        while lines_in(&log) < kill_at && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let logged = lines_in(&log);
        assert!(
            logged >= kill_at && logged < total,
            "killed at {logged} of {total}"
        );
    }
    run_into(dir.path(), 2);
    assert_eq!(without_seconds(&read(&log)), without_seconds(&expected));
    assert_eq!(
        read(&dir.path().join("summary.json")),
        read(&reference.path().join("summary.json"))
    );
}
