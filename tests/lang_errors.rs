//! Every bad input in tests/bad/ (glob-driven) is rejected with a located message; the rendered
//! message is pinned as a snapshot. Also `--set` errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;

fn located(rendered: &str, name: &str) -> bool {
    rendered.lines().any(|l| {
        l.trim_start()
            .strip_prefix("--> ")
            .and_then(|rest| rest.strip_prefix(name))
            .and_then(|rest| rest.strip_prefix(':'))
            .is_some_and(|lc| {
                let mut it = lc.split(':');
                it.next().is_some_and(|x| x.parse::<usize>().is_ok())
                    && it.next().is_some_and(|x| x.parse::<usize>().is_ok())
            })
    })
}

#[test]
fn bad_inputs_are_located_and_pinned() {
    let mut codes = BTreeSet::new();
    let mut files = 0;
    insta::glob!("bad/*.flik", |path| {
        let name = format!("bad/{}", path.file_name().unwrap().to_string_lossy());
        let bytes = std::fs::read(path).unwrap();
        let err = match flik::load::load_bytes(&name, &bytes, &[]) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => e,
        };
        assert_eq!(err.exit_code(), 1, "{name}");
        let rendered = err.to_string();
        assert!(
            located(&rendered, &name),
            "{name} has no file:line:col:\n{rendered}"
        );
        codes.extend(err.codes());
        files += 1;
        insta::assert_snapshot!(rendered);
    });
    assert!(files >= 25, "only {files} bad inputs");
    assert!(
        codes.len() >= 25,
        "only {} error kinds: {codes:?}",
        codes.len()
    );
}

#[test]
fn set_errors_point_into_the_argument() {
    let path = std::path::Path::new("specs/walk_straight.flik");
    let cases = [
        "repeat",
        "repaet=3",
        "repeat=",
        "repeat=0",
        "optimizer.iterations=ten",
        "optimizer.acquisition=eii",
        "trial=3 mm",
        "optimizer.init=(((",
        "optimizer.rho=0.1",
    ];
    let mut out = String::new();
    for (i, c) in cases.iter().enumerate() {
        let err = flik::load::load(path, &[c.to_string()]).expect_err(c);
        let rendered = err.to_string();
        assert!(
            located(&rendered, &format!("--set #{}", 1)),
            "--set {c} not located:\n{rendered}"
        );
        let _ = i;
        out.push_str(&format!("$ --set {c}\n{rendered}\n"));
    }
    insta::assert_snapshot!(out);
}

#[test]
fn a_set_that_no_experiment_takes_is_an_error() {
    let cases = [
        ("specs/walk_straight.flik", "plan.steps=3"),
        ("specs/maze.flik", "optimizer.init=4"),
        ("specs/maze.flik", "design=sobol"),
    ];
    let mut out = String::new();
    for (path, set) in cases {
        let err = flik::load::load(std::path::Path::new(path), &[set.to_string()]).expect_err(set);
        let rendered = err.to_string();
        assert!(
            located(&rendered, "--set #1"),
            "{set} not located:\n{rendered}"
        );
        out.push_str(&format!("$ flik run {path} --set {set}\n{rendered}\n"));
    }
    // Taken by one experiment of a file is enough (curve takes optimizer.*, the maze plan.*).
    for set in ["repeat=2", "optimizer.iterations=5"] {
        flik::load::load(
            std::path::Path::new("specs/walk_straight.flik"),
            &[set.to_string()],
        )
        .expect(set);
    }
    insta::assert_snapshot!(out);
}

#[test]
fn every_error_in_a_file_is_reported() {
    let text = std::fs::read("tests/bad/29_several_syntax_errors.flik").unwrap();
    let err = flik::load::load_bytes("x.flik", &text, &[]).unwrap_err();
    assert_eq!(err.len(), 4);
    let text = std::fs::read("tests/bad/13_missing_everything.flik").unwrap();
    let err = flik::load::load_bytes("x.flik", &text, &[]).unwrap_err();
    assert_eq!(err.codes(), ["flik::E031", "flik::E031", "flik::E031"]);
}

#[test]
fn hostile_inputs_are_rejected_without_panicking() {
    let long_line = format!(
        "experiment a {{ param x in [0, 1] # {} }}",
        "x".repeat(1 << 20)
    );
    let nested = format!(
        "experiment a {{ maximize {}speed{} }}",
        "[".repeat(10_000),
        "]".repeat(10_000)
    );
    let negs = format!("experiment a {{ maximize {}speed }}", "-".repeat(100_000));
    let garbage: Vec<u8> = (0..100_000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    for bytes in [
        long_line.as_bytes(),
        nested.as_bytes(),
        negs.as_bytes(),
        &garbage[..],
    ] {
        let err = flik::load::load_bytes("h.flik", bytes, &[]).unwrap_err();
        assert!(located(&err.to_string(), "h.flik"), "{}", err);
    }
}

#[test]
fn backtracking_bombs_stop_quickly() {
    // Points inside calls inside points make a PEG re-parse each level twice; the parser's
    // call limit turns that into a located error instead of a hang.
    let mut s = String::from("x");
    for _ in 0..30 {
        s = format!("(f({s}), 1)");
    }
    let text = format!(
        "experiment a {{\n  evaluator command \"x\"\n  param x in [0, 1]\n  context c in [0, 1] train [{s}]\n  maximize y\n  optimizer cbo\n}}\n"
    );
    let start = std::time::Instant::now();
    let err = flik::load::load_bytes("b.flik", text.as_bytes(), &[]).unwrap_err();
    assert!(located(&err.to_string(), "b.flik"));
    assert_eq!(err.codes(), ["flik::E001"], "{err}");
    assert!(start.elapsed().as_secs() < 20);
}

#[test]
fn reuse_is_checked_against_the_other_file() {
    let err =
        flik::load::load(std::path::Path::new("tests/reuse/bad_reuse.flik"), &[]).unwrap_err();
    assert_eq!(
        err.codes(),
        ["flik::E052", "flik::E052", "flik::E052"],
        "{err}"
    );
    insta::assert_snapshot!(err.to_string());
    // The paper's maze reuses curve.flik, which checks and has the same parameters.
    flik::load::load(std::path::Path::new("specs/maze.flik"), &[]).unwrap();
}

#[test]
fn set_reaches_the_plan_risk_and_refine() {
    let path = std::path::Path::new("specs/maze.flik");
    let sets = ["plan.risk=0.2".to_string(), "plan.refine=3".to_string()];
    let (spec, _) = flik::load::load(path, &sets).expect("maze with --set plan.*");
    let plans: Vec<_> = spec
        .experiments
        .iter()
        .filter_map(|e| e.plan.as_ref())
        .collect();
    assert!(!plans.is_empty(), "specs/maze.flik has a plan");
    for plan in plans {
        assert_eq!(plan.risk, 0.2);
        assert_eq!(plan.refine, 3);
    }
    let err = flik::load::load(path, &["plan.risk=1.5".to_string()]).expect_err("risk 1.5");
    assert!(located(&err.to_string(), "--set #1"), "{err}");
}

#[test]
fn a_plan_needs_a_source_that_runs_the_trials_it_learns_from() {
    let err = flik::load::load(std::path::Path::new("tests/reuse/chains.flik"), &[]).unwrap_err();
    assert_eq!(
        err.codes(),
        ["flik::E052", "flik::E052", "flik::E052"],
        "{err}"
    );
    insta::assert_snapshot!(err.to_string());
}

#[test]
fn an_integer_literal_is_read_exactly() {
    // 2^53 + 1 does not survive a trip through f64; the spec and --set both keep it.
    let text = "experiment a {\n  param freq in [1, 60]\n  maximize speed\n  \
                optimizer random { iterations = 2 }\n  seed 9007199254740993\n}\n";
    let (spec, _) = flik::load::load_bytes("a.flik", text.as_bytes(), &[]).unwrap();
    assert_eq!(spec.experiments[0].seed, 9_007_199_254_740_993);
    let sets = ["seed=18446744073709551615".to_string()];
    let (spec, _) = flik::load::load_bytes("a.flik", text.as_bytes(), &sets).unwrap();
    assert_eq!(spec.experiments[0].seed, u64::MAX);
    let sets = ["seed=18446744073709551616".to_string()];
    let err = flik::load::load_bytes("a.flik", text.as_bytes(), &sets).unwrap_err();
    assert_eq!(err.codes(), ["flik::E023"], "{err}");
}

#[test]
fn a_byte_order_mark_is_not_part_of_the_spec() {
    let text = "\u{feff}experiment a {\n  param freq in [1, 60]\n  maximize speed\n  \
                optimizer random { iterations = 2 }\n}\n";
    let (spec, _) = flik::load::load_bytes("bom.flik", text.as_bytes(), &[]).unwrap();
    assert_eq!(spec.experiments[0].name, "a");
}

#[test]
fn optimizer_sets_skip_a_plan_experiment_that_runs_no_optimizer() {
    // A file of curve and its maze: `--set optimizer.init` is for curve; the maze runs no
    // optimizer, so the setting does not apply to it (it used to be an E041 error there).
    let curve = std::fs::read_to_string("specs/curve.flik").unwrap();
    let maze = std::fs::read_to_string("specs/maze.flik").unwrap().replace(
        "data  from \"curve.flik\"",
        "data from \"both.flik\" experiment curve",
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("both.flik");
    std::fs::write(&path, format!("{curve}\n{maze}")).unwrap();
    let sets = ["optimizer.init=6".to_string(), "plan.grid=3".to_string()];
    let (spec, _) = flik::load::load(&path, &sets).unwrap();
    assert_eq!(spec.experiments[0].optimizer.init, 6);
    assert_eq!(spec.experiments[1].plan.as_ref().unwrap().grid, 3);
}
