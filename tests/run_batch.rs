//! Batch proposals (`optimizer … { batch = q }`) through a real `flik run`: the same bytes
//! for `--jobs 1` and `--jobs 4`; the trials of a batch run at once on separate evaluator
//! processes; a run SIGKILLed in the middle of a batch keeps the batch's finished trials and,
//! resumed, re-asks and runs only the missing one, ending with the log and summary of an
//! uninterrupted run (up to `seconds`); and the checker bounds `batch`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod run_support;

use run_support::{read, without_seconds};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A smooth 2-D objective; every call is recorded in `calls.txt` as `start TRIAL PID` and
/// `end TRIAL PID`; while the file `block-TRIAL` exists that trial waits (at most 60 s).
const EVALUATOR: &str = r#"
import json, os, sys, time
here = os.path.dirname(os.path.abspath(__file__))
def note(what):
    with open(os.path.join(here, "calls.txt"), "a") as f:
        f.write(what + "\n")
for line in sys.stdin:
    r = json.loads(line)
    t, p = r["trial"], r["params"]
    note("start %d %d" % (t, os.getpid()))
    waited = 0.0
    while os.path.exists(os.path.join(here, "block-%d" % t)) and waited < 60:
        time.sleep(0.02)
        waited += 0.02
    time.sleep(0.05)
    y = (p["x1"] - 0.3) ** 2 + (p["x2"] - 0.6) ** 2 + 0.1 * p["x1"] * p["x2"]
    note("end %d %d" % (t, os.getpid()))
    print(json.dumps({"metrics": {"y": y}}), flush=True)
"#;

const INIT: usize = 4;
const ITERATIONS: usize = 8;
const TRIALS: usize = INIT + ITERATIONS;

fn setup(dir: &Path, optimizer: &str) -> PathBuf {
    std::fs::write(dir.join("eval.py"), EVALUATOR).unwrap();
    let options = match optimizer {
        "random" => format!("iterations = {TRIALS}, batch = 4"),
        _ => format!("init = {INIT}, iterations = {ITERATIONS}, batch = 4, candidates = 300"),
    };
    let text = format!(
        "experiment batched {{\n  evaluator command \"python3 eval.py\"\n  \
         param x1 in [0, 1]\n  param x2 in [0, 1]\n  minimize y\n  \
         optimizer {optimizer} {{ {options} }}\n}}\n"
    );
    let spec = dir.join("batched.flik");
    std::fs::write(&spec, text).unwrap();
    spec
}

fn flik_run(spec: &Path, out: &Path, jobs: usize) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_flik"));
    command.arg("run").arg(spec).arg("--out").arg(out).args([
        "--jobs",
        &jobs.to_string(),
        "--quiet",
    ]);
    command
}

fn run(spec: &Path, out: &Path, jobs: usize) {
    let output = flik_run(spec, out, jobs).output().unwrap();
    assert!(output.status.success(), "{output:?}");
}

/// `(event, trial, pid)` of each line of `calls.txt`.
fn calls(dir: &Path) -> Vec<(String, usize, u32)> {
    std::fs::read_to_string(dir.join("calls.txt"))
        .unwrap_or_default()
        .lines()
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            (
                w[0].to_string(),
                w[1].parse().unwrap(),
                w[2].parse().unwrap(),
            )
        })
        .collect()
}

fn lines_in(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count())
}

#[test]
fn jobs_do_not_change_the_bytes_and_a_batch_runs_at_once() {
    for optimizer in ["bo", "random"] {
        let one = tempfile::tempdir().unwrap();
        let four = tempfile::tempdir().unwrap();
        let spec_one = setup(one.path(), optimizer);
        let spec_four = setup(four.path(), optimizer);
        run(&spec_one, &one.path().join("out"), 1);
        run(&spec_four, &four.path().join("out"), 4);
        let log = |d: &Path| read(&d.join("out/trials.jsonl"));
        assert_eq!(lines_in(&one.path().join("out/trials.jsonl")), TRIALS);
        assert_eq!(
            without_seconds(&log(one.path())),
            without_seconds(&log(four.path())),
            "{optimizer}"
        );
        assert_eq!(
            read(&one.path().join("out/summary.json")),
            read(&four.path().join("out/summary.json")),
            "{optimizer}"
        );
        // Batch position i runs on the i-th evaluator process: 4 processes either way.
        for dir in [one.path(), four.path()] {
            let mut pids: Vec<u32> = calls(dir).iter().map(|c| c.2).collect();
            pids.sort_unstable();
            pids.dedup();
            assert_eq!(pids.len(), 4, "{optimizer}");
        }
        // With --jobs 4 a batch's trials overlap; with --jobs 1 none does.
        let most_at_once = |dir: &Path| {
            let mut running = 0usize;
            let mut most = 0;
            for (event, _, _) in calls(dir) {
                running = if event == "start" {
                    running + 1
                } else {
                    running - 1
                };
                most = most.max(running);
            }
            most
        };
        assert_eq!(most_at_once(one.path()), 1, "{optimizer}");
        assert!(most_at_once(four.path()) > 1, "{optimizer}");
    }
}

#[test]
fn a_run_killed_mid_batch_keeps_its_finished_trials_and_resumes_exactly() {
    let reference = tempfile::tempdir().unwrap();
    let spec = setup(reference.path(), "bo");
    run(&spec, &reference.path().join("out"), 4);
    let expected = read(&reference.path().join("out/trials.jsonl"));

    // Batches: [0, 4) and [4, 8) from the design and the first BO round, [8, 12) the second.
    // Trial 9 waits while the other three of its batch finish; then the run is killed.
    let dir = tempfile::tempdir().unwrap();
    let spec = setup(dir.path(), "bo");
    let blocked = 9;
    let block = dir.path().join(format!("block-{blocked}"));
    std::fs::write(&block, "").unwrap();
    let out = dir.path().join("out");
    let log = out.join("trials.jsonl");
    let mut child = flik_run(&spec, &out, 4)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while lines_in(&log) < TRIALS - 1 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    // The blocked trial had started; its evaluator (its own process group) outlives flik.
    let orphan = calls(dir.path())
        .iter()
        .find(|c| c.0 == "start" && c.1 == blocked)
        .map(|c| c.2)
        .expect("the blocked trial started");
    let _ = Command::new("kill")
        .args(["-9", &orphan.to_string()])
        .status();
    std::fs::remove_file(&block).unwrap();
    let logged: Vec<usize> = read(&log)
        .lines()
        .map(|l| {
            let record: serde_json::Value = serde_json::from_str(l).unwrap();
            record["trial"].as_u64().unwrap() as usize
        })
        .collect();
    assert_eq!(logged.len(), TRIALS - 1, "{logged:?}");
    assert!(!logged.contains(&blocked), "{logged:?}");

    run(&spec, &out, 4);
    assert_eq!(without_seconds(&read(&log)), without_seconds(&expected));
    assert_eq!(
        read(&out.join("summary.json")),
        read(&reference.path().join("out/summary.json"))
    );
    // The resumed run evaluated only the missing trial: each finished trial ran once.
    let ends: Vec<usize> = calls(dir.path())
        .iter()
        .filter(|c| c.0 == "end")
        .map(|c| c.1)
        .collect();
    for trial in 0..TRIALS {
        let times = ends.iter().filter(|&&t| t == trial).count();
        assert_eq!(times, 1, "trial {trial} finished {times} times: {ends:?}");
    }
}

/// `flik check` on a one-experiment spec with the given optimizer line: (success, stderr).
fn check(optimizer: &str) -> (bool, String) {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("b.flik");
    let text = format!(
        "experiment b {{\n  evaluator benchmark branin\n  param x1 in [-5, 10]\n  \
         param x2 in [0, 15]\n  minimize y\n  {optimizer}\n}}\n"
    );
    std::fs::write(&spec, text).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_flik"))
        .arg("check")
        .arg(&spec)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    (output.status.success(), stderr)
}

#[test]
fn the_checker_bounds_batch() {
    assert!(check("optimizer bo { iterations = 8, batch = 4 }").0);
    assert!(check("optimizer random { iterations = 8, batch = 8 }").0);
    let (ok, err) = check("optimizer bo { iterations = 8, batch = 0 }");
    assert!(!ok && err.contains("flik::E023"), "{err}");
    let (ok, err) = check("optimizer bo { iterations = 8, batch = 2.5 }");
    assert!(!ok && err.contains("flik::E024"), "{err}");
    let (ok, err) = check("optimizer bo { init = 20, iterations = 3, batch = 4 }");
    assert!(!ok && err.contains("flik::E035"), "{err}");
    assert!(err.contains("use batch = 3 or less"), "{err}");
}
