//! `flik run --shard` and `flik merge` through the binary (docs/sharding.md): a reduced
//! contextual run (cBO with policy and continued riders, a BO compare study and the random
//! baseline: 12 units) sharded 2 and 3 ways and merged is byte for byte the unsharded run's
//! folder (trials.jsonl except each record's `seconds`); a missing or a doubled shard is
//! named; a shard whose log was cut (a torn line) and one killed with SIGKILL part-way are
//! refused by merge as incomplete, then resume with the same command and merge; another
//! shard's folder and maze experiments are refused.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SPEC: &str = "\
experiment sharded {
  evaluator benchmark branin
  param x1 in [-5, 10]
  param x2 in [0, 15]
  context c in [0, 10] train [2, 8] test [0, 5, 10]
  minimize y + c
  optimizer cbo { init = 4, iterations = 3 }
  repeat 4
  seed 11
  compare bo at c = 5
  figure learning_curve
  figure compare_curve
}
";

fn flik(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flik"))
        .args(args)
        .output()
        .expect("flik runs")
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

fn ok(output: Output, what: &str) -> Output {
    assert!(
        output.status.success(),
        "{what} failed ({}):\n{}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

struct Fixture {
    dir: tempfile::TempDir,
    spec: PathBuf,
}

impl Fixture {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        let spec = dir.path().join("sharded.flik");
        std::fs::write(&spec, SPEC).unwrap();
        Fixture { dir, spec }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn run(&self, out: &Path, shard: Option<&str>) -> Output {
        let mut args = vec![
            os("run"),
            self.spec.as_os_str(),
            os("--out"),
            out.as_os_str(),
            os("--quiet"),
            os("--jobs"),
            os("2"),
        ];
        if let Some(shard) = shard {
            args.extend([os("--shard"), os(shard)]);
        }
        flik(&args)
    }

    /// Runs shards 1..=n into `<name>/<i-1>` and returns the folders.
    fn shards(&self, name: &str, n: usize) -> Vec<PathBuf> {
        (1..=n)
            .map(|i| {
                let out = self.path(name).join((i - 1).to_string());
                ok(self.run(&out, Some(&format!("{i}/{n}"))), "a shard");
                out
            })
            .collect()
    }

    fn merge(&self, out: &Path, dirs: &[PathBuf]) -> Output {
        Fixture::merge_dirs(out, dirs)
    }

    fn merge_dirs(out: &Path, dirs: &[PathBuf]) -> Output {
        let mut args = vec![os("merge"), out.as_os_str()];
        args.extend(dirs.iter().map(|d| d.as_os_str()));
        flik(&args)
    }
}

fn files(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect()
}

fn without_seconds(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|line| {
            let mut value: serde_json::Value = serde_json::from_str(line).unwrap();
            assert!(value.get("seconds").is_some(), "{line}");
            value["seconds"] = serde_json::json!(0);
            value
        })
        .collect()
}

/// `merged` holds the files of `reference`, byte for byte (trials.jsonl up to `seconds`).
fn assert_same_run(merged: &Path, reference: &Path) {
    let names = files(reference);
    assert_eq!(files(merged), names);
    for needed in ["run.json", "trials.jsonl", "summary.json"] {
        assert!(names.contains(needed), "{needed}");
    }
    let csv = names.iter().filter(|n| n.ends_with(".csv")).count();
    let svg = names.iter().filter(|n| n.ends_with(".svg")).count();
    assert!(csv >= 1 && svg >= 1, "{names:?}");
    for name in &names {
        if name == "trials.jsonl" {
            let got = without_seconds(&merged.join(name));
            assert_eq!(got.len(), without_seconds(&reference.join(name)).len());
            assert_eq!(got, without_seconds(&reference.join(name)), "{name}");
        } else {
            let got = std::fs::read(merged.join(name)).unwrap();
            let want = std::fs::read(reference.join(name)).unwrap();
            assert!(got == want, "merged {name} differs from the unsharded one");
        }
    }
}

#[test]
fn two_and_three_shards_merge_to_the_unsharded_run_and_bad_sets_are_named() {
    let f = Fixture::new();
    let reference = f.path("reference");
    ok(f.run(&reference, None), "the unsharded run");

    for n in [2, 3] {
        let shards = f.shards(&format!("s{n}"), n);
        // A shard writes its run.json with the shard and the resolved experiment, its log,
        // and nothing a reader would take for the run's results.
        for (i, shard) in shards.iter().enumerate() {
            let names = files(shard);
            assert_eq!(
                names,
                ["run.json", "trials.jsonl"].map(String::from).into(),
                "{}",
                shard.display()
            );
            let meta: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(shard.join("run.json")).unwrap())
                    .unwrap();
            assert_eq!(meta["shard"], format!("{}/{n}", i + 1));
            assert_eq!(meta["resolved"]["name"], "sharded");
        }
        // Any order; the spec file is not needed (it is removed for the 3-way merge).
        let mut given = shards.clone();
        given.reverse();
        if n == 3 {
            std::fs::rename(&f.spec, f.path("moved.flik")).unwrap();
        }
        let merged = f.path(&format!("merged{n}"));
        ok(f.merge(&merged, &given), "merge");
        assert_same_run(&merged, &reference);
        // Merging again into the same folder is a resume of the same run: the same bytes.
        ok(f.merge(&merged, &given), "merge again");
        assert_same_run(&merged, &reference);
        if n == 3 {
            std::fs::rename(f.path("moved.flik"), &f.spec).unwrap();

            let missing = f.merge(&f.path("m-missing"), &shards[..2]);
            assert!(!missing.status.success());
            assert!(
                stderr(&missing).contains("shard 3/3 is missing"),
                "{}",
                stderr(&missing)
            );

            let twice = [shards.clone(), vec![shards[1].clone()]].concat();
            let doubled = f.merge(&f.path("m-doubled"), &twice);
            assert!(!doubled.status.success());
            let text = stderr(&doubled);
            let named = format!(
                "shard 2/3 is given twice: {}, {}",
                shards[1].display(),
                shards[1].display()
            );
            assert!(text.contains(&named), "{text}");
            // A refused merge writes nothing.
            assert!(!f.path("m-missing").exists() && !f.path("m-doubled").exists());

            // Shards of 2 and of 3 do not mix.
            let mixed = [shards[..2].to_vec(), vec![f.path("s2/1")]].concat();
            let mixed = f.merge(&f.path("m-mixed"), &mixed);
            assert!(
                stderr(&mixed).contains("is shard 2/2, but"),
                "{}",
                stderr(&mixed)
            );

            // OUT holding another run (a shard's folder) is refused.
            let into_shard = f.merge(&shards[0], &shards);
            assert!(!into_shard.status.success());
        }
    }
}

#[test]
fn a_killed_shard_is_refused_by_merge_then_resumes() {
    let f = Fixture::new();
    let reference = f.path("reference");
    ok(f.run(&reference, None), "the unsharded run");
    let shards = f.shards("s", 2);

    // Kill shard 2/2 mid-log: keep its first half and a torn half line, as `kill -9` leaves.
    let log_path = shards[1].join("trials.jsonl");
    let log = std::fs::read_to_string(&log_path).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let keep = lines.len() / 2;
    let mut cut: String = lines[..keep].iter().map(|l| format!("{l}\n")).collect();
    cut.push_str(&lines[keep][..lines[keep].len() / 2]);
    std::fs::write(&log_path, &cut).unwrap();

    let refused = f.merge(&f.path("merged"), &shards);
    assert!(!refused.status.success());
    // The merge only reads the shard: the torn line is still there for its resume.
    assert_eq!(std::fs::read_to_string(&log_path).unwrap(), cut);
    let text = stderr(&refused);
    assert!(
        text.contains("(shard 2/2)") && text.contains("is incomplete"),
        "{text}"
    );
    assert!(
        text.contains("resume the shard with the same command"),
        "{text}"
    );

    // Another shard, or the unsharded run, into the shard's folder is refused.
    let other = f.run(&shards[1], Some("1/2"));
    assert!(!other.status.success());
    assert!(stderr(&other).contains("holds shard 2/2 of this run, not shard 1/2"));
    let unsharded = f.run(&shards[1], None);
    assert!(!unsharded.status.success());

    // The same command resumes it: the finished trials are kept, the rest run.
    let resumed = ok(f.run(&shards[1], Some("2/2")), "the resumed shard");
    assert!(resumed.status.success());
    assert_eq!(without_seconds(&log_path).len(), lines.len());
    ok(f.merge(&f.path("merged"), &shards), "merge after resume");
    assert_same_run(&f.path("merged"), &reference);
}

#[test]
fn shard_arguments_and_unshardable_experiments_are_refused() {
    let f = Fixture::new();
    let out = f.path("x");
    // Slurm's variables are absent in a test process (cargo test is not an array task).
    let slurm = f.run(&out, Some("slurm"));
    assert_eq!(slurm.status.code(), Some(2));
    assert!(stderr(&slurm).contains("SLURM_ARRAY_TASK_ID is not set"));
    let zero = f.run(&out, Some("0/3"));
    assert_eq!(zero.status.code(), Some(2));
    // 12 units: a set of 13 shards would leave one empty, so every shard of it is refused
    // before doing any work (not only the empty one), naming the experiment.
    for shard in ["13/13", "1/13"] {
        let empty = f.run(&out, Some(shard));
        assert!(!empty.status.success());
        assert!(
            stderr(&empty).contains("has 12 unit(s) (studies × repeats), so a set of 13 shards"),
            "{}",
            stderr(&empty)
        );
    }
    assert!(!out.join("trials.jsonl").exists());
    // The maze stage runs no units of its own to split.
    let maze = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/maze.flik");
    let refused = flik(&[
        os("run"),
        maze.as_os_str(),
        os("--out"),
        out.as_os_str(),
        os("--shard"),
        os("1/2"),
    ]);
    assert!(!refused.status.success());
    assert!(
        stderr(&refused).contains("is not split into shards"),
        "{}",
        stderr(&refused)
    );
    // A folder that is not a shard is named.
    ok(f.run(&f.path("whole"), None), "an unsharded run");
    let not_shard = f.merge(&f.path("m"), &[f.path("whole")]);
    assert!(stderr(&not_shard).contains("is not a shard"));
}

/// A shard's run through an evaluator that takes 40 ms a trial, slow enough to kill.
fn slow_spec(dir: &Path) -> PathBuf {
    let slow = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/evaluators/slow.py");
    let spec = dir.join("slow.flik");
    let text = format!(
        "experiment slow {{\n  evaluator command \"python3 {}\"\n  param x1 in [0, 4]\n  \
         maximize speed\n  optimizer bo {{ init = 3, iterations = 5 }}\n  repeat 4\n  \
         seed 3\n  figure learning_curve\n}}\n",
        slow.display()
    );
    std::fs::write(&spec, text).unwrap();
    spec
}

fn lines_in(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count())
}

#[test]
fn a_shard_killed_with_sigkill_resumes_and_merges() {
    let dir = tempfile::tempdir().unwrap();
    let spec = slow_spec(dir.path());
    let run = |out: &Path, shard: Option<&str>| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_flik"));
        command
            .arg("run")
            .arg(&spec)
            .arg("--out")
            .arg(out)
            .args(["--quiet", "--jobs", "1"]);
        if let Some(shard) = shard {
            command.args(["--shard", shard]);
        }
        command
    };
    let reference = dir.path().join("reference");
    ok(run(&reference, None).output().unwrap(), "the unsharded run");
    let shards: Vec<PathBuf> = (0..2).map(|i| dir.path().join(format!("s/{i}"))).collect();
    ok(run(&shards[1], Some("2/2")).output().unwrap(), "shard 2/2");

    // Shard 1/2 (4 units of 8 trials) is killed part-way, then run again.
    let log = shards[0].join("trials.jsonl");
    let mut child = run(&shards[0], Some("1/2"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while lines_in(&log) < 12 && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let logged = lines_in(&log);
    assert!((12..32).contains(&logged), "killed at {logged} of 32");
    let refused = Fixture::merge_dirs(&dir.path().join("merged"), &shards);
    assert!(
        stderr(&refused).contains("is incomplete"),
        "{}",
        stderr(&refused)
    );

    ok(
        run(&shards[0], Some("1/2")).output().unwrap(),
        "the resumed shard",
    );
    assert_eq!(lines_in(&log), 32);
    let merged = dir.path().join("merged");
    ok(Fixture::merge_dirs(&merged, &shards), "merge");
    assert_same_run(&merged, &reference);
}
