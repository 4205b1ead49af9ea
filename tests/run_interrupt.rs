//! Ctrl-C on a real `flik run`: SIGINT part-way makes it say how many trials it finished and
//! exit 130; rerunning the same command resumes to the log and summary of an uninterrupted
//! run (except `seconds`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod run_support;

use run_support::{read, without_seconds};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const TRIALS: usize = 40;

fn slow_spec(dir: &Path) -> PathBuf {
    let evaluator = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/evaluators/slow.py");
    let text = format!(
        "experiment slow {{\n  evaluator command \"python3 {}\"\n  param x1 in [0, 4]\n  \
         minimize y\n  optimizer random {{ iterations = {TRIALS} }}\n  repeat 2\n}}\n",
        evaluator.display()
    );
    let path = dir.join("slow.flik");
    std::fs::write(&path, text).unwrap();
    path
}

fn command(spec: &Path, out: &Path) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_flik"));
    command
        .arg("run")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .args(["--jobs", "2"]);
    command
}

fn lines_in(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count())
}

fn succeeded(output: Output) -> String {
    assert!(output.status.success(), "{output:?}");
    String::from_utf8_lossy(&output.stdout).into_owned()
}

#[test]
fn ctrl_c_reports_the_trials_done_exits_130_and_resumes_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let spec = slow_spec(dir.path());
    let reference = dir.path().join("reference");
    succeeded(command(&spec, &reference).output().unwrap());
    let expected = read(&reference.join("trials.jsonl"));

    let out = dir.path().join("out");
    let log = out.join("trials.jsonl");
    let child = command(&spec, &out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while lines_in(&log) < 10 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(5));
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let interrupted = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&interrupted.stderr);
    assert_eq!(interrupted.status.code(), Some(130), "{stderr}");
    let done = lines_in(&log);
    assert!((10..2 * TRIALS).contains(&done), "{done} trials");
    assert!(
        stderr.contains(&format!(
            "interrupted after {done} trials; run the same command to resume"
        )),
        "{stderr}"
    );
    assert!(!out.join("run.lock").exists());
    assert!(!out.join("summary.json").exists());

    let stdout = succeeded(command(&spec, &out).output().unwrap());
    assert!(
        stdout.contains(&format!("{} new", 2 * TRIALS - done)),
        "{stdout}"
    );
    assert_eq!(without_seconds(&read(&log)), without_seconds(&expected));
    assert_eq!(
        read(&out.join("summary.json")),
        read(&reference.join("summary.json"))
    );
}
