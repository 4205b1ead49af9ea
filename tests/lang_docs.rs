//! The docs are tested: every ```flik example in docs/*.md checks as it says (accepted, or
//! refused with the `error=E0NN` code it names), every error code the checker can report is
//! documented in docs/language.md, and the Python rig of docs/evaluator-protocol.md runs
//! through `flik run` with every trial succeeding.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

/// `(info string, body, line)` of every fenced block in `text`.
fn blocks(text: &str) -> Vec<(String, String, usize)> {
    let mut out = Vec::new();
    let mut current: Option<(String, String, usize)> = None;
    for (i, line) in text.lines().enumerate() {
        match (&mut current, line.strip_prefix("```")) {
            (None, Some(info)) => current = Some((info.trim().to_string(), String::new(), i + 1)),
            (Some(_), Some(_)) => out.extend(current.take()),
            (Some((_, body, _)), None) => {
                body.push_str(line);
                body.push('\n');
            }
            (None, None) => {}
        }
    }
    out
}

fn doc(name: &str) -> String {
    std::fs::read_to_string(Path::new("docs").join(name)).unwrap()
}

#[test]
fn every_flik_example_checks_as_documented() {
    let mut checked = 0;
    for name in ["language.md", "evaluator-protocol.md", "design.md"] {
        for (info, body, line) in blocks(&doc(name)) {
            let mut words = info.split_whitespace();
            if words.next() != Some("flik") {
                continue;
            }
            let expected = words.find_map(|w| w.strip_prefix("error="));
            let place = format!("docs/{name}:{line}");
            let result = flik::load::load_bytes(&place, body.as_bytes(), &[]);
            match (expected, result) {
                (None, Ok(_)) => {}
                (None, Err(d)) => panic!("{place} should be accepted:\n{d}"),
                (Some(code), Ok(_)) => panic!("{place} should fail with {code}"),
                (Some(code), Err(d)) => {
                    let codes = d.codes();
                    assert!(
                        codes.iter().any(|c| c == &format!("flik::{code}")),
                        "{place} should fail with {code}, got {codes:?}:\n{d}"
                    );
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 40, "only {checked} examples found");
}

#[test]
fn every_error_code_is_documented() {
    let diag = std::fs::read_to_string("src/diag.rs").unwrap();
    let language = doc("language.md");
    let mut codes: Vec<&str> = diag
        .split("code(flik::")
        .skip(1)
        .filter_map(|rest| rest.get(..4))
        .collect();
    codes.sort_unstable();
    codes.dedup();
    assert!(codes.len() >= 30, "{codes:?}");
    for code in codes {
        assert!(
            language.contains(&format!("| {code} |")),
            "{code} is not in docs/language.md's table"
        );
        assert!(
            language.contains(&format!("error={code}")) || language.contains(&format!("{code}  ")),
            "{code} has no example in docs/language.md"
        );
    }
}

#[test]
fn the_python_rig_runs_every_trial() {
    if std::process::Command::new("python3")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("python3 not found; skipping the rig");
        return;
    }
    let protocol = doc("evaluator-protocol.md");
    let all = blocks(&protocol);
    let rig = &all.iter().find(|(info, _, _)| info == "python").unwrap().1;
    let spec = &all.iter().find(|(info, _, _)| info == "flik").unwrap().1;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rig.py"), rig).unwrap();
    std::fs::write(dir.path().join("rig.flik"), spec).unwrap();
    let out = dir.path().join("out");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_flik"))
        .arg("run")
        .arg(dir.path().join("rig.flik"))
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .status()
        .unwrap();
    assert!(status.success());
    let trials = std::fs::read_to_string(out.join("trials.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = trials
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 8, "{trials}");
    for t in &lines {
        assert_eq!(t["status"], "ok", "{t}");
        assert!(t["metrics"]["y"].as_f64().unwrap() >= 0.397);
    }
}
