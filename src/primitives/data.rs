//! The primitive model's training set, taken from a curve experiment's trials: parameters θ
//! (display units) → observed dx, dy (mm) and heading change (rad).

use crate::eval::Values;
use crate::spec::Param;

/// Names of the trial metrics read as a step's outcome. Defaults: `dx`, `dy` (mm, start
/// frame) and `heading` (degrees, counter-clockwise), as the hexapod logs them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MetricNames {
    pub dx: String,
    pub dy: String,
    /// Heading change, in degrees.
    pub heading_deg: String,
}

impl Default for MetricNames {
    fn default() -> Self {
        Self {
            dx: "dx".into(),
            dy: "dy".into(),
            heading_deg: "heading".into(),
        }
    }
}

/// One logged trial as the data set needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrimitiveTrial<'a> {
    pub params: &'a Values,
    pub metrics: &'a Values,
    /// `false` for a failed trial (left out).
    pub ok: bool,
}

/// θ → (dx, dy, heading) samples; `theta[i]` has one value per `param_names` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveData {
    pub param_names: Vec<String>,
    /// Display-unit bounds per parameter, from the spec.
    pub bounds: Vec<(f64, f64)>,
    pub theta: Vec<Vec<f64>>,
    /// mm, robot frame at the trial's start.
    pub dx: Vec<f64>,
    pub dy: Vec<f64>,
    /// Heading change, radians.
    pub heading: Vec<f64>,
    /// Trials left out: failed, or missing / non-finite parameters or metrics.
    pub excluded: usize,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    #[error("line {line} of the trial log is not a JSON object: {reason}")]
    Malformed { line: usize, reason: String },
    #[error("the experiment has no parameters")]
    NoParams,
    #[error("no usable trials ({excluded} left out)")]
    Empty { excluded: usize },
}

impl PrimitiveData {
    /// Collects the usable trials; failed ones and ones missing a parameter or metric (or
    /// with a non-finite one) are counted in `excluded`.
    pub fn from_trials<'a>(
        params: &[Param],
        names: &MetricNames,
        trials: impl IntoIterator<Item = PrimitiveTrial<'a>>,
    ) -> Result<Self, DataError> {
        if params.is_empty() {
            return Err(DataError::NoParams);
        }
        let mut data = PrimitiveData {
            param_names: params.iter().map(|p| p.name.clone()).collect(),
            bounds: params.iter().map(|p| (p.lo, p.hi)).collect(),
            theta: Vec::new(),
            dx: Vec::new(),
            dy: Vec::new(),
            heading: Vec::new(),
            excluded: 0,
        };
        for trial in trials {
            let finite = |m: &Values, k: &str| m.get(k).copied().filter(|v| v.is_finite());
            let theta: Option<Vec<f64>> = data
                .param_names
                .iter()
                .map(|n| finite(trial.params, n))
                .collect();
            let outcome = (
                finite(trial.metrics, &names.dx),
                finite(trial.metrics, &names.dy),
                finite(trial.metrics, &names.heading_deg),
            );
            match (trial.ok, theta, outcome) {
                (true, Some(theta), (Some(dx), Some(dy), Some(h))) => {
                    data.theta.push(theta);
                    data.dx.push(dx);
                    data.dy.push(dy);
                    data.heading.push(h.to_radians());
                }
                _ => data.excluded += 1,
            }
        }
        if data.theta.is_empty() {
            return Err(DataError::Empty {
                excluded: data.excluded,
            });
        }
        Ok(data)
    }

    /// Reads a `trials.jsonl` log (keys `params`, `metrics`, `status`; see the README). Blank
    /// lines are skipped; when `study` is given only that study's lines are used.
    pub fn from_jsonl(
        params: &[Param],
        names: &MetricNames,
        jsonl: &str,
        study: Option<&str>,
    ) -> Result<Self, DataError> {
        let mut rows: Vec<(Values, Values, bool)> = Vec::new();
        for (i, line) in jsonl.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let malformed = |reason: String| DataError::Malformed {
                line: i + 1,
                reason,
            };
            let value: serde_json::Value =
                serde_json::from_str(line).map_err(|e| malformed(e.to_string()))?;
            let obj = value
                .as_object()
                .ok_or_else(|| malformed("not an object".into()))?;
            if let Some(study) = study {
                if obj.get("study").and_then(|s| s.as_str()) != Some(study) {
                    continue;
                }
            }
            let numbers = |key: &str| -> Values {
                obj.get(key)
                    .and_then(|v| v.as_object())
                    .map(|m| {
                        m.iter()
                            .filter_map(|(k, v)| v.as_f64().map(|f| (k.clone(), f)))
                            .collect()
                    })
                    .unwrap_or_default()
            };
            let ok = obj.get("status").and_then(|s| s.as_str()) == Some("ok");
            rows.push((numbers("params"), numbers("metrics"), ok));
        }
        Self::from_trials(
            params,
            names,
            rows.iter().map(|(p, m, ok)| PrimitiveTrial {
                params: p,
                metrics: m,
                ok: *ok,
            }),
        )
    }

    pub fn len(&self) -> usize {
        self.theta.len()
    }

    /// The trials at `indices` (in that order; out-of-range indices are skipped), e.g. one
    /// cross-validation fold. `excluded` is carried over.
    pub fn subset(&self, indices: &[usize]) -> PrimitiveData {
        let pick =
            |v: &[f64]| -> Vec<f64> { indices.iter().filter_map(|&i| v.get(i).copied()).collect() };
        PrimitiveData {
            param_names: self.param_names.clone(),
            bounds: self.bounds.clone(),
            theta: indices
                .iter()
                .filter_map(|&i| self.theta.get(i).cloned())
                .collect(),
            dx: pick(&self.dx),
            dy: pick(&self.dy),
            heading: pick(&self.heading),
            excluded: self.excluded,
        }
    }

    /// Appends trials (θ, outcome), e.g. extra executions of a plan's primitives.
    pub fn extend(&mut self, trials: impl IntoIterator<Item = (Vec<f64>, super::StepOutcome)>) {
        for (theta, o) in trials {
            self.theta.push(theta);
            self.dx.push(o.dx);
            self.dy.push(o.dy);
            self.heading.push(o.dheading);
        }
    }

    pub fn is_empty(&self) -> bool {
        self.theta.is_empty()
    }
}
