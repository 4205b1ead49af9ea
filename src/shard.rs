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
//! - [`check_merge`]: given the canonical unit list and each shard folder's metadata, the
//!   source folder of every unit, or every problem found (missing or duplicated shard,
//!   mismatched fingerprint or shard count, units in the wrong shard, incomplete units).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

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

// ---- merge validation ---------------------------------------------------------------------

/// A unit of a run: a study's repeat, named as in the trial log.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct UnitKey {
    pub study: String,
    pub repeat: usize,
}

impl UnitKey {
    pub fn new(study: impl Into<String>, repeat: usize) -> UnitKey {
        UnitKey {
            study: study.into(),
            repeat,
        }
    }
}

impl fmt::Display for UnitKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} repeat {}", self.study, self.repeat)
    }
}

/// A unit as a shard folder holds it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnitStatus {
    pub key: UnitKey,
    /// Trials logged (for the message when incomplete).
    pub trials: usize,
    /// Every trial of the unit and its riders is logged, or the unit stopped early by rule.
    pub complete: bool,
}

/// What `flik merge` reads from one shard folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShardFolder {
    /// The folder as the user named it, for messages.
    pub folder: String,
    pub fingerprint: String,
    pub shard: Shard,
    pub units: Vec<UnitStatus>,
}

/// One reason a set of shard folders does not merge.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MergeError {
    #[error("no shard folders given")]
    NoShards,
    #[error(
        "{folder} is a run of another spec or seed (fingerprint {fingerprint}; \
         {reference} has {expected})"
    )]
    FingerprintMismatch {
        folder: String,
        fingerprint: String,
        reference: String,
        expected: String,
    },
    #[error("{folder} is shard {shard}, but {reference} is one of {expected} shards")]
    CountMismatch {
        folder: String,
        shard: Shard,
        reference: String,
        expected: usize,
    },
    #[error("shard {shard} is given twice: {}", folders.join(", "))]
    DuplicateShard { shard: Shard, folders: Vec<String> },
    #[error("shard {shard} is missing")]
    MissingShard { shard: Shard },
    #[error("{count} shards for {units} unit(s): at most {units} shards can each have a unit")]
    TooManyShards { count: usize, units: usize },
    #[error("{folder} (shard {shard}) holds {unit}, which belongs to shard {owner}")]
    ForeignUnit {
        folder: String,
        shard: Shard,
        unit: UnitKey,
        owner: String,
    },
    #[error("{folder} (shard {shard}) lacks {unit}")]
    MissingUnit {
        folder: String,
        shard: Shard,
        unit: UnitKey,
    },
    #[error("{folder} (shard {shard}): {unit} is incomplete ({trials} trials logged); resume the shard with the same command")]
    IncompleteUnit {
        folder: String,
        shard: Shard,
        unit: UnitKey,
        trials: usize,
    },
}

/// Every problem found, in a stable order (folder-level ones first).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the shards do not merge:{}", list(.0))]
pub struct MergeErrors(pub Vec<MergeError>);

fn list(errors: &[MergeError]) -> String {
    errors.iter().map(|e| format!("\n  - {e}")).collect()
}

/// Where each unit comes from: `source[k]` is the index, into the `shards` given to
/// [`check_merge`], of the folder that holds unit `k` of the canonical order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergePlan {
    pub fingerprint: String,
    pub count: usize,
    pub source: Vec<usize>,
}

/// Checks that `shards` are the complete, disjoint shards of one run whose units, in
/// canonical order, are `canonical`: one fingerprint, one shard count, every shard exactly
/// once, each holding exactly its units (by [`Shard::owns`]) and each of those complete.
/// The first folder is the reference for the fingerprint and the count.
pub fn check_merge(
    canonical: &[UnitKey],
    shards: &[ShardFolder],
) -> Result<MergePlan, MergeErrors> {
    let Some(first) = shards.first() else {
        return Err(MergeErrors(vec![MergeError::NoShards]));
    };
    let count = first.shard.count();
    let mut errors = same_run(first, &shards[1..]);
    if !errors.is_empty() {
        return Err(MergeErrors(errors));
    }
    if count > canonical.len() {
        errors.push(MergeError::TooManyShards {
            count,
            units: canonical.len(),
        });
    }
    let by_index = shard_set(shards, count, &mut errors);
    let position: BTreeMap<&UnitKey, usize> =
        canonical.iter().enumerate().map(|(k, u)| (u, k)).collect();
    for s in shards {
        shard_units(s, canonical, &position, count, &mut errors);
    }
    if !errors.is_empty() {
        return Err(MergeErrors(errors));
    }
    let source = (0..canonical.len())
        .map(|k| by_index[&(k % count)][0])
        .collect();
    Ok(MergePlan {
        fingerprint: first.fingerprint.clone(),
        count,
        source,
    })
}

/// The other shards against the first: one fingerprint and one shard count.
fn same_run(first: &ShardFolder, others: &[ShardFolder]) -> Vec<MergeError> {
    let count = first.shard.count();
    let fingerprints = others
        .iter()
        .filter(|s| s.fingerprint != first.fingerprint)
        .map(|s| MergeError::FingerprintMismatch {
            folder: s.folder.clone(),
            fingerprint: s.fingerprint.clone(),
            reference: first.folder.clone(),
            expected: first.fingerprint.clone(),
        });
    let counts =
        others
            .iter()
            .filter(|s| s.shard.count() != count)
            .map(|s| MergeError::CountMismatch {
                folder: s.folder.clone(),
                shard: s.shard,
                reference: first.folder.clone(),
                expected: count,
            });
    fingerprints.chain(counts).collect()
}

/// The folders of each shard index; a doubled or missing shard is an error.
fn shard_set(
    shards: &[ShardFolder],
    count: usize,
    errors: &mut Vec<MergeError>,
) -> BTreeMap<usize, Vec<usize>> {
    let mut by_index: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, s) in shards.iter().enumerate() {
        by_index.entry(s.shard.index()).or_default().push(i);
    }
    for (index, folders) in &by_index {
        if folders.len() > 1 {
            errors.push(MergeError::DuplicateShard {
                shard: Shard {
                    index: *index,
                    count,
                },
                folders: folders.iter().map(|&i| shards[i].folder.clone()).collect(),
            });
        }
    }
    for index in 0..count {
        if !by_index.contains_key(&index) {
            errors.push(MergeError::MissingShard {
                shard: Shard { index, count },
            });
        }
    }
    by_index
}

/// One shard's units: each one it holds is its own and complete, and it holds all of its own.
fn shard_units(
    s: &ShardFolder,
    canonical: &[UnitKey],
    position: &BTreeMap<&UnitKey, usize>,
    count: usize,
    errors: &mut Vec<MergeError>,
) {
    let mut held = vec![false; canonical.len()];
    for unit in &s.units {
        let foreign = |owner: String| MergeError::ForeignUnit {
            folder: s.folder.clone(),
            shard: s.shard,
            unit: unit.key.clone(),
            owner,
        };
        match position.get(&unit.key) {
            Some(&k) if s.shard.owns(k) => {
                held[k] = true;
                if !unit.complete {
                    errors.push(MergeError::IncompleteUnit {
                        folder: s.folder.clone(),
                        shard: s.shard,
                        unit: unit.key.clone(),
                        trials: unit.trials,
                    });
                }
            }
            Some(&k) => errors.push(foreign(
                Shard {
                    index: k % count,
                    count,
                }
                .to_string(),
            )),
            None => errors.push(foreign("none (no such unit in this run)".into())),
        }
    }
    for (k, unit) in canonical.iter().enumerate() {
        if s.shard.owns(k) && !held[k] {
            errors.push(MergeError::MissingUnit {
                folder: s.folder.clone(),
                shard: s.shard,
                unit: unit.clone(),
            });
        }
    }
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

    fn units(names: &[(&str, usize)]) -> Vec<UnitKey> {
        names
            .iter()
            .flat_map(|(s, r)| (0..*r).map(move |i| UnitKey::new(*s, i)))
            .collect()
    }

    fn folder(name: &str, fp: &str, s: &str, canonical: &[UnitKey]) -> ShardFolder {
        let s = shard(s);
        ShardFolder {
            folder: name.into(),
            fingerprint: fp.into(),
            shard: s,
            units: canonical
                .iter()
                .enumerate()
                .filter(|(k, _)| s.owns(*k))
                .map(|(_, u)| UnitStatus {
                    key: u.clone(),
                    trials: 12,
                    complete: true,
                })
                .collect(),
        }
    }

    fn errors(r: Result<MergePlan, MergeErrors>) -> Vec<MergeError> {
        match r {
            Ok(plan) => panic!("merged: {plan:?}"),
            Err(MergeErrors(e)) => e,
        }
    }

    #[test]
    fn complete_disjoint_shards_merge_in_any_order() {
        let canon = units(&[("curve", 4), ("bo@target", 4), ("curve/random", 2)]);
        let shards = vec![
            folder("s/2", "fp", "3/3", &canon),
            folder("s/0", "fp", "1/3", &canon),
            folder("s/1", "fp", "2/3", &canon),
        ];
        let plan = check_merge(&canon, &shards).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(plan.count, 3);
        assert_eq!(plan.fingerprint, "fp");
        assert_eq!(plan.source, vec![1, 2, 0, 1, 2, 0, 1, 2, 0, 1]);
        let one = vec![folder("all", "fp", "1/1", &canon)];
        assert_eq!(check_merge(&canon, &one).map(|p| p.source), Ok(vec![0; 10]));
    }

    #[test]
    fn missing_and_duplicated_shards_are_named() {
        let canon = units(&[("curve", 6)]);
        let shards = vec![
            folder("a", "fp", "1/3", &canon),
            folder("b", "fp", "1/3", &canon),
        ];
        let e = errors(check_merge(&canon, &shards));
        assert_eq!(
            e,
            vec![
                MergeError::DuplicateShard {
                    shard: shard("1/3"),
                    folders: vec!["a".into(), "b".into()]
                },
                MergeError::MissingShard {
                    shard: shard("2/3")
                },
                MergeError::MissingShard {
                    shard: shard("3/3")
                },
            ]
        );
        let text = MergeErrors(e).to_string();
        assert!(text.contains("shard 1/3 is given twice: a, b"), "{text}");
        assert!(text.contains("shard 3/3 is missing"), "{text}");
        assert_eq!(errors(check_merge(&canon, &[])), vec![MergeError::NoShards]);
    }

    #[test]
    fn fingerprints_and_counts_must_agree() {
        let canon = units(&[("curve", 6)]);
        let shards = vec![
            folder("a", "fp1", "1/2", &canon),
            folder("b", "fp2", "2/2", &canon),
            folder("c", "fp1", "3/3", &canon),
        ];
        let e = errors(check_merge(&canon, &shards));
        assert_eq!(
            e,
            vec![
                MergeError::FingerprintMismatch {
                    folder: "b".into(),
                    fingerprint: "fp2".into(),
                    reference: "a".into(),
                    expected: "fp1".into()
                },
                MergeError::CountMismatch {
                    folder: "c".into(),
                    shard: shard("3/3"),
                    reference: "a".into(),
                    expected: 2
                },
            ]
        );
    }

    #[test]
    fn incomplete_foreign_and_missing_units_are_named() {
        let canon = units(&[("curve", 4)]);
        let mut a = folder("a", "fp", "1/2", &canon);
        let mut b = folder("b", "fp", "2/2", &canon);
        a.units[1].complete = false;
        a.units[1].trials = 7;
        // b ran curve 0 (shard 1's) and a unit this run does not have, and lost curve 3.
        b.units.retain(|u| u.key.repeat != 3);
        for key in [UnitKey::new("curve", 0), UnitKey::new("other", 0)] {
            b.units.push(UnitStatus {
                key,
                trials: 1,
                complete: true,
            });
        }
        let e = errors(check_merge(&canon, &[a, b]));
        assert_eq!(
            e,
            vec![
                MergeError::IncompleteUnit {
                    folder: "a".into(),
                    shard: shard("1/2"),
                    unit: UnitKey::new("curve", 2),
                    trials: 7
                },
                MergeError::ForeignUnit {
                    folder: "b".into(),
                    shard: shard("2/2"),
                    unit: UnitKey::new("curve", 0),
                    owner: "1/2".into()
                },
                MergeError::ForeignUnit {
                    folder: "b".into(),
                    shard: shard("2/2"),
                    unit: UnitKey::new("other", 0),
                    owner: "none (no such unit in this run)".into()
                },
                MergeError::MissingUnit {
                    folder: "b".into(),
                    shard: shard("2/2"),
                    unit: UnitKey::new("curve", 3)
                },
            ]
        );
        let text = MergeErrors(e).to_string();
        assert!(text.contains("a (shard 1/2): curve repeat 2 is incomplete (7 trials logged)"));
        assert!(text.contains("b (shard 2/2) lacks curve repeat 3"));
    }

    #[test]
    fn too_many_shards_for_the_units() {
        let canon = units(&[("curve", 2)]);
        let shards: Vec<ShardFolder> = ["1/3", "2/3", "3/3"]
            .iter()
            .map(|s| folder(s, "fp", s, &canon))
            .collect();
        let e = errors(check_merge(&canon, &shards));
        assert_eq!(e, vec![MergeError::TooManyShards { count: 3, units: 2 }]);
    }
}
