//! Calibration of the primitive model's predictive uncertainty (issue 14): on steps the model
//! was not fitted on, how often does the executed outcome fall inside the predicted 1-sd and
//! 2-sd regions?
//!
//! Two views, both reported:
//! - per output (dx, dy, heading): the standardised error `z = (observed − mean) / sd`, with
//!   `sd² = latent variance + noise` as [`super::PrimitiveModel::predict`] gives it; a
//!   calibrated Gaussian has 68.3 % of `|z| ≤ 1` and 95.4 % of `|z| ≤ 2`;
//! - the 2-D end point (dx, dy): the squared Mahalanobis distance `z_dx² + z_dy²` (the model's
//!   outputs are independent, so its covariance is diagonal), compared with the χ²(2) radii
//!   that hold the same 68.3 % / 95.4 % (`−2 ln(1 − p)`: 2.30 and 6.18).
//!
//! Held-out data: [`cross_validated`] refits the model `k` times, each time without one fold
//! of the training trials (trial `i` is in fold `i mod k`), and predicts the left-out trials;
//! executions (accuracy-map trials, maze steps) are scored with [`calibration`] directly.

use super::{LearnedPrimitives, PrimitiveData, PrimitiveFitError, PrimitiveModel, StepPrediction};
use crate::gp::GpConfig;
use serde::Serialize;

/// Probability mass of a Gaussian within 1 and 2 sd (the targets).
pub const ONE_SD: f64 = 0.682_689_492_137_085_9;
pub const TWO_SD: f64 = 0.954_499_736_103_641_6;

/// An executed step: displacement (mm) and heading change (rad) in the frame at its start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct StepOutcome {
    pub dx: f64,
    pub dy: f64,
    pub dheading: f64,
}

/// One output's calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputCalibration {
    /// Fraction with `|z| ≤ 1` (target 0.683).
    pub within_1sd: f64,
    /// Fraction with `|z| ≤ 2` (target 0.954).
    pub within_2sd: f64,
    /// Mean z (bias in sd units; 0 when unbiased).
    pub mean_z: f64,
    /// Root mean square z (1 when the sd is right on average; above 1: over-confident).
    pub rms_z: f64,
    /// Median |z| (0.674 for a calibrated Gaussian; robust to a few outliers).
    pub median_abs_z: f64,
}

/// The 2-D end point's calibration (Mahalanobis, diagonal covariance).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PositionCalibration {
    /// Fraction with `z_dx² + z_dy² ≤ 2.30` (the 68.3 % ellipse).
    pub within_1sd: f64,
    /// Fraction with `z_dx² + z_dy² ≤ 6.18` (the 95.4 % ellipse).
    pub within_2sd: f64,
    /// Median end-point error (mm) and median predicted position sd `sqrt(var_dx + var_dy)`.
    pub median_error_mm: f64,
    pub median_sd_mm: f64,
}

/// Calibration of a set of predictions against what happened; ready to serialise as
/// `maze.calibration` (one per source of held-out steps).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// Where the steps came from, e.g. `"training steps, 5-fold cross-validation"`.
    pub source: String,
    /// Steps scored (those with a finite prediction and outcome).
    pub samples: usize,
    pub target_1sd: f64,
    pub target_2sd: f64,
    pub dx: OutputCalibration,
    pub dy: OutputCalibration,
    pub heading: OutputCalibration,
    pub position: PositionCalibration,
    /// `(z_dx, z_dy, z_heading)` per scored step, in input order (for the figure; not
    /// serialised: `summary.json` keeps the fractions, the figure's CSV the points).
    #[serde(skip)]
    pub z: Vec<[f64; 3]>,
}

/// χ²(2) radius holding probability `p`: `−2 ln(1 − p)`.
fn chi2_2(p: f64) -> f64 {
    -2.0 * (1.0 - p).ln()
}

/// Heading difference wrapped to (−π, π].
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = a - b;
    d - std::f64::consts::TAU * (d / std::f64::consts::TAU).round()
}

fn median(values: &mut [f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) / 2.0
    }
}

fn output(z: &[f64]) -> OutputCalibration {
    let n = z.len().max(1) as f64;
    let mut abs: Vec<f64> = z.iter().map(|v| v.abs()).collect();
    OutputCalibration {
        within_1sd: z.iter().filter(|v| v.abs() <= 1.0).count() as f64 / n,
        within_2sd: z.iter().filter(|v| v.abs() <= 2.0).count() as f64 / n,
        mean_z: z.iter().sum::<f64>() / n,
        rms_z: (z.iter().map(|v| v * v).sum::<f64>() / n).sqrt(),
        median_abs_z: median(&mut abs),
    }
}

/// Scores `predictions[i]` against `observed[i]` (pairs with a non-finite number or a zero
/// variance are left out; see the module docs).
pub fn calibration(
    source: &str,
    predictions: &[StepPrediction],
    observed: &[StepOutcome],
) -> Calibration {
    let mut z = Vec::new();
    let mut errors = Vec::new();
    let mut sds = Vec::new();
    for (p, o) in predictions.iter().zip(observed) {
        let finite = [o.dx, o.dy, o.dheading].iter().all(|v| v.is_finite());
        if !p.is_valid() || !finite || p.var_dx <= 0.0 || p.var_dy <= 0.0 || p.var_dheading <= 0.0 {
            continue;
        }
        z.push([
            (o.dx - p.dx) / p.var_dx.sqrt(),
            (o.dy - p.dy) / p.var_dy.sqrt(),
            angle_diff(o.dheading, p.dheading) / p.var_dheading.sqrt(),
        ]);
        errors.push((o.dx - p.dx).hypot(o.dy - p.dy));
        sds.push((p.var_dx + p.var_dy).sqrt());
    }
    let column = |k: usize| -> Vec<f64> { z.iter().map(|v| v[k]).collect() };
    let n = z.len().max(1) as f64;
    let d2: Vec<f64> = z.iter().map(|v| v[0] * v[0] + v[1] * v[1]).collect();
    Calibration {
        source: source.to_string(),
        samples: z.len(),
        target_1sd: ONE_SD,
        target_2sd: TWO_SD,
        dx: output(&column(0)),
        dy: output(&column(1)),
        heading: output(&column(2)),
        position: PositionCalibration {
            within_1sd: d2.iter().filter(|&&v| v <= chi2_2(ONE_SD)).count() as f64 / n,
            within_2sd: d2.iter().filter(|&&v| v <= chi2_2(TWO_SD)).count() as f64 / n,
            median_error_mm: median(&mut errors),
            median_sd_mm: median(&mut sds),
        },
        z,
    }
}

/// The training trials as outcomes, in order.
pub fn outcomes(data: &PrimitiveData) -> Vec<StepOutcome> {
    (0..data.len())
        .map(|i| StepOutcome {
            dx: data.dx[i],
            dy: data.dy[i],
            dheading: data.heading[i],
        })
        .collect()
}

/// `k`-fold cross-validated predictions of the training trials (trial `i` predicted by the
/// model fitted without fold `i mod k`), in the data's order. `fit` builds the model from a
/// training subset, so any model (and any of its settings) can be checked the same way.
pub fn cross_validated_with<M, F>(
    data: &PrimitiveData,
    folds: usize,
    fit: F,
) -> Result<Vec<StepPrediction>, PrimitiveFitError>
where
    M: PrimitiveModel,
    F: Fn(&PrimitiveData) -> Result<M, PrimitiveFitError>,
{
    let folds = folds.clamp(2, data.len().max(2));
    let mut predictions = vec![StepPrediction::default(); data.len()];
    for fold in 0..folds {
        let keep = |i: &usize| i % folds != fold;
        let train = data.subset(&(0..data.len()).filter(keep).collect::<Vec<_>>());
        let test: Vec<usize> = (0..data.len()).filter(|i| !keep(i)).collect();
        let model = fit(&train)?;
        let thetas: Vec<Vec<f64>> = test.iter().map(|&i| data.theta[i].clone()).collect();
        for (&i, p) in test.iter().zip(model.predict_batch(&thetas)) {
            predictions[i] = p;
        }
    }
    Ok(predictions)
}

/// [`cross_validated_with`] for [`LearnedPrimitives::fit`] with `config`, scored with
/// [`calibration`].
pub fn cross_validated(
    data: &PrimitiveData,
    folds: usize,
    config: &GpConfig,
) -> Result<Calibration, PrimitiveFitError> {
    let predictions = cross_validated_with(data, folds, |d| LearnedPrimitives::fit(d, config))?;
    Ok(calibration(
        &format!("training steps, {folds}-fold cross-validation"),
        &predictions,
        &outcomes(data),
    ))
}
