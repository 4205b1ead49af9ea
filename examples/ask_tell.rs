#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Bayesian optimisation of your own Rust function through the ask/tell API.
//!
//! `cargo run --release --example ask_tell`

use flik::opt::{build, default_spec, Observation, Outcome, Problem};
use flik::spec::{OptimizerKind, Sense};

/// Any function of the parameters: here a tilted, bumpy bowl with its minimum near (1.2, -0.7).
fn my_cost(x: &[f64]) -> f64 {
    (x[0] - 1.2).powi(2)
        + 2.0 * (x[1] + 0.7).powi(2)
        + 0.3 * (3.0 * x[0]).sin() * (2.0 * x[1]).cos()
}

fn main() {
    let problem = Problem::new(vec![(-3.0, 3.0), (-3.0, 3.0)], vec![Sense::Minimize]);
    let spec = default_spec(OptimizerKind::Bo, 8, 22);
    let mut optimizer = build(&spec, problem, 42).unwrap();

    let mut best = (f64::INFINITY, Vec::new());
    for trial in 0..spec.trials() {
        let x = optimizer.ask(&[]).unwrap();
        let cost = my_cost(&x);
        if cost < best.0 {
            best = (cost, x.clone());
        }
        println!(
            "trial {trial:2}: x = [{:+.4}, {:+.4}]  cost = {cost:.6}",
            x[0], x[1]
        );
        optimizer.tell(Observation {
            x,
            context: vec![],
            outcome: Outcome::Values(vec![cost]),
        });
    }
    println!("best observed: x = {:?}, cost = {:.6}", best.1, best.0);
    let recommended = optimizer.recommend(&[]).unwrap();
    println!(
        "model's recommendation: x = {recommended:?}, cost = {:.6}",
        my_cost(&recommended)
    );
}
