//! The batch rule of the model-based optimizers (`optimizer … { batch = q }`): the Kriging
//! believer (Ginsbourger, Le Riche & Carraro 2010), with the later points of a
//! single-objective batch kept local. A batch is built one point at a time:
//! after each pick the model is told its own posterior mean there, as if observed exactly,
//! and is conditioned on it with the hyperparameters it already has (no refit, one
//! Cholesky), so the latent variance at the pick collapses and the next maximisation of the
//! acquisition looks elsewhere. The picks are also kept out of the next maximisations (as
//! failed points are), so a batch's points are distinct. Everything a batch uses is a
//! function of the told history and the batch index (`opt::batch_rng`), so a batch
//! re-asked after a resume is the same batch.
//!
//! BO and cBO believe their one GP, ParEGO the GP of each point's own scalarisation (the
//! weights a sequential run would draw for it), EHVI each objective's GP. Believed points count as observed everywhere: in EI's incumbent (BO,
//! cBO, ParEGO) and in the front the hypervolume improvement is measured against (EHVI).
//!
//! Local later points (BO and cBO). The first point of a batch is the plain ask, the
//! acquisition's maximiser over the whole box. Each later one maximises the believer's
//! acquisition inside [`local_box`]: the box cut to ± [`LOCAL_HALF_WIDTH`] (a tenth) of each
//! parameter's range round the believed model's incumbent (the point, told or believed,
//! with the best posterior mean at that point's context); should nothing there be feasible,
//! over the whole box. Left global, the believer sends the later points to wherever the
//! variance is still high, so most of each round explores and little of it refines. On
//! Hartmann-6 (10 initial points, 10 rounds of 4, 500 seeds) the global believer's median
//! regret at 48 evaluations was 5.5 times the sequential optimizer's, the local one's 1.2
//! times (BENCHMARKS.md, "Batch proposals", with the half-widths 0.05 and 0.2 and the
//! problems outside the suite). ParEGO's and EHVI's batches are global: they were already at
//! the sequential optimizers' hypervolume.
//!
//! Conditioning ([`crate::gp::Gp::condition_keeping_scale`]) takes believed values without
//! observation noise and keeps the fit's output standardisation. Each variant was measured
//! on Hartmann-6 (10 initial points, rounds of 4, 30 seeds) to go wrong otherwise:
//! - with the fitted noise, a believed point barely lowers a latent variance that is already
//!   below the noise, and batches repeated a point to within 1e-5;
//! - re-standardising with the (mostly high) believed values in raises the prior mean, so
//!   every unexplored region looks better with each pick;
//! - leaving believed points out of the incumbent repeats picks too: next to a pick
//!   predicted above the real best, the mean alone still promises an improvement.

use super::model::TrainingSet;
use super::{OptError, Problem};
use crate::gp::Gp;

/// Half the side of [`local_box`], as a fraction of each parameter's range.
pub(crate) const LOCAL_HALF_WIDTH: f64 = 0.1;

/// Where a single-objective batch's points after the first are maximised: `bounds` cut to
/// `centre` ± [`LOCAL_HALF_WIDTH`] of each range.
pub(crate) fn local_box(bounds: &[(f64, f64)], centre: &[f64]) -> Vec<(f64, f64)> {
    bounds
        .iter()
        .zip(centre)
        .map(|(&(lo, hi), &c)| {
            let r = LOCAL_HALF_WIDTH * (hi - lo);
            ((c - r).max(lo), (c + r).min(hi))
        })
        .collect()
}

/// The one point of a single-context `ask_batch`: how every batch-capable optimizer's `ask`
/// answers (point 0 of a batch is the plain ask).
pub(crate) fn ask_one(
    ask_batch: impl FnOnce(&[Vec<f64>]) -> Result<Vec<Vec<f64>>, OptError>,
    context: &[f64],
) -> Result<Vec<f64>, OptError> {
    ask_batch(std::slice::from_ref(&context.to_vec()))?
        .into_iter()
        .next()
        .ok_or(OptError::Infeasible)
}

/// How many points a batch may hold after `told` observations: the initial design's
/// remaining points while it lasts (a batch never runs past its end), then any number.
pub(crate) fn design_batch_limit(design: usize, told: usize) -> usize {
    if told < design {
        design - told
    } else {
        usize::MAX
    }
}

/// How a model-based `ask_batch` starts, after every context is checked.
pub(crate) enum BatchStart {
    /// The initial design's next points.
    Design(Vec<Vec<f64>>),
    /// Past the design: propose this many points from the model.
    Propose(usize),
}

/// The start every model-based `ask_batch` shares (BO, cBO, ParEGO, EHVI).
pub(crate) fn batch_start(
    problem: &Problem,
    design: &[Vec<f64>],
    told: usize,
    contexts: &[Vec<f64>],
) -> Result<BatchStart, OptError> {
    for context in contexts {
        problem.check_context(context)?;
    }
    let q = contexts.len().min(design_batch_limit(design.len(), told));
    Ok(if told < design.len() {
        BatchStart::Design(design[told..told + q].to_vec())
    } else {
        BatchStart::Propose(q)
    })
}

/// `q` uniform feasible points, the i-th from `batch_rng(seed, told, i)`: what the
/// multi-objective optimizers propose while they have too few successes to model.
pub(crate) fn uniform_batch(
    problem: &Problem,
    seed: u64,
    told: usize,
    q: usize,
) -> Result<Vec<Vec<f64>>, OptError> {
    (0..q)
        .map(|i| {
            let mut rng = super::batch_rng(seed, told, i);
            let mut pts = super::design::uniform_feasible(
                1,
                &problem.bounds,
                &problem.constraints,
                &mut rng,
            )?;
            pts.pop().ok_or(OptError::Infeasible)
        })
        .collect()
}

/// A GP and the data it is conditioned on, real and believed.
#[derive(Debug, Clone)]
pub(crate) struct Believer {
    gp: Gp,
    z: Vec<Vec<f64>>,
    y: Vec<f64>,
    bounds: Vec<(f64, f64)>,
    /// How many of `z` are real (the rest are believed).
    told: usize,
}

impl Believer {
    /// Starts from `gp`, fitted on `set` over `bounds` (the GP's input box).
    pub fn new(gp: Gp, set: &TrainingSet, bounds: Vec<(f64, f64)>) -> Self {
        Believer {
            gp,
            z: set.z.clone(),
            y: set.y.clone(),
            bounds,
            told: set.z.len(),
        }
    }

    pub fn gp(&self) -> &Gp {
        &self.gp
    }

    /// The inputs the model is conditioned on: the training set's, then the believed ones.
    pub fn inputs(&self) -> &[Vec<f64>] {
        &self.z
    }

    /// The values, in the order of [`Believer::inputs`].
    pub fn values(&self) -> &[f64] {
        &self.y
    }

    /// Believes the model at `z` (GP coordinates): adds `(z, μ(z))` to its data and
    /// conditions on it with the same hyperparameters. Returns `μ(z)`. Should conditioning
    /// fail numerically, the model stays as it was (the pick is still avoided).
    pub fn believe(&mut self, z: &[f64]) -> f64 {
        let mean = self.gp.predict(z).mean;
        self.z.push(z.to_vec());
        self.y.push(mean);
        if let Ok(gp) = self
            .gp
            .condition_keeping_scale(&self.z, &self.y, &self.bounds, self.told)
        {
            self.gp = gp;
        }
        mean
    }
}

#[cfg(test)]
mod tests {
    use crate::opt::{build, default_spec, Observation, Optimizer, Outcome, Problem};
    use crate::spec::{OptimizerKind, OptimizerSpec, Sense};

    fn told(kind: OptimizerKind, objectives: usize, n: usize) -> Box<dyn Optimizer> {
        let problem = Problem::new(vec![(0.0, 1.0); 3], vec![Sense::Minimize; objectives]);
        let spec = OptimizerSpec {
            candidates: 300,
            ..default_spec(kind, 6, 20)
        };
        let mut opt = build(&spec, problem, 11).unwrap();
        for _ in 0..n {
            let x = opt.ask(&[]).unwrap();
            let f1 = (x[0] - 0.3).powi(2) + (x[1] - 0.7).powi(2) + x[2];
            let f2 = (x[0] - 0.8).powi(2) + x[1] * x[2];
            let values = [f1, f2][..objectives].to_vec();
            opt.tell(Observation {
                x,
                context: vec![],
                outcome: Outcome::Values(values),
            });
        }
        opt
    }

    /// Per optimizer: the design ends a batch, the first point of a batch is the plain ask,
    /// the points are distinct, and a fresh optimizer told the same history proposes the same
    /// batch.
    #[test]
    fn batches_start_with_the_plain_ask_are_distinct_and_reproducible() {
        for (kind, objectives) in [
            (OptimizerKind::Bo, 1),
            (OptimizerKind::Parego, 2),
            (OptimizerKind::Ehvi, 2),
            (OptimizerKind::Random, 1),
        ] {
            let contexts = vec![Vec::new(); 4];
            let mut early = told(kind, objectives, 4);
            if kind != OptimizerKind::Random {
                assert_eq!(early.batch_limit(), 2, "{kind:?}");
                assert_eq!(early.ask_batch(&contexts).unwrap().len(), 2, "{kind:?}");
            }
            let mut a = told(kind, objectives, 9);
            let batch = a.ask_batch(&contexts).unwrap();
            assert_eq!(batch.len(), 4, "{kind:?}");
            assert_eq!(batch[0], a.ask(&[]).unwrap(), "{kind:?}");
            for i in 0..4 {
                for j in 0..i {
                    assert_ne!(batch[i], batch[j], "{kind:?}");
                }
            }
            let mut b = told(kind, objectives, 0);
            for o in a.observations().to_vec() {
                b.tell(o);
            }
            assert_eq!(b.ask_batch(&contexts).unwrap(), batch, "{kind:?}");
        }
    }

    /// After a batch asked at a cold-fit told count (10, with init 6 and q = 4), a
    /// fresh optimizer told the same history proposes the same next batch: the models a
    /// batch fits for its later positions leave no trace a resumed run would lack.
    #[test]
    fn a_resumed_optimizer_proposes_the_next_batch_identically() {
        use crate::opt::run_batch_loop;
        for (kind, objectives) in [
            (OptimizerKind::Bo, 1),
            (OptimizerKind::Parego, 2),
            (OptimizerKind::Ehvi, 2),
        ] {
            let mut a = told(kind, objectives, 0);
            run_batch_loop(a.as_mut(), 14, 4, |x| {
                Some([x[0] + x[1], (1.0 - x[0]) * (1.0 + x[2])][..objectives].to_vec())
            })
            .unwrap();
            let mut b = told(kind, objectives, 0);
            for o in a.observations().to_vec() {
                b.tell(o);
            }
            let contexts = vec![Vec::new(); 4];
            assert_eq!(
                a.ask_batch(&contexts).unwrap(),
                b.ask_batch(&contexts).unwrap(),
                "{kind:?}"
            );
        }
    }

    /// BO's and cBO's later batch points are local ([`super::local_box`]).
    #[test]
    fn a_single_objective_batch_refines_near_its_incumbent() {
        use super::LOCAL_HALF_WIDTH;
        for kind in [OptimizerKind::Bo, OptimizerKind::Cbo] {
            let mut opt = told(kind, 1, 9);
            let seen: Vec<Vec<f64>> = opt.observations().iter().map(|o| o.x.clone()).collect();
            let batch = opt.ask_batch(&vec![Vec::new(); 4]).unwrap();
            // Each later point lies in the box round the incumbent of the model believed so
            // far: a told point or one of the batch's earlier points (the box is on [0, 1]).
            for i in 1..batch.len() {
                let near = seen.iter().chain(&batch[..i]).any(|c| {
                    c.iter()
                        .zip(&batch[i])
                        .all(|(a, b)| (a - b).abs() <= LOCAL_HALF_WIDTH + 1e-12)
                });
                assert!(near, "{kind:?} point {i}: {batch:?}");
            }
        }
    }

    /// Local later points keep to the problem's linear constraints, also where the constraint
    /// cuts through the box round the incumbent.
    #[test]
    fn a_local_batch_stays_feasible_under_a_linear_constraint() {
        use crate::opt::{design::is_feasible, Constraint};
        let mut problem = Problem::new(vec![(0.0, 1.0); 3], vec![Sense::Minimize]);
        // x1 + x2 <= 0.6, with the unconstrained optimum (0.3, 0.7, 0) outside it.
        problem.constraints = vec![Constraint {
            coefficients: vec![1.0, 1.0, 0.0],
            rhs: 0.6,
        }];
        let spec = OptimizerSpec {
            candidates: 300,
            ..default_spec(OptimizerKind::Bo, 6, 20)
        };
        let mut opt = build(&spec, problem.clone(), 5).unwrap();
        for _ in 0..4 {
            let batch = opt.ask_batch(&vec![Vec::new(); 4]).unwrap();
            for x in batch {
                assert!(
                    is_feasible(&x, &problem.bounds, &problem.constraints),
                    "{x:?}"
                );
                let y = (x[0] - 0.3).powi(2) + (x[1] - 0.7).powi(2) + x[2];
                opt.tell(Observation {
                    x,
                    context: vec![],
                    outcome: Outcome::Values(vec![y]),
                });
            }
        }
    }

    /// The believer spreads a batch: its later points are not all at the first one.
    #[test]
    fn believed_points_spread_the_batch() {
        let mut opt = told(OptimizerKind::Bo, 1, 9);
        let batch = opt.ask_batch(&vec![Vec::new(); 4]).unwrap();
        let spread = batch[1..]
            .iter()
            .map(|x| {
                x.iter()
                    .zip(&batch[0])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        assert!(spread > 1e-3, "{batch:?}");
    }
}
