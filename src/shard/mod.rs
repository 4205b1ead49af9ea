//! Sharding: which of a run's units a shard runs, and whether a set of shard folders merges.
//!
//! Pure logic on plain data (unit keys, fingerprint strings, counts), independent of the
//! interpreter's types so `flik run --shard` and `flik merge` can wire it in; the contract it
//! implements is docs/sharding.md.
//!
//! - [`ShardArg`]: the `--shard` argument: `i/n` (1-based: `1/3`, `2/3`, `3/3`), `slurm`
//!   (Slurm job-array variables), or `k8s/N` (a Kubernetes Indexed Job's
//!   `JOB_COMPLETION_INDEX` with its `completions` N). [`ShardArg::resolve`] reads the
//!   environment through a lookup function, so it is testable without touching the process's.
//! - [`Shard`]: a resolved shard, 0-based `index` of `count`; shown and serialized 1-based
//!   (`"2/3"`).
//! - Slicing: unit `k` (its index in the plan's canonical order) belongs to shard `k mod n`.
//!   The canonical order groups units by study (all repeats of the main study, then each
//!   compare study, then the random baseline), and studies differ in cost by far more than
//!   repeats of one study do; striding deals every study's repeats out evenly (each shard gets
//!   ⌊R/n⌋ or ⌈R/n⌉ repeats of each study), where contiguous blocks would give one shard all
//!   the expensive units. Shard loads then differ by at most one unit per study.
//! - [`check_merge`] (in `merge.rs`): given the canonical unit list and each shard folder's
//!   metadata, the source folder of every unit, or every problem found (missing or duplicated
//!   shard, mismatched fingerprint or shard count, units in the wrong shard, incomplete units).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

mod merge;

pub use merge::{
    check_merge, MergeError, MergeErrors, MergePlan, ShardFolder, UnitKey, UnitStatus,
};

/// A resolved shard: the `index`-th (0-based) of `count` slices of a run's units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Shard {
    index: usize,
    count: usize,
}

/// The `--shard` argument before the environment is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardArg {
    /// `i/n`, 1-based on the command line.
    Fixed(Shard),
    /// `slurm`: `SLURM_ARRAY_TASK_ID` within the array's range.
    Slurm,
    /// `k8s/N`: `JOB_COMPLETION_INDEX` (0-based) of a Job with `completions: N`.
    Kubernetes { count: usize },
}

/// Errors of `--shard`: its text, the environment it reads, or a shard with nothing to run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("--shard `{text}`: expected `i/n` (1-based, e.g. `1/3`), `slurm` or `k8s/N`")]
    Syntax { text: String },
    #[error("--shard `{text}`: the shard count must be at least 1")]
    ZeroCount { text: String },
    #[error("--shard `{text}`: shard numbers are 1-based, from 1/{count} to {count}/{count}")]
    OutOfRange { text: String, count: usize },
    #[error("--shard {arg}: {var} is not set (is this a {system} job?)")]
    MissingVar {
        arg: &'static str,
        var: &'static str,
        system: &'static str,
    },
    #[error("--shard {arg}: {var}=`{value}` is not a non-negative integer")]
    BadVar {
        arg: &'static str,
        var: &'static str,
        value: String,
    },
    #[error(
        "--shard slurm: the array is not an evenly spaced range \
         (SLURM_ARRAY_TASK_MIN={min}, MAX={max}, STEP={step}, COUNT={count}); \
         submit it as `--array=0-{last}`",
        last = count.saturating_sub(1)
    )]
    UnevenArray {
        min: usize,
        max: usize,
        step: usize,
        count: usize,
    },
    #[error("--shard slurm: SLURM_ARRAY_TASK_ID={id} is outside the array {min}-{max}:{step}")]
    TaskOutsideArray {
        id: usize,
        min: usize,
        max: usize,
        step: usize,
    },
    #[error(
        "--shard k8s/{count}: JOB_COMPLETION_INDEX={index} is not below the completions {count}"
    )]
    IndexOutsideJob { index: usize, count: usize },
    #[error(
        "shard {shard} has no units: the run has {units} unit(s), so use at most {units} shards"
    )]
    Empty { shard: Shard, units: usize },
}

impl Shard {
    /// The `index`-th (0-based) of `count` shards; `None` unless `index < count`.
    pub fn new(index: usize, count: usize) -> Option<Shard> {
        (index < count).then_some(Shard { index, count })
    }

    /// 0-based position among the shards.
    pub fn index(self) -> usize {
        self.index
    }

    /// 1-based number, as written on the command line and shown.
    pub fn number(self) -> usize {
        self.index + 1
    }

    pub fn count(self) -> usize {
        self.count
    }

    /// Whether unit `unit` (its index in canonical order) belongs to this shard.
    pub fn owns(self, unit: usize) -> bool {
        unit % self.count == self.index
    }

    /// The indices, in canonical order, of this shard's units among `total` units; an error
    /// when there are none (more shards than units).
    pub fn units(self, total: usize) -> Result<Vec<usize>, ShardError> {
        let mine: Vec<usize> = (self.index..total).step_by(self.count).collect();
        if mine.is_empty() {
            return Err(ShardError::Empty {
                shard: self,
                units: total,
            });
        }
        Ok(mine)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.number(), self.count)
    }
}

impl From<Shard> for String {
    fn from(shard: Shard) -> String {
        shard.to_string()
    }
}

impl TryFrom<String> for Shard {
    type Error = ShardError;
    fn try_from(text: String) -> Result<Shard, ShardError> {
        text.parse()
    }
}

impl FromStr for Shard {
    type Err = ShardError;
    /// `i/n`, 1-based: `1/3`, `2/3`, `3/3`.
    fn from_str(text: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax { text: text.into() };
        let (i, n) = text.trim().split_once('/').ok_or_else(syntax)?;
        let number = parse_count(i).ok_or_else(syntax)?;
        let count = parse_count(n).ok_or_else(syntax)?;
        if count == 0 {
            return Err(ShardError::ZeroCount { text: text.into() });
        }
        if number == 0 || number > count {
            return Err(ShardError::OutOfRange {
                text: text.into(),
                count,
            });
        }
        Ok(Shard {
            index: number - 1,
            count,
        })
    }
}

impl FromStr for ShardArg {
    type Err = ShardError;
    fn from_str(text: &str) -> Result<ShardArg, ShardError> {
        let trimmed = text.trim();
        if trimmed.eq_ignore_ascii_case("slurm") {
            return Ok(ShardArg::Slurm);
        }
        if let Some(n) = trimmed
            .strip_prefix("k8s/")
            .or_else(|| trimmed.strip_prefix("K8S/"))
        {
            let count = parse_count(n).ok_or_else(|| ShardError::Syntax { text: text.into() })?;
            if count == 0 {
                return Err(ShardError::ZeroCount { text: text.into() });
            }
            return Ok(ShardArg::Kubernetes { count });
        }
        trimmed.parse().map(ShardArg::Fixed)
    }
}

/// Slurm's array variables that [`ShardArg::resolve`] reads.
pub const SLURM_VARS: [&str; 5] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_STEP",
    "SLURM_ARRAY_TASK_COUNT",
];

/// The Kubernetes Indexed Job variable that [`ShardArg::resolve`] reads.
pub const K8S_INDEX_VAR: &str = "JOB_COMPLETION_INDEX";

impl ShardArg {
    /// The shard, reading variables through `env` (`|k| std::env::var(k).ok()` in the CLI).
    ///
    /// Slurm: the task's position in the array, `(ID - MIN) / STEP`, of `COUNT` tasks (or
    /// `(MAX - MIN) / STEP + 1` when `COUNT` is absent), so `--array=0-2`, `--array=1-3`
    /// and `--array=0-8:4` all give shards 1/3, 2/3, 3/3. A list such as `--array=1,5,6` is
    /// not an evenly spaced range and is refused. `STEP` defaults to 1, `MIN` to 0.
    pub fn resolve(self, env: impl Fn(&str) -> Option<String>) -> Result<Shard, ShardError> {
        match self {
            ShardArg::Fixed(shard) => Ok(shard),
            ShardArg::Kubernetes { count } => {
                let index = var(&env, "k8s", K8S_INDEX_VAR)?.ok_or(ShardError::MissingVar {
                    arg: "k8s",
                    var: K8S_INDEX_VAR,
                    system: "Kubernetes Indexed",
                })?;
                Shard::new(index, count).ok_or(ShardError::IndexOutsideJob { index, count })
            }
            ShardArg::Slurm => resolve_slurm(&env),
        }
    }
}

fn resolve_slurm(env: &impl Fn(&str) -> Option<String>) -> Result<Shard, ShardError> {
    let get = |name: &'static str| var(env, "slurm", name);
    let missing = |name: &'static str| ShardError::MissingVar {
        arg: "slurm",
        var: name,
        system: "Slurm array",
    };
    let id = get(SLURM_VARS[0])?.ok_or(missing(SLURM_VARS[0]))?;
    let min = get(SLURM_VARS[1])?.unwrap_or(0);
    let step = get(SLURM_VARS[3])?.unwrap_or(1).max(1);
    let max = get(SLURM_VARS[2])?;
    let count = get(SLURM_VARS[4])?;
    let span = |max: usize| max.checked_sub(min).map(|d| d / step + 1);
    let count = match (count, max) {
        (Some(count), Some(max)) => {
            if max < min || (max - min) % step != 0 || span(max) != Some(count) {
                return Err(ShardError::UnevenArray {
                    min,
                    max,
                    step,
                    count,
                });
            }
            count
        }
        (Some(count), None) => count,
        (None, Some(max)) => {
            span(max).ok_or(ShardError::TaskOutsideArray { id, min, max, step })?
        }
        (None, None) => return Err(missing(SLURM_VARS[4])),
    };
    let max = min + (count.max(1) - 1) * step;
    let outside = ShardError::TaskOutsideArray { id, min, max, step };
    let offset = id.checked_sub(min).ok_or(outside.clone())?;
    if offset % step != 0 {
        return Err(outside);
    }
    Shard::new(offset / step, count).ok_or(outside)
}

fn var(
    env: &impl Fn(&str) -> Option<String>,
    arg: &'static str,
    name: &'static str,
) -> Result<Option<usize>, ShardError> {
    match env(name) {
        None => Ok(None),
        Some(value) if value.trim().is_empty() => Ok(None),
        Some(value) => parse_count(&value).map(Some).ok_or(ShardError::BadVar {
            arg,
            var: name,
            value,
        }),
    }
}

fn parse_count(text: &str) -> Option<usize> {
    let t = text.trim();
    if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    t.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let map: HashMap<String, String> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |k| map.get(k).cloned()
    }

    fn shard(text: &str) -> Shard {
        text.parse().unwrap_or_else(|e| panic!("{text}: {e}"))
    }

    #[test]
    fn fixed_shards_are_one_based() {
        assert_eq!(shard("1/3"), Shard { index: 0, count: 3 });
        assert_eq!(shard(" 3/3 "), Shard { index: 2, count: 3 });
        assert_eq!(shard("2/3").to_string(), "2/3");
        assert_eq!(shard("1/1").number(), 1);
        for bad in ["0/3", "4/3"] {
            assert!(matches!(
                bad.parse::<Shard>(),
                Err(ShardError::OutOfRange { count: 3, .. })
            ));
        }
        assert!(matches!(
            "1/0".parse::<Shard>(),
            Err(ShardError::ZeroCount { .. })
        ));
        for bad in ["", "3", "1/", "/3", "a/3", "-1/3", "1/3/4", "+1/3", "1.0/3"] {
            assert!(
                matches!(bad.parse::<Shard>(), Err(ShardError::Syntax { .. })),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn arguments_parse() {
        assert_eq!("slurm".parse(), Ok(ShardArg::Slurm));
        assert_eq!("SLURM".parse(), Ok(ShardArg::Slurm));
        assert_eq!("k8s/4".parse(), Ok(ShardArg::Kubernetes { count: 4 }));
        assert_eq!("2/4".parse(), Ok(ShardArg::Fixed(shard("2/4"))));
        assert!(matches!(
            "k8s/0".parse::<ShardArg>(),
            Err(ShardError::ZeroCount { .. })
        ));
        assert!(matches!(
            "k8s/x".parse::<ShardArg>(),
            Err(ShardError::Syntax { .. })
        ));
        assert!(matches!(
            "slurmy".parse::<ShardArg>(),
            Err(ShardError::Syntax { .. })
        ));
    }

    #[test]
    fn serde_uses_the_command_line_form() {
        let json = serde_json::to_string(&shard("2/3")).unwrap_or_default();
        assert_eq!(json, "\"2/3\"");
        let back: Shard = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, shard("2/3"));
        assert!(serde_json::from_str::<Shard>("\"0/3\"").is_err());
    }

    fn slurm(pairs: &[(&str, &str)]) -> Result<Shard, ShardError> {
        ShardArg::Slurm.resolve(env(pairs))
    }

    #[test]
    fn slurm_arrays_map_to_shards_whatever_their_range() {
        // The variables as Slurm 22.05 sets them (recorded on a real single-node Slurm).
        for (min, max, step, ids) in [
            ("0", "2", "1", ["0", "1", "2"]),
            ("1", "3", "1", ["1", "2", "3"]),
            ("0", "8", "4", ["0", "4", "8"]),
        ] {
            for (i, id) in ids.iter().enumerate() {
                let got = slurm(&[
                    ("SLURM_ARRAY_TASK_ID", id),
                    ("SLURM_ARRAY_TASK_MIN", min),
                    ("SLURM_ARRAY_TASK_MAX", max),
                    ("SLURM_ARRAY_TASK_STEP", step),
                    ("SLURM_ARRAY_TASK_COUNT", "3"),
                ]);
                assert_eq!(
                    got,
                    Ok(Shard { index: i, count: 3 }),
                    "{min}-{max}:{step} id {id}"
                );
            }
        }
        // COUNT alone, or MAX alone, is enough.
        let only_count = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "5"),
        ];
        assert_eq!(slurm(&only_count), Ok(Shard { index: 4, count: 5 }));
        let only_max = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ];
        assert_eq!(slurm(&only_max), Ok(Shard { index: 1, count: 3 }));
    }

    #[test]
    fn slurm_errors_name_the_variable() {
        assert_eq!(
            slurm(&[]),
            Err(ShardError::MissingVar {
                arg: "slurm",
                var: "SLURM_ARRAY_TASK_ID",
                system: "Slurm array"
            })
        );
        assert!(matches!(
            slurm(&[("SLURM_ARRAY_TASK_ID", "1")]),
            Err(ShardError::MissingVar {
                var: "SLURM_ARRAY_TASK_COUNT",
                ..
            })
        ));
        assert!(matches!(
            slurm(&[
                ("SLURM_ARRAY_TASK_ID", "x"),
                ("SLURM_ARRAY_TASK_COUNT", "3")
            ]),
            Err(ShardError::BadVar {
                var: "SLURM_ARRAY_TASK_ID",
                ..
            })
        ));
        // `--array=1,5,6` as Slurm reports it: COUNT 3 but the range 1-6 holds 6 ids.
        let list = |id: &'static str| {
            slurm(&[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_MAX", "6"),
                ("SLURM_ARRAY_TASK_STEP", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ])
        };
        assert!(matches!(list("5"), Err(ShardError::UnevenArray { .. })));
        let message = list("1")
            .map(|_| String::new())
            .unwrap_or_else(|e| e.to_string());
        assert!(message.contains("--array=0-2"), "{message}");
        // An id off the step or outside the range.
        let stepped = |id: &'static str| {
            slurm(&[
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_STEP", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ])
        };
        assert_eq!(stepped("8"), Ok(Shard { index: 2, count: 3 }));
        for id in ["3", "12"] {
            assert!(
                matches!(stepped(id), Err(ShardError::TaskOutsideArray { .. })),
                "{id}"
            );
        }
    }

    #[test]
    fn kubernetes_indexed_jobs() {
        let arg = ShardArg::Kubernetes { count: 3 };
        assert_eq!(
            arg.resolve(env(&[("JOB_COMPLETION_INDEX", "0")])),
            Ok(shard("1/3"))
        );
        assert_eq!(
            arg.resolve(env(&[("JOB_COMPLETION_INDEX", "2")])),
            Ok(shard("3/3"))
        );
        assert_eq!(
            arg.resolve(env(&[("JOB_COMPLETION_INDEX", "3")])),
            Err(ShardError::IndexOutsideJob { index: 3, count: 3 })
        );
        assert!(matches!(
            arg.resolve(env(&[])),
            Err(ShardError::MissingVar { .. })
        ));
    }

    #[test]
    fn slicing_partitions_the_units_by_stride() {
        for total in 1..20 {
            for count in 1..=total {
                let mut seen = vec![0; total];
                for index in 0..count {
                    let s = Shard { index, count };
                    let mine = s.units(total).unwrap_or_default();
                    assert!(!mine.is_empty());
                    assert!(mine.windows(2).all(|w| w[0] < w[1]));
                    for k in mine {
                        assert!(s.owns(k));
                        seen[k] += 1;
                    }
                }
                assert!(
                    seen.iter().all(|&n| n == 1),
                    "{total} units, {count} shards"
                );
            }
        }
        assert_eq!(shard("2/3").units(8), Ok(vec![1, 4, 7]));
        assert_eq!(
            shard("3/3").units(2),
            Err(ShardError::Empty {
                shard: shard("3/3"),
                units: 2
            })
        );
    }

    #[test]
    fn striding_balances_the_paper_curve_run() {
        // curve: 10 repeats of the cBO unit (250 trials + 13 policy + 250 continued), then
        // 10 of the BO compare study and 10 of random search (250 each): 10,130 trials.
        let cost: Vec<usize> = (0..30).map(|k| if k < 10 { 513 } else { 250 }).collect();
        let total: usize = cost.iter().sum();
        assert_eq!(total, 10_130);
        let load = |s: Shard| -> usize {
            s.units(cost.len())
                .unwrap_or_default()
                .iter()
                .map(|&k| cost[k])
                .sum()
        };
        let loads: Vec<usize> = (0..3).map(|i| load(Shard { index: i, count: 3 })).collect();
        let max = loads.iter().copied().max().unwrap_or(0);
        // Within 6% of a perfect third; contiguous blocks would give one shard 5,130.
        assert!(max * 3 * 100 <= total * 106, "{loads:?}");
    }
}
