//! The GP-based machinery shared by BO, cBO and ParEGO: training sets under the failure
//! policy, deterministic GP fits with warm-started hyperparameters, and the single-objective
//! ask/recommend logic (BO is the context-free case of cBO).

use super::acquisition::Acquisition;
use super::batch::Believer;
use super::design::{initial_design, is_feasible, uniform_feasible};
use super::maximize::{maximize, MaximizeConfig, Score, Space};
use super::random::best_observed;
use super::{ask_rng, batch_rng, splitmix64, Observation, OptError, Outcome, Problem};
use crate::gp::{Gp, GpConfig, Hyperparameters, LogNormalPrior};
use crate::spec::{FailurePolicy, InitialDesign, KernelKind, OptimizerSpec, Sense};

/// Optimizer settings taken from the spec.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Settings {
    pub init: usize,
    pub acquisition: Acquisition,
    pub kernel: KernelKind,
    pub design: InitialDesign,
    pub maximize: MaximizeConfig,
}

impl Settings {
    /// The initial design these settings ask for on `problem`.
    pub fn initial_design(&self, problem: &Problem, seed: u64) -> Result<Vec<Vec<f64>>, OptError> {
        initial_design(
            self.design,
            self.init,
            &problem.bounds,
            &problem.constraints,
            seed,
        )
    }

    pub fn from_spec(spec: &OptimizerSpec) -> Self {
        Settings {
            // A GP needs a few points; the spec's `init` is honoured when larger.
            init: spec.init.max(2),
            acquisition: Acquisition::from_spec(spec.acquisition, spec.beta),
            kernel: spec.kernel,
            design: spec.design,
            maximize: MaximizeConfig {
                candidates: spec.candidates.max(1),
                ..MaximizeConfig::default()
            },
        }
    }
}

/// What the GP is trained on, in maximisation form, plus the points never to propose again.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct TrainingSet {
    pub z: Vec<Vec<f64>>,
    pub y: Vec<f64>,
    pub failed: Vec<Vec<f64>>,
}

/// Applies the failure policy to `(point, value-to-maximise or None for a failure)`.
///
/// - `Skip` / `Abort`: failures stay out of the GP and go to `failed` (never proposed again).
/// - `Penalize`: failures get the worst value seen minus 10% of the observed range (or minus
///   0.1·max(1, |worst|) when all values are equal); with no successful value yet they are
///   left out, since there is nothing to anchor a penalty to.
pub(crate) fn training_set(
    items: Vec<(Vec<f64>, Option<f64>)>,
    policy: FailurePolicy,
) -> TrainingSet {
    let values: Vec<f64> = items.iter().filter_map(|(_, v)| *v).collect();
    let penalty = if values.is_empty() {
        None
    } else {
        let worst = values.iter().copied().fold(f64::INFINITY, f64::min);
        let top = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let margin = if top > worst {
            0.1 * (top - worst)
        } else {
            0.1 * worst.abs().max(1.0)
        };
        Some(worst - margin)
    };
    let mut set = TrainingSet::default();
    for (z, v) in items {
        match (v, policy, penalty) {
            (Some(v), _, _) => {
                set.z.push(z);
                set.y.push(v);
            }
            (None, FailurePolicy::Penalize, Some(p)) => {
                set.z.push(z);
                set.y.push(p);
            }
            (None, _, _) => set.failed.push(z),
        }
    }
    set
}

/// Converts a raw value to the maximisation form; non-finite values count as failures.
pub(crate) fn to_max(value: f64, sense: Sense) -> Option<f64> {
    value.is_finite().then_some(match sense {
        Sense::Maximize => value,
        Sense::Minimize => -value,
    })
}

/// Random restarts of a cold hyperparameter fit (on top of the default first start).
const COLD_RESTARTS: usize = 2;
/// A warm-started fit is a single local refinement from the anchor's hyperparameters.
const WARM_RESTARTS: usize = 0;
/// L-BFGS iterations of a warm fit: it starts close to an optimum.
const WARM_ITERATIONS: usize = 20;
/// The smallest observation-noise variance the optimizers' GPs may fit (standardised, warped
/// units). On a noise-free objective the fitted noise sits at this floor, and the GP cannot
/// tell apart values closer than about its square root: at the GP crate's 1e-6 (an sd of
/// 1e-3) BO stalled near an optimum (Branin, 100 seeds, regret at 50 evaluations 2.75e-5;
/// 1.68e-6 at this floor). Noisy objectives fit their noise far above it (BENCHMARKS.md).
const NOISE_FLOOR: f64 = 1e-8;
/// Whether the fit after `told` observations is a cold (multi-start) one: every 5 told
/// below 50, every 10 below 100, every 25 beyond, since a cold fit costs ~1 s at n = 250.
/// Fits in between start from the last cold fit's hyperparameters. Anchoring warm starts to
/// told counts (not to whatever this process fitted last) keeps resumed runs bit-identical.
/// ParEGO follows this schedule; BO and cBO follow [`single_objective_fit`].
pub(crate) fn is_cold_fit(told: usize) -> bool {
    let every = match told {
        0..50 => 5,
        50..100 => 10,
        _ => 25,
    };
    told % every == 0
}

/// The told count of the cold fit that warm-starts the fit after `told` observations.
pub(crate) fn cold_anchor(told: usize) -> usize {
    (0..=told).rev().find(|&k| is_cold_fit(k)).unwrap_or(0)
}

/// How the GP after `told` observations gets its hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FitKind {
    /// Multi-start maximum likelihood.
    Cold,
    /// One short local fit from the last cold fit's hyperparameters.
    Warm,
    /// No fit: the hyperparameters of the last cold or warm fit, conditioned on all data.
    Condition,
}

/// Told count from which BO and cBO stop refitting hyperparameters at every ask.
const CONDITION_FROM: usize = 100;

/// The BO/cBO schedule. Below 100 told it is [`is_cold_fit`]'s (a fit at every ask). From
/// 100 on, the hyperparameters move little per point while a likelihood evaluation costs
/// O(n³) (≈ 50 ms at n = 500, where a cBO continued at a new context gets to): cold every
/// 50 told, a warm refit every 5, and the GP in between is conditioned on the new data with
/// the last refit's hyperparameters (Limbo's `hp_period`). Each kind is a function of the
/// told count alone, so resumed runs stay bit-identical.
pub(crate) fn single_objective_fit(told: usize) -> FitKind {
    if told < CONDITION_FROM {
        if is_cold_fit(told) {
            FitKind::Cold
        } else {
            FitKind::Warm
        }
    } else if told % 50 == 0 {
        FitKind::Cold
    } else if told % 5 == 0 {
        FitKind::Warm
    } else {
        FitKind::Condition
    }
}

/// The last told count at or before `told` whose fit has the given kind, or any refit
/// (cold or warm) when `kind` is `Warm`.
fn last_fit(told: usize, kind: FitKind) -> usize {
    (0..=told)
        .rev()
        .find(|&k| {
            matches!(
                (kind, single_objective_fit(k)),
                (FitKind::Cold, FitKind::Cold) | (FitKind::Warm, FitKind::Cold | FitKind::Warm)
            )
        })
        .unwrap_or(0)
}

/// A GP on `set` with MAP hyperparameters under the dimension-scaled lengthscale prior: a
/// cold multi-start fit, or a short local one from `initial`.
pub(crate) fn fit_gp(
    set: &TrainingSet,
    bounds: &[(f64, f64)],
    kernel: KernelKind,
    seed: u64,
    initial: Option<Hyperparameters>,
) -> Result<Gp, OptError> {
    let defaults = GpConfig::default();
    let (restarts, max_iterations) = if initial.is_some() {
        (WARM_RESTARTS, WARM_ITERATIONS.min(defaults.max_iterations))
    } else {
        (COLD_RESTARTS, defaults.max_iterations)
    };
    let config = GpConfig {
        kernel,
        restarts,
        max_iterations,
        seed,
        initial,
        lengthscale_prior: Some(LogNormalPrior::dimension_scaled(bounds.len())),
        noise_bounds: (NOISE_FLOOR, defaults.noise_bounds.1),
        ..defaults
    };
    Gp::fit(&set.z, &set.y, bounds, &config).map_err(|e| OptError::Numerical(e.to_string()))
}

/// BO and cBO: one objective, a GP over parameters (++ context when contextual).
#[derive(Debug, Clone)]
pub(crate) struct SingleObjective {
    pub problem: Problem,
    pub settings: Settings,
    pub seed: u64,
    /// Whether contexts are GP inputs (cBO) or ignored (BO).
    pub contextual: bool,
    pub design: Vec<Vec<f64>>,
    pub observations: Vec<Observation>,
    /// Hyperparameters of the last cold fit, keyed by its told count.
    anchor: Option<(usize, Hyperparameters)>,
    /// Hyperparameters of the last cold or warm fit, keyed by its told count.
    refit: Option<(usize, Hyperparameters)>,
    /// The GP fitted on everything told, keyed by the told count (None: too little data).
    model: Option<(usize, Option<Gp>)>,
}

/// The incumbent value and the parameters of the best training points.
type Incumbents = (f64, Vec<Vec<f64>>);

const RECOMMEND_SALT: u64 = 0x5EC0_3E4D;

impl SingleObjective {
    pub fn new(
        spec: &OptimizerSpec,
        problem: Problem,
        seed: u64,
        contextual: bool,
    ) -> Result<Self, OptError> {
        super::validate(&problem)?;
        if problem.senses.len() != 1 {
            return Err(OptError::InvalidProblem(format!(
                "BO optimises one objective, the problem has {}",
                problem.senses.len()
            )));
        }
        let settings = Settings::from_spec(spec);
        let design = settings.initial_design(&problem, seed)?;
        Ok(SingleObjective {
            problem,
            settings,
            seed,
            contextual,
            design,
            observations: Vec::new(),
            anchor: None,
            refit: None,
            model: None,
        })
    }

    fn gp_bounds(&self) -> Vec<(f64, f64)> {
        let mut b = self.problem.bounds.clone();
        if self.contextual {
            b.extend_from_slice(&self.problem.context_bounds);
        }
        b
    }

    fn gp_input(&self, x: &[f64], context: &[f64]) -> Vec<f64> {
        let mut z = x.to_vec();
        if self.contextual {
            z.extend_from_slice(context);
        }
        z
    }

    /// The training set from the first `told` observations, values warped ([`super::warp`]).
    fn data_at(&self, told: usize) -> TrainingSet {
        let sense = self.problem.senses[0];
        let items = self.observations[..told]
            .iter()
            .map(|o| {
                let value = match &o.outcome {
                    Outcome::Values(v) => v.first().and_then(|&v| to_max(v, sense)),
                    Outcome::Failed => None,
                };
                (self.gp_input(&o.x, &o.context), value)
            })
            .collect();
        let mut set = training_set(items, self.problem.on_failure);
        set.y = super::warp::yeo_johnson(&set.y);
        set
    }

    fn fit_seed(&self, told: usize) -> u64 {
        splitmix64(self.seed ^ splitmix64(told as u64 ^ 0x6A09_E667))
    }

    /// The GP on everything told (None while fewer than two values are usable).
    pub fn model(&mut self) -> Result<Option<&Gp>, OptError> {
        self.ensure_model()?;
        Ok(self.fitted())
    }

    fn ensure_model(&mut self) -> Result<(), OptError> {
        if self.model_is_stale() {
            let set = self.data_at(self.observations.len());
            self.ensure_model_on(&set)?;
        }
        Ok(())
    }

    /// [`SingleObjective::ensure_model`] given the training set of everything told (built
    /// once per ask: its warp is a grid search over the values).
    fn ensure_model_on(&mut self, set: &TrainingSet) -> Result<(), OptError> {
        if self.model_is_stale() {
            let told = self.observations.len();
            let gp = self.fit_at(told, set)?;
            self.model = Some((told, gp));
        }
        Ok(())
    }

    fn model_is_stale(&self) -> bool {
        let told = self.observations.len();
        self.model.as_ref().is_none_or(|(n, _)| *n != told)
    }

    /// The model fitted by the last `ensure_model`.
    fn fitted(&self) -> Option<&Gp> {
        self.model.as_ref().and_then(|(_, gp)| gp.as_ref())
    }

    /// The model at `told` on `set`, that told count's training set.
    fn fit_at(&mut self, told: usize, set: &TrainingSet) -> Result<Option<Gp>, OptError> {
        if set.y.len() < 2 {
            return Ok(None);
        }
        let bounds = self.gp_bounds();
        let kernel = self.settings.kernel;
        // A conditioning that cannot be done (no refit to take hyperparameters from, or a
        // kernel matrix no jitter repairs) falls back to a fit at this told count.
        if single_objective_fit(told) == FitKind::Condition {
            if let Some(hyper) = self.refit_hyperparameters(last_fit(told, FitKind::Warm))? {
                if let Ok(gp) = Gp::condition(&set.z, &set.y, &bounds, kernel, &hyper) {
                    return Ok(Some(gp));
                }
            }
        }
        self.refit(told, set).map(Some)
    }

    /// The cold or warm fit at `told` (a refit point, or a fallback when conditioning is not
    /// possible), remembered for the asks that condition on its hyperparameters.
    fn refit(&mut self, told: usize, set: &TrainingSet) -> Result<Gp, OptError> {
        let bounds = self.gp_bounds();
        let kernel = self.settings.kernel;
        let seed = self.fit_seed(told);
        let anchor_told = last_fit(told, FitKind::Cold);
        let initial = if anchor_told == told {
            None
        } else {
            self.cold_hyperparameters(anchor_told)?
        };
        let warm = initial.is_some();
        let gp = match fit_gp(set, &bounds, kernel, seed, initial) {
            Ok(gp) => gp,
            // A warm start that fails numerically gets one cold retry.
            Err(_) if warm => fit_gp(set, &bounds, kernel, seed, None)?,
            Err(e) => return Err(e),
        };
        let hyper = gp.hyperparameters().clone();
        if anchor_told == told {
            self.anchor = Some((told, hyper.clone()));
        }
        self.refit = Some((told, hyper));
        Ok(gp)
    }

    /// Hyperparameters of the cold fit at `told` (None with fewer than two usable values).
    fn cold_hyperparameters(&mut self, told: usize) -> Result<Option<Hyperparameters>, OptError> {
        if let Some((n, h)) = &self.anchor {
            if *n == told {
                return Ok(Some(h.clone()));
            }
        }
        let set = self.data_at(told);
        if set.y.len() < 2 {
            return Ok(None);
        }
        let gp = fit_gp(
            &set,
            &self.gp_bounds(),
            self.settings.kernel,
            self.fit_seed(told),
            None,
        )?;
        let hyper = gp.hyperparameters().clone();
        self.anchor = Some((told, hyper.clone()));
        Ok(Some(hyper))
    }

    /// Hyperparameters of the refit (cold or warm) at `told`, fitting it if this process has
    /// not (a resumed run).
    fn refit_hyperparameters(&mut self, told: usize) -> Result<Option<Hyperparameters>, OptError> {
        if let Some((n, h)) = &self.refit {
            if *n == told {
                return Ok(Some(h.clone()));
            }
        }
        let set = self.data_at(told);
        if set.y.len() < 2 {
            return Ok(None);
        }
        Ok(Some(self.refit(told, &set)?.hyperparameters().clone()))
    }

    pub fn ask(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        super::batch::ask_one(|contexts| self.ask_batch(contexts), context)
    }

    /// The design's remaining points while it lasts (a batch never runs past its end),
    /// then any number.
    pub fn batch_limit(&self) -> usize {
        super::batch::design_batch_limit(self.design.len(), self.observations.len())
    }

    /// One point per context (at most [`SingleObjective::batch_limit`]): design points, or
    /// acquisition maximisations under the Kriging believer, the later ones local
    /// ([`super::batch`]).
    pub fn ask_batch(&mut self, contexts: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, OptError> {
        let told = self.observations.len();
        let q = match super::batch::batch_start(&self.problem, &self.design, told, contexts)? {
            super::batch::BatchStart::Design(points) => return Ok(points),
            super::batch::BatchStart::Propose(q) => q,
        };
        let set = self.data_at(told);
        let mut avoid = set.failed.clone();
        self.ensure_model_on(&set)?;
        let mut believer = self
            .fitted()
            .cloned()
            .map(|gp| Believer::new(gp, &set, self.gp_bounds()));
        let mut batch = Vec::with_capacity(q);
        for (i, context) in contexts[..q].iter().enumerate() {
            let mut rng = batch_rng(self.seed, told, i);
            // Believed points count as observed, also for EI's incumbent, and the points
            // after the first are local (`opt::batch`).
            let x = match &believer {
                Some(b) => self.propose(b.gp(), b.inputs(), context, &avoid, i > 0, &mut rng)?,
                None => self.fallback(&avoid, &mut rng)?,
            };
            let z = self.gp_input(&x, context);
            if i + 1 < q {
                if let Some(b) = believer.as_mut() {
                    b.believe(&z);
                }
            }
            avoid.push(z);
            batch.push(x);
        }
        Ok(batch)
    }

    /// The acquisition's maximiser at `context` on `gp`, conditioned on `inputs`: over the
    /// whole box, or (`local`) over [`super::batch::local_box`] round the incumbent, falling
    /// back to the whole box should no candidate there be feasible. The fallback when no
    /// incumbent is finite.
    fn propose(
        &self,
        gp: &Gp,
        inputs: &[Vec<f64>],
        context: &[f64],
        avoid: &[Vec<f64>],
        local: bool,
        rng: &mut rand_chacha::ChaCha8Rng,
    ) -> Result<Vec<f64>, OptError> {
        let Some((best, incumbents)) = self.incumbents_on(gp, inputs, context) else {
            return self.fallback(avoid, rng);
        };
        let fixed = if self.contextual {
            context.to_vec()
        } else {
            Vec::new()
        };
        let score = Score::Acquisition {
            acquisition: self.settings.acquisition,
            best,
        };
        let maximize_in = |bounds: &[(f64, f64)], incumbents: &[Vec<f64>], rng: &mut _| {
            let space = Space {
                bounds,
                constraints: &self.problem.constraints,
                fixed: &fixed,
                avoid,
                incumbents,
            };
            maximize(gp, &score, &space, &self.settings.maximize, rng).map(|(theta, _)| theta)
        };
        if let (true, Some(centre)) = (local, incumbents.first()) {
            let bounds = super::batch::local_box(&self.problem.bounds, centre);
            let inside: Vec<Vec<f64>> = incumbents
                .iter()
                .filter(|t| is_feasible(t, &bounds, &[]))
                .cloned()
                .collect();
            match maximize_in(&bounds, &inside, rng) {
                Err(OptError::Infeasible) => {}
                other => return other,
            }
        }
        maximize_in(&self.problem.bounds, &incumbents, rng)
    }

    /// The plug-in incumbent `max_i μ(θ_i, c)` over the training parameters at the asked
    /// context, and the parameters of the three best by that mean.
    fn incumbents(&mut self, context: &[f64]) -> Result<Option<Incumbents>, OptError> {
        let set = self.data_at(self.observations.len());
        self.ensure_model_on(&set)?;
        let inputs = set.z;
        Ok(self
            .fitted()
            .and_then(|gp| self.incumbents_on(gp, &inputs, context)))
    }

    /// [`SingleObjective::incumbents`] on a given model and its inputs (GP coordinates).
    fn incumbents_on(&self, gp: &Gp, inputs: &[Vec<f64>], context: &[f64]) -> Option<Incumbents> {
        let dims = self.problem.bounds.len();
        let thetas: Vec<Vec<f64>> = inputs.iter().map(|z| z[..dims].to_vec()).collect();
        let at: Vec<Vec<f64>> = thetas.iter().map(|t| self.gp_input(t, context)).collect();
        let means: Vec<f64> = gp.predict_batch(&at).iter().map(|p| p.mean).collect();
        let mut order: Vec<usize> = (0..thetas.len())
            .filter(|&i| means[i].is_finite())
            .collect();
        if order.is_empty() {
            return None;
        }
        order.sort_by(|&a, &b| means[b].total_cmp(&means[a]).then(a.cmp(&b)));
        let best = means[order[0]];
        let top = order.iter().take(3).map(|&i| thetas[i].clone()).collect();
        Some((best, top))
    }

    fn fallback(
        &self,
        failed: &[Vec<f64>],
        rng: &mut rand_chacha::ChaCha8Rng,
    ) -> Result<Vec<f64>, OptError> {
        let dims = self.problem.bounds.len();
        for _ in 0..64 {
            let mut pts =
                uniform_feasible(1, &self.problem.bounds, &self.problem.constraints, rng)?;
            if let Some(p) = pts.pop() {
                if !failed.iter().any(|f| f[..dims] == p[..]) {
                    return Ok(p);
                }
            }
        }
        Err(OptError::Infeasible)
    }

    /// Argmax over parameters of the posterior mean at `context`.
    pub fn recommend(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        self.problem.check_context(context)?;
        let told = self.observations.len();
        let incumbents = self.incumbents(context)?;
        let maximize_config = self.settings.maximize;
        let fixed = if self.contextual {
            context.to_vec()
        } else {
            Vec::new()
        };
        let Some((_, incumbents)) = incumbents else {
            return match best_observed(&self.observations, self.problem.senses[0], context) {
                Some(x) => Ok(x),
                None => Ok(self.design.first().cloned().unwrap_or_else(|| {
                    self.problem
                        .bounds
                        .iter()
                        .map(|(lo, hi)| 0.5 * (lo + hi))
                        .collect()
                })),
            };
        };
        let mut rng = ask_rng(self.seed ^ RECOMMEND_SALT, told);
        self.ensure_model()?;
        let Some(gp) = self.fitted() else {
            return Err(OptError::Numerical("model vanished".into()));
        };
        let space = Space {
            bounds: &self.problem.bounds,
            constraints: &self.problem.constraints,
            fixed: &fixed,
            avoid: &[],
            incumbents: &incumbents,
        };
        maximize(gp, &Score::Mean, &space, &maximize_config, &mut rng).map(|(theta, _)| theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cold_fit_schedule() {
        assert_eq!(cold_anchor(12), 10);
        assert_eq!(cold_anchor(49), 45);
        assert_eq!(cold_anchor(57), 50);
        assert_eq!(cold_anchor(249), 225);
        assert!(is_cold_fit(0) && is_cold_fit(250) && !is_cold_fit(255));
    }

    #[test]
    fn single_objective_schedule_conditions_between_refits_from_100_told() {
        use FitKind::*;
        let kinds: Vec<FitKind> = [0, 3, 50, 57, 99, 100, 101, 105, 125, 150, 499]
            .iter()
            .map(|&t| single_objective_fit(t))
            .collect();
        assert_eq!(
            kinds,
            vec![Cold, Warm, Cold, Warm, Warm, Cold, Condition, Warm, Warm, Cold, Condition]
        );
        assert_eq!(last_fit(499, Warm), 495);
        assert_eq!(last_fit(499, Cold), 450);
        assert_eq!(last_fit(57, Warm), 57);
        assert_eq!(last_fit(57, Cold), 50);
    }

    /// A resumed optimizer (fresh caches, the same told history) proposes exactly what the
    /// uninterrupted one does, also on conditioned asks past 100 told.
    #[test]
    fn conditioned_asks_are_identical_after_a_resume() {
        use crate::opt::{default_spec, Observation, Outcome, Problem};
        use crate::spec::OptimizerKind;
        let problem = Problem {
            bounds: vec![(0.0, 1.0), (0.0, 1.0)],
            context_bounds: vec![],
            constraints: vec![],
            senses: vec![Sense::Maximize],
            on_failure: FailurePolicy::Skip,
        };
        let spec = OptimizerSpec {
            candidates: 200,
            ..default_spec(OptimizerKind::Bo, 5, 200)
        };
        let f = |x: &[f64]| -((x[0] - 0.3).powi(2) + (x[1] - 0.6).powi(2));
        let mut a = SingleObjective::new(&spec, problem.clone(), 7, false).unwrap();
        for _ in 0..103 {
            let x = a.ask(&[]).unwrap();
            let y = f(&x);
            a.observations.push(Observation {
                x,
                context: vec![],
                outcome: Outcome::Values(vec![y]),
            });
        }
        assert_eq!(single_objective_fit(103), FitKind::Condition);
        let mut b = SingleObjective::new(&spec, problem, 7, false).unwrap();
        b.observations = a.observations.clone();
        assert_eq!(a.ask(&[]).unwrap(), b.ask(&[]).unwrap());
    }

    #[test]
    fn penalty_is_worst_minus_a_tenth_of_the_range() {
        let items = vec![
            (vec![0.0], Some(1.0)),
            (vec![1.0], None),
            (vec![2.0], Some(3.0)),
        ];
        let set = training_set(items.clone(), FailurePolicy::Penalize);
        assert_eq!(set.y, vec![1.0, 0.8, 3.0]);
        assert!(set.failed.is_empty());
        for policy in [FailurePolicy::Skip, FailurePolicy::Abort] {
            let set = training_set(items.clone(), policy);
            assert_eq!(set.y, vec![1.0, 3.0]);
            assert_eq!(set.failed, vec![vec![1.0]]);
        }
        assert_eq!(to_max(f64::NAN, Sense::Minimize), None);
        assert_eq!(to_max(2.0, Sense::Minimize), Some(-2.0));
    }
}
