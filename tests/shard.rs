//! Properties of sharding (src/shard.rs): the slices partition a run's units and deal every
//! study's repeats out evenly, any Slurm array range maps onto shards 1..n, and complete
//! shards merge in any order while a dropped or doubled one is named.

use flik::shard::{
    check_merge, MergeError, MergeErrors, Shard, ShardArg, ShardFolder, UnitKey, UnitStatus,
};
use proptest::prelude::*;
use std::collections::HashMap;

/// A canonical unit list: studies in order, each with its repeats.
fn canonical(repeats: &[usize]) -> Vec<UnitKey> {
    repeats
        .iter()
        .enumerate()
        .flat_map(|(s, &r)| (0..r).map(move |i| UnitKey::new(format!("study{s}"), i)))
        .collect()
}

fn folder_of(shard: Shard, units: &[UnitKey]) -> ShardFolder {
    ShardFolder {
        folder: format!("runs/shards/{}", shard.index()),
        fingerprint: "0123456789abcdef0123456789abcdef".into(),
        shard,
        units: units
            .iter()
            .enumerate()
            .filter(|(k, _)| shard.owns(*k))
            .map(|(_, key)| UnitStatus {
                key: key.clone(),
                trials: 3,
                complete: true,
            })
            .collect(),
    }
}

fn shards_of(count: usize, units: &[UnitKey]) -> Vec<ShardFolder> {
    (0..count)
        .filter_map(|i| Shard::new(i, count))
        .map(|s| folder_of(s, units))
        .collect()
}

proptest! {
    #[test]
    fn text_round_trips(n in 1usize..1000, i in 0usize..1000) {
        let i = i % n + 1;
        let text = format!("{i}/{n}");
        let shard: Shard = text.parse().map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert_eq!(shard.number(), i);
        prop_assert_eq!(shard.count(), n);
        prop_assert_eq!(shard.to_string(), text);
    }

    #[test]
    fn slices_partition_and_balance_every_study(
        repeats in prop::collection::vec(1usize..40, 1..6),
        count in 1usize..12,
    ) {
        let units = canonical(&repeats);
        prop_assume!(count <= units.len());
        let mut owner = vec![usize::MAX; units.len()];
        for i in 0..count {
            let shard = Shard::new(i, count).ok_or_else(|| TestCaseError::fail("shard"))?;
            let mine = shard.units(units.len()).map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let lo = units.len() / count;
            prop_assert!(mine.len() == lo || mine.len() == lo + 1);
            for k in mine {
                prop_assert_eq!(owner[k], usize::MAX, "unit {} in two shards", k);
                owner[k] = i;
            }
        }
        prop_assert!(owner.iter().all(|&o| o != usize::MAX));
        // Each study's repeats are dealt out: every shard holds ⌊R/n⌋ or ⌈R/n⌉ of them.
        let mut start = 0;
        for &r in &repeats {
            let mut per_shard = vec![0usize; count];
            for &o in &owner[start..start + r] {
                per_shard[o] += 1;
            }
            let lo = r / count;
            prop_assert!(per_shard.iter().all(|&c| c == lo || c == lo + 1), "{:?}", per_shard);
            start += r;
        }
    }

    #[test]
    fn any_evenly_spaced_slurm_array_gives_shards_one_to_n(
        min in 0usize..100,
        step in 1usize..5,
        count in 1usize..20,
    ) {
        let max = min + (count - 1) * step;
        let mut seen = vec![false; count];
        for t in 0..count {
            let id = min + t * step;
            let vars: HashMap<&str, String> = [
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", min),
                ("SLURM_ARRAY_TASK_MAX", max),
                ("SLURM_ARRAY_TASK_STEP", step),
                ("SLURM_ARRAY_TASK_COUNT", count),
            ]
            .into_iter()
            .map(|(k, v)| (k, v.to_string()))
            .collect();
            let shard = ShardArg::Slurm
                .resolve(|k| vars.get(k).cloned())
                .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            prop_assert_eq!(shard.count(), count);
            prop_assert!(!seen[shard.index()]);
            seen[shard.index()] = true;
        }
        prop_assert!(seen.iter().all(|&s| s));
    }

    #[test]
    fn complete_shards_merge_in_any_order(
        repeats in prop::collection::vec(1usize..15, 1..4),
        count in 1usize..8,
        rotate in 0usize..8,
    ) {
        let units = canonical(&repeats);
        prop_assume!(count <= units.len());
        let mut shards = shards_of(count, &units);
        shards.rotate_left(rotate % count);
        let plan = check_merge(&units, &shards).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        prop_assert_eq!(plan.source.len(), units.len());
        for (k, &s) in plan.source.iter().enumerate() {
            prop_assert!(shards[s].shard.owns(k));
        }
    }

    #[test]
    fn a_dropped_or_doubled_shard_is_named(
        repeats in prop::collection::vec(1usize..15, 1..4),
        count in 2usize..8,
        pick in 0usize..8,
    ) {
        let units = canonical(&repeats);
        prop_assume!(count <= units.len());
        let pick = pick % count;
        let target = Shard::new(pick, count).ok_or_else(|| TestCaseError::fail("shard"))?;

        let mut dropped = shards_of(count, &units);
        dropped.remove(pick);
        let Err(MergeErrors(errors)) = check_merge(&units, &dropped) else {
            return Err(TestCaseError::fail("merged without a shard"));
        };
        prop_assert_eq!(errors, vec![MergeError::MissingShard { shard: target }]);

        let mut doubled = shards_of(count, &units);
        let mut copy = doubled[pick].clone();
        copy.folder.push_str("-again");
        doubled.push(copy);
        let Err(MergeErrors(errors)) = check_merge(&units, &doubled) else {
            return Err(TestCaseError::fail("merged a doubled shard"));
        };
        prop_assert_eq!(errors.len(), 1);
        let is_named = matches!(
            &errors[0],
            MergeError::DuplicateShard { shard, folders } if *shard == target && folders.len() == 2
        );
        prop_assert!(is_named, "{:?}", errors);
    }
}
