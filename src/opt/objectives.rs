//! One GP per objective, for the multi-objective optimizers that model each objective on its
//! own (EHVI, and ParEGO's composite model): each objective's training set in maximisation
//! form with its far bad tail squeezed, and its fits on the told-count schedule of
//! `model::is_cold_fit` (cold multi-start at the schedule's told counts, a short fit
//! warm-started from the last cold one in between), so a resumed run fits what an
//! uninterrupted one did.

use super::batch::Believer;
use super::maximize::{finite_or_worst, Objective};
use super::model::{cold_anchor, fit_gp, to_max, training_set, TrainingSet};
use super::{splitmix64, Observation, OptError, Outcome, Problem};
use crate::gp::{Gp, Hyperparameters};
use crate::spec::KernelKind;

/// Minimisation form of each of the first `told` observations (None: failed or malformed).
pub(crate) fn minimisation_values(
    observations: &[Observation],
    problem: &Problem,
    told: usize,
) -> Vec<Option<Vec<f64>>> {
    let k = problem.senses.len();
    observations[..told]
        .iter()
        .map(|o| match &o.outcome {
            Outcome::Values(v) if v.len() == k => v
                .iter()
                .zip(&problem.senses)
                .map(|(&x, &s)| to_max(x, s).map(|m| -m))
                .collect(),
            _ => None,
        })
        .collect()
}

/// The training set of objective `j` (maximisation form) from the first `told` observations.
/// Every objective's set holds the same points in the same order (an observation fails as a
/// whole).
pub(crate) fn objective_set(
    observations: &[Observation],
    problem: &Problem,
    told: usize,
    j: usize,
) -> TrainingSet {
    let items = observations[..told]
        .iter()
        .zip(minimisation_values(observations, problem, told))
        .map(|(o, m)| (o.x.clone(), m.map(|m| -m[j])))
        .collect();
    let mut set = training_set(items, problem.on_failure);
    // One far-off value must not set the GP's scale (maximisation form here, so the bad
    // tail is the lower one).
    set.y = super::warp::squeeze_far_lower_tail(&set.y);
    set
}

/// Per objective, the hyperparameters of the last cold fit (the warm starts).
#[derive(Debug, Clone)]
pub(crate) struct ObjectiveFits {
    kernel: KernelKind,
    /// The optimizer's seed.
    seed: u64,
    /// Mixed into each fit's seed, one per optimizer kind.
    salt: u64,
    anchors: Vec<Option<(usize, Hyperparameters)>>,
}

impl ObjectiveFits {
    pub fn new(objectives: usize, kernel: KernelKind, seed: u64, salt: u64) -> Self {
        ObjectiveFits {
            kernel,
            seed,
            salt,
            anchors: vec![None; objectives],
        }
    }

    fn fit_seed(&self, told: usize, j: usize) -> u64 {
        splitmix64(self.seed ^ splitmix64(told as u64 ^ self.salt ^ ((j as u64) << 40)))
    }

    /// Each objective's GP on its set (`sets[j]`, after `told` observations), ready to
    /// believe a batch's picks (`opt::batch`).
    pub fn believers(
        &mut self,
        observations: &[Observation],
        problem: &Problem,
        told: usize,
        sets: &[TrainingSet],
    ) -> Result<Vec<Believer>, OptError> {
        sets.iter()
            .enumerate()
            .map(|(j, set)| {
                let gp = self.fit(observations, problem, told, j, set)?;
                Ok(Believer::new(gp, set, problem.bounds.clone()))
            })
            .collect()
    }

    /// The GP of objective `j` on `set`, its training set after `told` observations.
    fn fit(
        &mut self,
        observations: &[Observation],
        problem: &Problem,
        told: usize,
        j: usize,
        set: &TrainingSet,
    ) -> Result<Gp, OptError> {
        let kernel = self.kernel;
        let bounds = &problem.bounds;
        let anchor_told = cold_anchor(told);
        let cached = self.anchors[j]
            .as_ref()
            .is_some_and(|(n, _)| *n == anchor_told);
        if anchor_told != told && !cached {
            let anchor_set = objective_set(observations, problem, anchor_told, j);
            self.anchors[j] = if anchor_set.y.len() >= 2 {
                let gp = fit_gp(
                    &anchor_set,
                    bounds,
                    kernel,
                    self.fit_seed(anchor_told, j),
                    None,
                )?;
                Some((anchor_told, gp.hyperparameters().clone()))
            } else {
                None
            };
        }
        let initial = self.anchors[j]
            .as_ref()
            .filter(|(n, _)| *n == anchor_told && anchor_told != told)
            .map(|(_, h)| h.clone());
        let warm = initial.is_some();
        let fit_seed = self.fit_seed(told, j);
        match fit_gp(set, bounds, kernel, fit_seed, initial) {
            Ok(gp) => {
                if !warm {
                    self.anchors[j] = Some((told, gp.hyperparameters().clone()));
                }
                Ok(gp)
            }
            // A warm start that fails numerically gets one cold retry.
            Err(_) if warm => fit_gp(set, bounds, kernel, fit_seed, None),
            Err(e) => Err(e),
        }
    }
}

/// Variances below this are taken as this (a standard deviation of 1e-15).
const MIN_VARIANCE: f64 = 1e-30;

/// A differentiable score of the objectives' independent Gaussian predictions, as a function
/// of the parameters: log-EHVI, and the composite ParEGO's log EI. The GPs are in
/// maximisation form; objective `j`'s prediction reaches `score` in minimisation form,
/// shifted and scaled: mean `(−μ_j − shift_j) / scale_j`, sd `σ_j / scale_j`. `score(mean, sd,
/// with_gradient)` returns its value and, when asked, its gradient in `(mean, sd)`
/// interleaved per objective.
pub(crate) struct PredictionScore<'a, F> {
    pub gps: &'a [Gp],
    pub shift: Vec<f64>,
    pub scale: Vec<f64>,
    pub score: F,
}

impl<F: Fn(&[f64], &[f64], bool) -> (f64, Vec<f64>) + Sync> PredictionScore<'_, F> {
    /// Each objective's `(mean, variance)` in the score's units.
    fn normalised(&self, predictions: impl Iterator<Item = (f64, f64)>) -> (Vec<f64>, Vec<f64>) {
        predictions
            .enumerate()
            .map(|(j, (mean, variance))| {
                (
                    (-mean - self.shift[j]) / self.scale[j],
                    variance.max(MIN_VARIANCE).sqrt() / self.scale[j],
                )
            })
            .unzip()
    }

    fn at(&self, predictions: impl Iterator<Item = (f64, f64)>) -> f64 {
        let (mean, sd) = self.normalised(predictions);
        finite_or_worst((self.score)(&mean, &sd, false).0)
    }
}

impl<F: Fn(&[f64], &[f64], bool) -> (f64, Vec<f64>) + Sync> Objective for PredictionScore<'_, F> {
    fn value(&self, z: &[f64]) -> f64 {
        self.at(self.gps.iter().map(|g| {
            let p = g.predict(z);
            (p.mean, p.variance)
        }))
    }

    fn values(&self, zs: &[Vec<f64>]) -> Vec<f64> {
        let predictions: Vec<Vec<crate::gp::Prediction>> =
            self.gps.iter().map(|g| g.predict_batch(zs)).collect();
        (0..zs.len())
            .map(|i| self.at(predictions.iter().map(|p| (p[i].mean, p[i].variance))))
            .collect()
    }

    fn value_and_gradient(&self, z: &[f64]) -> (f64, Vec<f64>) {
        let predictions: Vec<_> = self
            .gps
            .iter()
            .map(|g| g.predict_with_gradient(z))
            .collect();
        let (mean, sd) = self.normalised(predictions.iter().map(|p| (p.mean, p.variance)));
        let (value, g) = (self.score)(&mean, &sd, true);
        let mut gradient = vec![0.0; z.len()];
        for (j, p) in predictions.iter().enumerate() {
            let clamped = p.variance <= MIN_VARIANCE;
            let scale = self.scale[j];
            for (i, out) in gradient.iter_mut().enumerate() {
                // d mean/dz = −μ'/scale; d sd/dz = σ'/scale with σ' = v'/(2σ).
                let d_sd = if clamped {
                    0.0
                } else {
                    p.d_variance[i] / (2.0 * p.variance.sqrt()) / scale
                };
                *out += g[2 * j] * (-p.d_mean[i] / scale) + g[2 * j + 1] * d_sd;
            }
        }
        if value.is_finite() && gradient.iter().all(|v| v.is_finite()) {
            (value, gradient)
        } else {
            (finite_or_worst(value), vec![0.0; z.len()])
        }
    }
}
