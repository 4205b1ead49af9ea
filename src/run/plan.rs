//! Plan: an [`Experiment`] becomes studies, each repeated, each repeat with its own seed.
//!
//! Studies, in canonical (log) order, for each main study S (one per gait of `gait each`,
//! named by the gait; else one, named by the experiment):
//! - `S`: the experiment's optimizer and budget;
//! - `S/policy` (cBO with `test` contexts): the trained policy `recommend(c)` evaluated once
//!   per test context, per repeat;
//! - `S/cbo@c=v` per `compare` (cBO only): the trained cBO continued at the fixed compare
//!   context for the compare budget (the paper's "cBO" curve);
//! - `S/bo@c=v` per `compare`: the compare optimizer from scratch at that context (the "BO"
//!   curve), same budget;
//! - `S/random`: random search with the same budget, the floor every learning curve is drawn
//!   against; only when a learning-curve figure is asked for and the optimizer is not already
//!   random, with at most [`RANDOM_BASELINE_REPEATS`] repeats to keep it cheap.
//!
//! With a single main study the `S/` prefix of compare studies is dropped (`bo@slope=12`).
//! Policy and continued studies run inside their main study's (repeat) unit since they need
//! its trained optimizer; every other study runs as units of its own.
//!
//! Seeds: `derive_seed(experiment seed, study name, repeat)` — FNV-1a of the name mixed with
//! splitmix64, stable across platforms and Rust versions. Policy and continued studies use
//! their main study's seed (they are the same optimizer).

use crate::spec::{Experiment, FigureKind, OptimizerKind, OptimizerSpec};

/// Repeats of the random-search baseline at most.
pub const RANDOM_BASELINE_REPEATS: usize = 10;

#[derive(Debug, Clone, PartialEq)]
pub enum StudyRole {
    Main,
    /// The trained policy at the test contexts.
    Policy {
        main: usize,
    },
    /// The trained contextual optimizer continued at a fixed context.
    Continued {
        main: usize,
        at: Vec<f64>,
    },
    /// Another optimizer from scratch at a fixed context.
    Compare {
        main: usize,
        at: Vec<f64>,
    },
    /// Random search beside the main study.
    RandomBaseline {
        main: usize,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct StudyPlan {
    pub name: String,
    pub role: StudyRole,
    /// Index into `experiment.gaits` (0 when there are none).
    pub gait: usize,
    pub optimizer: OptimizerSpec,
    /// Whether the optimizer sees the context dimensions (cBO).
    pub contextual: bool,
    /// Context of every trial when fixed (compare studies).
    pub fixed_context: Option<Vec<f64>>,
    pub trials: usize,
    /// One seed per repeat.
    pub seeds: Vec<u64>,
}

/// A piece of work run by one worker: a study's repeat, plus the studies riding on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    pub study: usize,
    pub repeat: usize,
    /// Studies run after `study` in the same unit, with its trained optimizer (in order).
    pub riders: Vec<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub experiment: String,
    pub seed: u64,
    pub studies: Vec<StudyPlan>,
    pub units: Vec<Unit>,
}

impl Plan {
    pub fn study_index(&self, name: &str) -> Option<usize> {
        self.studies.iter().position(|s| s.name == name)
    }
    pub fn total_trials(&self) -> usize {
        self.studies.iter().map(|s| s.trials * s.seeds.len()).sum()
    }
}

/// Builds the plan; `seed` overrides the experiment's seed (`--seed`).
pub fn plan(experiment: &Experiment, seed: Option<u64>) -> Plan {
    let mut planner = Planner {
        experiment,
        base: seed.unwrap_or(experiment.seed),
        repeats: experiment.repeat.max(1),
        contextual: experiment.optimizer.kind == OptimizerKind::Cbo && experiment.context.is_some(),
        studies: Vec::new(),
        units: Vec::new(),
    };
    let main_names: Vec<String> = if experiment.gaits.len() > 1 {
        experiment
            .gaits
            .iter()
            .map(|g| g.name().to_string())
            .collect()
    } else {
        vec![experiment.name.clone()]
    };
    let single = main_names.len() == 1;
    for (gait, main_name) in main_names.iter().enumerate() {
        planner.gait(gait, main_name, single);
    }
    Plan {
        experiment: experiment.name.clone(),
        seed: planner.base,
        studies: planner.studies,
        units: planner.units,
    }
}

/// The plan under construction: studies and units in the order they are added.
struct Planner<'a> {
    experiment: &'a Experiment,
    base: u64,
    repeats: usize,
    /// cBO over a declared context (policy and continued studies exist only then).
    contextual: bool,
    studies: Vec<StudyPlan>,
    units: Vec<Unit>,
}

/// A compare study to add after its gait's main units: name, budget, context.
type CompareStudy = (String, OptimizerSpec, Vec<f64>);

impl Planner<'_> {
    fn seeds_of(&self, name: &str, n: usize) -> Vec<u64> {
        (0..n).map(|r| derive_seed(self.base, name, r)).collect()
    }

    fn push(&mut self, study: StudyPlan) -> usize {
        self.studies.push(study);
        self.studies.len() - 1
    }

    fn push_units(&mut self, study: usize, repeats: usize, riders: &[usize]) {
        self.units.extend((0..repeats).map(|repeat| Unit {
            study,
            repeat,
            riders: riders.to_vec(),
        }));
    }

    /// One gait's studies: the main study with its riders (policy, continued cBO), its
    /// units, then the compare studies and the random baseline.
    fn gait(&mut self, gait: usize, main_name: &str, single: bool) {
        let experiment = self.experiment;
        let main_seeds = self.seeds_of(main_name, self.repeats);
        let main = self.push(StudyPlan {
            name: main_name.to_string(),
            role: StudyRole::Main,
            gait,
            optimizer: experiment.optimizer.clone(),
            contextual: self.contextual,
            fixed_context: None,
            trials: experiment.optimizer.trials(),
            seeds: main_seeds.clone(),
        });
        let mut riders = Vec::new();
        let test_points = experiment.context.as_ref().map_or(0, |c| c.test.len());
        if experiment.optimizer.kind == OptimizerKind::Cbo && test_points > 0 {
            riders.push(self.push(StudyPlan {
                name: format!("{main_name}/policy"),
                role: StudyRole::Policy { main },
                gait,
                optimizer: experiment.optimizer.clone(),
                contextual: true,
                fixed_context: None,
                trials: test_points,
                seeds: main_seeds.clone(),
            }));
        }
        let prefix = if single {
            String::new()
        } else {
            format!("{main_name}/")
        };
        let compares = self.continued(gait, main, &prefix, &main_seeds, &mut riders);
        self.push_units(main, self.repeats, &riders);
        for compare in compares {
            self.compare(gait, main, compare);
        }
        let wants_curve = experiment
            .figures
            .iter()
            .any(|f| f.kind == FigureKind::LearningCurve);
        if wants_curve && experiment.optimizer.kind != OptimizerKind::Random {
            self.random_baseline(gait, main, main_name);
        }
    }

    /// Per compare point: the main cBO continued there (a rider, when contextual), and the
    /// compare study to add after the main units.
    fn continued(
        &mut self,
        gait: usize,
        main: usize,
        prefix: &str,
        main_seeds: &[u64],
        riders: &mut Vec<usize>,
    ) -> Vec<CompareStudy> {
        let experiment = self.experiment;
        let context_dims: Vec<String> = experiment
            .context
            .as_ref()
            .map(|c| c.dims.iter().map(|d| d.name.clone()).collect())
            .unwrap_or_default();
        let at_texts = compare_labels(&context_dims, &experiment.compare);
        let mut compares = Vec::new();
        for (compare, at_text) in experiment.compare.iter().zip(at_texts) {
            let budget = OptimizerSpec {
                kind: compare.optimizer,
                ..experiment.optimizer.clone()
            };
            if self.contextual {
                riders.push(self.push(StudyPlan {
                    name: format!("{prefix}cbo@{at_text}"),
                    role: StudyRole::Continued {
                        main,
                        at: compare.at.clone(),
                    },
                    gait,
                    optimizer: experiment.optimizer.clone(),
                    contextual: true,
                    fixed_context: Some(compare.at.clone()),
                    trials: budget.trials(),
                    seeds: main_seeds.to_vec(),
                }));
            }
            compares.push((
                format!("{prefix}{}@{at_text}", kind_name(compare.optimizer)),
                budget,
                compare.at.clone(),
            ));
        }
        compares
    }

    /// A compare study (its own optimizer at a fixed context) and its units.
    fn compare(&mut self, gait: usize, main: usize, (name, budget, at): CompareStudy) {
        let seeds = self.seeds_of(&name, self.repeats);
        let contextual = budget.kind == OptimizerKind::Cbo && self.experiment.context.is_some();
        let index = self.push(StudyPlan {
            name,
            role: StudyRole::Compare {
                main,
                at: at.clone(),
            },
            gait,
            contextual,
            trials: budget.trials(),
            optimizer: budget,
            fixed_context: Some(at),
            seeds,
        });
        self.push_units(index, self.repeats, &[]);
    }

    /// Random search at the main study's budget, for the learning curve's baseline.
    fn random_baseline(&mut self, gait: usize, main: usize, main_name: &str) {
        let name = format!("{main_name}/random");
        let n = self.repeats.min(RANDOM_BASELINE_REPEATS);
        let trials = self.experiment.optimizer.trials();
        let index = self.push(StudyPlan {
            seeds: self.seeds_of(&name, n),
            name,
            role: StudyRole::RandomBaseline { main },
            gait,
            optimizer: OptimizerSpec {
                kind: OptimizerKind::Random,
                init: 0,
                iterations: trials,
                ..self.experiment.optimizer.clone()
            },
            contextual: false,
            fixed_context: None,
            trials,
        });
        self.push_units(index, n, &[]);
    }
}

/// `target_x=39.2314,target_y=7.8036` per compare point: display values to 4 decimals
/// (trailing zeros dropped), or in full if rounding would make two labels equal.
fn compare_labels(dims: &[String], compares: &[crate::spec::Compare]) -> Vec<String> {
    let label = |at: &[f64], round: bool| {
        dims.iter()
            .zip(at)
            .map(|(d, v)| {
                if round {
                    format!("{d}={}", short_number(*v))
                } else {
                    format!("{d}={v}")
                }
            })
            .collect::<Vec<_>>()
            .join(",")
    };
    let rounded: Vec<String> = compares.iter().map(|c| label(&c.at, true)).collect();
    let distinct = rounded
        .iter()
        .enumerate()
        .all(|(i, a)| !rounded[..i].contains(a));
    if distinct {
        rounded
    } else {
        compares.iter().map(|c| label(&c.at, false)).collect()
    }
}

/// `v` to 4 decimals without trailing zeros: 12 → "12", 39.23141 → "39.2314", -0.00001 → "0".
fn short_number(v: f64) -> String {
    let text = format!("{v:.4}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    };
    if text == "-0" {
        "0".to_string()
    } else {
        text
    }
}

pub fn kind_name(kind: OptimizerKind) -> &'static str {
    kind.keyword()
}

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in bytes {
        hash ^= u64::from(*byte);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

pub fn splitmix64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// The seed of one repeat of one study.
pub fn derive_seed(base: u64, study: &str, repeat: usize) -> u64 {
    splitmix64(splitmix64(base ^ fnv1a(study.as_bytes())) ^ repeat as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_stable_and_distinct() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        let a = derive_seed(1, "tripod", 0);
        assert_eq!(a, derive_seed(1, "tripod", 0));
        assert_ne!(a, derive_seed(1, "tripod", 1));
        assert_ne!(a, derive_seed(1, "ripple", 0));
        assert_ne!(a, derive_seed(2, "tripod", 0));
    }

    #[test]
    fn compare_labels_round_unless_that_merges_two() {
        use crate::spec::{Compare, OptimizerKind};
        assert_eq!(short_number(12.0), "12");
        assert_eq!(short_number(39.23141121612922), "39.2314");
        assert_eq!(short_number(-0.00001), "0");
        assert_eq!(short_number(-2.5), "-2.5");
        let dims = vec!["x".to_string(), "y".to_string()];
        let at = |a: f64, b: f64| Compare {
            optimizer: OptimizerKind::Bo,
            at: vec![a, b],
        };
        assert_eq!(
            compare_labels(&dims, &[at(39.23141121612922, 7.8036128806451295)]),
            vec!["x=39.2314,y=7.8036"]
        );
        assert_eq!(
            compare_labels(&dims, &[at(1.00001, 2.0), at(1.00002, 2.0)]),
            vec!["x=1.00001,y=2", "x=1.00002,y=2"]
        );
    }
}
