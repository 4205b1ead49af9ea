//! The optimizer benchmark suite: runs every spec in `examples/suite/` through the same
//! check → run → log path as `flik run` (10 repeats each, fresh, into `target/suite/`), reads
//! the logged trials back and writes `BENCHMARKS.md` (medians and quartiles of simple regret
//! at 10/20/30/50 evaluations, or of the hypervolume at 20/50/100, beside the peers' figures
//! from issue 13, and wall times) and `examples/suite/curves.csv` (per-trial curves of every
//! repeat).
//!
//! `cargo run --release --example suite [NAME…]` (names: spec file stems; default all).

use flik::eval::benchmarks::functions::*;
use flik::opt::pareto::hypervolume;
use flik::run::log::TrialRecord;
use flik::run::{run_file, RunOptions};
use flik::spec::Sense;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How a problem is scored: the known minimum (simple regret), or a hypervolume reference.
enum Score {
    Regret(f64),
    Hypervolume(Vec<f64>, f64),
}

fn score_of(problem: &str) -> Score {
    match problem {
        "branin" => Score::Regret(BRANIN_MIN),
        "hartmann3" => Score::Regret(HARTMANN3_MIN),
        "hartmann6" | "hartmann6_batch" => Score::Regret(HARTMANN6_MIN),
        "ackley" | "rosenbrock" => Score::Regret(0.0),
        "styblinski_tang" => Score::Regret(4.0 * STYBLINSKI_TANG_MIN_PER_DIM),
        // True-front hypervolumes at the usual literature references.
        "zdt1" => Score::Hypervolume(vec![1.1, 1.1], 1.21 - 1.0 / 3.0),
        "zdt2" => Score::Hypervolume(vec![1.1, 1.1], 1.21 - 2.0 / 3.0),
        "zdt3" => Score::Hypervolume(vec![1.1, 1.1], f64::NAN),
        "branin_currin" => Score::Hypervolume(vec![18.0, 6.0], 59.36),
        "dtlz2" => Score::Hypervolume(vec![1.1, 1.1, 1.1], DTLZ2_HV_REF11),
        _ => Score::Regret(f64::NAN),
    }
}

/// Peer figures from issue 13 (median at the last budget), where measured.
fn peers(experiment: &str) -> &'static str {
    match experiment {
        "hartmann6_bo" => {
            "Optuna GP 0.00165, BoTorch logEI 0.049, skopt EI 0.0103, random 1.53 (10 + 40)"
        }
        "zdt1_ehvi" | "zdt1_parego" => {
            "Optuna GP 0.8286, skopt ParEGO 0.687, BoTorch ParEGO 0.658, MOTPE 0.177, random 0"
        }
        _ => "",
    }
}

fn quartiles(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| {
        let h = (v.len() - 1) as f64 * p;
        let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
        v[lo] + (h - lo as f64) * (v[hi] - v[lo])
    };
    (q(0.25), q(0.5), q(0.75))
}

/// Per-repeat curves: best-so-far regret, or the hypervolume of the first t trials.
fn curves(records: &[TrialRecord], score: &Score) -> BTreeMap<usize, Vec<f64>> {
    let mut by_repeat: BTreeMap<usize, Vec<&TrialRecord>> = BTreeMap::new();
    for r in records {
        by_repeat.entry(r.repeat).or_default().push(r);
    }
    by_repeat
        .into_iter()
        .map(|(repeat, mut trials)| {
            trials.sort_by_key(|r| r.trial);
            let mut out = Vec::with_capacity(trials.len());
            match score {
                Score::Regret(min) => {
                    let mut best = f64::INFINITY;
                    for t in &trials {
                        if let Some(&v) = t.objectives.first().filter(|_| t.is_ok()) {
                            best = best.min(v);
                        }
                        out.push(best - min);
                    }
                }
                Score::Hypervolume(reference, _) => {
                    let senses = vec![Sense::Minimize; reference.len()];
                    let mut pts: Vec<Vec<f64>> = Vec::new();
                    for t in &trials {
                        if t.is_ok() && t.objectives.len() == reference.len() {
                            pts.push(t.objectives.clone());
                        }
                        out.push(hypervolume(&pts, &senses, reference));
                    }
                }
            }
            (repeat, out)
        })
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let suite = root.join("examples/suite");
    let wanted: Vec<String> = std::env::args().skip(1).collect();
    let mut specs: Vec<PathBuf> = std::fs::read_dir(&suite)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "flik"))
        .filter(|p| {
            wanted.is_empty()
                || p.file_stem()
                    .is_some_and(|s| wanted.iter().any(|w| w.as_str() == s))
        })
        .collect();
    specs.sort();
    let mut single = String::new();
    let mut multi = String::new();
    let mut csv = String::from("experiment,repeat,trial,value\n");
    for path in &specs {
        let problem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        let (spec, _) = flik::load::load(path, &[]).map_err(|d| format!("{d:?}"))?;
        let out = root.join("target/suite").join(&problem);
        let options = RunOptions {
            out: Some(out.clone()),
            seed: None,
            jobs: 0,
            quiet: true,
            fresh: true,
            overrides_text: Vec::new(),
            experiment: None,
        };
        let score = score_of(&problem);
        for experiment in &spec.experiments {
            let one = flik::spec::Spec {
                experiments: vec![experiment.clone()],
            };
            let dir = out.join(&experiment.name);
            let started = Instant::now();
            run_file(
                &one,
                path,
                &RunOptions {
                    out: Some(dir.clone()),
                    ..options.clone()
                },
            )?;
            let seconds = started.elapsed().as_secs_f64();
            let records = read_trials(&dir)?;
            let curves = curves(&records, &score);
            for (repeat, c) in &curves {
                for (t, v) in c.iter().enumerate() {
                    let _ = writeln!(csv, "{},{repeat},{},{v:e}", experiment.name, t + 1);
                }
            }
            let at = |n: usize| {
                quartiles(
                    curves
                        .values()
                        .filter_map(|c| c.get(n - 1).copied())
                        .collect(),
                )
            };
            let cell = |n: usize| {
                let (a, b, c) = at(n);
                format!("{b:.3e} [{a:.2e}, {c:.2e}]")
            };
            match &score {
                Score::Regret(_) => {
                    let _ = writeln!(
                        single,
                        "| {} | {} | {} | {} | {} | {:.1} | {} |",
                        experiment.name,
                        cell(10),
                        cell(20),
                        cell(30),
                        cell(50),
                        seconds,
                        peers(&experiment.name)
                    );
                }
                Score::Hypervolume(reference, truth) => {
                    let hv = |n: usize| {
                        let (a, b, c) = at(n);
                        format!("{b:.4} [{a:.4}, {c:.4}]")
                    };
                    let _ = writeln!(
                        multi,
                        "| {} | {:?} | {} | {} | {} | {} | {:.1} | {} |",
                        experiment.name,
                        reference,
                        if truth.is_finite() {
                            format!("{truth:.4}")
                        } else {
                            "".into()
                        },
                        hv(20),
                        hv(50),
                        hv(100),
                        seconds,
                        peers(&experiment.name)
                    );
                }
            }
            eprintln!("{}: {seconds:.1} s", experiment.name);
        }
    }
    let mut md = String::from(
        "# Optimizer benchmarks\n\n\
         Written by `cargo run --release --example suite` from the specs in `examples/suite/`\n\
         (run through the same check → run → log path as `flik run`; 10 repeats each, one\n\
         seed per repeat). Cells: median [first quartile, third quartile] over the 10\n\
         repeats. Wall time: the whole experiment (10 repeats, parallel over the machine's\n\
         cores, on a shared 2-core machine). Peer figures are from issue 13 (10 seeds each,\n\
         measured through the external evaluator). Per-trial curves of every repeat:\n\
         `examples/suite/curves.csv`.\n\n\
         ## Single objective: simple regret after n evaluations (10 initial + BO)\n\n\
         | experiment | n = 10 | n = 20 | n = 30 | n = 50 | wall s | peers at 50 |\n\
         |---|---|---|---|---|---|---|\n",
    );
    md.push_str(&single);
    md.push_str(
        "\n## Multi-objective: hypervolume of the first n evaluations\n\n\
         | experiment | reference | true front | n = 20 | n = 50 | n = 100 | wall s | peers at 100 |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    md.push_str(&multi);
    if wanted.is_empty() {
        // The sections written by hand (from the first heading that says so) are kept.
        let path = root.join("BENCHMARKS.md");
        let old = std::fs::read_to_string(&path).unwrap_or_default();
        let by_hand = old.match_indices("\n## ").map(|(i, _)| i).find(|&i| {
            old[i + 1..]
                .lines()
                .next()
                .is_some_and(|heading| heading.contains("written by hand"))
        });
        if let Some(at) = by_hand {
            md.push_str(&old[at..]);
        }
        std::fs::write(&path, md)?;
        std::fs::write(suite.join("curves.csv"), csv)?;
    } else {
        print!("{md}");
    }
    Ok(())
}

fn read_trials(dir: &Path) -> Result<Vec<TrialRecord>, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(dir.join("trials.jsonl"))?;
    let mut out = Vec::new();
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        out.push(serde_json::from_str(line)?);
    }
    Ok(out)
}
