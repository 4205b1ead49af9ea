//! The maze stage: the learned model screened to where it is trustworthy ([`Trusted`]).

use super::*;

/// A primitive model restricted to where it is trustworthy: a step whose predictive sd
/// exceeds the limits is reported as invalid (NaN), which the planner rejects.
pub struct Trusted<'a, M: PrimitiveModel + ?Sized> {
    pub model: &'a M,
    pub max_sd_mm: f64,
    pub max_heading_sd: f64,
}

impl<M: PrimitiveModel + ?Sized> Trusted<'_, M> {
    pub(super) fn screen(&self, step: StepPrediction) -> StepPrediction {
        let sd = (step.var_dx + step.var_dy).sqrt();
        if sd <= self.max_sd_mm && step.var_dheading.sqrt() <= self.max_heading_sd {
            step
        } else {
            StepPrediction {
                dx: f64::NAN,
                ..step
            }
        }
    }
}

impl<M: PrimitiveModel + ?Sized> PrimitiveModel for Trusted<'_, M> {
    fn dim(&self) -> usize {
        self.model.dim()
    }
    fn bounds(&self) -> &[(f64, f64)] {
        self.model.bounds()
    }
    fn predict(&self, theta: &[f64]) -> StepPrediction {
        self.screen(self.model.predict(theta))
    }
    fn predict_batch(&self, thetas: &[Vec<f64>]) -> Vec<StepPrediction> {
        self.model
            .predict_batch(thetas)
            .into_iter()
            .map(|s| self.screen(s))
            .collect()
    }
}
