//! `constraint` statements: linear inequalities over parameters.

use super::*;

/// The smallest interior radius accepted, in the unit cube the box is scaled to.
const MIN_INTERIOR: f64 = 1e-6;

impl Cx {
    /// The `constraint` statements.
    pub(super) fn constraints(&mut self, s: &Slots, params: &[Param]) -> Vec<LinearConstraint> {
        let mut out = Vec::new();
        for st in &s.constraints {
            let K::Constraint { lhs, op, rhs } = &st.kind else {
                continue;
            };
            out.extend(self.constraint(lhs, *op, rhs, params, st.span));
        }
        if out.len() == s.constraints.len() && !out.is_empty() {
            if let Some(st) = s.constraints.first() {
                self.interior(&out, params, st.span);
            }
        }
        out
    }

    /// The constraints together must leave the box an interior: the optimizers sample and
    /// search strictly inside it, so a region that is empty, a line (`x1 - x2 <= 0` with
    /// `x1 - x2 >= 0`) or a point cannot be run. Measured as the widest ball inside, in the
    /// box scaled to the unit cube (the Chebyshev centre, one LP).
    fn interior(&mut self, constraints: &[LinearConstraint], params: &[Param], span: ast::Span) {
        let d = params.len();
        let mut rows = Vec::new();
        for c in constraints {
            let mut a = vec![0.0; d + 1];
            let mut rhs = c.rhs;
            for &(i, coef) in &c.terms {
                a[i] = coef * (params[i].hi - params[i].lo);
                rhs -= coef * params[i].lo;
            }
            let norm = a[..d].iter().map(|v| v * v).sum::<f64>().sqrt();
            a[d] = norm;
            rows.push(crate::opt::qp::Row {
                coefficients: a,
                rhs,
            });
        }
        for i in 0..d {
            for (sign, rhs) in [(1.0, 1.0), (-1.0, 0.0)] {
                let mut a = vec![0.0; d + 1];
                a[i] = sign;
                a[d] = 1.0;
                rows.push(crate::opt::qp::Row {
                    coefficients: a,
                    rhs,
                });
            }
        }
        let mut q = vec![0.0; d + 1];
        q[d] = -1.0;
        let radius = crate::opt::qp::solve(&vec![0.0; d + 1], &q, &[], &rows)
            .ok()
            .and_then(|u| u.get(d).copied());
        // A solver failure is not the user's error: the run's own checks still apply.
        let Some(radius) = radius else { return };
        if radius < MIN_INTERIOR {
            self.err(Error::Conflict {
                what: format!(
                    "the constraints together leave no room inside the parameter box (the \
                     widest ball that fits has radius {} of the box's unit side)",
                    fmt_num(radius.max(0.0))
                ),
                span: span.miette(),
                label: "the first of the constraints".into(),
                help: Some(
                    "the optimizers sample strictly inside the feasible region: relax a \
                     constraint (an equality written as two opposite inequalities leaves only \
                     a line), or fix a parameter by leaving it out"
                        .into(),
                ),
            });
        }
    }

    pub(super) fn constraint(
        &mut self,
        lhs: &ast::Expr,
        op: ast::CmpOp,
        rhs: &ast::Expr,
        params: &[Param],
        span: ast::Span,
    ) -> Option<LinearConstraint> {
        let l = self.linear(lhs, params);
        let r = self.linear(rhs, params);
        let (mut terms, mut c) = l?;
        let (rt, rc) = r?;
        for (i, v) in rt {
            *terms.entry(i).or_insert(0.0) -= v;
        }
        c -= rc;
        // terms + c (<= or >=) 0
        let sign = if op == ast::CmpOp::Le { 1.0 } else { -1.0 };
        let terms: Vec<(usize, f64)> = terms
            .into_iter()
            .filter(|(_, v)| *v != 0.0)
            .map(|(i, v)| (i, v * sign))
            .collect();
        let rhs_v = -c * sign;
        if terms.is_empty() {
            self.err(Error::NonLinear {
                span: span.miette(),
                reason: "no parameter left after simplifying".into(),
            });
            return None;
        }
        let min: f64 = terms
            .iter()
            .map(|(i, a)| {
                if *a > 0.0 {
                    a * params[*i].lo
                } else {
                    a * params[*i].hi
                }
            })
            .sum();
        if min > rhs_v + 1e-12 {
            self.err(Error::Infeasible {
                min: format!(
                    "even at its best corner of the parameter box the constraint misses by {}",
                    fmt_num(min - rhs_v)
                ),
                span: span.miette(),
            });
            return None;
        }
        Some(LinearConstraint { terms, rhs: rhs_v })
    }

    /// Linear form: coefficients by parameter index and a constant.
    pub(super) fn linear(
        &mut self,
        e: &ast::Expr,
        params: &[Param],
    ) -> Option<(BTreeMap<usize, f64>, f64)> {
        use ast::ExprKind as E;
        Some(match &e.kind {
            E::Num(v) => (BTreeMap::new(), *v),
            E::Var(n) if n == "pi" => (BTreeMap::new(), std::f64::consts::PI),
            E::Var(n) => match params.iter().position(|p| &p.name == n) {
                Some(i) => (BTreeMap::from([(i, 1.0)]), 0.0),
                None => {
                    self.err(Error::UnknownName {
                        what: "parameter",
                        name: n.clone(),
                        span: e.span.miette(),
                        help: did_you_mean(n, params.iter().map(|p| p.name.as_str())),
                    });
                    return None;
                }
            },
            E::Neg(x) => {
                let (t, c) = self.linear(x, params)?;
                (t.into_iter().map(|(i, v)| (i, -v)).collect(), -c)
            }
            E::Bin(op, a, b) => {
                let a = self.linear(a, params)?;
                let b = self.linear(b, params)?;
                return self.linear_bin(e, *op, a, b);
            }
            E::Call(..) => {
                self.nonlinear(e, "a function call");
                return None;
            }
        })
    }

    /// `a op b` of two linear forms, when it is linear.
    fn linear_bin(
        &mut self,
        e: &ast::Expr,
        op: ast::BinOpAst,
        (at, ac): (BTreeMap<usize, f64>, f64),
        (bt, bc): (BTreeMap<usize, f64>, f64),
    ) -> Option<(BTreeMap<usize, f64>, f64)> {
        Some(match op {
            ast::BinOpAst::Add | ast::BinOpAst::Sub => {
                let s = if op == ast::BinOpAst::Add { 1.0 } else { -1.0 };
                let mut t = at;
                for (i, v) in bt {
                    *t.entry(i).or_insert(0.0) += s * v;
                }
                (t, ac + s * bc)
            }
            ast::BinOpAst::Mul => {
                if at.is_empty() {
                    (bt.into_iter().map(|(i, v)| (i, v * ac)).collect(), bc * ac)
                } else if bt.is_empty() {
                    (at.into_iter().map(|(i, v)| (i, v * bc)).collect(), ac * bc)
                } else {
                    self.nonlinear(e, "a product of parameters");
                    return None;
                }
            }
            ast::BinOpAst::Div => {
                if !bt.is_empty() {
                    self.nonlinear(e, "division by a parameter");
                    return None;
                }
                if bc == 0.0 {
                    self.err(Error::NotFinite {
                        span: e.span.miette(),
                        value: "a division by zero".into(),
                    });
                    return None;
                }
                (at.into_iter().map(|(i, v)| (i, v / bc)).collect(), ac / bc)
            }
            ast::BinOpAst::Pow => {
                if !at.is_empty() || !bt.is_empty() {
                    self.nonlinear(e, "a power of a parameter");
                    return None;
                }
                (BTreeMap::new(), ac.powf(bc))
            }
        })
    }

    fn nonlinear(&mut self, e: &ast::Expr, why: &str) {
        self.err(Error::NonLinear {
            span: e.span.miette(),
            reason: why.to_string(),
        });
    }
}
