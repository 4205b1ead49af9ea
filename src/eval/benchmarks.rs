//! Built-in benchmark evaluators (`evaluator benchmark branin|hartmann6|zdt1`) for checking
//! optimizers end to end without a robot.
//!
//! The parameters are taken in spec order as x1..xd whatever they are named; the metrics are
//! `y` (branin, hartmann6; both to be minimised) and `f1`, `f2` (zdt1, both minimised).

use super::{Evaluator, TrialFailure, TrialInput, TrialOutput, Values};
use crate::spec::{Benchmark, Param};
use std::f64::consts::PI;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BenchmarkSetupError {
    #[error("benchmark {benchmark} takes {expected} parameters, the experiment has {got}")]
    Arity {
        benchmark: &'static str,
        expected: String,
        got: usize,
    },
}

/// Evaluates one of the built-in test functions.
#[derive(Debug, Clone)]
pub struct BenchmarkEvaluator {
    benchmark: Benchmark,
    names: Vec<String>,
}

pub fn benchmark_name(benchmark: Benchmark) -> &'static str {
    match benchmark {
        Benchmark::Branin => "branin",
        Benchmark::Hartmann6 => "hartmann6",
        Benchmark::Zdt1 => "zdt1",
    }
}

impl BenchmarkEvaluator {
    pub fn new(benchmark: Benchmark, params: &[Param]) -> Result<Self, BenchmarkSetupError> {
        let got = params.len();
        let ok = match benchmark {
            Benchmark::Branin => got == 2,
            Benchmark::Hartmann6 => got == 6,
            Benchmark::Zdt1 => got >= 2,
        };
        if !ok {
            let expected = match benchmark {
                Benchmark::Branin => "2",
                Benchmark::Hartmann6 => "6",
                Benchmark::Zdt1 => "2 or more",
            };
            return Err(BenchmarkSetupError::Arity {
                benchmark: benchmark_name(benchmark),
                expected: expected.to_string(),
                got,
            });
        }
        Ok(Self {
            benchmark,
            names: params.iter().map(|p| p.name.clone()).collect(),
        })
    }
}

impl Evaluator for BenchmarkEvaluator {
    fn evaluate(&mut self, input: &TrialInput) -> Result<TrialOutput, TrialFailure> {
        let mut x = Vec::with_capacity(self.names.len());
        for name in &self.names {
            match input.params.get(name) {
                Some(v) if v.is_finite() => x.push(*v),
                Some(_) => {
                    return Err(TrialFailure::NonFinite {
                        metric: name.clone(),
                    })
                }
                None => {
                    return Err(TrialFailure::Malformed(format!(
                        "parameter '{name}' missing"
                    )))
                }
            }
        }
        let mut metrics = Values::new();
        match self.benchmark {
            Benchmark::Branin => {
                metrics.insert("y".into(), branin(x[0], x[1]));
            }
            Benchmark::Hartmann6 => {
                let mut a = [0.0; 6];
                a.copy_from_slice(&x[..6]);
                metrics.insert("y".into(), hartmann6(&a));
            }
            Benchmark::Zdt1 => {
                let (f1, f2) = zdt1(&x);
                metrics.insert("f1".into(), f1);
                metrics.insert("f2".into(), f2);
            }
        }
        if let Some((name, _)) = metrics.iter().find(|(_, v)| !v.is_finite()) {
            return Err(TrialFailure::NonFinite {
                metric: name.clone(),
            });
        }
        Ok(TrialOutput { metrics })
    }
}

/// Branin-Hoo on [-5, 10] × [0, 15]; minimum 0.397887 at (-π, 12.275), (π, 2.275),
/// (9.42478, 2.475).
pub fn branin(x1: f64, x2: f64) -> f64 {
    let b = 5.1 / (4.0 * PI * PI);
    let c = 5.0 / PI;
    let t = 1.0 / (8.0 * PI);
    (x2 - b * x1 * x1 + c * x1 - 6.0).powi(2) + 10.0 * (1.0 - t) * x1.cos() + 10.0
}

/// Hartmann 6-D on [0, 1]^6; minimum −3.32237.
pub fn hartmann6(x: &[f64; 6]) -> f64 {
    const ALPHA: [f64; 4] = [1.0, 1.2, 3.0, 3.2];
    const A: [[f64; 6]; 4] = [
        [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
        [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
        [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
        [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
    ];
    const P: [[f64; 6]; 4] = [
        [0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
        [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
        [0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650],
        [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381],
    ];
    -(0..4)
        .map(|i| {
            let inner: f64 = (0..6).map(|j| A[i][j] * (x[j] - P[i][j]).powi(2)).sum();
            ALPHA[i] * (-inner).exp()
        })
        .sum::<f64>()
}

/// ZDT1 on [0, 1]^n (n ≥ 2): two objectives, both minimised; the Pareto front is
/// f2 = 1 − √f1 with x2..xn = 0.
pub fn zdt1(x: &[f64]) -> (f64, f64) {
    let f1 = x[0];
    let rest = &x[1..];
    let g = 1.0 + 9.0 * rest.iter().sum::<f64>() / rest.len() as f64;
    let ratio = (f1 / g).max(0.0);
    (f1, g * (1.0 - ratio.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_optima() {
        assert!((branin(-PI, 12.275) - 0.397887).abs() < 1e-5);
        let x = [0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573];
        assert!((hartmann6(&x) + 3.32237).abs() < 1e-4);
        let (f1, f2) = zdt1(&[0.25, 0.0, 0.0]);
        assert_eq!(f1, 0.25);
        assert!((f2 - 0.5).abs() < 1e-12);
    }
}
