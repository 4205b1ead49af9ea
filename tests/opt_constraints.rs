#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Linear constraints: every proposal satisfies them; an empty feasible set is reported.

use flik::eval::benchmarks::functions::{branin, BRANIN_BOUNDS};
use flik::opt::{build, default_spec, Constraint, Observation, OptError, Outcome, Problem};
use flik::spec::{FailurePolicy, OptimizerKind, Sense};

fn satisfies(x: &[f64], p: &Problem) -> bool {
    x.iter()
        .zip(&p.bounds)
        .all(|(v, (lo, hi))| v >= lo && v <= hi)
        && p.constraints.iter().all(|c| {
            c.coefficients
                .iter()
                .zip(x)
                .map(|(a, v)| a * v)
                .sum::<f64>()
                <= c.rhs
        })
}

/// Two of Branin's three global minima violate `x1 + x2 ≤ 4`, so the search is pushed against
/// the constraint boundary, where round-off matters most.
fn constrained_branin() -> Problem {
    let mut p = Problem::new(BRANIN_BOUNDS.to_vec(), vec![Sense::Minimize]);
    p.constraints = vec![
        Constraint {
            coefficients: vec![1.0, 1.0],
            rhs: 4.0,
        },
        Constraint {
            coefficients: vec![-1.0, 0.5],
            rhs: 4.0,
        },
    ];
    p
}

#[test]
fn every_proposal_satisfies_the_constraints() {
    for kind in [OptimizerKind::Bo, OptimizerKind::Random] {
        let problem = constrained_branin();
        let mut opt = build(&default_spec(kind, 6, 14), problem.clone(), 9).unwrap();
        let mut best = f64::INFINITY;
        for _ in 0..20 {
            let x = opt.ask(&[]).unwrap();
            assert!(satisfies(&x, &problem), "{kind:?} proposed {x:?}");
            let y = branin(&x);
            best = best.min(y);
            opt.tell(Observation {
                x,
                context: vec![],
                outcome: Outcome::Values(vec![y]),
            });
        }
        let rec = opt.recommend(&[]).unwrap();
        assert!(satisfies(&rec, &problem), "{kind:?} recommended {rec:?}");
        eprintln!("{kind:?}: best constrained value {best}");
    }
}

#[test]
fn contextual_proposals_satisfy_constraints() {
    let problem = Problem {
        bounds: vec![(0.0, 1.0), (0.0, 1.0)],
        context_bounds: vec![(0.0, 1.0)],
        constraints: vec![Constraint {
            coefficients: vec![1.0, 1.0],
            rhs: 0.8,
        }],
        senses: vec![Sense::Maximize],
        on_failure: FailurePolicy::Skip,
    };
    let mut opt = build(&default_spec(OptimizerKind::Cbo, 5, 10), problem.clone(), 1).unwrap();
    for t in 0..15 {
        let c = [0.2, 0.8][t % 2];
        let x = opt.ask(&[c]).unwrap();
        assert!(satisfies(&x, &problem), "proposed {x:?}");
        // The unconstrained optimum (0.6, 0.6) is infeasible: proposals crowd the boundary.
        let y = -((x[0] - 0.6).powi(2) + (x[1] - 0.6).powi(2)) + 0.1 * c;
        opt.tell(Observation {
            x,
            context: vec![c],
            outcome: Outcome::Values(vec![y]),
        });
    }
    let rec = opt.recommend(&[0.5]).unwrap();
    assert!(satisfies(&rec, &problem));
    assert!(
        rec[0] + rec[1] > 0.75,
        "recommended {rec:?} is far from the boundary optimum"
    );
}

#[test]
fn infeasible_constraints_are_reported() {
    let mut problem = Problem::new(vec![(0.0, 1.0), (0.0, 1.0)], vec![Sense::Minimize]);
    problem.constraints = vec![
        Constraint {
            coefficients: vec![1.0, 0.0],
            rhs: 0.2,
        },
        Constraint {
            coefficients: vec![-1.0, 0.0],
            rhs: -0.5,
        },
    ];
    for kind in [OptimizerKind::Bo, OptimizerKind::Cbo, OptimizerKind::Random] {
        let result =
            build(&default_spec(kind, 5, 5), problem.clone(), 0).and_then(|mut o| o.ask(&[]));
        assert_eq!(result.err(), Some(OptError::Infeasible), "{kind:?}");
    }
}

#[test]
fn maximiser_reports_an_empty_feasible_set() {
    use flik::gp::{Gp, GpConfig};
    use flik::opt::acquisition::Acquisition;
    use flik::opt::maximize::{maximize, MaximizeConfig, Score, Space};
    use rand::SeedableRng;
    let bounds = [(0.0, 1.0), (0.0, 1.0)];
    let x = vec![
        vec![0.1, 0.2],
        vec![0.5, 0.9],
        vec![0.8, 0.3],
        vec![0.3, 0.6],
    ];
    let y: Vec<f64> = x.iter().map(|p| p[0] - p[1]).collect();
    let gp = Gp::fit(&x, &y, &bounds, &GpConfig::default()).unwrap();
    let empty = [Constraint {
        coefficients: vec![1.0, 1.0],
        rhs: -0.1,
    }];
    let space = Space {
        bounds: &bounds,
        constraints: &empty,
        fixed: &[],
        avoid: &[],
        incumbents: &[],
    };
    let score = Score::Acquisition {
        acquisition: Acquisition::LogEi { xi: 0.0 },
        best: 0.9,
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let result = maximize(&gp, &score, &space, &MaximizeConfig::default(), &mut rng);
    assert_eq!(result.err(), Some(OptError::Infeasible));
    // A feasible sliver is found and respected.
    let sliver = [Constraint {
        coefficients: vec![1.0, 1.0],
        rhs: 1e-3,
    }];
    let space = Space {
        constraints: &sliver,
        ..space
    };
    let (theta, _) = maximize(&gp, &score, &space, &MaximizeConfig::default(), &mut rng).unwrap();
    assert!(
        theta[0] + theta[1] <= 1e-3 && theta.iter().all(|v| *v >= 0.0),
        "{theta:?}"
    );
}
