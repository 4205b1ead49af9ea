//! `maximize` / `minimize` expressions: metric and context names, unit consistency, and the
//! normalised expression text.

use super::*;

/// The expression as text with only the parentheses precedence needs.
pub fn expr_text(e: &Expr) -> String {
    fn prec(e: &Expr) -> u8 {
        match e {
            Expr::Bin(BinOp::Add | BinOp::Sub, ..) => 1,
            Expr::Bin(BinOp::Mul | BinOp::Div, ..) => 2,
            Expr::Neg(_) => 3,
            Expr::Bin(BinOp::Pow, ..) => 4,
            _ => 5,
        }
    }
    fn go(e: &Expr, out: &mut String) {
        match e {
            Expr::Num(v) => {
                if (*v - std::f64::consts::PI).abs() < 1e-15 {
                    out.push_str("pi");
                } else {
                    out.push_str(&fmt_num(*v));
                }
            }
            Expr::Var(n) => out.push_str(n),
            Expr::Neg(x) => {
                out.push('-');
                wrap(x, prec(x) < 3, out);
            }
            Expr::Call(f, x) => {
                out.push_str(match f {
                    Func::Abs => "abs(",
                    Func::Sqrt => "sqrt(",
                });
                go(x, out);
                out.push(')');
            }
            Expr::Bin(op, a, b) => {
                let p = prec(e);
                let (sym, right_strict) = match op {
                    BinOp::Add => (" + ", false),
                    BinOp::Sub => (" - ", true),
                    BinOp::Mul => (" * ", false),
                    BinOp::Div => (" / ", true),
                    BinOp::Pow => ("^", false),
                };
                if *op == BinOp::Pow {
                    wrap(a, prec(a) <= p, out);
                    out.push_str(sym);
                    wrap(b, prec(b) < p, out);
                } else {
                    wrap(a, prec(a) < p, out);
                    out.push_str(sym);
                    wrap(b, prec(b) < p || (right_strict && prec(b) == p), out);
                }
            }
        }
    }
    fn wrap(e: &Expr, paren: bool, out: &mut String) {
        if paren {
            out.push('(');
        }
        go(e, out);
        if paren {
            out.push(')');
        }
    }
    let mut s = String::new();
    go(e, &mut s);
    s
}

/// The metrics an evaluator reports, with their units (none known for a command).
fn metrics(eval_kind: EvalKind) -> Vec<(String, Unit)> {
    match eval_kind {
        EvalKind::Hexapod => HEXAPOD_METRICS
            .iter()
            .map(|(n, u)| (n.to_string(), *u))
            .collect(),
        EvalKind::Benchmark(b) => crate::eval::benchmarks::metric_names(b)
            .iter()
            .map(|n| (n.to_string(), Unit::None))
            .collect(),
        EvalKind::Command => Vec::new(),
    }
}

impl Cx {
    /// The `maximize` / `minimize` statements; names of contexts they use go into `used`.
    /// A hexapod context no objective or terrain uses is an error.
    pub(super) fn objectives(
        &mut self,
        s: &Slots,
        eval_kind: EvalKind,
        ctx: &Contexts,
        params: &[Param],
        used: &mut Vec<String>,
    ) -> Vec<Objective> {
        let metrics = metrics(eval_kind);
        let mut out = Vec::new();
        for st in &s.objectives {
            let K::Objective { sense, expr } = &st.kind else {
                continue;
            };
            let mut names = Vec::new();
            let Some(x) =
                self.objective_expr(expr, eval_kind, &metrics, &ctx.names, params, &mut names)
            else {
                continue;
            };
            self.unit_consistency(expr, &metrics, &ctx.dims);
            for n in names {
                if ctx.names.contains(&n) && !used.contains(&n) {
                    used.push(n);
                }
            }
            out.push(Objective {
                sense: match sense {
                    ast::SenseAst::Maximize => Sense::Maximize,
                    ast::SenseAst::Minimize => Sense::Minimize,
                },
                text: expr_text(&x),
                expr: x,
            });
        }
        let usage_failed = s.failed("robot") || s.failed("maximize") || s.failed("minimize");
        if eval_kind == EvalKind::Hexapod && !usage_failed {
            self.unused_contexts(ctx, used);
        }
        out
    }

    fn unused_contexts(&mut self, ctx: &Contexts, used: &[String]) {
        let Some(c) = ctx.ast else { return };
        for d in &ctx.dims {
            if !used.contains(&d.name) {
                self.err(Error::UnusedContext {
                    name: d.name.clone(),
                    span: c.name.span.miette(),
                    help: if d.name == "slope" {
                        "write `robot hexapod { terrain = incline(slope) }`".into()
                    } else {
                        format!("use '{}' in an objective, e.g. `minimize sqrt((dx - target_x)^2 + (dy - target_y)^2)`", d.name)
                    },
                });
            }
        }
    }

    pub(super) fn objective_expr(
        &mut self,
        e: &ast::Expr,
        eval: EvalKind,
        metrics: &[(String, Unit)],
        ctx: &[String],
        params: &[Param],
        names: &mut Vec<String>,
    ) -> Option<Expr> {
        use ast::ExprKind as E;
        Some(match &e.kind {
            E::Num(v) => {
                if !v.is_finite() {
                    self.err(Error::NotFinite {
                        span: e.span.miette(),
                        value: format!("{v}"),
                    });
                    return None;
                }
                Expr::Num(*v)
            }
            E::Var(n) if n == "pi" => Expr::Num(std::f64::consts::PI),
            E::Var(n) => {
                let known = eval == EvalKind::Command
                    || metrics.iter().any(|(m, _)| m == n)
                    || ctx.contains(n);
                if !known {
                    self.unknown_metric(n, e.span, metrics, ctx, params);
                    return None;
                }
                names.push(n.clone());
                Expr::Var(n.clone())
            }
            E::Neg(x) => Expr::Neg(Box::new(
                self.objective_expr(x, eval, metrics, ctx, params, names)?,
            )),
            E::Bin(op, a, b) => {
                let a = self.objective_expr(a, eval, metrics, ctx, params, names);
                let b = self.objective_expr(b, eval, metrics, ctx, params, names);
                let op = match op {
                    ast::BinOpAst::Add => BinOp::Add,
                    ast::BinOpAst::Sub => BinOp::Sub,
                    ast::BinOpAst::Mul => BinOp::Mul,
                    ast::BinOpAst::Div => BinOp::Div,
                    ast::BinOpAst::Pow => BinOp::Pow,
                };
                Expr::Bin(op, Box::new(a?), Box::new(b?))
            }
            E::Call(f, args) => {
                let (func, arg) = self.objective_call(e, f, args)?;
                Expr::Call(
                    func,
                    Box::new(self.objective_expr(arg, eval, metrics, ctx, params, names)?),
                )
            }
        })
    }

    /// `abs(x)` or `sqrt(x)`: the function and its one argument, a plain number.
    fn objective_call<'e>(
        &mut self,
        e: &ast::Expr,
        f: &ast::Ident,
        args: &'e [ast::Arg],
    ) -> Option<(Func, &'e ast::Expr)> {
        let func = match f.name.as_str() {
            "abs" => Func::Abs,
            "sqrt" => Func::Sqrt,
            _ => {
                self.err(Error::UnknownName {
                    what: "function",
                    name: f.name.clone(),
                    span: f.span.miette(),
                    help: did_you_mean(&f.name, ["abs", "sqrt"])
                        .or_else(|| Some("objectives may use abs() and sqrt()".into())),
                });
                return None;
            }
        };
        match args {
            [ast::Arg::Quantity(q)] if q.unit.is_none() => Some((func, &q.expr)),
            [ast::Arg::Quantity(q)] => {
                let u = q.unit.as_ref().map_or(q.span, |u| u.span);
                self.err(Error::UnitMismatch {
                    what: "an objective".into(),
                    expected: "plain numbers".into(),
                    found: q.unit.as_ref().map_or(String::new(), |u| u.symbol.clone()),
                    span: u.miette(),
                    help: Some("objectives are in the metrics' own units; remove the unit".into()),
                });
                None
            }
            _ => {
                self.err(Error::WrongCount {
                    what: format!("{}()", f.name),
                    expected: "one argument".into(),
                    found: args.len(),
                    span: e.span.miette(),
                });
                None
            }
        }
    }

    /// An objective names something that is neither a metric nor a context.
    fn unknown_metric(
        &mut self,
        n: &str,
        span: ast::Span,
        metrics: &[(String, Unit)],
        ctx: &[String],
        params: &[Param],
    ) {
        let mut cands: Vec<&str> = metrics.iter().map(|(m, _)| m.as_str()).collect();
        cands.extend(ctx.iter().map(String::as_str));
        let help = did_you_mean(n, cands.iter().copied()).or_else(|| {
            Some(if params.iter().any(|p| p.name == n) {
                format!(
                    "'{n}' is a parameter; objectives are over trial metrics: {}",
                    cands.join(", ")
                )
            } else {
                format!("metrics: {}", cands.join(", "))
            })
        });
        self.err(Error::UnknownName {
            what: "metric",
            name: n.to_string(),
            span: span.miette(),
            help,
        });
    }

    /// `a ± b` where both sides are (abs/neg of) names with known, different units.
    pub(super) fn unit_consistency(
        &mut self,
        e: &ast::Expr,
        metrics: &[(String, Unit)],
        ctx: &[ContextDim],
    ) {
        use ast::ExprKind as E;
        fn unit_of(
            e: &ast::Expr,
            metrics: &[(String, Unit)],
            ctx: &[ContextDim],
        ) -> Option<(String, Unit)> {
            match &e.kind {
                E::Var(n) => metrics
                    .iter()
                    .find(|(m, _)| m == n)
                    .map(|(_, u)| *u)
                    .or_else(|| ctx.iter().find(|d| &d.name == n).map(|d| d.unit))
                    .filter(|u| *u != Unit::None)
                    .map(|u| (n.clone(), u)),
                E::Neg(x) => unit_of(x, metrics, ctx),
                E::Call(_, args) => match args.as_slice() {
                    [ast::Arg::Quantity(q)] => unit_of(&q.expr, metrics, ctx),
                    _ => None,
                },
                _ => None,
            }
        }
        match &e.kind {
            E::Bin(op, a, b) => {
                if matches!(op, ast::BinOpAst::Add | ast::BinOpAst::Sub) {
                    if let (Some((an, au)), Some((bn, bu))) =
                        (unit_of(a, metrics, ctx), unit_of(b, metrics, ctx))
                    {
                        if au != bu {
                            self.err(Error::MixedUnits {
                                left: an,
                                left_unit: au.symbol().into(),
                                right: bn,
                                right_unit: bu.symbol().into(),
                                span: e.span.miette(),
                            });
                        }
                    }
                }
                self.unit_consistency(a, metrics, ctx);
                self.unit_consistency(b, metrics, ctx);
            }
            E::Neg(x) => self.unit_consistency(x, metrics, ctx),
            E::Call(_, args) => {
                for a in args {
                    if let ast::Arg::Quantity(q) = a {
                        self.unit_consistency(&q.expr, metrics, ctx);
                    }
                }
            }
            _ => {}
        }
    }
}
