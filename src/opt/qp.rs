//! Small dense convex QPs through clarabel: minimise `½ Σ p_i u_i² + qᵀu` subject to
//! `G u ≤ h` (rows of `inequalities`) and `E u = f` (rows of `equalities`).
//!
//! Used for projections onto the feasible polytope (initial designs) and for the trust-region
//! steps of the constrained acquisition maximiser.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// One linear row `coefficients · u (≤ or =) rhs`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub coefficients: Vec<f64>,
    pub rhs: f64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    #[error("the QP is infeasible")]
    Infeasible,
    #[error("the QP solver stopped with status {0}")]
    Solver(String),
}

fn dense_to_csc(rows: &[&[f64]], n: usize) -> CscMatrix<f64> {
    let m = rows.len();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for (i, row) in rows.iter().enumerate() {
            let v = row[j];
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// Solves the QP described in the module header; `p_diagonal` must be ≥ 0.
pub fn solve(
    p_diagonal: &[f64],
    q: &[f64],
    equalities: &[Row],
    inequalities: &[Row],
) -> Result<Vec<f64>, QpError> {
    let n = q.len();
    let p_rows: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut r = vec![0.0; n];
            r[i] = p_diagonal[i];
            r
        })
        .collect();
    let p_refs: Vec<&[f64]> = p_rows.iter().map(|r| r.as_slice()).collect();
    let p = dense_to_csc(&p_refs, n);
    let a_refs: Vec<&[f64]> = equalities
        .iter()
        .chain(inequalities)
        .map(|r| r.coefficients.as_slice())
        .collect();
    let a = dense_to_csc(&a_refs, n);
    let b: Vec<f64> = equalities.iter().chain(inequalities).map(|r| r.rhs).collect();
    let mut cones = Vec::new();
    if !equalities.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(equalities.len()));
    }
    if !inequalities.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(inequalities.len()));
    }
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, q, &a, &b, &cones, settings)
        .map_err(|e| QpError::Solver(e.to_string()))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x.clone()),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(QpError::Infeasible)
        }
        other => Err(QpError::Solver(format!("{other:?}"))),
    }
}
