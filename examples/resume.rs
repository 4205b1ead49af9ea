#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Resuming an optimisation from its told history: a fresh optimizer with the same seed that
//! is re-told the log proposes exactly what the interrupted one would have.
//!
//! `cargo run --release --example resume`

use flik::eval::benchmarks::functions::{branin, BRANIN_BOUNDS, BRANIN_MIN};
use flik::opt::{build, default_spec, Observation, Outcome, Problem};
use flik::spec::{OptimizerKind, Sense};

fn evaluate(x: &[f64]) -> Observation {
    Observation {
        x: x.to_vec(),
        context: vec![],
        outcome: Outcome::Values(vec![branin(x)]),
    }
}

fn main() {
    let problem = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Minimize]);
    let spec = default_spec(OptimizerKind::Bo, 10, 30);
    let seed = 7;

    // A first session runs 20 trials, keeps its history (e.g. a trials.jsonl) and stops.
    let mut first = build(&spec, problem.clone(), seed).unwrap();
    let mut history = Vec::new();
    for _ in 0..20 {
        let x = first.ask(&[]).unwrap();
        let observation = evaluate(&x);
        first.tell(observation.clone());
        history.push(observation);
    }
    let would_have_asked = first.ask(&[]).unwrap();
    drop(first);

    // A later session rebuilds the optimizer, tells it the saved history and continues.
    let mut resumed = build(&spec, problem, seed).unwrap();
    for observation in history {
        resumed.tell(observation);
    }
    let next = resumed.ask(&[]).unwrap();
    assert_eq!(next, would_have_asked);
    println!(
        "resumed after 20 trials; next proposal {next:?} (identical to the uninterrupted run)"
    );
    for _ in 20..spec.trials() {
        let x = resumed.ask(&[]).unwrap();
        resumed.tell(evaluate(&x));
    }
    let best = resumed
        .observations()
        .iter()
        .filter_map(|o| match &o.outcome {
            Outcome::Values(v) => Some(v[0]),
            Outcome::Failed => None,
        })
        .fold(f64::INFINITY, f64::min);
    println!(
        "after {} trials: best Branin value {best:.6} (regret {:.2e})",
        spec.trials(),
        best - BRANIN_MIN
    );
}
