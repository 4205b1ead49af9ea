//! The learned primitive model `g: θ → (dx, dy, dheading)`: one GP per output over the
//! curve experiment's trials (paper §V).

use super::{PrimitiveData, PrimitiveModel, StepPrediction};
use crate::gp::{GpConfig, GpError, MultiGp, Prediction};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrimitiveFitError {
    #[error("too few trials to fit primitives: {got} (need at least {need})")]
    TooFew { got: usize, need: usize },
    #[error("fitting the primitive model failed: {0}")]
    Gp(#[from] GpError),
}

/// Fewest usable trials to fit from; below this a GP over several parameters says nothing.
const MIN_TRIALS: usize = 3;

/// Three independent GPs (dx mm, dy mm, heading rad) over θ in display units.
#[derive(Debug, Clone)]
pub struct LearnedPrimitives {
    param_names: Vec<String>,
    bounds: Vec<(f64, f64)>,
    model: MultiGp,
}

impl LearnedPrimitives {
    pub fn fit(data: &PrimitiveData, config: &GpConfig) -> Result<Self, PrimitiveFitError> {
        if data.len() < MIN_TRIALS {
            return Err(PrimitiveFitError::TooFew {
                got: data.len(),
                need: MIN_TRIALS,
            });
        }
        let ys = vec![data.dx.clone(), data.dy.clone(), data.heading.clone()];
        let model = MultiGp::fit(&data.theta, &ys, &data.bounds, config)?;
        Ok(Self {
            param_names: data.param_names.clone(),
            bounds: data.bounds.clone(),
            model,
        })
    }

    pub fn param_names(&self) -> &[String] {
        &self.param_names
    }

    /// The underlying GPs (outputs 0, 1, 2 = dx, dy, heading).
    pub fn gps(&self) -> &MultiGp {
        &self.model
    }
}

impl PrimitiveModel for LearnedPrimitives {
    fn dim(&self) -> usize {
        self.bounds.len()
    }

    fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// Mean of each GP; variance = latent variance + learned observation noise, i.e. the
    /// spread of an executed step, which is what the chained path inherits.
    fn predict(&self, theta: &[f64]) -> StepPrediction {
        if theta.len() != self.bounds.len() {
            return invalid_step();
        }
        match self.model.predict(theta).as_slice() {
            [x, y, h] => step_from(x, y, h),
            _ => invalid_step(),
        }
    }

    /// One batched GP prediction per output (matrix products instead of per-point solves).
    fn predict_batch(&self, thetas: &[Vec<f64>]) -> Vec<StepPrediction> {
        if self.model.outputs() != 3 || thetas.iter().any(|t| t.len() != self.bounds.len()) {
            return thetas.iter().map(|t| self.predict(t)).collect();
        }
        let dx = self.model.output(0).predict_batch(thetas);
        let dy = self.model.output(1).predict_batch(thetas);
        let dh = self.model.output(2).predict_batch(thetas);
        dx.iter()
            .zip(&dy)
            .zip(&dh)
            .map(|((x, y), h)| step_from(x, y, h))
            .collect()
    }
}

/// Mean of each GP; variance = latent variance + learned observation noise.
fn step_from(x: &Prediction, y: &Prediction, h: &Prediction) -> StepPrediction {
    StepPrediction {
        dx: x.mean,
        dy: y.mean,
        dheading: h.mean,
        var_dx: x.variance + x.noise,
        var_dy: y.variance + y.noise,
        var_dheading: h.variance + h.noise,
    }
}

/// A NaN step: the planner rejects it, nothing downstream sees a number.
fn invalid_step() -> StepPrediction {
    StepPrediction {
        dx: f64::NAN,
        ..StepPrediction::default()
    }
}
