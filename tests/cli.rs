//! The `flik` binary, driven as a user would: exit codes, stdout/stderr, help and version.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::{Command, Output};

/// A builder for one CLI invocation and its expectations.
struct Test {
    args: Vec<String>,
}

impl Test {
    fn new() -> Self {
        Test { args: Vec::new() }
    }
    fn args(mut self, args: &[&str]) -> Self {
        self.args.extend(args.iter().map(|s| s.to_string()));
        self
    }
    fn run(self) -> Done {
        let out = Command::new(env!("CARGO_BIN_EXE_flik"))
            .args(&self.args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        Done { out }
    }
}

struct Done {
    out: Output,
}

impl Done {
    fn code(self, code: i32) -> Self {
        assert_eq!(
            self.out.status.code(),
            Some(code),
            "stderr:\n{}",
            self.stderr_text()
        );
        self
    }
    fn stdout(self, needle: &str) -> Self {
        let s = String::from_utf8_lossy(&self.out.stdout).to_string();
        assert!(s.contains(needle), "stdout lacks {needle:?}:\n{s}");
        self
    }
    fn stderr(self, needle: &str) -> Self {
        let s = self.stderr_text();
        assert!(s.contains(needle), "stderr lacks {needle:?}:\n{s}");
        self
    }
    fn stderr_text(&self) -> String {
        String::from_utf8_lossy(&self.out.stderr).to_string()
    }
}

#[test]
fn check_accepts_every_shipped_spec() {
    let mut args = vec!["check".to_string()];
    for dir in [
        "specs",
        "examples/specs",
        "examples/mazes",
        "examples/suite",
        "examples/suite/outside",
        "examples/suite/batch_wall",
    ] {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "flik"))
            .collect();
        files.sort();
        args.extend(files.iter().map(|p| p.display().to_string()));
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    Test::new()
        .args(&refs)
        .run()
        .code(0)
        .stdout("specs/maze.flik: ok (maze)")
        .stdout("specs/walk_straight.flik: ok (walk_straight)");
}

#[test]
fn check_reports_a_bad_file_with_exit_1() {
    Test::new()
        .args(&["check", "tests/bad/01_unknown_gait.flik"])
        .run()
        .code(1)
        .stderr("tests/bad/01_unknown_gait.flik:3:8")
        .stderr("did you mean 'ripple'?");
}

#[test]
fn check_keeps_going_after_a_bad_file() {
    Test::new()
        .args(&[
            "check",
            "tests/bad/04_empty_range.flik",
            "specs/incline.flik",
        ])
        .run()
        .code(1)
        .stdout("specs/incline.flik: ok")
        .stderr("empty range");
}

#[test]
fn missing_file_is_a_usage_error() {
    Test::new()
        .args(&["check", "no/such/file.flik"])
        .run()
        .code(2)
        .stderr("cannot read 'no/such/file.flik'");
}

#[test]
fn usage_errors_exit_2() {
    Test::new()
        .args(&["frobnicate"])
        .run()
        .code(2)
        .stderr("Usage");
    Test::new().args(&["check"]).run().code(2);
    Test::new()
        .args(&["run", "specs/incline.flik", "--jobs", "many"])
        .run()
        .code(2)
        .stderr("--jobs");
    Test::new()
        .args(&["run", "specs/incline.flik", "--jobs", "5000"])
        .run()
        .code(2)
        .stderr("5000 is not in 0..=1024");
}

#[test]
fn help_lists_commands_and_examples() {
    Test::new()
        .args(&["--help"])
        .run()
        .code(0)
        .stdout("check")
        .stdout("run")
        .stdout("Examples:")
        .stdout("--set repeat=3");
    Test::new()
        .args(&["run", "--help"])
        .run()
        .code(0)
        .stdout("--fresh")
        .stdout("--out");
}

#[test]
fn version_prints_the_crate_version() {
    Test::new()
        .args(&["--version"])
        .run()
        .code(0)
        .stdout(env!("CARGO_PKG_VERSION"));
}

#[test]
fn bad_set_is_located_and_a_usage_error() {
    Test::new()
        .args(&[
            "run",
            "specs/incline.flik",
            "--set",
            "optimizer.iteratons=5",
        ])
        .run()
        .code(2)
        .stderr("--set #1:1:1")
        .stderr("did you mean 'optimizer.iterations'?");
    Test::new()
        .args(&[
            "run",
            "specs/incline.flik",
            "--set",
            "repeat=2",
            "--set",
            "repeat=-1",
        ])
        .run()
        .code(2)
        .stderr("--set #2:1:8");
}

/// `flik run examples/specs/benchmarks.flik` into `out` on a tiny budget, plus `extra`.
fn benchmarks_run(out: &std::path::Path, extra: &[&str]) -> Done {
    let out_dir = out.to_string_lossy().to_string();
    let mut args = vec![
        "run",
        "examples/specs/benchmarks.flik",
        "--out",
        &out_dir,
        "--set",
        "repeat=1",
        "--set",
        "optimizer.iterations=2",
    ];
    args.extend_from_slice(extra);
    Test::new().args(&args).run()
}

#[test]
fn run_checks_then_runs() {
    let out = tempfile::tempdir().unwrap();
    benchmarks_run(out.path(), &["--seed", "3"])
        .code(0)
        .stdout("branin_builtin: 24 trials");
    assert!(out.path().join("branin_builtin/trials.jsonl").exists());
    assert!(out.path().join("zdt1/summary.json").exists());
    Test::new()
        .args(&["run", "tests/bad/01_unknown_gait.flik"])
        .run()
        .code(1)
        .stderr("rippel");
}

#[test]
fn run_experiment_runs_one_experiment_where_the_whole_file_would() {
    let out = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["--jobs", "1"];
        args.extend_from_slice(extra);
        benchmarks_run(out.path(), &args)
    };
    let only = run(&["--experiment", "zdt1"]).code(0).stdout("zdt1: ");
    let text = String::from_utf8_lossy(&only.out.stdout).to_string();
    assert_eq!(text.lines().count(), 1, "one experiment ran:\n{text}");
    assert!(out.path().join("zdt1/trials.jsonl").exists());
    assert!(!out.path().join("branin_builtin").exists());
    let zdt1 = std::fs::read(out.path().join("zdt1/trials.jsonl")).unwrap();
    // The whole file then resumes zdt1 from that folder: nothing new for it.
    let all = run(&[]).code(0);
    let text = String::from_utf8_lossy(&all.out.stdout).to_string();
    let line = text.lines().find(|l| l.starts_with("zdt1: ")).unwrap();
    assert!(line.contains("(0 new, 0 failed)"), "{text}");
    assert_eq!(text.lines().filter(|l| !l.starts_with(' ')).count(), 4);
    assert_eq!(
        std::fs::read(out.path().join("zdt1/trials.jsonl")).unwrap(),
        zdt1
    );
    // A name the file lacks is refused before anything runs, with the names it has.
    let bad = run(&["--experiment", "zdt"]).code(2);
    insta::assert_snapshot!(bad.stderr_text());
}
