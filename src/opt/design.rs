//! Initial designs and feasibility: scrambled Sobol, Latin hypercube and uniform random
//! points in a box, constraint-aware (infeasible samples are rejected; when rejection keeps
//! failing, samples are projected onto the feasible polytope with a clarabel QP, which also
//! proves infeasibility).

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::qp::{self, QpError, Row};
use super::{splitmix64, Constraint, OptError};
use crate::spec::InitialDesign;

/// Whether `x` lies in the box and satisfies every constraint (exactly, no tolerance).
pub fn is_feasible(x: &[f64], bounds: &[(f64, f64)], constraints: &[Constraint]) -> bool {
    x.iter().zip(bounds).all(|(&v, &(lo, hi))| v >= lo && v <= hi)
        && constraints.iter().all(|c| constraint_value(c, x) <= c.rhs)
}

pub(crate) fn constraint_value(c: &Constraint, x: &[f64]) -> f64 {
    c.coefficients.iter().zip(x).map(|(a, v)| a * v).sum()
}

/// A source of points in the unit cube.
enum UnitStream {
    Sobol { seed: u32, index: u32, dims: usize },
    Lhs { rng: ChaCha8Rng, batch: Vec<Vec<f64>>, n: usize, dims: usize },
    Uniform { rng: ChaCha8Rng, dims: usize },
}

/// sobol_burley supports 256 dimensions and 2^16 points.
const SOBOL_MAX_DIMS: usize = 256;
const SOBOL_MAX_INDEX: u32 = 1 << 16;

impl UnitStream {
    fn new(kind: InitialDesign, n: usize, dims: usize, seed: u64) -> Self {
        let rng = ChaCha8Rng::seed_from_u64(splitmix64(seed ^ 0xD15E_5EED));
        match kind {
            InitialDesign::Sobol if dims <= SOBOL_MAX_DIMS => UnitStream::Sobol {
                seed: (splitmix64(seed) >> 32) as u32,
                index: 0,
                dims,
            },
            InitialDesign::Sobol | InitialDesign::Random => UnitStream::Uniform { rng, dims },
            InitialDesign::Lhs => UnitStream::Lhs { rng, batch: Vec::new(), n: n.max(1), dims },
        }
    }

    fn next_point(&mut self) -> Vec<f64> {
        match self {
            UnitStream::Sobol { seed, index, dims } => {
                let i = *index % SOBOL_MAX_INDEX;
                // Past 2^16 points, move on to an independent scramble.
                let s = seed.wrapping_add(*index / SOBOL_MAX_INDEX);
                *index = index.wrapping_add(1);
                (0..*dims)
                    .map(|d| f64::from(sobol_burley::sample(i, d as u32, s)))
                    .collect()
            }
            UnitStream::Uniform { rng, dims } => (0..*dims).map(|_| rng.random::<f64>()).collect(),
            UnitStream::Lhs { rng, batch, n, dims } => {
                if batch.is_empty() {
                    *batch = latin_hypercube_unit(*n, *dims, rng);
                    batch.reverse();
                }
                batch.pop().unwrap_or_default()
            }
        }
    }
}

fn latin_hypercube_unit(n: usize, dims: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let mut points = vec![vec![0.0; dims]; n];
    for d in 0..dims {
        let mut strata: Vec<usize> = (0..n).collect();
        // Fisher–Yates with our own RNG keeps the design a pure function of the seed.
        for i in (1..n).rev() {
            let j = rng.random_range(0..=i);
            strata.swap(i, j);
        }
        for (i, p) in points.iter_mut().enumerate() {
            p[d] = (strata[i] as f64 + rng.random::<f64>()) / n as f64;
        }
    }
    points
}

fn from_unit(u: &[f64], bounds: &[(f64, f64)]) -> Vec<f64> {
    u.iter()
        .zip(bounds)
        .map(|(&t, &(lo, hi))| (lo + t * (hi - lo)).clamp(lo, hi))
        .collect()
}

/// `n` points of the given design in the box, all feasible. Deterministic in `seed`.
pub fn initial_design(
    kind: InitialDesign,
    n: usize,
    bounds: &[(f64, f64)],
    constraints: &[Constraint],
    seed: u64,
) -> Result<Vec<Vec<f64>>, OptError> {
    let mut stream = UnitStream::new(kind, n, bounds.len(), seed);
    let mut points = Vec::with_capacity(n);
    let max_attempts = 64 * n + 1024;
    let mut attempts = 0;
    while points.len() < n && attempts < max_attempts {
        let x = from_unit(&stream.next_point(), bounds);
        attempts += 1;
        if is_feasible(&x, bounds, constraints) {
            points.push(x);
        }
    }
    while points.len() < n {
        let x = from_unit(&stream.next_point(), bounds);
        points.push(project(&x, bounds, constraints)?);
    }
    Ok(points)
}

/// `n` uniform random feasible points from `rng` (rejection, then projection).
pub fn uniform_feasible(
    n: usize,
    bounds: &[(f64, f64)],
    constraints: &[Constraint],
    rng: &mut ChaCha8Rng,
) -> Result<Vec<Vec<f64>>, OptError> {
    let dims = bounds.len();
    let mut points = Vec::with_capacity(n);
    let mut attempts = 0;
    while points.len() < n {
        let u: Vec<f64> = (0..dims).map(|_| rng.random::<f64>()).collect();
        let x = from_unit(&u, bounds);
        attempts += 1;
        if is_feasible(&x, bounds, constraints) {
            points.push(x);
        } else if attempts > 64 * n + 1024 {
            points.push(project(&x, bounds, constraints)?);
        }
    }
    Ok(points)
}

/// The feasible point nearest to `x` (in unit-cube-scaled distance), strictly inside each
/// linear constraint by a small margin so round-off cannot make it violate one.
pub fn project(
    x: &[f64],
    bounds: &[(f64, f64)],
    constraints: &[Constraint],
) -> Result<Vec<f64>, OptError> {
    if is_feasible(x, bounds, constraints) {
        return Ok(x.to_vec());
    }
    let dims = bounds.len();
    let ranges: Vec<f64> = bounds.iter().map(|(lo, hi)| hi - lo).collect();
    // Variables u = (x - lo) / range ∈ [0, 1].
    let target: Vec<f64> = x
        .iter()
        .zip(bounds)
        .map(|(&v, &(lo, hi))| (v - lo) / (hi - lo))
        .collect();
    let mut rows = Vec::new();
    for c in constraints {
        let coefficients: Vec<f64> = c.coefficients.iter().zip(&ranges).map(|(a, r)| a * r).collect();
        let offset: f64 = c.coefficients.iter().zip(bounds).map(|(a, (lo, _))| a * lo).sum();
        let scale = coefficients.iter().map(|a| a.abs()).sum::<f64>().max(1e-300);
        rows.push(Row { coefficients, rhs: c.rhs - offset - 1e-9 * scale });
    }
    for i in 0..dims {
        let mut up = vec![0.0; dims];
        up[i] = 1.0;
        rows.push(Row { coefficients: up, rhs: 1.0 });
        let mut down = vec![0.0; dims];
        down[i] = -1.0;
        rows.push(Row { coefficients: down, rhs: 0.0 });
    }
    let q: Vec<f64> = target.iter().map(|t| -t).collect();
    let u = qp::solve(&vec![1.0; dims], &q, &[], &rows).map_err(|e| match e {
        QpError::Infeasible => OptError::Infeasible,
        QpError::Solver(s) => OptError::Numerical(s),
    })?;
    let projected = from_unit(&u, bounds);
    if is_feasible(&projected, bounds, constraints) {
        Ok(projected)
    } else if constraints.iter().any(|c| constraint_value(c, &projected) > c.rhs + 1e-6) {
        // The solver "solved" but the point is clearly outside: treat as no feasible point.
        Err(OptError::Infeasible)
    } else {
        Err(OptError::Numerical(
            "projection onto the constraints missed by round-off".into(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn designs_are_in_the_box_and_deterministic() {
        let bounds = [(-5.0, 10.0), (0.0, 15.0), (1.0, 2.0)];
        for kind in [InitialDesign::Sobol, InitialDesign::Lhs, InitialDesign::Random] {
            let a = initial_design(kind, 16, &bounds, &[], 7).unwrap();
            let b = initial_design(kind, 16, &bounds, &[], 7).unwrap();
            let c = initial_design(kind, 16, &bounds, &[], 8).unwrap();
            assert_eq!(a, b);
            assert_ne!(a, c);
            assert!(a.iter().all(|x| is_feasible(x, &bounds, &[])));
        }
    }

    #[test]
    fn lhs_fills_every_stratum() {
        let bounds = [(0.0, 1.0), (0.0, 1.0)];
        let pts = initial_design(InitialDesign::Lhs, 10, &bounds, &[], 3).unwrap();
        for d in 0..2 {
            let mut strata: Vec<usize> = pts.iter().map(|p| (p[d] * 10.0) as usize).collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..10).collect::<Vec<_>>());
        }
    }

    #[test]
    fn thin_feasible_region_is_reached_by_projection_and_empty_one_is_reported() {
        let bounds = [(0.0, 1.0), (0.0, 1.0)];
        // x + y <= 1e-4: a sliver rejection sampling essentially never hits.
        let thin = [Constraint { coefficients: vec![1.0, 1.0], rhs: 1e-4 }];
        let pts = initial_design(InitialDesign::Sobol, 5, &bounds, &thin, 1).unwrap();
        assert!(pts.iter().all(|x| is_feasible(x, &bounds, &thin)));
        let empty = [Constraint { coefficients: vec![1.0, 1.0], rhs: -1.0 }];
        assert_eq!(
            initial_design(InitialDesign::Sobol, 5, &bounds, &empty, 1),
            Err(OptError::Infeasible)
        );
    }
}
