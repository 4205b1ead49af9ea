#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Contextual BO: trained on three contexts, the policy generalises to unseen ones.

use flik::opt::{default_spec, Cbo, Observation, Optimizer, Outcome, Problem};
use flik::spec::{FailurePolicy, OptimizerKind, Sense};

/// The optimum moves with the context: θ*(c) = (0.2 + 0.6c, 0.7 - 0.4c²).
fn optimum(c: f64) -> [f64; 2] {
    [0.2 + 0.6 * c, 0.7 - 0.4 * c * c]
}

/// To be maximised; its maximum over θ is 1 at every context.
fn reward(theta: &[f64], c: f64) -> f64 {
    let o = optimum(c);
    let d2 = (theta[0] - o[0]).powi(2) + (theta[1] - o[1]).powi(2);
    (-d2 / 0.08).exp()
}

fn problem() -> Problem {
    Problem {
        bounds: vec![(0.0, 1.0), (0.0, 1.0)],
        context_bounds: vec![(0.0, 1.0)],
        constraints: Vec::new(),
        senses: vec![Sense::Maximize],
        on_failure: FailurePolicy::Skip,
    }
}

fn train(seed: u64, trials: usize) -> Cbo {
    let spec = default_spec(OptimizerKind::Cbo, 9, trials - 9);
    let mut cbo = Cbo::new(&spec, problem(), seed).unwrap();
    let contexts = [0.1, 0.5, 0.9];
    for t in 0..trials {
        let c = contexts[t % 3];
        let x = cbo.ask(&[c]).unwrap();
        let y = reward(&x, c);
        cbo.tell(Observation {
            x,
            context: vec![c],
            outcome: Outcome::Values(vec![y]),
        });
    }
    cbo
}

#[test]
fn cbo_recommends_near_optimum_at_unseen_contexts() {
    let mut cbo = train(4, 36);
    for c in [0.1, 0.3, 0.7] {
        let theta = cbo.recommend(&[c]).unwrap();
        let o = optimum(c);
        let dist = ((theta[0] - o[0]).powi(2) + (theta[1] - o[1]).powi(2)).sqrt();
        eprintln!(
            "context {c}: recommended {theta:?}, optimum {o:?}, distance {dist:.4}, reward {:.4}",
            reward(&theta, c)
        );
        assert!(dist < 0.1, "context {c}: {theta:?} vs {o:?}");
    }
    // The ask at an unseen context is also sensible: the acquisition over θ with c fixed.
    let proposal = cbo.ask(&[0.3]).unwrap();
    assert!(reward(&proposal, 0.3) > 0.5, "{proposal:?}");
}

#[test]
fn cbo_checks_context_arity_and_resumes_identically() {
    let mut cbo = train(2, 15);
    assert!(cbo.ask(&[]).is_err());
    let next = cbo.ask(&[0.4]).unwrap();
    let spec = default_spec(OptimizerKind::Cbo, 9, 6);
    let mut resumed = Cbo::new(&spec, problem(), 2).unwrap();
    for o in cbo.observations() {
        resumed.tell(o.clone());
    }
    assert_eq!(resumed.ask(&[0.4]).unwrap(), next);
    assert_eq!(
        resumed.recommend(&[0.6]).unwrap(),
        cbo.recommend(&[0.6]).unwrap()
    );
}
