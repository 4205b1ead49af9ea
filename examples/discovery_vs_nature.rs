//! The gait-discovery figure (paper Fig. 8): the Pareto front of the free gait (discovery.flik,
//! all repeats) against the fronts of the four nature-inspired gaits (pareto.flik), from two
//! finished runs' `summary.json`.
//!
//! `cargo run --release --example discovery_vs_nature -- runs/discovery runs/pareto OUT.svg`
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::report::{self, Figure, ParetoFronts, PointSet};
use flik::spec::Sense;
use serde_json::Value;

fn fronts(summary: &Value) -> Vec<(String, Vec<(f64, f64)>)> {
    summary["figures"]["pareto_front"]["series"]
        .as_array()
        .expect("a pareto_front figure")
        .iter()
        .map(|s| {
            let mut front: Vec<(f64, f64)> = s["front"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    let o = &p["objectives"];
                    (o[0].as_f64().unwrap(), o[1].as_f64().unwrap())
                })
                .collect();
            front.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
            (s["study"].as_str().unwrap().to_string(), front)
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (discovery, nature, out) = match args.as_slice() {
        [_, d, n, o] => (d.clone(), n.clone(), o.clone()),
        _ => {
            eprintln!("usage: discovery_vs_nature DISCOVERY_RUN PARETO_RUN OUT.svg");
            std::process::exit(2);
        }
    };
    let read = |dir: &str| -> Value {
        let text = std::fs::read_to_string(std::path::Path::new(dir).join("summary.json"))
            .unwrap_or_else(|e| panic!("{dir}/summary.json: {e}"));
        serde_json::from_str(&text).unwrap()
    };
    let mut sets = Vec::new();
    for (name, front) in fronts(&read(&discovery)) {
        if name != "combined" {
            sets.push(PointSet {
                label: format!("discovered ({name}, 5 × 250 trials)"),
                points: Vec::new(),
                front,
            });
        }
    }
    for (name, front) in fronts(&read(&nature)) {
        if name != "combined" {
            sets.push(PointSet {
                label: format!("{name} (50 trials)"),
                points: Vec::new(),
                front,
            });
        }
    }
    // Best of all: where each front stands, printed for REPRODUCTION.md.
    for s in &sets {
        let fastest = s
            .front
            .iter()
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max);
        println!(
            "{}: {} front points, fastest {:.3} cm/s",
            s.label,
            s.front.len(),
            fastest
        );
    }
    let figure = Figure::ParetoFronts(ParetoFronts {
        title: "Discovered gaits vs the nature-inspired gaits".into(),
        x_label: "speed (cm/s, maximize)".into(),
        y_label: "cost of transport (minimize)".into(),
        senses: (Sense::Maximize, Sense::Minimize),
        sets,
    });
    report::render_svg(&figure, std::path::Path::new(&out)).unwrap();
    println!("wrote {out}");
}
