//! Pareto utilities for mixed-sense objectives: the non-dominated filter and exact
//! hypervolumes (a sweep in 2-D, slicing in N-D).
//!
//! Convention: points are raw objective vectors in spec order; `senses` says, per objective,
//! which direction is better. The hypervolume is the Lebesgue measure of the region dominated
//! by the points and dominating the reference point, so the reference must be worse than the
//! front in every objective (larger for `Minimize`, smaller for `Maximize`); points that do
//! not strictly dominate the reference contribute nothing.

use crate::spec::Sense;

/// Maps a value to "smaller is better".
fn to_min(value: f64, sense: Sense) -> f64 {
    match sense {
        Sense::Minimize => value,
        Sense::Maximize => -value,
    }
}

fn minimisation_form(points: &[Vec<f64>], senses: &[Sense]) -> Vec<Vec<f64>> {
    points
        .iter()
        .map(|p| p.iter().zip(senses).map(|(&v, &s)| to_min(v, s)).collect())
        .collect()
}

/// `a` dominates `b` (both in minimisation form): no worse anywhere, better somewhere.
fn dominates_min(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
}

/// Whether `a` dominates `b` under `senses`.
pub fn dominates(a: &[f64], b: &[f64], senses: &[Sense]) -> bool {
    let am: Vec<f64> = a.iter().zip(senses).map(|(&v, &s)| to_min(v, s)).collect();
    let bm: Vec<f64> = b.iter().zip(senses).map(|(&v, &s)| to_min(v, s)).collect();
    dominates_min(&am, &bm)
}

/// Indices (ascending) of the non-dominated points. Exact duplicates are all kept; points
/// containing a non-finite value are dropped.
pub fn non_dominated(points: &[Vec<f64>], senses: &[Sense]) -> Vec<usize> {
    let mins = minimisation_form(points, senses);
    (0..mins.len())
        .filter(|&i| mins[i].iter().all(|v| v.is_finite()))
        .filter(|&i| {
            !mins.iter().enumerate().any(|(j, q)| {
                j != i && q.iter().all(|v| v.is_finite()) && dominates_min(q, &mins[i])
            })
        })
        .collect()
}

/// The exact hypervolume of `points` w.r.t. `reference` (see the module convention).
/// Any number of objectives; exact 2-D sweep, recursive slicing above (fine for fronts of a
/// few hundred points in 3-D).
pub fn hypervolume(points: &[Vec<f64>], senses: &[Sense], reference: &[f64]) -> f64 {
    let reference_min: Vec<f64> = reference
        .iter()
        .zip(senses)
        .map(|(&v, &s)| to_min(v, s))
        .collect();
    let mins = minimisation_form(points, senses);
    let candidates: Vec<Vec<f64>> = non_dominated(points, senses)
        .into_iter()
        .map(|i| mins[i].clone())
        .filter(|p| p.iter().zip(&reference_min).all(|(v, r)| v < r))
        .collect();
    hv_min(candidates, &reference_min)
}

/// Hypervolume in minimisation form of points that all strictly dominate `reference`.
fn hv_min(mut points: Vec<Vec<f64>>, reference: &[f64]) -> f64 {
    let d = reference.len();
    if points.is_empty() || d == 0 {
        return 0.0;
    }
    match d {
        1 => points
            .iter()
            .map(|p| reference[0] - p[0])
            .fold(0.0, f64::max),
        2 => {
            points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
            let mut volume = 0.0;
            let mut best_second = reference[1];
            for p in &points {
                if p[1] < best_second {
                    volume += (reference[0] - p[0]) * (best_second - p[1]);
                    best_second = p[1];
                }
            }
            volume
        }
        _ => {
            // Slice along the last objective: between consecutive levels, the cross-section
            // is the (d-1)-D hypervolume of every point at or below the level.
            points.sort_by(|a, b| a[d - 1].total_cmp(&b[d - 1]));
            let sub_reference = &reference[..d - 1];
            let mut volume = 0.0;
            for i in 0..points.len() {
                let upper = if i + 1 < points.len() {
                    points[i + 1][d - 1]
                } else {
                    reference[d - 1]
                };
                let height = upper - points[i][d - 1];
                if height <= 0.0 {
                    continue;
                }
                let slice: Vec<Vec<f64>> =
                    points[..=i].iter().map(|p| p[..d - 1].to_vec()).collect();
                let slice = prune_dominated(slice);
                volume += hv_min(slice, sub_reference) * height;
            }
            volume
        }
    }
}

fn prune_dominated(points: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    (0..points.len())
        .filter(|&i| {
            !points.iter().enumerate().any(|(j, q)| {
                (j != i && dominates_min(q, &points[i])) || (j < i && q == &points[i])
            })
        })
        .map(|i| points[i].clone())
        .collect()
}

/// A box `[lo, hi)` of objective space (minimisation form); `lo` may be `-∞`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// An exact partition into disjoint boxes of the region below `reference` that no point of
/// `points` dominates (minimisation form, 2 or 3 objectives), for hypervolume-improvement
/// integrals: the improvement of `y` is `Σ_cells Π_k (hi_k − max(lo_k, y_k))⁺`.
///
/// 2-D: a staircase of `m + 1` cells. 3-D: slabs between consecutive third-objective levels,
/// each the 2-D staircase of the points at or below the slab (O(m²) cells). Points that do
/// not strictly dominate the reference are ignored. `None` for other objective counts.
pub fn non_dominated_cells(points: &[Vec<f64>], reference: &[f64]) -> Option<Vec<Cell>> {
    let inside: Vec<Vec<f64>> = points
        .iter()
        .filter(|p| {
            p.len() == reference.len()
                && p.iter().zip(reference).all(|(v, r)| v.is_finite() && v < r)
        })
        .cloned()
        .collect();
    match reference.len() {
        2 => Some(staircase(inside, reference, None)),
        3 => {
            let mut pts = prune_dominated(inside);
            pts.sort_by(|a, b| a[2].total_cmp(&b[2]));
            let mut cells = Vec::new();
            let mut lower = f64::NEG_INFINITY;
            for i in 0..=pts.len() {
                let upper = pts.get(i).map_or(reference[2], |p| p[2]);
                if upper > lower {
                    let below: Vec<Vec<f64>> = pts[..i].iter().map(|p| p[..2].to_vec()).collect();
                    cells.extend(staircase(below, &reference[..2], Some((lower, upper))));
                }
                lower = lower.max(upper);
            }
            Some(cells)
        }
        _ => None,
    }
}

/// The 2-D staircase cells of `points` (first two objectives) below `reference`, extended by
/// the third-objective interval `slab` when given.
fn staircase(points: Vec<Vec<f64>>, reference: &[f64], slab: Option<(f64, f64)>) -> Vec<Cell> {
    let mut pts = prune_dominated(points);
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    // Keep the strict staircase: f1 ascending, f2 strictly descending.
    let mut stairs: Vec<Vec<f64>> = Vec::with_capacity(pts.len());
    for p in pts {
        if stairs
            .last()
            .is_none_or(|q: &Vec<f64>| p[1] < q[1] && p[0] > q[0])
        {
            stairs.push(p);
        }
    }
    let cell = |lo: [f64; 2], hi: [f64; 2]| {
        let (mut lo, mut hi) = (lo.to_vec(), hi.to_vec());
        if let Some((a, b)) = slab {
            lo.push(a);
            hi.push(b);
        }
        Cell { lo, hi }
    };
    let mut cells = Vec::with_capacity(stairs.len() + 1);
    let mut left = f64::NEG_INFINITY;
    let mut top = reference[1];
    for p in &stairs {
        if p[0] > left {
            cells.push(cell([left, f64::NEG_INFINITY], [p[0], top]));
        }
        left = p[0];
        top = p[1];
    }
    if reference[0] > left {
        cells.push(cell([left, f64::NEG_INFINITY], [reference[0], top]));
    }
    cells
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN2: [Sense; 2] = [Sense::Minimize, Sense::Minimize];

    #[test]
    fn two_d_staircase_by_hand() {
        // (1,3), (2,2), (3,1) w.r.t. (4,4): 3·1 + 2·1 + 1·1 = 6.
        let pts = vec![
            vec![1.0, 3.0],
            vec![2.0, 2.0],
            vec![3.0, 1.0],
            vec![3.5, 3.5],
        ];
        assert_eq!(non_dominated(&pts, &MIN2), vec![0, 1, 2]);
        assert!((hypervolume(&pts, &MIN2, &[4.0, 4.0]) - 6.0).abs() < 1e-12);
    }

    #[test]
    fn mixed_senses_mirror_minimisation() {
        let pts = vec![vec![1.0, -3.0], vec![2.0, -2.0], vec![3.0, -1.0]];
        let senses = [Sense::Minimize, Sense::Maximize];
        assert!((hypervolume(&pts, &senses, &[4.0, -4.0]) - 6.0).abs() < 1e-12);
    }

    #[test]
    fn three_d_by_inclusion_exclusion() {
        // Boxes [p, (2,2,2)]: A=(0,1,1) → 2·1·1=2, B=(1,0,1) → 1·2·1=2, C=(1,1,0) → 1·1·2=2;
        // pairwise intersections are (1,1,1)-boxes of volume 1 each, the triple one too:
        // 6 - 3 + 1 = 4.
        let pts = vec![
            vec![0.0, 1.0, 1.0],
            vec![1.0, 0.0, 1.0],
            vec![1.0, 1.0, 0.0],
        ];
        let senses = [Sense::Minimize; 3];
        assert!((hypervolume(&pts, &senses, &[2.0, 2.0, 2.0]) - 4.0).abs() < 1e-12);
    }

    /// Inclusion–exclusion over all subsets: the union of the boxes [p, r].
    fn brute_force(points: &[Vec<f64>], reference: &[f64]) -> f64 {
        let n = points.len();
        let mut total = 0.0;
        for mask in 1u32..(1 << n) {
            let members: Vec<&Vec<f64>> = (0..n)
                .filter(|i| mask >> i & 1 == 1)
                .map(|i| &points[i])
                .collect();
            let volume: f64 = (0..reference.len())
                .map(|d| {
                    let corner = members
                        .iter()
                        .map(|p| p[d])
                        .fold(f64::NEG_INFINITY, f64::max);
                    (reference[d] - corner).max(0.0)
                })
                .product();
            total += if members.len() % 2 == 1 {
                volume
            } else {
                -volume
            };
        }
        total
    }

    #[test]
    fn slicing_matches_inclusion_exclusion_on_random_fronts() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for dims in [2usize, 3, 4] {
            for _ in 0..20 {
                let n = rng.random_range(1..=7);
                let pts: Vec<Vec<f64>> = (0..n)
                    .map(|_| (0..dims).map(|_| rng.random::<f64>()).collect())
                    .collect();
                let reference = vec![1.2; dims];
                let senses = vec![Sense::Minimize; dims];
                let exact = hypervolume(&pts, &senses, &reference);
                let brute = brute_force(&pts, &reference);
                assert!(
                    (exact - brute).abs() < 1e-12,
                    "{dims}-D: {exact} vs {brute}"
                );
            }
        }
    }

    #[test]
    fn cells_measure_the_improvement_exactly() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for k in [2usize, 3] {
            let reference = vec![1.0; k];
            let points: Vec<Vec<f64>> = (0..12)
                .map(|_| (0..k).map(|_| rng.random::<f64>()).collect())
                .collect();
            let cells = non_dominated_cells(&points, &reference).unwrap();
            let senses = vec![Sense::Minimize; k];
            let base = hypervolume(&points, &senses, &reference);
            for _ in 0..20 {
                let y: Vec<f64> = (0..k).map(|_| rng.random::<f64>() * 1.2 - 0.1).collect();
                let by_cells: f64 = cells
                    .iter()
                    .map(|c| {
                        (0..k)
                            .map(|j| (c.hi[j] - c.lo[j].max(y[j])).max(0.0))
                            .product::<f64>()
                    })
                    .sum();
                let mut with = points.clone();
                with.push(y.clone());
                let direct = hypervolume(&with, &senses, &reference) - base;
                assert!(
                    (by_cells - direct).abs() < 1e-12,
                    "k={k}: {by_cells} vs {direct}"
                );
            }
        }
    }
}
