//! Every paper spec in specs/ runs end to end at a tiny budget through `--set` (the built-in
//! hexapod, the real optimizers); the summary's figure data is pinned, rounded, per spec.
//! `maze.flik` (reuse + planning) is covered end to end by tests/maze_run.rs at its own
//! reduced budget, so it is skipped here.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::run::{run_file, RunOptions};
use std::path::Path;

fn round(value: &serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::Number(n) if n.is_f64() => {
            let f = n.as_f64().unwrap_or_default();
            serde_json::json!((f * 1e3).round() / 1e3)
        }
        serde_json::Value::Array(a) => a.iter().map(round).collect(),
        serde_json::Value::Object(o) => o.iter().map(|(k, v)| (k.clone(), round(v))).collect(),
        other => other.clone(),
    }
}

/// Fields of one CSV line (RFC 4180: quoted fields may hold commas, `""` is a quote).
fn csv_fields(line: &str) -> Vec<String> {
    let (mut fields, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    fields.push(cur);
    fields
}

/// Every CSV in `dir` has as many fields in each row as in its header.
fn assert_csvs_are_rectangular(dir: &Path, name: &str) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|x| x != "csv") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let width = csv_fields(lines.next().unwrap_or_default()).len();
        for (i, line) in lines.enumerate() {
            assert_eq!(
                csv_fields(line).len(),
                width,
                "{name}: {} row {}: {line}",
                path.display(),
                i + 2
            );
        }
    }
}

#[test]
fn paper_specs_run_at_a_tiny_budget() {
    let sets: Vec<String> = ["repeat=1", "optimizer.init=2", "optimizer.iterations=1"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let specs = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let mut files: Vec<_> = std::fs::read_dir(&specs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "flik"))
        .collect();
    files.sort();
    assert!(files.len() >= 5);
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        if name == "maze" {
            continue;
        }
        let (spec, _) = flik::load::load(&path, &sets).unwrap_or_else(|d| panic!("{d:?}"));
        let out = tempfile::tempdir().unwrap();
        let options = RunOptions {
            out: Some(out.path().to_path_buf()),
            jobs: 2,
            quiet: true,
            overrides_text: sets.clone(),
            ..RunOptions::default()
        };
        let started = std::time::Instant::now();
        let result = run_file(&spec, &path, &options);
        eprintln!("{name}: {:.1} s", started.elapsed().as_secs_f64());
        let report = result.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            report.experiments[0].stops.is_empty(),
            "{name}: {:?}",
            report.experiments[0].stops
        );
        // Study names such as `cbo@target_x=39.2314,target_y=7.8036` hold commas.
        assert_csvs_are_rectangular(out.path(), &name);
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.path().join("summary.json")).unwrap(),
        )
        .unwrap();
        let studies: Vec<serde_json::Value> = summary["studies"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| serde_json::json!({"name": s["name"], "role": s["role"], "failed": s["failed"]}))
            .collect();
        insta::assert_json_snapshot!(
            format!("paper_spec_{name}"),
            serde_json::json!({"trials": summary["trials"], "studies": studies, "figures": round(&summary["figures"])})
        );
    }
}
