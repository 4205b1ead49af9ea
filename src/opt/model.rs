//! The GP-based machinery shared by BO, cBO and ParEGO: training sets under the failure
//! policy, deterministic GP fits with warm-started hyperparameters, and the single-objective
//! ask/recommend logic (BO is the context-free case of cBO).

use super::acquisition::Acquisition;
use super::design::{initial_design, uniform_feasible};
use super::maximize::{maximize, MaximizeConfig, Score, Space};
use super::random::best_observed;
use super::{ask_rng, splitmix64, Observation, OptError, Outcome, Problem};
use crate::gp::{Gp, GpConfig, Hyperparameters};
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
        let margin = if top > worst { 0.1 * (top - worst) } else { 0.1 * worst.abs().max(1.0) };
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

/// Multi-start restarts of a full (cold) hyperparameter fit.
const FULL_RESTARTS: usize = 4;
/// Restarts of a warm-started fit, on top of the warm start itself.
const WARM_RESTARTS: usize = 1;
/// Cold fits happen when the number of observations told is a multiple of this; fits in
/// between start from that fit's hyperparameters. Anchoring warm starts to told counts (not
/// to whatever was fitted last in this process) keeps resumed runs bit-identical.
pub(crate) const COLD_FIT_EVERY: usize = 5;

pub(crate) fn fit_gp(
    set: &TrainingSet,
    bounds: &[(f64, f64)],
    kernel: KernelKind,
    seed: u64,
    initial: Option<Hyperparameters>,
) -> Result<Gp, OptError> {
    let restarts = if initial.is_some() { WARM_RESTARTS } else { FULL_RESTARTS };
    let config = GpConfig { kernel, restarts, seed, initial, ..GpConfig::default() };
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
    /// Hyperparameters of the cold fit at a given told count.
    anchor: Option<(usize, Hyperparameters)>,
    /// The GP fitted on everything told, keyed by the told count (None: too little data).
    model: Option<(usize, Option<Gp>)>,
}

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
        let design = initial_design(
            settings.design,
            settings.init,
            &problem.bounds,
            &problem.constraints,
            seed,
        )?;
        Ok(SingleObjective {
            problem,
            settings,
            seed,
            contextual,
            design,
            observations: Vec::new(),
            anchor: None,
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

    /// The training set from the first `told` observations.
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
        training_set(items, self.problem.on_failure)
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
        let told = self.observations.len();
        if self.model.as_ref().is_none_or(|(n, _)| *n != told) {
            let gp = self.fit_at(told)?;
            self.model = Some((told, gp));
        }
        Ok(())
    }

    /// The model fitted by the last `ensure_model`.
    fn fitted(&self) -> Option<&Gp> {
        self.model.as_ref().and_then(|(_, gp)| gp.as_ref())
    }

    fn fit_at(&mut self, told: usize) -> Result<Option<Gp>, OptError> {
        let bounds = self.gp_bounds();
        let anchor_told = told - told % COLD_FIT_EVERY;
        if self.anchor.as_ref().is_none_or(|(n, _)| *n != anchor_told) {
            let set = self.data_at(anchor_told);
            self.anchor = if set.y.len() >= 2 {
                let gp = fit_gp(&set, &bounds, self.settings.kernel, self.fit_seed(anchor_told), None)?;
                Some((anchor_told, gp.hyperparameters().clone()))
            } else {
                None
            };
        }
        let set = self.data_at(told);
        if set.y.len() < 2 {
            return Ok(None);
        }
        let initial = self
            .anchor
            .as_ref()
            .filter(|(n, _)| *n == anchor_told && anchor_told != told)
            .map(|(_, h)| h.clone());
        let warm = initial.is_some();
        let seed = self.fit_seed(told);
        match fit_gp(&set, &bounds, self.settings.kernel, seed, initial) {
            Ok(gp) => Ok(Some(gp)),
            // A warm start that fails numerically gets one cold retry.
            Err(_) if warm => fit_gp(&set, &bounds, self.settings.kernel, seed, None).map(Some),
            Err(e) => Err(e),
        }
    }

    pub fn ask(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        self.problem.check_context(context)?;
        let told = self.observations.len();
        if told < self.design.len() {
            return Ok(self.design[told].clone());
        }
        let mut rng = ask_rng(self.seed, told);
        let failed = self.data_at(told).failed;
        let acquisition = self.settings.acquisition;
        let maximize_config = self.settings.maximize;
        let (best, incumbents) = match self.incumbents(context)? {
            Some(v) => v,
            None => return self.fallback(&failed, &mut rng),
        };
        self.ensure_model()?;
        let Some(gp) = self.fitted() else {
            return self.fallback(&failed, &mut rng);
        };
        let fixed = if self.contextual { context.to_vec() } else { Vec::new() };
        let space = Space {
            bounds: &self.problem.bounds,
            constraints: &self.problem.constraints,
            fixed: &fixed,
            avoid: &failed,
            incumbents: &incumbents,
        };
        let score = Score::Acquisition { acquisition, best };
        maximize(gp, &score, &space, &maximize_config, &mut rng).map(|(theta, _)| theta)
    }

    /// The plug-in incumbent `max_i μ(θ_i, c)` over the training parameters at the asked
    /// context, and the parameters of the three best by that mean.
    fn incumbents(&mut self, context: &[f64]) -> Result<Option<(f64, Vec<Vec<f64>>)>, OptError> {
        let dims = self.problem.bounds.len();
        let thetas: Vec<Vec<f64>> = self.data_at(self.observations.len())
            .z
            .iter()
            .map(|z| z[..dims].to_vec())
            .collect();
        let inputs: Vec<Vec<f64>> = thetas.iter().map(|t| self.gp_input(t, context)).collect();
        let Some(gp) = self.model()? else {
            return Ok(None);
        };
        let means: Vec<f64> = gp.predict_batch(&inputs).iter().map(|p| p.mean).collect();
        let mut order: Vec<usize> = (0..thetas.len()).filter(|&i| means[i].is_finite()).collect();
        if order.is_empty() {
            return Ok(None);
        }
        order.sort_by(|&a, &b| means[b].total_cmp(&means[a]).then(a.cmp(&b)));
        let best = means[order[0]];
        let top = order.iter().take(3).map(|&i| thetas[i].clone()).collect();
        Ok(Some((best, top)))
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
        let fixed = if self.contextual { context.to_vec() } else { Vec::new() };
        let Some((_, incumbents)) = incumbents else {
            return match best_observed(&self.observations, self.problem.senses[0], context) {
                Some(x) => Ok(x),
                None => Ok(self.design.first().cloned().unwrap_or_else(|| {
                    self.problem.bounds.iter().map(|(lo, hi)| 0.5 * (lo + hi)).collect()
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
