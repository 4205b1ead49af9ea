//! ParEGO (Knowles 2006): each ask draws a weight vector λ, normalises the objectives
//! (minimisation form, each objective's far bad tail squeezed, `warp::squeeze_bad_tails`, so
//! one far-off value cannot set a range), scalarises with the augmented Tchebycheff function
//! `f_λ = max_j λ_j f_j + ρ Σ_j λ_j f_j` and proposes the maximiser of an expected
//! improvement of `f_λ`. What is modelled is the spec's `model`:
//! - `composite` (the default): one GP per objective (`opt::objectives`), and the log EI of
//!   the scalarisation of their predictions (`opt::scalarised`), each objective normalised by
//!   the observed front's extent from a utopian point below its ideal
//!   ([`composite_normalisation`]). Each objective alone is as smooth as the problem, where
//!   the scalarised values have a kink wherever two weighted objectives tie. Measured against
//!   `scalarised` (10 seeds, 100 evaluations, BENCHMARKS.md) it gains on every two- and
//!   three-objective problem of the suite and outside it: VLMOP2 0.3215 → 0.3343 (94.0 → 97.7 %
//!   of the true front), Branin–Currin 57.09 → 58.25, DTLZ2 0.6136 → 0.6927, ZDT3 1.3079 →
//!   1.3179.
//! - `scalarised`: the paper's (and Knowles's) ParEGO, one GP fitted to `-f_λ` of the
//!   observed values normalised to [0, 1] by their observed ranges, and plain EI.
//!
//! A batch (`batch = q`, `opt::batch`) gives each point its own scalarisation, the weights
//! of told + i (as qParEGO does), and conditions the model on the batch's earlier points at
//! its mean (Kriging believer): the composite model's every objective GP, the scalarised
//! model's GP of that point's own scalarisation, fitted on the real observations. Measured on
//! ZDT1 with the scalarised model (10 seeds, 100 evaluations, q = 4): hypervolume 0.8579
//! against 0.8587 sequential (with the lattice weights below: 0.8535 against 0.8552, and
//! 0.8398 with one scalarisation for the whole batch).
//!
//! Weights: the ask after `told` observations takes point `told` of a low-discrepancy
//! sequence that is uniform on the simplex ([`simplex_weights`]), shifted by the seed. The
//! paper draws one of the simplex-lattice vectors with components in {0, 1/s, …, 1}, s = 10,
//! and so was this module until 2026-12: with 2 objectives that is 11 directions, and the
//! Tchebycheff optima of 11 directions cover at most 85.6 % of VLMOP2's front hypervolume
//! however well each is optimised (41 evenly spaced directions: 95.7 %). BoTorch's ParEGO
//! draws its weights uniformly on the simplex; a low-discrepancy sequence spreads the same
//! distribution more evenly over a short run.

use rand::Rng;

use super::acquisition::Acquisition;
use super::batch::Believer;
use super::maximize::maximize_objective;
use super::maximize::{maximize, Score, Space};
use super::model::{cold_anchor, fit_gp, to_max, training_set, Settings, TrainingSet};
use super::objectives::{self, ObjectiveFits, PredictionScore};
use super::random::recommend_observed;
use super::scalarised::{lattice_draws, log_scalarised_ei};
use super::{
    ask_rng, batch_rng, pareto, splitmix64, Observation, OptError, Optimizer, Outcome, Problem,
};
use crate::gp::{Gp, Hyperparameters};
use crate::spec::{OptimizerSpec, ParegoModel};

/// The composite model's utopian point: this share of each objective's observed range below
/// the front's best value ([`composite_normalisation`]).
const UTOPIA_MARGIN: f64 = 0.1;
/// Mixed into the seeds of the composite model's per-objective fits.
const FIT_SALT: u64 = 0x9B05_688C;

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
    model: ParegoModel,
    /// The composite model's per-objective fits.
    fits: ObjectiveFits,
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
        let problem_objectives = problem.senses.len();
        Ok(Parego {
            problem,
            settings,
            rho: spec.rho,
            seed,
            design,
            observations: Vec::new(),
            anchor: None,
            model: spec.model,
            fits: ObjectiveFits::new(problem_objectives, spec.kernel, seed, FIT_SALT),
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

    /// The weight vector of the ask after `told` observations: a function of the seed and
    /// `told` alone, so a resumed run draws the same weights.
    pub fn weights(&self, told: usize) -> Vec<f64> {
        let k = self.problem.senses.len();
        let mut rng = ask_rng(self.seed ^ 0x7E16_4735, 0);
        let offset: Vec<f64> = (0..k.saturating_sub(1)).map(|_| rng.random()).collect();
        simplex_weights(k, told, &offset)
    }
}

impl Parego {
    /// The search space of one proposal: the box and constraints, keeping clear of `avoid`,
    /// with local candidates round `incumbents`.
    fn space<'a>(&'a self, avoid: &'a [Vec<f64>], incumbents: &'a [Vec<f64>]) -> Space<'a> {
        Space {
            bounds: &self.problem.bounds,
            constraints: &self.problem.constraints,
            fixed: &[],
            avoid,
            incumbents,
        }
    }

    /// `q` uniform feasible points: the proposals while fewer than two observations succeeded.
    fn uniform_points(&self, told: usize, q: usize) -> Result<Vec<Vec<f64>>, OptError> {
        super::batch::uniform_batch(&self.problem, self.seed, told, q)
    }

    /// The composite model's batch (`model = composite`, `opt::scalarised`): one GP per
    /// objective, each position's weights those a sequential run would draw after
    /// `told + i` observations, and the batch's earlier points believed by every objective's
    /// GP (`opt::batch`).
    fn ask_composite(&mut self, told: usize, q: usize) -> Result<Vec<Vec<f64>>, OptError> {
        let k = self.problem.senses.len();
        let sets: Vec<TrainingSet> = (0..k)
            .map(|j| objectives::objective_set(&self.observations, &self.problem, told, j))
            .collect();
        if sets.iter().any(|s| s.y.len() < 2) {
            return self.uniform_points(told, q);
        }
        let (low, range) = composite_normalisation(&sets);
        let mut believers = self
            .fits
            .believers(&self.observations, &self.problem, told, &sets)?;
        let draws = lattice_draws(k - 1);
        let mut avoid = sets[0].failed.clone();
        let mut batch: Vec<Vec<f64>> = Vec::with_capacity(q);
        for i in 0..q {
            let weights = self.weights(told + i);
            // The scalarisation of every point the models hold, real or believed.
            let points = believers
                .iter()
                .map(|b| b.values().len())
                .min()
                .unwrap_or(0);
            let scalarised: Vec<f64> = (0..points)
                .map(|t| {
                    let normalised: Vec<f64> = (0..k)
                        .map(|j| (-believers[j].values()[t] - low[j]) / range[j])
                        .collect();
                    augmented_tchebycheff(&normalised, &weights, self.rho)
                })
                .collect();
            let mut order: Vec<usize> = (0..points).collect();
            order.sort_by(|&a, &b| scalarised[a].total_cmp(&scalarised[b]).then(a.cmp(&b)));
            let Some(&first) = order.first() else {
                return self.uniform_points(told, q);
            };
            let best = scalarised[first];
            let inputs = believers[0].inputs();
            let incumbents: Vec<Vec<f64>> =
                order.iter().take(3).map(|&t| inputs[t].clone()).collect();
            let gps: Vec<Gp> = believers.iter().map(|b| b.gp().clone()).collect();
            let rho = self.rho;
            let objective = PredictionScore {
                gps: &gps,
                shift: low.clone(),
                scale: range.clone(),
                score: |mean: &[f64], sd: &[f64], with_gradient: bool| {
                    log_scalarised_ei(mean, sd, &weights, rho, best, &draws, with_gradient)
                },
            };
            let space = self.space(&avoid, &incumbents);
            let mut rng = batch_rng(self.seed, told, i);
            let (x, _) = maximize_objective(&objective, &space, &self.settings.maximize, &mut rng)?;
            if i + 1 < q {
                for b in believers.iter_mut() {
                    b.believe(&x);
                }
            }
            avoid.push(x.clone());
            batch.push(x);
        }
        Ok(batch)
    }
}

/// The composite model's normalisation `(low, range)` per objective, from the training sets
/// (maximisation form, so the minimisation-form values are their negations): each objective
/// is scaled by the extent of the observed Pareto front (its ideal to its nadir, as MOEA/D
/// and NSGA-III normalise; the observed range where the front's is zero), and measured from
/// a utopian point [`UTOPIA_MARGIN`] of the observed range below the front's ideal. Measured
/// on the suite's two- and three-objective problems and VLMOP2 and Binh–Korn (10 seeds, 100
/// evaluations; BENCHMARKS.md): scaling by the observed range instead (as Knowles 2006 and
/// BoTorch do) lets dominated values far off the front squeeze an objective's front into a
/// sliver of its scale, so that most weights point at the other objective's extreme (on
/// ZDT3 a third of the proposals sat at f1 = 0; hypervolume 1.236 against 1.320); a margin
/// of the front's range instead of the observed one puts the utopian point so close to a
/// front that is still narrow that the front stays narrow (ZDT1 0.824 against 0.862).
fn composite_normalisation(sets: &[TrainingSet]) -> (Vec<f64>, Vec<f64>) {
    let k = sets.len();
    // Every set holds the same points (`objectives::objective_set`); the shortest bounds them.
    let points = sets.iter().map(|s| s.y.len()).min().unwrap_or(0);
    let rows: Vec<Vec<f64>> = (0..points)
        .map(|t| sets.iter().map(|s| -s.y[t]).collect())
        .collect();
    let front = pareto::non_dominated(&rows, &vec![crate::spec::Sense::Minimize; k]);
    (0..k)
        .map(|j| {
            let span = |members: &mut dyn Iterator<Item = usize>| {
                members.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
                    (lo.min(rows[t][j]), hi.max(rows[t][j]))
                })
            };
            let (ideal, nadir) = span(&mut front.iter().copied());
            let (lowest, highest) = span(&mut (0..points));
            let usable = |r: f64| r > 0.0 && r.is_finite();
            let observed = if usable(highest - lowest) {
                highest - lowest
            } else {
                1.0
            };
            let range = if usable(nadir - ideal) {
                nadir - ideal
            } else {
                observed
            };
            (ideal - UTOPIA_MARGIN * observed, range)
        })
        .unzip()
}

/// Point `index` of the additive-recurrence sequence R_d (Roberts 2018: the j-th coordinate
/// steps by φ_d^-j, φ_d the positive root of x^(d+1) = x + 1; for d = 1 the golden ratio) in
/// [0, 1)^d, d = k - 1, shifted by `offset` (d values in [0, 1)), and mapped to the simplex of
/// `k` weights by sorted spacings (uniform points of the cube map to uniform weights). Each
/// weight is ≥ 0 and they sum to 1.
pub fn simplex_weights(k: usize, index: usize, offset: &[f64]) -> Vec<f64> {
    let d = k.saturating_sub(1);
    if d == 0 {
        return vec![1.0; k];
    }
    // Newton's method on x^(d+1) - x - 1 from 2 (convex there, so it descends to the root).
    let mut phi = 2.0_f64;
    for _ in 0..64 {
        let pow_d = (0..d).fold(1.0, |p, _| p * phi);
        phi -= (pow_d * phi - phi - 1.0) / ((d + 1) as f64 * pow_d - 1.0);
    }
    let mut alpha = 1.0;
    let mut u: Vec<f64> = (0..d)
        .map(|j| {
            alpha /= phi;
            let step = (index as f64 * alpha).fract();
            (offset.get(j).copied().unwrap_or(0.0) + step).fract()
        })
        .collect();
    u.sort_by(f64::total_cmp);
    let mut weights = Vec::with_capacity(k);
    let mut last = 0.0;
    for v in u {
        weights.push(v - last);
        last = v;
    }
    weights.push(1.0 - last);
    weights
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
        if self.model == ParegoModel::Composite {
            return self.ask_composite(told, q);
        }
        let set = self.scalarised_set(told);
        if set.y.len() < 2 {
            return self.uniform_points(told, q);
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
            let space = self.space(&avoid, &incumbents);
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
    fn weights_lie_on_the_simplex() {
        for k in [1_usize, 2, 3, 6] {
            let offset = vec![0.37; k.saturating_sub(1)];
            for i in 0..200 {
                let w = simplex_weights(k, i, &offset);
                assert_eq!(w.len(), k);
                assert!(w.iter().all(|&v| v >= 0.0), "{w:?}");
                assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{w:?}");
            }
        }
    }

    #[test]
    fn two_objective_weights_spread_evenly() {
        // The golden-ratio sequence: 90 points leave no gap in [0, 1] over 2.7 / 90 (the
        // three-distance theorem bounds it by about φ² / n); 90 i.i.d. uniform draws leave
        // a largest gap of about ln(90) / 90 = 5 / 90.
        let mut first: Vec<f64> = (0..90)
            .map(|i| simplex_weights(2, i, &[0.123])[0])
            .collect();
        first.push(0.0);
        first.push(1.0);
        first.sort_by(f64::total_cmp);
        let gap = first.windows(2).map(|p| p[1] - p[0]).fold(0.0, f64::max);
        assert!(gap < 2.7 / 90.0, "largest gap {gap}");
    }

    #[test]
    fn the_golden_ratio_for_two_objectives() {
        // Index 1 from offset 0 steps by 1/φ = 0.618…
        let w = simplex_weights(2, 1, &[0.0]);
        assert!((w[0] - (5.0_f64.sqrt() - 1.0) / 2.0).abs() < 1e-12, "{w:?}");
        // φ_2 is the plastic number 1.3247…: index 1 steps by 1/φ and 1/φ².
        let p = 1.324_717_957_244_746;
        let w = simplex_weights(3, 1, &[0.0, 0.0]);
        let mut u = [1.0 / p, 1.0 / (p * p)];
        u.sort_by(f64::total_cmp);
        assert!(
            (w[0] - u[0]).abs() < 1e-12 && (w[1] - (u[1] - u[0])).abs() < 1e-12,
            "{w:?}"
        );
    }

    #[test]
    fn tchebycheff_by_hand() {
        // max(0.3·0.2, 0.7·0.5) + 0.05·(0.06 + 0.35) = 0.35 + 0.0205.
        let v = augmented_tchebycheff(&[0.2, 0.5], &[0.3, 0.7], 0.05);
        assert!((v - 0.3705).abs() < 1e-12);
    }
}
