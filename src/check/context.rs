//! `context` statements: dimensions, training and test points (lists, grids, polar).

use super::*;

/// An experiment's context as later statement families see it.
pub(super) struct Contexts<'a> {
    /// The checked context, `None` when absent or in error.
    pub spec: Option<ContextSpec>,
    pub ast: Option<&'a ast::ContextAst>,
    /// The checked dimensions (empty when absent or in error).
    pub dims: Vec<ContextDim>,
    /// Every name declared as a context, even when the context had errors.
    pub names: Vec<String>,
}

impl Cx {
    /// The `context` statement, with the names later statements may use.
    pub(super) fn contexts<'a>(
        &mut self,
        s: &Slots<'a>,
        eval_kind: EvalKind,
        param_spans: &BTreeMap<String, ast::Span>,
    ) -> Contexts<'a> {
        let ast = match s.context.map(|st| &st.kind) {
            Some(K::Context(c)) => Some(c),
            _ => None,
        };
        let spec = ast.and_then(|c| self.context(c, eval_kind));
        let dims: Vec<ContextDim> = spec.as_ref().map(|c| c.dims.clone()).unwrap_or_default();
        // Names declared as contexts, even when the context itself had errors (no follow-ons).
        let mut names: Vec<String> = ast
            .map(|c| c.dims.iter().map(|(n, _)| n.name.clone()).collect())
            .unwrap_or_default();
        if s.failed("context") {
            names.extend(HEXAPOD_CONTEXTS.iter().map(|(n, _, _)| n.to_string()));
        }
        for d in &dims {
            if param_spans.contains_key(&d.name) {
                if let Some(c) = ast {
                    self.err(Error::NameClash {
                        name: d.name.clone(),
                        first_kind: "parameter",
                        second_kind: "context",
                        span: c.name.span.miette(),
                    });
                }
            }
        }
        Contexts {
            spec,
            ast,
            dims,
            names,
        }
    }

    pub(super) fn context(&mut self, c: &ast::ContextAst, eval: EvalKind) -> Option<ContextSpec> {
        let mut dims = Vec::new();
        let mut ok = true;
        let mut seen: BTreeMap<String, ast::Span> = BTreeMap::new();
        for (name, range) in &c.dims {
            if !self.first_occurrence(&mut seen, "context dimension", name) {
                ok = false;
                continue;
            }
            let (want, default) = if eval == EvalKind::Hexapod {
                match HEXAPOD_CONTEXTS.iter().find(|(n, _, _)| *n == name.name) {
                    Some((_, d, u)) => (Some(*d), *u),
                    None => {
                        let known: Vec<&str> =
                            HEXAPOD_CONTEXTS.iter().map(|(n, _, _)| *n).collect();
                        self.err(Error::UnknownName {
                            what: "context",
                            name: name.name.clone(),
                            span: name.span.miette(),
                            help: did_you_mean(&name.name, known.iter().copied()).or_else(|| {
                                Some("the hexapod's contexts: slope, and target_x/target_y as `context target (target_x in [..], target_y in [..])`".to_string())
                            }),
                        });
                        ok = false;
                        continue;
                    }
                }
            } else {
                (None, Unit::None)
            };
            match self.range(range, &format!("context '{}'", name.name), want, default) {
                Some((lo, hi, unit)) => dims.push(ContextDim {
                    name: name.name.clone(),
                    lo,
                    hi,
                    unit,
                }),
                None => ok = false,
            }
        }
        if !ok {
            return None;
        }
        let train = match &c.train {
            Some(v) => self.context_values(v, &dims, "a training context")?,
            None => {
                self.err(Error::Missing {
                    experiment: c.name.name.clone(),
                    what: "training values",
                    span: c.name.span.miette(),
                    help: "add `train [...]` after the range: cBO trains at those contexts".into(),
                });
                return None;
            }
        };
        let test = match &c.test {
            Some(v) => self.context_values(v, &dims, "a test context")?,
            None => Vec::new(),
        };
        Some(ContextSpec { dims, train, test })
    }

    /// One point (`12 deg`, `(40 mm, 0 mm)`, `polar(4 cm, 10 deg)`) in the dims' units.
    pub(super) fn context_point(
        &mut self,
        v: &ast::ItemValue,
        dims: &[ContextDim],
        what: &str,
    ) -> Option<Vec<Vec<f64>>> {
        match v {
            ast::ItemValue::Point(p) => {
                if p.coords.len() != dims.len() {
                    self.err(Error::WrongCount {
                        what: what.to_string(),
                        expected: format!("{} coordinate(s)", dims.len()),
                        found: p.coords.len(),
                        span: p.span.miette(),
                    });
                    return None;
                }
                let mut out = Vec::new();
                for (q, d) in p.coords.iter().zip(dims) {
                    out.push(self.quantity_as(q, &format!("context '{}'", d.name), d.unit));
                }
                let out: Option<Vec<f64>> = out.into_iter().collect();
                Some(vec![out?])
            }
            ast::ItemValue::Quantity(q) => {
                if let (ast::ExprKind::Call(f, args), None) = (&q.expr.kind, &q.unit) {
                    if f.name == "polar" {
                        return self.polar(f, args, dims, q.span);
                    }
                }
                if dims.len() != 1 {
                    self.err(Error::WrongCount {
                        what: what.to_string(),
                        expected: format!(
                            "{} coordinates, e.g. (40 mm, 0 mm) or polar(4 cm, 0 deg)",
                            dims.len()
                        ),
                        found: 1,
                        span: q.span.miette(),
                    });
                    return None;
                }
                let d = &dims[0];
                Some(vec![vec![self.quantity_as(
                    q,
                    &format!("context '{}'", d.name),
                    d.unit,
                )?]])
            }
        }
    }

    /// `polar(r, angle)` or `polar(r, a .. b, n)`: points at radius r, angles from +x.
    pub(super) fn polar(
        &mut self,
        f: &ast::Ident,
        args: &[ast::Arg],
        dims: &[ContextDim],
        span: ast::Span,
    ) -> Option<Vec<Vec<f64>>> {
        if dims.len() != 2 {
            self.err(Error::WrongCount {
                what: "polar()".into(),
                expected: "a 2-D context".into(),
                found: dims.len(),
                span: f.span.miette(),
            });
            return None;
        }
        let bad = |cx: &mut Cx, n: usize| {
            cx.err(Error::WrongCount {
                what: "polar()".into(),
                expected: "(radius, angle) or (radius, from .. to, count)".into(),
                found: n,
                span: span.miette(),
            });
        };
        let (r, angles) = match args {
            [ast::Arg::Quantity(r), ast::Arg::Quantity(a)] => {
                let rv = self.quantity_as(r, "the radius", Unit::Millimetre);
                let av = self.quantity_as(a, "the angle", Unit::Rad);
                (rv?, vec![av?])
            }
            [ast::Arg::Quantity(r), ast::Arg::Interval(iv), ast::Arg::Quantity(n)]
                if iv.step.is_none() =>
            {
                let rv = self.quantity_as(r, "the radius", Unit::Millimetre);
                let lo = self.quantity_as(&iv.lo, "the angle", Unit::Rad);
                let hi = self.quantity_as(&iv.hi, "the angle", Unit::Rad);
                let n = self.integer(n, "the number of points", 1, 10_000);
                let (rv, lo, hi, n) = (rv?, lo?, hi?, n? as usize);
                let angles = if n == 1 {
                    vec![lo]
                } else {
                    (0..n)
                        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                        .collect()
                };
                (rv, angles)
            }
            _ => {
                bad(self, args.len());
                return None;
            }
        };
        Some(
            angles
                .into_iter()
                .map(|a| {
                    vec![
                        r * a.cos() / dims[0].unit.scale(),
                        r * a.sin() / dims[1].unit.scale(),
                    ]
                })
                .collect(),
        )
    }

    pub(super) fn context_values(
        &mut self,
        v: &ast::Values,
        dims: &[ContextDim],
        what: &str,
    ) -> Option<Vec<Vec<f64>>> {
        let points: Vec<(Vec<f64>, ast::Span)> = match v {
            ast::Values::List(items, _) => self.context_list(items, dims, what)?,
            ast::Values::One(q) => self
                .context_point(&ast::ItemValue::Quantity(q.clone()), dims, what)?
                .into_iter()
                .map(|p| (p, q.span))
                .collect(),
            ast::Values::Interval(iv) => self.context_interval(iv, dims, what)?,
        };
        let mut ok = self.points_in_range(&points, dims, what);
        if points.is_empty() {
            self.err(Error::WrongCount {
                what: what.to_string(),
                expected: "at least one value".into(),
                found: 0,
                span: match v {
                    ast::Values::List(_, s) => *s,
                    ast::Values::One(q) => q.span,
                    ast::Values::Interval(i) => i.span,
                }
                .miette(),
            });
            ok = false;
        }
        ok.then(|| points.into_iter().map(|(p, _)| p).collect())
    }

    /// `[p, q, ...]`: every item's points, each with the item's span.
    fn context_list(
        &mut self,
        items: &[ast::ItemValue],
        dims: &[ContextDim],
        what: &str,
    ) -> Option<Vec<(Vec<f64>, ast::Span)>> {
        let mut out = Vec::new();
        let mut ok = true;
        for it in items {
            match self.context_point(it, dims, what) {
                Some(ps) => out.extend(ps.into_iter().map(|p| (p, it.span()))),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// `lo .. hi step s` over a 1-D context: at most 100,000 points.
    fn context_interval(
        &mut self,
        iv: &ast::Interval,
        dims: &[ContextDim],
        what: &str,
    ) -> Option<Vec<(Vec<f64>, ast::Span)>> {
        let [d] = dims else {
            self.err(Error::WrongCount {
                what: "an interval of contexts".into(),
                expected: "a 1-D context".into(),
                found: dims.len(),
                span: iv.span.miette(),
            });
            return None;
        };
        let lo = self.quantity_as(&iv.lo, what, d.unit);
        let hi = self.quantity_as(&iv.hi, what, d.unit);
        let Some(step_q) = &iv.step else {
            self.err(Error::WrongKind {
                what: "an interval of contexts".into(),
                expected: "a step (`lo .. hi step s`)".into(),
                found: "no step".into(),
                span: iv.span.miette(),
            });
            return None;
        };
        let step = self.quantity_as(step_q, what, d.unit);
        let (lo, hi, step) = (lo?, hi?, step?);
        if step <= 0.0 {
            self.err(Error::OutOfRange {
                what: "the step of a context sweep".into(),
                value: fmt_q(step, d.unit),
                range: "(0, ∞): a positive step".into(),
                span: step_q.span.miette(),
            });
            return None;
        }
        if lo > hi {
            self.err(Error::EmptyRange {
                lo: fmt_q(lo, d.unit),
                hi: fmt_q(hi, d.unit),
                span: iv.span.miette(),
            });
            return None;
        }
        let n = ((hi - lo) / step + 1e-9).floor() + 1.0;
        if n > 100_000.0 {
            self.err(Error::OutOfRange {
                what: "the number of contexts".into(),
                value: fmt_num(n),
                range: "at most 100000".into(),
                span: iv.span.miette(),
            });
            return None;
        }
        Some(
            (0..n as usize)
                .map(|i| (vec![lo + step * i as f64], iv.span))
                .collect(),
        )
    }

    /// Every coordinate inside its dimension's range (each one outside is an error).
    fn points_in_range(
        &mut self,
        points: &[(Vec<f64>, ast::Span)],
        dims: &[ContextDim],
        what: &str,
    ) -> bool {
        let mut ok = true;
        for (p, span) in points {
            for (v, d) in p.iter().zip(dims) {
                if outside(d, *v) {
                    self.err(Error::OutOfRange {
                        what: format!("{what} for '{}'", d.name),
                        value: fmt_q(*v, d.unit),
                        range: format!("[{}, {}]", fmt_q(d.lo, d.unit), fmt_q(d.hi, d.unit)),
                        span: span.miette(),
                    });
                    ok = false;
                }
            }
        }
        ok
    }
}

/// `x` outside the dimension's range by more than a relative 1e-9 of its width.
pub(super) fn outside(d: &ContextDim, x: f64) -> bool {
    let tol = 1e-9 * (d.hi - d.lo).abs().max(1.0);
    x < d.lo - tol || x > d.hi + tol
}
