//! A sharded run on a real Slurm: `.ci/slurm-up` starts a single-node Slurm (installing
//! Debian's slurm-wlm and munge if needed), `examples/slurm/submit.sh --wait` runs a reduced
//! curve as a 3-task job array and merges it after `--dependency=afterok`, and the merged
//! folder must be the one an unsharded run writes: the same files, summary.json, run.json,
//! every CSV and SVG byte for byte, and trials.jsonl record for record except each record's
//! wall-clock `seconds` (docs/sharding.md).
//!
//! Skips, with a message, only outside CI (`CI` unset or false), when not root or when
//! neither Slurm nor apt-get is there.
//!
//! Under CI=true a missing root or apt is a failure, not a skip.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

const SHARDS: usize = 3;

/// A curve run small enough for a test: 3 repeats of each of its three studies (9 units,
/// 3 per shard), 3 initial points and 2 iterations, 1-s trials.
const REDUCED: [&str; 8] = [
    "--set",
    "repeat=3",
    "--set",
    "optimizer.init=3",
    "--set",
    "optimizer.iterations=2",
    "--set",
    "trial=1 s",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn flik() -> &'static str {
    env!("CARGO_BIN_EXE_flik")
}

fn under_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0")
}

fn on_path(program: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// `Some(reason)` when this test cannot run here; panics instead under CI for reasons CI
/// must not have.
fn cannot_run() -> Option<String> {
    let missing = if !is_root() {
        Some("not root: .ci/slurm-up installs packages and starts daemons")
    } else if !on_path("sbatch") && !on_path("apt-get") {
        Some("neither Slurm (sbatch) nor apt-get is available")
    } else {
        None
    };
    match missing {
        Some(reason) if under_ci() => panic!("CI must run the Slurm test, but {reason}"),
        Some(reason) => Some(reason.into()),
        None => None,
    }
}

fn run(command: &mut Command, what: &str) {
    let output = command
        .stdin(Stdio::null())
        .output()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        output.status.success(),
        "{what} failed ({}):\n{}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

fn files(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect()
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A trial log's records with the wall-clock `seconds` set to 0, in file order.
fn records_without_seconds(path: &Path) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(&read(path))
        .lines()
        .map(|line| {
            let mut value: serde_json::Value = serde_json::from_str(line)
                .unwrap_or_else(|e| panic!("{}: {e}: {line}", path.display()));
            value["seconds"] = serde_json::json!(0);
            value
        })
        .collect()
}

/// The (study, repeat) pairs a trial log holds.
fn units_in(path: &Path) -> BTreeSet<(String, u64)> {
    records_without_seconds(path)
        .iter()
        .map(|r| {
            (
                r["study"].as_str().unwrap_or_default().to_string(),
                r["repeat"].as_u64().unwrap_or(u64::MAX),
            )
        })
        .collect()
}

#[test]
fn sharded_curve_on_slurm_merges_to_the_unsharded_run() {
    if let Some(reason) = cannot_run() {
        eprintln!("skipping the Slurm test: {reason}");
        return;
    }
    let start = Instant::now();
    run(
        Command::new("bash").arg(root().join(".ci/slurm-up")),
        ".ci/slurm-up",
    );
    let slurm_up = start.elapsed();

    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("tempdir: {e}"));
    let spec = root().join("specs/curve.flik");
    let work = dir.path().join("shards");
    let merged = dir.path().join("merged");
    let reference = dir.path().join("reference");

    let sharded = Instant::now();
    run(
        Command::new("bash")
            .arg(root().join("examples/slurm/submit.sh"))
            .arg("--wait")
            .args(REDUCED)
            .current_dir(dir.path())
            .env("FLIK", flik())
            .env("SPEC", &spec)
            .env("SHARDS", SHARDS.to_string())
            .env("WORK", &work)
            .env("OUT", &merged),
        "examples/slurm/submit.sh --wait",
    );
    let sharded = sharded.elapsed();

    let unsharded = Instant::now();
    run(
        Command::new(flik())
            .arg("run")
            .arg(&spec)
            .arg("--out")
            .arg(&reference)
            .args(["--jobs", "2", "--quiet"])
            .args(REDUCED),
        "the unsharded run",
    );
    let unsharded = unsharded.elapsed();
    eprintln!(
        "slurm-up {:.1}s, 3-task array + merge {:.1}s, unsharded run {:.1}s",
        slurm_up.as_secs_f64(),
        sharded.as_secs_f64(),
        unsharded.as_secs_f64()
    );

    // Each array task ran a non-empty slice, and the slices are disjoint.
    let mut seen = BTreeSet::new();
    for task in 0..SHARDS {
        let log = work.join(task.to_string()).join("trials.jsonl");
        let units = units_in(&log);
        assert!(!units.is_empty(), "shard folder {task} ran nothing");
        for unit in units {
            assert!(seen.insert(unit.clone()), "{unit:?} ran in two shards");
        }
    }
    assert_eq!(seen, units_in(&reference.join("trials.jsonl")));

    // The merged folder is the unsharded run's.
    let names = files(&reference);
    assert_eq!(
        files(&merged),
        names,
        "merged and unsharded folders hold other files"
    );
    for name in ["trials.jsonl", "run.json", "summary.json"] {
        assert!(names.contains(name), "the unsharded run wrote no {name}");
    }
    assert!(names.iter().any(|n| n.ends_with(".csv")));
    assert!(names.iter().any(|n| n.ends_with(".svg")));
    for name in &names {
        if name == "trials.jsonl" {
            assert_eq!(
                records_without_seconds(&merged.join(name)),
                records_without_seconds(&reference.join(name)),
                "merged trials.jsonl differs from the unsharded one"
            );
        } else {
            assert!(
                read(&merged.join(name)) == read(&reference.join(name)),
                "merged {name} differs from the unsharded one"
            );
        }
    }
}
