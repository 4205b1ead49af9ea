//! The layers: a module may name (`crate::x`) only the modules below it. Each file under
//! src/ is scanned for `crate::<module>` and checked against the table; a lower layer that
//! names a higher one (e.g. `primitives`, `report`, `opt`, `gp`, `sim` or `cpg` naming
//! `crate::run`) fails the test, naming the file and the line.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

/// What each top-level module may name. The stages run
/// load → syntax → check → plan/run → summarize → report; subsystems (`trials`, the model
/// layers) sit below the stages that use them, and `report` names neither `run` nor
/// `summarize`.
const ALLOWED: &[(&str, &[&str])] = &[
    ("diag", &[]),
    ("spec", &["diag"]),
    ("syntax", &["diag", "spec"]),
    ("load", &["diag", "spec", "syntax", "check"]),
    (
        "check",
        &[
            "diag",
            "spec",
            "syntax",
            "load",
            "cpg",
            "opt",
            "eval",
            "sim",
            "primitives",
        ],
    ),
    ("cpg", &["spec"]),
    ("gp", &["spec"]),
    ("eval", &["spec"]),
    ("opt", &["spec", "gp"]),
    ("sim", &["spec", "cpg", "eval"]),
    ("primitives", &["spec", "gp", "cpg", "sim", "eval", "opt"]),
    ("trials", &["spec"]),
    ("shard", &[]),
    ("report", &["spec", "opt"]),
    // The controller figures recompute a representative gait's CPG output (cpg, sim, eval);
    // the maze summary reads the planner's plan and g's calibration (primitives).
    (
        "summarize",
        &[
            "spec",
            "opt",
            "cpg",
            "sim",
            "eval",
            "primitives",
            "trials",
            "report",
        ],
    ),
    (
        "run",
        &[
            "spec",
            "diag",
            "syntax",
            "check",
            "load",
            "cpg",
            "sim",
            "gp",
            "opt",
            "eval",
            "primitives",
            "trials",
            "summarize",
            "report",
            "shard",
        ],
    ),
    (
        "cli",
        &[
            "spec",
            "diag",
            "syntax",
            "check",
            "load",
            "run",
            "report",
            "summarize",
            "trials",
            "shard",
        ],
    ),
];

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level module a file under src/ belongs to (None for lib.rs and main.rs).
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let relative = file.strip_prefix(src).unwrap();
    let first = relative
        .components()
        .next()?
        .as_os_str()
        .to_str()?
        .to_string();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    (name != "lib" && name != "main").then_some(name)
}

#[test]
fn no_module_names_a_layer_above_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let mut broken = Vec::new();
    for file in &all {
        let Some(module) = module_of(&src, file) else {
            continue;
        };
        let allowed = ALLOWED
            .iter()
            .find(|(m, _)| *m == module)
            .map(|(_, a)| *a)
            .unwrap_or_else(|| panic!("{module} (from {}) is not in the table", file.display()));
        let text = std::fs::read_to_string(file).unwrap();
        for (number, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or_default();
            for (at, _) in code.match_indices("crate::") {
                let named: String = code[at + 7..]
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if named != module && !named.is_empty() && !allowed.contains(&named.as_str()) {
                    broken.push(format!(
                        "{}:{}: {module} names crate::{named}",
                        file.strip_prefix(&src).unwrap().display(),
                        number + 1
                    ));
                }
            }
        }
    }
    assert!(
        broken.is_empty(),
        "imports up the layers:\n{}",
        broken.join("\n")
    );
}
