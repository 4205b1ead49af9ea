//! The language's single keyword vocabulary and its defaults: every keyword-named enum of the
//! IR with `keyword()` / `from_keyword()` and its `KEYWORDS` table (in the order error
//! messages list them), the optimizer, plan and run-setting defaults, and the built-in gaits.
//! The checker, the planner, the evaluators and the optimizers all read these; nothing else
//! spells a keyword.

use super::*;

/// `keyword()`, `from_keyword()` and `KEYWORDS` for a keyword-named enum. `keyword()` is an
/// exhaustive match, so a new variant without a keyword does not compile.
macro_rules! keywords {
    ($ty:ident { $($variant:ident => $kw:literal),+ $(,)? }) => {
        impl $ty {
            /// Every keyword with its value, in the order messages list them.
            pub const KEYWORDS: &'static [(&'static str, $ty)] = &[$(($kw, $ty::$variant)),+];
            /// The keyword a spec writes for this value.
            pub fn keyword(self) -> &'static str {
                match self {
                    $($ty::$variant => $kw),+
                }
            }
            /// The value a keyword names, if any.
            pub fn from_keyword(word: &str) -> Option<Self> {
                match word {
                    $($kw => Some($ty::$variant),)+
                    _ => None,
                }
            }
        }
    };
}

keywords!(OptimizerKind {
    Random => "random",
    Bo => "bo",
    Cbo => "cbo",
    Parego => "parego",
    Ehvi => "ehvi",
});
keywords!(AcquisitionKind { Ei => "ei", Ucb => "ucb", Pi => "pi" });
keywords!(KernelKind { Matern52 => "matern52", Se => "se" });
keywords!(ParegoModel { Scalarised => "scalarised", Composite => "composite" });
keywords!(InitialDesign { Sobol => "sobol", Lhs => "lhs", Random => "random" });
keywords!(Benchmark {
    Branin => "branin",
    Hartmann6 => "hartmann6",
    Zdt1 => "zdt1",
    Hartmann3 => "hartmann3",
    Ackley => "ackley",
    Rosenbrock => "rosenbrock",
    StyblinskiTang => "styblinski_tang",
    Zdt2 => "zdt2",
    Zdt3 => "zdt3",
    BraninCurrin => "branin_currin",
    Dtlz2 => "dtlz2",
});
keywords!(FailurePolicy { Skip => "skip", Penalize => "penalize", Abort => "abort" });
keywords!(Stat { Median => "median", Mean => "mean" });
keywords!(FigureKind {
    LearningCurve => "learning_curve",
    ParetoFront => "pareto_front",
    ContextGeneralisation => "context_generalisation",
    CompareCurve => "compare_curve",
    AccuracyMap => "accuracy_map",
    MazePath => "maze_path",
    CpgTrace => "cpg_trace",
    GaitPattern => "gait_pattern",
});

/// Optimizers `compare OPT at ...` accepts as baselines.
pub const COMPARE_BASELINES: &[(&str, OptimizerKind)] =
    &[("bo", OptimizerKind::Bo), ("random", OptimizerKind::Random)];

impl OptimizerSpec {
    /// Defaults: bo/cbo/parego init 10, iterations 40, ei, matern52, sobol, beta 2,
    /// candidates 2000, rho 0.05, batch 1, the composite model for parego; random init 0.
    pub fn defaults(kind: OptimizerKind) -> OptimizerSpec {
        OptimizerSpec {
            kind,
            init: if kind == OptimizerKind::Random { 0 } else { 10 },
            iterations: 40,
            acquisition: AcquisitionKind::Ei,
            kernel: KernelKind::Matern52,
            design: InitialDesign::Sobol,
            rho: 0.05,
            beta: 2.0,
            candidates: 2000,
            batch: 1,
            model: if kind == OptimizerKind::Parego {
                ParegoModel::Composite
            } else {
                ParegoModel::Scalarised
            },
        }
    }
}

impl MazePlan {
    /// `plan { }` with nothing set: 4 steps, 10,000 candidates, a 9 × 9 accuracy grid, a 5 %
    /// risk of touching a wall, no refinement.
    pub const DEFAULT: MazePlan = MazePlan {
        steps: 4,
        candidates: 10_000,
        grid: 9,
        risk: 0.05,
        refine: 0,
    };

    /// The `plan { ... }` option keywords.
    pub const OPTIONS: [&'static str; 5] = ["steps", "candidates", "grid", "risk", "refine"];
}

/// Run settings when a spec does not give them.
pub mod defaults {
    use super::FailurePolicy;
    /// `trial` (simulated seconds per trial).
    pub const TRIAL_SECONDS: f64 = 5.0;
    pub const REPEAT: usize = 1;
    pub const SEED: u64 = 0;
    /// `timeout` (seconds per external-evaluator trial).
    pub const TIMEOUT_SECONDS: f64 = 30.0;
    pub const ON_FAILURE: FailurePolicy = FailurePolicy::Penalize;
    /// The gait when none is given (hexapod only).
    pub const GAIT: &str = "tripod";
}

/// Built-in gait tables (paper §III), leg order FL, ML, BL, BR, MR, FR; `tripod` first.
pub fn builtin_gaits() -> [(&'static str, [f64; 6]); 4] {
    use std::f64::consts::PI;
    [
        ("tripod", [0.0, PI, 0.0, PI, 0.0, PI]),
        ("ripple", [0.0, 1.5 * PI, PI, 0.0, 0.5 * PI, PI]),
        (
            "wave",
            [
                2.0 * PI / 3.0,
                PI / 3.0,
                0.0,
                PI,
                4.0 * PI / 3.0,
                5.0 * PI / 3.0,
            ],
        ),
        (
            "four_two",
            [0.0, PI, 4.0 * PI / 3.0, 4.0 * PI / 3.0, PI, 0.0],
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trips<T: Copy + PartialEq + std::fmt::Debug>(
        table: &[(&str, T)],
        keyword: fn(T) -> &'static str,
        from: fn(&str) -> Option<T>,
    ) {
        for (word, value) in table {
            assert_eq!(keyword(*value), *word);
            assert_eq!(from(word), Some(*value));
        }
        assert_eq!(from("no_such_keyword"), None);
    }

    #[test]
    fn every_table_round_trips() {
        round_trips(
            OptimizerKind::KEYWORDS,
            OptimizerKind::keyword,
            OptimizerKind::from_keyword,
        );
        round_trips(
            AcquisitionKind::KEYWORDS,
            AcquisitionKind::keyword,
            AcquisitionKind::from_keyword,
        );
        round_trips(
            KernelKind::KEYWORDS,
            KernelKind::keyword,
            KernelKind::from_keyword,
        );
        round_trips(
            ParegoModel::KEYWORDS,
            ParegoModel::keyword,
            ParegoModel::from_keyword,
        );
        round_trips(
            InitialDesign::KEYWORDS,
            InitialDesign::keyword,
            InitialDesign::from_keyword,
        );
        round_trips(
            Benchmark::KEYWORDS,
            Benchmark::keyword,
            Benchmark::from_keyword,
        );
        round_trips(
            FailurePolicy::KEYWORDS,
            FailurePolicy::keyword,
            FailurePolicy::from_keyword,
        );
        round_trips(Stat::KEYWORDS, Stat::keyword, Stat::from_keyword);
        round_trips(
            FigureKind::KEYWORDS,
            FigureKind::keyword,
            FigureKind::from_keyword,
        );
        assert_eq!(builtin_gaits()[0].0, defaults::GAIT);
    }
}
