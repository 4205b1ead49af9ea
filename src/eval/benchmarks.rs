//! Built-in benchmark evaluators (`evaluator benchmark branin|hartmann6|zdt1`) for checking
//! optimizers end to end without a robot.
//!
//! The parameters are taken in spec order as x1..xd whatever they are named; the metrics are
//! `y` (branin, hartmann6; both to be minimised) and `f1`, `f2` (zdt1, both minimised).

use super::{Evaluator, TrialFailure, TrialInput, TrialOutput, Values};
use crate::opt::bench_functions::{branin, hartmann6, zdt1};
use crate::spec::{Benchmark, Param};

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
    benchmark.keyword()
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
                metrics.insert("y".into(), branin(&x));
            }
            Benchmark::Hartmann6 => {
                metrics.insert("y".into(), hartmann6(&x));
            }
            Benchmark::Zdt1 => {
                let [f1, f2] = zdt1(&x);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Unit;

    fn params(n: usize) -> Vec<Param> {
        (1..=n)
            .map(|i| Param {
                name: format!("x{i}"),
                lo: 0.0,
                hi: 1.0,
                unit: Unit::None,
            })
            .collect()
    }

    #[test]
    fn evaluates_the_shared_test_functions_by_parameter_order() {
        let mut e = BenchmarkEvaluator::new(Benchmark::Zdt1, &params(3)).unwrap();
        let input = TrialInput {
            trial: 0,
            params: [("x1", 0.25), ("x2", 0.0), ("x3", 0.0)]
                .iter()
                .map(|(k, v)| (k.to_string(), *v))
                .collect(),
            context: Values::new(),
        };
        let out = e.evaluate(&input).unwrap();
        assert_eq!(out.metrics["f1"], 0.25);
        assert!((out.metrics["f2"] - 0.5).abs() < 1e-12);
        assert!(BenchmarkEvaluator::new(Benchmark::Branin, &params(3)).is_err());
    }
}
