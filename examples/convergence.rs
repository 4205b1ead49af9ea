//! The robot model's step-size convergence table (issue 11): every case of
//! `flik::sim::convergence::full_cases` at the model's stepping against a reference at a
//! quarter of its dt, with each checked metric's error over its tolerance (≤ 1 passes).
//!
//! `cargo run --release --example convergence [-- --dt 1/480 --substeps 2 --seconds 1 --reduced
//! --set NAME=VALUE --perturb DFREQ --average N --time N]`
//!
//! `--average N` compares the means over 2N+1 points (freq shifted by multiples of
//! `NEIGHBOUR_SPACING`) instead of single points: dy and heading are chaotic in the point.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use flik::sim::convergence::{compare, full_cases, reduced_cases, reference_stepping, Robots};
use flik::sim::{RobotModel, Stepping};

fn parse_dt(s: &str) -> f64 {
    match s.split_once('/') {
        Some((a, b)) => a.parse::<f64>().unwrap() / b.parse::<f64>().unwrap(),
        None => s.parse().unwrap(),
    }
}

fn time_one_trial(model: RobotModel, stepping: Stepping, n: usize) {
    let setup = flik::sim::TrialSetup {
        model,
        stepping,
        ..flik::sim::TrialSetup::flat()
    };
    let hex = flik::sim::Hexapod::new(&setup).unwrap();
    let p = flik::cpg::CpgParams::symmetric(
        53.0,
        -1.3,
        1.0,
        flik::cpg::builtin_gait("tripod").unwrap(),
    );
    let mut ms: Vec<f64> = (0..n)
        .map(|_| {
            let t = std::time::Instant::now();
            std::hint::black_box(hex.simulate(&p, 1.0).unwrap());
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    println!(
        "1-s tripod trial at dt 1/{:.0} x{}: median {:.2} ms, min {:.2} ms over {n}",
        1.0 / stepping.dt,
        stepping.substeps,
        ms[n / 2],
        ms[0]
    );
}

fn main() {
    let mut stepping = Stepping::default();
    let mut seconds = 1.0;
    let mut reduced = false;
    let mut perturb = 0.0;
    let mut overrides = std::collections::BTreeMap::new();
    let mut time_trials = None;
    let mut average = 0;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--dt" => stepping.dt = parse_dt(&args.next().unwrap()),
            "--substeps" => stepping.substeps = args.next().unwrap().parse().unwrap(),
            "--seconds" => seconds = args.next().unwrap().parse().unwrap(),
            "--reduced" => reduced = true,
            // A robot-model override, e.g. `--set retract_rate=3` (sim units, as in a spec).
            "--set" => {
                let kv = args.next().unwrap();
                let (k, v) = kv.split_once('=').unwrap();
                overrides.insert(k.to_string(), v.parse::<f64>().unwrap());
            }
            // Shifts every case's freq (rad/s): how sensitive the metrics are to the point.
            "--perturb" => perturb = args.next().unwrap().parse().unwrap(),
            // Compares means over 2N+1 neighbouring freqs (chaos; see the sim module docs).
            "--average" => average = args.next().unwrap().parse::<usize>().unwrap(),
            // Times N 1-s tripod trials (best walk point) and prints the median.
            "--time" => time_trials = Some(args.next().unwrap().parse::<usize>().unwrap()),
            other => panic!("unknown argument {other}"),
        }
    }
    let reference = reference_stepping(stepping);
    println!(
        "dt 1/{:.0} s, {} substeps vs reference 1/{:.0} s; {seconds} s trials; means over {} points",
        1.0 / stepping.dt,
        stepping.substeps,
        1.0 / reference.dt,
        2 * average + 1
    );
    println!(
        "| gait | point (freq, phase, amp_l, amp_r) | speed cm/s | dx mm | dy mm | energy J | heading ° | worst err/tol |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let model = RobotModel::with_overrides(&overrides).unwrap();
    if let Some(n) = time_trials {
        time_one_trial(model, stepping, n);
        return;
    }
    let (mut coarse, mut fine) = (
        Robots::new(model.clone(), stepping),
        Robots::new(model, reference),
    );
    let mut cases = if reduced {
        reduced_cases()
    } else {
        full_cases()
    };
    for c in cases.iter_mut() {
        c.params.freq += perturb;
    }
    let mut worst: Vec<(String, f64, String)> = Vec::new();
    let (mut failed, t0) = (0, std::time::Instant::now());
    for case in &cases {
        let a = coarse.run_mean(case, seconds, average).unwrap();
        let b = fine.run_mean(case, seconds, average).unwrap();
        let checks = compare(&a, &b);
        let cell = |name: &str| {
            let c = checks.iter().find(|c| c.name == name).unwrap();
            let mark = if c.ratio > 1.0 { " ✗" } else { "" };
            format!("{:.3} / {:.3}{mark}", c.value, c.reference)
        };
        let w = checks
            .iter()
            .max_by(|x, y| x.ratio.total_cmp(&y.ratio))
            .unwrap();
        if w.ratio > 1.0 {
            failed += 1;
        }
        let p = &case.params;
        let slope = if case.slope != 0.0 {
            format!(" {:.0}°", case.slope.to_degrees())
        } else {
            String::new()
        };
        println!(
            "| {} | {} ({:.1}, {:.2}, {:.1}, {:.1}){slope} | {} | {} | {} | {} | {} | {:.2} ({}) |",
            case.gait,
            case.label,
            p.freq,
            p.phase,
            p.amp_left,
            p.amp_right,
            cell("speed"),
            cell("dx"),
            cell("dy"),
            cell("energy"),
            cell("heading"),
            w.ratio,
            w.name
        );
        match worst.iter_mut().find(|(g, _, _)| *g == case.gait) {
            Some(entry) if entry.1 < w.ratio => {
                *entry = (
                    case.gait.clone(),
                    w.ratio,
                    format!("{} {}", case.label, w.name),
                )
            }
            Some(_) => {}
            None => worst.push((
                case.gait.clone(),
                w.ratio,
                format!("{} {}", case.label, w.name),
            )),
        }
    }
    println!("\nworst case per gait (error / tolerance, ≤ 1 passes):");
    for (gait, ratio, what) in &worst {
        println!("  {gait}: {ratio:.2} ({what})");
    }
    println!(
        "{failed} of {} cases fail; {:.1} s",
        cases.len(),
        t0.elapsed().as_secs_f64()
    );
}
