//! Built-in benchmark evaluators (`evaluator benchmark NAME`) for checking optimizers end to
//! end without a robot, on the standard test functions of [`functions`].
//!
//! The parameters are taken in spec order as x1..xd whatever they are named, in the
//! function's own coordinates (the spec's ranges give the box). Single-objective benchmarks
//! report `y`; multi-objective ones `f1`, `f2` (, `f3`); all are to be minimised.
//!
//! | name | d | metrics |
//! |---|---|---|
//! | branin | 2 | y |
//! | hartmann3, hartmann6 | 3, 6 | y |
//! | ackley, rosenbrock, styblinski_tang | ≥ 2 | y |
//! | zdt1, zdt2, zdt3 | ≥ 2 | f1, f2 |
//! | branin_currin | 2 | f1, f2 |
//! | dtlz2 | ≥ 3 | f1, f2, f3 |

pub mod functions;

use super::{Evaluator, TrialFailure, TrialInput, TrialOutput, Values};
use crate::spec::{Benchmark, Param};
use functions::*;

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

/// The parameter counts a benchmark accepts: `(min, max)`, `max = None` for any above.
pub fn arity(benchmark: Benchmark) -> (usize, Option<usize>) {
    match benchmark {
        Benchmark::Branin | Benchmark::BraninCurrin => (2, Some(2)),
        Benchmark::Hartmann3 => (3, Some(3)),
        Benchmark::Hartmann6 => (6, Some(6)),
        Benchmark::Dtlz2 => (3, None),
        Benchmark::Ackley
        | Benchmark::Rosenbrock
        | Benchmark::StyblinskiTang
        | Benchmark::Zdt1
        | Benchmark::Zdt2
        | Benchmark::Zdt3 => (2, None),
    }
}

/// The metrics a benchmark reports, all to be minimised.
pub fn metric_names(benchmark: Benchmark) -> &'static [&'static str] {
    match benchmark {
        Benchmark::Zdt1 | Benchmark::Zdt2 | Benchmark::Zdt3 | Benchmark::BraninCurrin => {
            &["f1", "f2"]
        }
        Benchmark::Dtlz2 => &["f1", "f2", "f3"],
        _ => &["y"],
    }
}

/// The benchmark's objective values at `x` (its own coordinates), in [`metric_names`] order.
pub fn evaluate(benchmark: Benchmark, x: &[f64]) -> Vec<f64> {
    match benchmark {
        Benchmark::Branin => vec![branin(x)],
        Benchmark::Hartmann3 => vec![hartmann3(x)],
        Benchmark::Hartmann6 => vec![hartmann6(x)],
        Benchmark::Ackley => vec![ackley(x)],
        Benchmark::Rosenbrock => vec![rosenbrock(x)],
        Benchmark::StyblinskiTang => vec![styblinski_tang(x)],
        Benchmark::Zdt1 => zdt1(x).to_vec(),
        Benchmark::Zdt2 => zdt2(x).to_vec(),
        Benchmark::Zdt3 => zdt3(x).to_vec(),
        Benchmark::BraninCurrin => branin_currin(x).to_vec(),
        Benchmark::Dtlz2 => dtlz2(x).to_vec(),
    }
}

impl BenchmarkEvaluator {
    pub fn new(benchmark: Benchmark, params: &[Param]) -> Result<Self, BenchmarkSetupError> {
        let got = params.len();
        let (min, max) = arity(benchmark);
        if got < min || max.is_some_and(|m| got > m) {
            let expected = match max {
                Some(m) if m == min => min.to_string(),
                _ => format!("{min} or more"),
            };
            return Err(BenchmarkSetupError::Arity {
                benchmark: benchmark_name(benchmark),
                expected,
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
        let values = evaluate(self.benchmark, &x);
        let mut metrics = Values::new();
        for (name, v) in metric_names(self.benchmark).iter().zip(values) {
            if !v.is_finite() {
                return Err(TrialFailure::NonFinite {
                    metric: name.to_string(),
                });
            }
            metrics.insert(name.to_string(), v);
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
