//! Merge validation: whether a set of shard folders are the complete, disjoint shards of one
//! run. Given the run's canonical unit list and what `flik merge` read from each folder
//! ([`ShardFolder`]), [`check_merge`] returns the source folder of every unit
//! ([`MergePlan`]) or every problem found ([`MergeErrors`]): a missing or duplicated shard, a
//! mismatched fingerprint or shard count, units in the wrong shard, incomplete units.
//! Pure logic on plain data, like the rest of `shard`; the contract is docs/sharding.md.

use super::Shard;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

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

    fn shard(text: &str) -> Shard {
        text.parse().unwrap_or_else(|e| panic!("{text}: {e}"))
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
