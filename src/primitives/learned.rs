//! The learned primitive model `g: θ → (dx, dy, dheading)`: one GP per output over the
//! curve experiment's trials (paper §V), the displacement modelled in the mid-heading frame
//! ([`LearnedPrimitives`]).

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

/// Three independent GPs over θ in display units: the step's forward and lateral
/// displacement (mm) in the frame turned by half its heading change, and the heading change
/// (rad); predictions are turned back into (dx, dy) in the start frame.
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
        let (forward, lateral): (Vec<f64>, Vec<f64>) = data
            .dx
            .iter()
            .zip(&data.dy)
            .zip(&data.heading)
            .map(|((&x, &y), &h)| to_mid_frame(x, y, h))
            .unzip();
        let ys = vec![forward, lateral, data.heading.clone()];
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

    /// The underlying GPs (outputs 0, 1, 2 = forward and lateral displacement in the
    /// mid-heading frame, heading).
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

/// A step's displacement in the frame turned by half its heading change: `(forward,
/// lateral)`. A step along a circular arc has its chord along that direction, so `forward` is
/// the chord and `lateral` is near zero whatever the turn; both vary far more smoothly with θ
/// than `dx` and `dy`, which fold round as the turn grows (a U-turn's `dx` is small and its
/// `dy` large, a straight walk's the other way round).
fn to_mid_frame(dx: f64, dy: f64, heading: f64) -> (f64, f64) {
    let (s, c) = (0.5 * heading).sin_cos();
    (c * dx + s * dy, -s * dx + c * dy)
}

/// The step from the three GPs' predictions (forward, lateral, heading), back in the start
/// frame. Means rotate by half the predicted heading; variances are the delta method's:
/// each output's latent variance plus learned observation noise, rotated, plus the
/// heading's contribution through the rotation (`∂dx/∂h = −dy/2`, `∂dy/∂h = dx/2`).
fn step_from(f: &Prediction, l: &Prediction, h: &Prediction) -> StepPrediction {
    let (s, c) = (0.5 * h.mean).sin_cos();
    let dx = c * f.mean - s * l.mean;
    let dy = s * f.mean + c * l.mean;
    let (var_f, var_l, var_h) = (
        f.variance + f.noise,
        l.variance + l.noise,
        h.variance + h.noise,
    );
    StepPrediction {
        dx,
        dy,
        dheading: h.mean,
        var_dx: c * c * var_f + s * s * var_l + 0.25 * dy * dy * var_h,
        var_dy: s * s * var_f + c * c * var_l + 0.25 * dx * dx * var_h,
        var_dheading: var_h,
    }
}

/// A NaN step: the planner rejects it, nothing downstream sees a number.
fn invalid_step() -> StepPrediction {
    StepPrediction {
        dx: f64::NAN,
        ..StepPrediction::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact(mean: f64, variance: f64) -> Prediction {
        Prediction {
            mean,
            variance,
            noise: 0.0,
        }
    }

    #[test]
    fn an_arc_has_its_chord_forward_and_round_trips() {
        // A step along a circular arc of radius 30 mm turning by 120°.
        let (r, h) = (30.0, 120f64.to_radians());
        let (dx, dy) = (r * h.sin(), r * (1.0 - h.cos()));
        let (f, l) = to_mid_frame(dx, dy, h);
        assert!((f - dx.hypot(dy)).abs() < 1e-9 && l.abs() < 1e-9);
        let step = step_from(&exact(f, 0.0), &exact(l, 0.0), &exact(h, 0.0));
        assert!((step.dx - dx).abs() < 1e-9 && (step.dy - dy).abs() < 1e-9);
        assert_eq!(step.dheading, h);
    }

    #[test]
    fn heading_uncertainty_spreads_the_end_point_across_the_chord() {
        // Straight ahead 40 mm, heading known to ±0.1 rad: the spread is sideways (dy).
        let step = step_from(&exact(40.0, 1.0), &exact(0.0, 1.0), &exact(0.0, 0.01));
        assert!((step.var_dx - 1.0).abs() < 1e-12);
        assert!((step.var_dy - (1.0 + 0.25 * 1600.0 * 0.01)).abs() < 1e-9);
        assert_eq!(step.var_dheading, 0.01);
    }
}
