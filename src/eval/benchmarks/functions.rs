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

/// Hartmann-3 on `[0, 1]^3`; to be minimised.
pub fn hartmann3(x: &[f64]) -> f64 {
    const A: [[f64; 3]; 4] = [
        [3.0, 10.0, 30.0],
        [0.1, 10.0, 35.0],
        [3.0, 10.0, 30.0],
        [0.1, 10.0, 35.0],
    ];
    const P: [[f64; 3]; 4] = [
        [0.3689, 0.1170, 0.2673],
        [0.4699, 0.4387, 0.7470],
        [0.1091, 0.8732, 0.5547],
        [0.0381, 0.5743, 0.8828],
    ];
    -(0..4)
        .map(|i| {
            let inner: f64 = (0..3).map(|j| A[i][j] * (x[j] - P[i][j]).powi(2)).sum();
            HARTMANN_ALPHA[i] * (-inner).exp()
        })
        .sum::<f64>()
}

/// The global minimum of [`hartmann3`] (at (0.114614, 0.555649, 0.852547)).
pub const HARTMANN3_MIN: f64 = -3.862_782_147_820_755;

/// Ackley in any dimension (usual box `[-32.768, 32.768]^d`); minimum 0 at the origin.
pub fn ackley(x: &[f64]) -> f64 {
    let d = x.len().max(1) as f64;
    let tau = 2.0 * std::f64::consts::PI;
    let sq = x.iter().map(|v| v * v).sum::<f64>() / d;
    let cos = x.iter().map(|v| (tau * v).cos()).sum::<f64>() / d;
    -20.0 * (-0.2 * sq.sqrt()).exp() - cos.exp() + 20.0 + std::f64::consts::E
}

/// Rosenbrock in `d ≥ 2` dimensions (usual box `[-5, 10]^d`); minimum 0 at `(1, …, 1)`.
pub fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

/// Styblinski–Tang in any dimension (usual box `[-5, 5]^d`); minimum
/// [`STYBLINSKI_TANG_MIN_PER_DIM`]` · d` at `x_i = -2.903534`.
pub fn styblinski_tang(x: &[f64]) -> f64 {
    0.5 * x
        .iter()
        .map(|v| v.powi(4) - 16.0 * v * v + 5.0 * v)
        .sum::<f64>()
}

/// The minimum of [`styblinski_tang`] per dimension.
pub const STYBLINSKI_TANG_MIN_PER_DIM: f64 = -39.166_165_703_771_42;

fn zdt_g(x: &[f64]) -> f64 {
    let n = x.len();
    1.0 + 9.0 * x[1..].iter().sum::<f64>() / (n as f64 - 1.0).max(1.0)
}

/// ZDT2 on `[0, 1]^n` (n ≥ 2), both minimised: a concave front `f2 = 1 - f1²`.
pub fn zdt2(x: &[f64]) -> [f64; 2] {
    let (f1, g) = (x[0], zdt_g(x));
    [f1, g * (1.0 - (f1 / g).powi(2))]
}

/// ZDT3 on `[0, 1]^n` (n ≥ 2), both minimised: a front in five disconnected pieces.
pub fn zdt3(x: &[f64]) -> [f64; 2] {
    let (f1, g) = (x[0], zdt_g(x));
    let r = f1 / g;
    [
        f1,
        g * (1.0 - r.sqrt() - r * (10.0 * std::f64::consts::PI * f1).sin()),
    ]
}

/// Branin–Currin on `[0, 1]^2` (Belakaria et al. 2019; BoTorch's `BraninCurrin`), both
/// minimised: Branin on the rescaled box and Currin's exponential function.
pub fn branin_currin(x: &[f64]) -> [f64; 2] {
    let f1 = branin(&[15.0 * x[0] - 5.0, 15.0 * x[1]]);
    let (a, b) = (x[0], x[1]);
    let factor = 1.0 - (-1.0 / (2.0 * b)).exp();
    let f2 = factor * (2300.0 * a.powi(3) + 1900.0 * a * a + 2092.0 * a + 60.0)
        / (100.0 * a.powi(3) + 500.0 * a * a + 4.0 * a + 20.0);
    [f1, f2]
}

/// DTLZ2 with three objectives on `[0, 1]^n` (n ≥ 3), all minimised: the front is the
/// positive octant of the unit sphere, reached at `x_3.. = 0.5`.
pub fn dtlz2(x: &[f64]) -> [f64; 3] {
    let g: f64 = x[2..].iter().map(|v| (v - 0.5).powi(2)).sum();
    let half_pi = std::f64::consts::FRAC_PI_2;
    let (a, b) = (x[0] * half_pi, x[1] * half_pi);
    [
        (1.0 + g) * a.cos() * b.cos(),
        (1.0 + g) * a.cos() * b.sin(),
        (1.0 + g) * a.sin(),
    ]
}

/// The hypervolume of the true DTLZ2 front w.r.t. (1.1, 1.1, 1.1): `1.1³ − π/6`.
pub const DTLZ2_HV_REF11: f64 = 1.331 - std::f64::consts::PI / 6.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_optima() {
        assert!((hartmann3(&[0.114614, 0.555649, 0.852547]) - HARTMANN3_MIN).abs() < 1e-5);
        assert!(ackley(&[0.0; 5]).abs() < 1e-12);
        assert_eq!(rosenbrock(&[1.0; 4]), 0.0);
        let st = styblinski_tang(&[-2.903_534; 3]);
        assert!((st - 3.0 * STYBLINSKI_TANG_MIN_PER_DIM).abs() < 1e-6);
        let [a, b] = zdt2(&[0.5, 0.0, 0.0]);
        assert!((b - (1.0 - a * a)).abs() < 1e-12);
        let f = dtlz2(&[0.3, 0.7, 0.5, 0.5]);
        assert!((f.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12);
        let [f1, f2] = branin_currin(&[0.5, 0.5]);
        assert!(f1.is_finite() && f2.is_finite());
        assert!(branin_currin(&[0.0, 0.0])[1].is_finite());
    }
}
