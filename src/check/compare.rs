//! `compare OPT at POINT`: baseline runs at fixed context points.

use super::*;

impl Cx {
    /// The `compare` statements.
    pub(super) fn compares(&mut self, s: &Slots, ctx: &Contexts) -> Vec<Compare> {
        let mut out: Vec<Compare> = Vec::new();
        let mut first_at: Vec<ast::Span> = Vec::new();
        for st in &s.compares {
            let K::Compare { optimizer: o, at } = &st.kind else {
                continue;
            };
            let Some(c) = self.compare(o, at, ctx.ast, ctx.spec.as_ref(), st) else {
                continue;
            };
            // The same baseline at the same point twice would run (and log) every trial twice
            // under one study name.
            if let Some(i) = out.iter().position(|x| *x == c) {
                self.err(Error::Duplicate {
                    what: "comparison",
                    name: format!("{} at this point", o.name),
                    span: st.span.miette(),
                    first: first_at[i].miette(),
                });
                continue;
            }
            first_at.push(st.span);
            out.push(c);
        }
        out
    }

    pub(super) fn compare(
        &mut self,
        o: &ast::Ident,
        at: &[(ast::Ident, ast::ItemValue)],
        ctx_ast: Option<&ast::ContextAst>,
        ctx: Option<&ContextSpec>,
        st: &ast::Statement,
    ) -> Option<Compare> {
        let kind = self.choice(o, "compare", COMPARE_BASELINES)?;
        let (Some(c_ast), Some(ctx)) = (ctx_ast, ctx) else {
            if ctx_ast.is_none() {
                self.err(Error::Conflict {
                    what: "compare needs a context to fix".into(),
                    span: st.keyword.miette(),
                    label: "no context in this experiment".into(),
                    help: Some(
                        "compare runs a baseline at one context point of a cbo experiment".into(),
                    ),
                });
            }
            return None;
        };
        let values = self.compare_values(at, c_ast, ctx)?;
        let at = self.compare_point(&values, at.len(), ctx, st)?;
        Some(Compare {
            optimizer: kind,
            at,
        })
    }

    /// The `at` assignments, per context dimension (`None`: not given): by dimension name, or
    /// a whole point under a grouped context's name.
    fn compare_values(
        &mut self,
        at: &[(ast::Ident, ast::ItemValue)],
        c_ast: &ast::ContextAst,
        ctx: &ContextSpec,
    ) -> Option<Vec<Option<f64>>> {
        let mut values: Vec<Option<f64>> = vec![None; ctx.dims.len()];
        let mut ok = true;
        let mut seen: BTreeMap<String, ast::Span> = BTreeMap::new();
        for (name, v) in at {
            if !self.first_occurrence(&mut seen, "comparison context", name) {
                ok = false;
                continue;
            }
            if c_ast.grouped && name.name == c_ast.name.name {
                match self.context_point(v, &ctx.dims, "a comparison context") {
                    Some(ps) if ps.len() == 1 => {
                        for (slot, x) in values.iter_mut().zip(&ps[0]) {
                            *slot = Some(*x);
                        }
                    }
                    Some(ps) => {
                        self.err(Error::WrongCount {
                            what: "a comparison context".into(),
                            expected: "one point".into(),
                            found: ps.len(),
                            span: v.span().miette(),
                        });
                        ok = false;
                    }
                    None => ok = false,
                }
            } else if let Some(i) = ctx.dims.iter().position(|d| d.name == name.name) {
                let d = ctx.dims[i].clone();
                match self.context_point(v, std::slice::from_ref(&d), "a comparison context") {
                    Some(ps) if ps.len() == 1 => values[i] = Some(ps[0][0]),
                    _ => ok = false,
                }
            } else {
                let mut cands: Vec<&str> = ctx.dims.iter().map(|d| d.name.as_str()).collect();
                if c_ast.grouped {
                    cands.push(&c_ast.name.name);
                }
                self.err(Error::UnknownName {
                    what: "context",
                    name: name.name.clone(),
                    span: name.span.miette(),
                    help: did_you_mean(&name.name, cands.iter().copied()),
                });
                ok = false;
            }
        }
        ok.then_some(values)
    }

    /// The comparison point: a value for every dimension, each inside its range.
    fn compare_point(
        &mut self,
        values: &[Option<f64>],
        given: usize,
        ctx: &ContextSpec,
        st: &ast::Statement,
    ) -> Option<Vec<f64>> {
        let mut out = Vec::new();
        for (v, d) in values.iter().zip(&ctx.dims) {
            let Some(x) = *v else {
                self.err(Error::WrongCount {
                    what: "compare".into(),
                    expected: format!(
                        "a value for every context dimension ({})",
                        ctx.dims
                            .iter()
                            .map(|d| d.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    found: given,
                    span: st.span.miette(),
                });
                return None;
            };
            if context::outside(d, x) {
                self.err(Error::OutOfRange {
                    what: format!("the comparison context for '{}'", d.name),
                    value: fmt_q(x, d.unit),
                    range: format!("[{}, {}]", fmt_q(d.lo, d.unit), fmt_q(d.hi, d.unit)),
                    span: st.span.miette(),
                });
                return None;
            }
            out.push(x);
        }
        Some(out)
    }
}
