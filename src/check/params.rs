//! `param` statements: names the evaluator accepts, ranges and units, benchmark parameter
//! lists.

use super::*;

impl Cx {
    /// The `param` statements, checked against the evaluator; also the name → span map of
    /// every declared name (duplicates and unknown names included, for later clash checks).
    pub(super) fn params(
        &mut self,
        e: &ast::ExperimentAst,
        s: &Slots,
        eval_kind: EvalKind,
        free: Option<&FreePhases>,
    ) -> (Vec<Param>, BTreeMap<String, ast::Span>) {
        let mut out: Vec<Param> = Vec::new();
        let mut spans: BTreeMap<String, ast::Span> = BTreeMap::new();
        for st in &s.params {
            let K::Param { name, range } = &st.kind else {
                continue;
            };
            if !self.first_occurrence(&mut spans, "parameter", name) {
                continue;
            }
            out.extend(self.param(name, range, eval_kind, free));
        }
        if eval_kind == EvalKind::Hexapod && spans.contains_key("amp") {
            for side in ["amp_l", "amp_r"] {
                if let Some(span) = spans.get(side) {
                    let span = *span;
                    self.err(Error::Conflict {
                        what: format!("'amp' sets both sides; '{side}' cannot be a parameter too"),
                        span: span.miette(),
                        label: "also set by 'amp'".into(),
                        help: Some("use either amp, or amp_l and amp_r".into()),
                    });
                }
            }
        }
        if let Some((names, span)) = free {
            for n in names {
                if !spans.contains_key(n) && !self.suppress_missing {
                    self.err(Error::MissingPhaseParam {
                        name: n.clone(),
                        span: span.miette(),
                    });
                }
            }
        }
        if let EvalKind::Benchmark(b) = eval_kind {
            self.benchmark_params(b, &out, &s.params, e);
        }
        (out, spans)
    }

    /// One `param NAME in [lo, hi]`.
    fn param(
        &mut self,
        name: &ast::Ident,
        range: &ast::RangeAst,
        eval_kind: EvalKind,
        free: Option<&FreePhases>,
    ) -> Option<Param> {
        let (want, default) = match eval_kind {
            EvalKind::Hexapod => self.hexapod_param(name, free)?,
            _ => (None, Unit::None),
        };
        let what = format!("parameter '{}'", name.name);
        let (lo, hi, unit) = self.range(range, &what, want, default)?;
        if eval_kind == EvalKind::Hexapod && name.name.starts_with("amp") && (lo < 0.0 || hi > 1.0)
        {
            self.err(Error::OutOfRange {
                what: format!("the range of '{}'", name.name),
                value: format!("[{}, {}]", fmt_num(lo), fmt_num(hi)),
                range: "[0, 1] (a fraction of the legs' travel)".into(),
                span: range.span.miette(),
            });
        }
        Some(Param {
            name: name.name.clone(),
            lo,
            hi,
            unit,
        })
    }

    /// A hexapod parameter's dimension and default unit; `None` (reported) when unknown.
    fn hexapod_param(
        &mut self,
        name: &ast::Ident,
        free: Option<&FreePhases>,
    ) -> Option<(Option<Dim>, Unit)> {
        if let Some((_, d, u)) = HEXAPOD_PARAMS.iter().find(|(n, _, _)| *n == name.name) {
            return Some((Some(*d), *u));
        }
        if free.is_some_and(|(names, _)| names.contains(&name.name)) {
            return Some((Some(Dim::Angle), Unit::Rad));
        }
        let mut known: Vec<&str> = HEXAPOD_PARAMS.iter().map(|(n, _, _)| *n).collect();
        if let Some((names, _)) = free {
            known.extend(names.iter().map(String::as_str));
        }
        let help = did_you_mean(&name.name, known.iter().copied()).or_else(|| {
            Some(if FREE_PHASE_PARAMS.contains(&name.name.as_str()) {
                "per-leg phases are parameters only with `gait free`".to_string()
            } else {
                format!("the hexapod's parameters: {}", known.join(", "))
            })
        });
        self.err(Error::UnknownName {
            what: "parameter",
            name: name.name.clone(),
            span: name.span.miette(),
            help,
        });
        None
    }

    pub(super) fn benchmark_params(
        &mut self,
        b: Benchmark,
        params: &[Param],
        stmts: &[&ast::Statement],
        e: &ast::ExperimentAst,
    ) {
        let names: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
        let (expected, ok) = match b {
            Benchmark::Branin => ("x1, x2".to_string(), names == ["x1", "x2"]),
            Benchmark::Hartmann6 => (
                "x1 .. x6".to_string(),
                names == ["x1", "x2", "x3", "x4", "x5", "x6"],
            ),
            Benchmark::Hartmann3 => ("x1, x2, x3".to_string(), names == ["x1", "x2", "x3"]),
            Benchmark::BraninCurrin => ("x1, x2".to_string(), names == ["x1", "x2"]),
            _ => {
                let min = if b == Benchmark::Dtlz2 { 3 } else { 2 };
                (
                    format!("x1 .. xn, n >= {min}, in order"),
                    names.len() >= min
                        && names
                            .iter()
                            .enumerate()
                            .all(|(i, n)| *n == format!("x{}", i + 1)),
                )
            }
        };
        if !ok && names.len() == stmts.len() {
            let span = stmts.first().map_or(e.name.span, |s| s.span);
            self.err(Error::BenchmarkParams {
                benchmark: b.keyword().to_string(),
                expected,
                found: if names.is_empty() {
                    "none".into()
                } else {
                    names.join(", ")
                },
                span: span.miette(),
            });
        }
    }
}
