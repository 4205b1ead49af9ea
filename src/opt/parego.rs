//! ParEGO (Knowles 2006): each ask normalises the observed objectives to [0, 1] by their
//! observed ranges (in minimisation form, after each objective's far bad tail is squeezed,
//! `warp::squeeze_bad_tails`, so one far-off value cannot set a range), draws a weight
//! vector λ, scalarises with the augmented Tchebycheff function
//! `f_λ = max_j λ_j f_j + ρ Σ_j λ_j f_j`, fits a GP to `-f_λ` and proposes the EI maximiser
//! (one BO step).
//!
//! A batch (`batch = q`, `opt::batch`) gives each point its own scalarisation, the weights
//! of told + i (as qParEGO does), fitted on the real observations, and conditioned on the
//! batch's earlier points at that model's mean (Kriging believer). Measured on ZDT1 (10
//! seeds, 100 evaluations, q = 4): hypervolume 0.8535 against 0.8552 sequential, and 0.8398
//! with one scalarisation for the whole batch.
//!
//! Weights: uniformly one of the simplex-lattice vectors with components in {0, 1/s, …, 1},
//! s = 10 (11 vectors for 2 objectives, 66 for 3), as in the paper; above 5 objectives the
//! lattice is large, so λ is drawn uniformly on the simplex instead.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Exp1};

use super::acquisition::Acquisition;
use super::batch::Believer;
use super::maximize::{maximize, Score, Space};
use super::model::{cold_anchor, fit_gp, to_max, training_set, Settings, TrainingSet};
use super::random::recommend_observed;
use super::{
    ask_rng, batch_rng, pareto, splitmix64, Observation, OptError, Optimizer, Outcome, Problem,
};
use crate::gp::{Gp, Hyperparameters};
use crate::spec::OptimizerSpec;

/// Lattice resolution `s` of the weight vectors.
pub const LATTICE_STEPS: usize = 10;
const MAX_LATTICE_OBJECTIVES: usize = 5;

#[derive(Debug, Clone)]
pub struct Parego {
    problem: Problem,
    settings: Settings,
    rho: f64,
    seed: u64,
    design: Vec<Vec<f64>>,
    observations: Vec<Observation>,
    /// Hyperparameters of the cold fit at a given told count (warm starts; see `fit_at`).
    anchor: Option<(usize, Hyperparameters)>,
}

impl Parego {
    pub fn new(spec: &OptimizerSpec, problem: Problem, seed: u64) -> Result<Self, OptError> {
        super::validate(&problem)?;
        if problem.senses.len() < 2 {
            return Err(OptError::InvalidProblem(
                "ParEGO needs two or more objectives".into(),
            ));
        }
        if !(spec.rho.is_finite() && spec.rho >= 0.0) {
            return Err(OptError::InvalidProblem(
                "rho must be finite and ≥ 0".into(),
            ));
        }
        let mut settings = Settings::from_spec(spec);
        // The scalarisation is an expected-improvement problem whatever the spec says for
        // single-objective BO; ParEGO is defined with EI.
        settings.acquisition = Acquisition::from_spec(crate::spec::AcquisitionKind::Ei, spec.beta);
        let design = settings.initial_design(&problem, seed)?;
        Ok(Parego {
            problem,
            settings,
            rho: spec.rho,
            seed,
            design,
            observations: Vec::new(),
            anchor: None,
        })
    }

    /// Indices of the told observations on the Pareto front (raw values, problem senses).
    pub fn pareto_front(&self) -> Vec<usize> {
        let (indices, values) = self.successes();
        pareto::non_dominated(&values, &self.problem.senses)
            .into_iter()
            .map(|i| indices[i])
            .collect()
    }

    /// The hypervolume of the told values w.r.t. `reference` (see [`pareto::hypervolume`]).
    pub fn hypervolume(&self, reference: &[f64]) -> f64 {
        let (_, values) = self.successes();
        pareto::hypervolume(&values, &self.problem.senses, reference)
    }

    fn successes(&self) -> (Vec<usize>, Vec<Vec<f64>>) {
        let k = self.problem.senses.len();
        self.observations
            .iter()
            .enumerate()
            .filter_map(|(i, o)| match &o.outcome {
                Outcome::Values(v) if v.len() == k && v.iter().all(|x| x.is_finite()) => {
                    Some((i, v.clone()))
                }
                _ => None,
            })
            .unzip()
    }

    /// The training set of the ask after `told` observations: the first `told` values
    /// normalised by their observed ranges and scalarised with [`Parego::weights`]`(told)`.
    fn scalarised_set(&self, told: usize) -> TrainingSet {
        self.scalarised_with(told, &self.weights(told))
    }

    /// [`Parego::scalarised_set`] with the given weights.
    fn scalarised_with(&self, told: usize, weights: &[f64]) -> TrainingSet {
        let k = self.problem.senses.len();
        // Minimisation form of each successful observation among the first `told` (the
        // ranges, too, are those of the first `told`: a resumed run's anchor fit must see
        // what the uninterrupted run's did).
        let mut mins: Vec<Option<Vec<f64>>> = self.observations[..told]
            .iter()
            .map(|o| match &o.outcome {
                Outcome::Values(v) if v.len() == k => v
                    .iter()
                    .zip(&self.problem.senses)
                    .map(|(&x, &s)| to_max(x, s).map(|m| -m))
                    .collect::<Option<Vec<f64>>>(),
                _ => None,
            })
            .collect();
        // One far-off value must not set an objective's range (`warp::squeeze_bad_tails`).
        super::warp::squeeze_bad_tails(mins.iter_mut().flatten().collect());
        let mut low = vec![f64::INFINITY; k];
        let mut high = vec![f64::NEG_INFINITY; k];
        for m in mins.iter().flatten() {
            for j in 0..k {
                low[j] = low[j].min(m[j]);
                high[j] = high[j].max(m[j]);
            }
        }
        let items: Vec<(Vec<f64>, Option<f64>)> = self.observations[..told]
            .iter()
            .zip(&mins)
            .map(|(o, m)| {
                let value = m.as_ref().map(|m| {
                    let normalised: Vec<f64> = (0..k)
                        .map(|j| {
                            let range = high[j] - low[j];
                            if range > 0.0 {
                                (m[j] - low[j]) / range
                            } else {
                                0.0
                            }
                        })
                        .collect();
                    -augmented_tchebycheff(&normalised, weights, self.rho)
                });
                (o.x.clone(), value)
            })
            .collect();
        training_set(items, self.problem.on_failure)
    }

    fn fit_seed(&self, told: usize) -> u64 {
        splitmix64(self.seed ^ splitmix64(told as u64 ^ 0x3C6E_F372))
    }

    /// The GP of the ask after `told` observations. As in BO below 100 told (`model::is_cold_fit`),
    /// only asks at fixed told counts fit cold (multi-start); the others refine the hyperparameters
    /// of the last such anchor — fitted on the anchor's own scalarisation — with one short local
    /// fit. The anchor is a function of the told history alone, so a resumed run proposes exactly
    /// what an uninterrupted one would.
    /// `set` is the scalarisation of `told`'s own weights (`own`: a cold fit is remembered as
    /// the anchor) or of a later batch position's (not remembered: an anchor is always fitted
    /// on its told count's own scalarisation, as a resumed run fits it).
    fn fit_at(&mut self, told: usize, set: &TrainingSet, own: bool) -> Result<Gp, OptError> {
        let kernel = self.settings.kernel;
        let bounds = self.problem.bounds.clone();
        let anchor_told = cold_anchor(told);
        if anchor_told != told && self.anchor.as_ref().is_none_or(|(n, _)| *n != anchor_told) {
            let anchor_set = self.scalarised_set(anchor_told);
            self.anchor = if anchor_set.y.len() >= 2 {
                let gp = fit_gp(
                    &anchor_set,
                    &bounds,
                    kernel,
                    self.fit_seed(anchor_told),
                    None,
                )?;
                Some((anchor_told, gp.hyperparameters().clone()))
            } else {
                None
            };
        }
        let initial = self
            .anchor
            .as_ref()
            .filter(|(n, _)| *n == anchor_told && anchor_told != told)
            .map(|(_, h)| h.clone());
        let warm = initial.is_some();
        let seed = self.fit_seed(told);
        match fit_gp(set, &bounds, kernel, seed, initial) {
            Ok(gp) => {
                if !warm && own {
                    self.anchor = Some((told, gp.hyperparameters().clone()));
                }
                Ok(gp)
            }
            // A warm start that fails numerically gets one cold retry.
            Err(_) if warm => fit_gp(set, &bounds, kernel, seed, None),
            Err(e) => Err(e),
        }
    }

    /// The weight vector of the ask after `told` observations.
    pub fn weights(&self, told: usize) -> Vec<f64> {
        let mut rng = ask_rng(self.seed ^ 0x7E16_4735, told);
        draw_weights(self.problem.senses.len(), &mut rng)
    }
}

/// All vectors of `k` non-negative multiples of 1/s summing to 1, in lexicographic order.
pub fn simplex_lattice(k: usize, s: usize) -> Vec<Vec<f64>> {
    fn rec(k: usize, left: usize, s: usize, prefix: &mut Vec<usize>, out: &mut Vec<Vec<f64>>) {
        if prefix.len() + 1 == k {
            prefix.push(left);
            out.push(prefix.iter().map(|&c| c as f64 / s as f64).collect());
            prefix.pop();
            return;
        }
        for c in 0..=left {
            prefix.push(c);
            rec(k, left - c, s, prefix, out);
            prefix.pop();
        }
    }
    let mut out = Vec::new();
    if k > 0 {
        rec(k, s, s, &mut Vec::new(), &mut out);
    }
    out
}

fn draw_weights(k: usize, rng: &mut ChaCha8Rng) -> Vec<f64> {
    if k <= MAX_LATTICE_OBJECTIVES {
        let lattice = simplex_lattice(k, LATTICE_STEPS);
        let i = rng.random_range(0..lattice.len());
        lattice[i].clone()
    } else {
        let e: Vec<f64> = (0..k).map(|_| Exp1.sample(rng)).collect();
        let total: f64 = e.iter().sum();
        e.iter().map(|v| v / total).collect()
    }
}

/// Augmented Tchebycheff of normalised minimisation-form objectives.
pub fn augmented_tchebycheff(normalised: &[f64], weights: &[f64], rho: f64) -> f64 {
    let weighted = normalised.iter().zip(weights).map(|(f, w)| f * w);
    let max = weighted.clone().fold(f64::NEG_INFINITY, f64::max);
    max + rho * weighted.sum::<f64>()
}

impl Optimizer for Parego {
    fn ask(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        super::batch::ask_one(|contexts| self.ask_batch(contexts), context)
    }

    /// The design's remaining points while it lasts, then any number.
    fn batch_limit(&self) -> usize {
        super::batch::design_batch_limit(self.design.len(), self.observations.len())
    }

    /// Design points, then one EI maximisation per point, each on its own scalarisation
    /// (the weights of told + i) under the Kriging believer (`opt::batch`).
    fn ask_batch(&mut self, contexts: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, OptError> {
        let told = self.observations.len();
        let q = match super::batch::batch_start(&self.problem, &self.design, told, contexts)? {
            super::batch::BatchStart::Design(points) => return Ok(points),
            super::batch::BatchStart::Propose(q) => q,
        };
        let set = self.scalarised_set(told);
        if set.y.len() < 2 {
            return (0..q)
                .map(|i| {
                    let mut rng = batch_rng(self.seed, told, i);
                    let mut pts = super::design::uniform_feasible(
                        1,
                        &self.problem.bounds,
                        &self.problem.constraints,
                        &mut rng,
                    )?;
                    pts.pop().ok_or(OptError::Infeasible)
                })
                .collect();
        }
        let mut avoid = set.failed.clone();
        let mut batch: Vec<Vec<f64>> = Vec::with_capacity(q);
        for i in 0..q {
            // Position i scalarises with the weights a sequential run would draw after
            // `told + i` observations (qParEGO: one scalarisation per point), and its model
            // believes the batch's earlier points (`opt::batch`).
            let own = i == 0;
            let set = if own {
                set.clone()
            } else {
                self.scalarised_with(told, &self.weights(told + i))
            };
            let gp = self.fit_at(told, &set, own)?;
            let mut believer = Believer::new(gp, &set, self.problem.bounds.clone());
            for x in &batch {
                believer.believe(x);
            }
            let mut rng = batch_rng(self.seed, told, i);
            let (z, y) = (believer.inputs(), believer.values());
            let mut order: Vec<usize> = (0..y.len()).collect();
            order.sort_by(|&a, &b| y[b].total_cmp(&y[a]).then(a.cmp(&b)));
            let best = y[order[0]];
            let incumbents: Vec<Vec<f64>> = order.iter().take(3).map(|&i| z[i].clone()).collect();
            let space = Space {
                bounds: &self.problem.bounds,
                constraints: &self.problem.constraints,
                fixed: &[],
                avoid: &avoid,
                incumbents: &incumbents,
            };
            let score = Score::Acquisition {
                acquisition: self.settings.acquisition,
                best,
            };
            let (x, _) = maximize(
                believer.gp(),
                &score,
                &space,
                &self.settings.maximize,
                &mut rng,
            )?;
            avoid.push(x.clone());
            batch.push(x);
        }
        Ok(batch)
    }

    fn tell(&mut self, observation: Observation) {
        self.observations.push(observation);
    }

    fn observations(&self) -> &[Observation] {
        &self.observations
    }

    /// The told point best in the first objective (the contract's multi-objective rule).
    fn recommend(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        match recommend_observed(&self.problem, &self.observations, context)? {
            Some(x) => Ok(x),
            None => self.ask(context),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_sizes_and_sums() {
        assert_eq!(simplex_lattice(2, 10).len(), 11);
        assert_eq!(simplex_lattice(3, 10).len(), 66);
        for w in simplex_lattice(3, 10) {
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn tchebycheff_by_hand() {
        // max(0.3·0.2, 0.7·0.5) + 0.05·(0.06 + 0.35) = 0.35 + 0.0205.
        let v = augmented_tchebycheff(&[0.2, 0.5], &[0.3, 0.7], 0.05);
        assert!((v - 0.3705).abs() < 1e-12);
    }
}
