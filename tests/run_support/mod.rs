//! Shared pieces of the interpreter's integration tests: hand-built experiments, a tiny
//! deterministic optimizer honouring the opt contract, and log comparison helpers.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use flik::eval::Evaluator;
use flik::opt::{Observation, OptError, Optimizer, Outcome, Problem};
use flik::run::plan::StudyPlan;
use flik::run::{Factories, RunError};
use flik::spec::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

/// Random search whose every proposal depends only on (seed, number of observations told).
pub struct TestRandom {
    problem: Problem,
    seed: u64,
    told: Vec<Observation>,
}

impl Optimizer for TestRandom {
    fn ask(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        if context.len() != self.problem.context_bounds.len() {
            return Err(OptError::ContextArity {
                expected: self.problem.context_bounds.len(),
                got: context.len(),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(
            self.seed ^ (self.told.len() as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
        );
        Ok(self
            .problem
            .bounds
            .iter()
            .map(|(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
            .collect())
    }
    fn tell(&mut self, observation: Observation) {
        self.told.push(observation);
    }
    fn observations(&self) -> &[Observation] {
        &self.told
    }
    fn recommend(&mut self, context: &[f64]) -> Result<Vec<f64>, OptError> {
        // Best first objective among the observations nearest in context.
        let sense = self.problem.senses[0];
        let distance = |o: &Observation| -> f64 {
            o.context
                .iter()
                .zip(context)
                .map(|(a, b)| (a - b).powi(2))
                .sum()
        };
        let best = self
            .told
            .iter()
            .filter_map(|o| match &o.outcome {
                Outcome::Values(v) => Some((o, v[0])),
                Outcome::Failed => None,
            })
            .min_by(|(a, va), (b, vb)| {
                let key = |v: f64| if sense == Sense::Maximize { -v } else { v };
                distance(a)
                    .total_cmp(&distance(b))
                    .then(key(*va).total_cmp(&key(*vb)))
            });
        best.map(|(o, _)| o.x.clone())
            .ok_or_else(|| OptError::Numerical("nothing told".into()))
    }
}

pub fn test_optimizer(
    _spec: &OptimizerSpec,
    problem: Problem,
    seed: u64,
) -> Result<Box<dyn Optimizer>, OptError> {
    Ok(Box::new(TestRandom {
        problem,
        seed,
        told: Vec::new(),
    }))
}

pub fn evaluator(
    experiment: &Experiment,
    study: &StudyPlan,
    dir: &Path,
) -> Result<Box<dyn Evaluator>, RunError> {
    flik::run::make_evaluator(experiment, study, dir)
}

pub fn factories() -> Factories<'static> {
    Factories {
        optimizer: &test_optimizer,
        evaluator: &evaluator,
    }
}

pub fn param(name: &str, lo: f64, hi: f64) -> Param {
    Param {
        name: name.into(),
        lo,
        hi,
        unit: Unit::None,
    }
}

pub fn objective(sense: Sense, expr: Expr, text: &str) -> Objective {
    Objective {
        sense,
        expr,
        text: text.into(),
    }
}

pub fn var(name: &str) -> Expr {
    Expr::Var(name.into())
}

pub fn optimizer(kind: OptimizerKind, init: usize, iterations: usize) -> OptimizerSpec {
    OptimizerSpec {
        kind,
        init,
        iterations,
        acquisition: AcquisitionKind::Ei,
        kernel: KernelKind::Matern52,
        design: InitialDesign::Sobol,
        rho: 0.05,
        beta: 2.0,
        candidates: 100,
        batch: 1,
        model: OptimizerSpec::defaults(kind).model,
    }
}

pub fn table_gait(name: &str) -> Gait {
    Gait::Table {
        name: name.into(),
        phases: [0.0; 6],
    }
}

/// Branin through the built-in benchmark evaluator, random search, `repeat` × `trials`.
pub fn branin(repeat: usize, trials: usize) -> Experiment {
    Experiment {
        name: "branin".into(),
        evaluator: EvaluatorSpec::Benchmark(Benchmark::Branin),
        gaits: Vec::new(),
        params: vec![param("x1", -5.0, 10.0), param("x2", 0.0, 15.0)],
        context: None,
        constraints: Vec::new(),
        objectives: vec![objective(Sense::Minimize, var("y"), "y")],
        optimizer: optimizer(OptimizerKind::Bo, 2, trials - 2),
        trial_seconds: 1.0,
        repeat,
        seed: 7,
        compare: Vec::new(),
        reuse: None,
        plan: None,
        figures: vec![FigureSpec {
            kind: FigureKind::LearningCurve,
            stat: Stat::Median,
            band: 0.65,
        }],
        on_failure: FailurePolicy::Skip,
        timeout_seconds: 30.0,
    }
}

/// ZDT1 swept over two "gaits" (two studies), ParEGO-shaped: two objectives.
pub fn zdt1_sweep(repeat: usize, trials: usize) -> Experiment {
    Experiment {
        name: "zdt".into(),
        evaluator: EvaluatorSpec::Benchmark(Benchmark::Zdt1),
        gaits: vec![table_gait("tripod"), table_gait("ripple")],
        params: vec![
            param("x1", 0.0, 1.0),
            param("x2", 0.0, 1.0),
            param("x3", 0.0, 1.0),
        ],
        objectives: vec![
            objective(Sense::Minimize, var("f1"), "f1"),
            objective(Sense::Minimize, var("f2"), "f2"),
        ],
        optimizer: optimizer(OptimizerKind::Parego, 2, trials - 2),
        ..branin(repeat, trials)
    }
}

/// A contextual benchmark through an external script: y depends on the context `slope`;
/// cBO with train points, test points and a compare study.
pub fn contextual(command: &str, repeat: usize, trials: usize) -> Experiment {
    Experiment {
        name: "ctx".into(),
        evaluator: EvaluatorSpec::Command {
            command: command.into(),
        },
        context: Some(ContextSpec {
            dims: vec![ContextDim {
                name: "slope".into(),
                lo: 0.0,
                hi: 30.0,
                unit: Unit::Deg,
            }],
            train: vec![vec![5.0], vec![10.0], vec![15.0]],
            test: vec![vec![0.0], vec![10.0], vec![20.0]],
        }),
        objectives: vec![objective(
            Sense::Maximize,
            Expr::Bin(BinOp::Sub, Box::new(var("speed")), Box::new(var("slope"))),
            "speed - slope",
        )],
        optimizer: optimizer(OptimizerKind::Cbo, 2, trials - 2),
        compare: vec![Compare {
            optimizer: OptimizerKind::Bo,
            at: vec![12.0],
        }],
        ..branin(repeat, trials)
    }
}

pub fn spec_of(experiment: Experiment) -> Spec {
    Spec {
        experiments: vec![experiment],
    }
}

/// The evaluator scripts' folder (the "spec file's folder" of command experiments).
pub fn evaluators_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/evaluators")
}

/// A log's lines with the `seconds` value blanked.
pub fn without_seconds(log: &str) -> Vec<String> {
    log.lines()
        .map(|line| {
            let mut value: serde_json::Value = serde_json::from_str(line).unwrap();
            value["seconds"] = serde_json::json!(0);
            value.to_string()
        })
        .collect()
}

pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}
