//! Standard optimisation test functions with their known optima, for checking the optimizers
//! (tests, benches, and the interpreter's `evaluator benchmark ...`).
//!
//! All are written in their usual (minimisation) form and take points in their usual boxes;
//! callers apply senses themselves.

/// Branin–Hoo on `x ∈ [-5, 10] × [0, 15]`; to be minimised.
pub fn branin(x: &[f64]) -> f64 {
    let (x1, x2) = (x[0], x[1]);
    let a = 1.0;
    let b = 5.1 / (4.0 * std::f64::consts::PI.powi(2));
    let c = 5.0 / std::f64::consts::PI;
    let r = 6.0;
    let s = 10.0;
    let t = 1.0 / (8.0 * std::f64::consts::PI);
    a * (x2 - b * x1 * x1 + c * x1 - r).powi(2) + s * (1.0 - t) * x1.cos() + s
}

/// The box of [`branin`].
pub const BRANIN_BOUNDS: [(f64, f64); 2] = [(-5.0, 10.0), (0.0, 15.0)];
/// The global minimum of [`branin`] (attained at (-π, 12.275), (π, 2.275), (9.42478, 2.475)).
pub const BRANIN_MIN: f64 = 0.397_887_357_729_738;

const HARTMANN_ALPHA: [f64; 4] = [1.0, 1.2, 3.0, 3.2];

/// Hartmann-6 on `[0, 1]^6`; to be minimised.
pub fn hartmann6(x: &[f64]) -> f64 {
    const A: [[f64; 6]; 4] = [
        [10.0, 3.0, 17.0, 3.5, 1.7, 8.0],
        [0.05, 10.0, 17.0, 0.1, 8.0, 14.0],
        [3.0, 3.5, 1.7, 10.0, 17.0, 8.0],
        [17.0, 8.0, 0.05, 10.0, 0.1, 14.0],
    ];
    const P: [[f64; 6]; 4] = [
        [0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
        [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
        [0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650],
        [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381],
    ];
    -(0..4)
        .map(|i| {
            let inner: f64 = (0..6).map(|j| A[i][j] * (x[j] - P[i][j]).powi(2)).sum();
            HARTMANN_ALPHA[i] * (-inner).exp()
        })
        .sum::<f64>()
}

/// The global minimum of [`hartmann6`].
pub const HARTMANN6_MIN: f64 = -3.322_368_011_415_51;
/// Where [`hartmann6`] attains [`HARTMANN6_MIN`].
pub const HARTMANN6_ARGMIN: [f64; 6] = [0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573];

/// Hartmann-4 on `[0, 1]^4` (Picheny et al. 2013 form: mean-zero, unit-variance rescaling);
/// to be minimised.
pub fn hartmann4(x: &[f64]) -> f64 {
    const A: [[f64; 4]; 4] = [
        [10.0, 3.0, 17.0, 3.5],
        [0.05, 10.0, 17.0, 0.1],
        [3.0, 3.5, 1.7, 10.0],
        [17.0, 8.0, 0.05, 10.0],
    ];
    const P: [[f64; 4]; 4] = [
        [0.1312, 0.1696, 0.5569, 0.0124],
        [0.2329, 0.4135, 0.8307, 0.3736],
        [0.2348, 0.1451, 0.3522, 0.2883],
        [0.4047, 0.8828, 0.8732, 0.5743],
    ];
    let sum: f64 = (0..4)
        .map(|i| {
            let inner: f64 = (0..4).map(|j| A[i][j] * (x[j] - P[i][j]).powi(2)).sum();
            HARTMANN_ALPHA[i] * (-inner).exp()
        })
        .sum();
    (1.1 - sum) / 0.839
}

/// The global minimum of [`hartmann4`] (≈ -3.1345 in the rescaled form).
pub const HARTMANN4_MIN: f64 = -3.134_494_787_605_13;

/// ZDT1 on `[0, 1]^n` (n ≥ 2); both objectives to be minimised. The Pareto front is
/// `f2 = 1 - sqrt(f1)`, `f1 ∈ [0, 1]`, attained at `x_2.. = 0`.
pub fn zdt1(x: &[f64]) -> [f64; 2] {
    let n = x.len();
    let f1 = x[0];
    let tail: f64 = x[1..].iter().sum();
    let g = 1.0 + 9.0 * tail / (n as f64 - 1.0).max(1.0);
    let f2 = g * (1.0 - (f1 / g).sqrt());
    [f1, f2]
}

/// The hypervolume of the true ZDT1 front w.r.t. the reference point (11, 11):
/// `11·11 - ∫₀¹ (1 - sqrt(f1)) df1 = 121 - 1/3 = 120.666…`.
pub const ZDT1_HV_REF11: f64 = 121.0 - 1.0 / 3.0;
