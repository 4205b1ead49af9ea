//! `optimizer KIND { ... }` and `design`: kinds, options, ranges and defaults.

use super::*;

/// The largest `batch`: each round conditions the model q times and runs q evaluators.
pub(super) const MAX_BATCH: u64 = 1024;

impl Cx {
    /// The `optimizer` (with `design`); a plan without one gets a zero-trial random search.
    pub(super) fn optimizer_of(&mut self, s: &Slots) -> Option<OptimizerSpec> {
        let mut opt = match s.optimizer.map(|st| &st.kind) {
            Some(K::Optimizer { kind, settings }) => self.optimizer(kind, settings),
            _ => None,
        };
        if let (Some(st), Some(o)) = (s.design, opt.as_mut()) {
            if let K::Design(id) = &st.kind {
                if let Some(d) = self.choice(id, "design", InitialDesign::KEYWORDS) {
                    o.design = d;
                }
            }
        }
        if opt.is_none() && s.optimizer.is_none() && s.plan.is_some() {
            opt = Some(OptimizerSpec {
                kind: OptimizerKind::Random,
                init: 0,
                iterations: 0,
                ..OptimizerSpec::defaults(OptimizerKind::Random)
            });
        }
        opt
    }

    /// After overrides: the objective count, context and budget fit the optimizer.
    pub(super) fn optimizer_fit(&mut self, s: &Slots, opt: Option<&OptimizerSpec>) {
        let (Some(o), Some(span)) = (opt, s.optimizer.map(|st| st.span)) else {
            return;
        };
        let n = s.objectives.len();
        let name = o.kind.keyword();
        let bad = match o.kind {
            OptimizerKind::Parego => (n < 2).then_some("2 or more"),
            OptimizerKind::Ehvi => (!(2..=3).contains(&n)).then_some("2 or 3"),
            _ => (n != 1 && (n > 1 || !self.suppress_missing)).then_some("exactly 1"),
        };
        let objective_failed = s.failed("maximize") || s.failed("minimize");
        if let Some(expected) = bad.filter(|_| !objective_failed) {
            if n > 0 || !self.suppress_missing {
                self.err(Error::ObjectiveCount {
                    optimizer: name.into(),
                    expected,
                    found: n,
                    span: span.miette(),
                    help: if matches!(o.kind, OptimizerKind::Parego | OptimizerKind::Ehvi) {
                        "add another `maximize`/`minimize` line, or use bo".into()
                    } else {
                        "for several objectives use `optimizer parego { ... }`".into()
                    },
                });
            }
        }
        if o.kind == OptimizerKind::Cbo && s.context.is_none() && !s.failed("context") {
            self.err(Error::CboWithoutContext {
                span: span.miette(),
            });
        }
        if o.kind != OptimizerKind::Cbo {
            if let Some(c) = s.context {
                self.err(Error::ContextWithoutCbo {
                    optimizer: name.into(),
                    span: c.keyword.miette(),
                });
            }
        }
        self.batch_fit(s, o, span);
        if o.trials() == 0 && s.plan.is_none() {
            self.err(Error::OutOfRange {
                what: "the trial budget (init + iterations)".into(),
                value: "0".into(),
                range: "at least 1".into(),
                span: span.miette(),
            });
        }
    }

    /// A batch of q splits the iterations into rounds of q proposals: more than `iterations`
    /// (random search: its trials) would never fill one.
    fn batch_fit(&mut self, s: &Slots, o: &OptimizerSpec, optimizer_span: ast::Span) {
        let rounds_of = if o.kind == OptimizerKind::Random {
            o.trials()
        } else {
            o.iterations
        };
        if o.batch <= 1 || o.batch <= rounds_of {
            return;
        }
        // The `batch = q` value when the file sets it, else the optimizer (a `--set`).
        let span = match s.optimizer.map(|st| &st.kind) {
            Some(K::Optimizer { settings, .. }) => settings
                .iter()
                .find(|st| st.key.name == "batch")
                .map_or(optimizer_span, |st| st.value.span()),
            _ => optimizer_span,
        };
        self.err(Error::Conflict {
            what: format!(
                "batch = {} is larger than the {} iterations it splits into rounds",
                o.batch, rounds_of
            ),
            span: span.miette(),
            label: format!("{} points per round", o.batch),
            help: Some(format!(
                "use batch = {} or less, or raise `iterations` to at least {}",
                rounds_of.max(1),
                o.batch
            )),
        });
    }

    pub(super) fn optimizer(
        &mut self,
        kind: &ast::Ident,
        settings: &[ast::Setting],
    ) -> Option<OptimizerSpec> {
        let k = self.choice(kind, "optimizer", OptimizerKind::KEYWORDS)?;
        let mut spec = OptimizerSpec::defaults(k);
        let mut seen: BTreeMap<String, ast::Span> = BTreeMap::new();
        for s in settings {
            if !self.first_occurrence(&mut seen, "optimizer option", &s.key) {
                continue;
            }
            self.optimizer_option(&mut spec, &s.key, &s.value);
        }
        Some(spec)
    }

    pub(super) fn optimizer_option(
        &mut self,
        spec: &mut OptimizerSpec,
        key: &ast::Ident,
        value: &ast::Value,
    ) {
        if self.option_applies(spec.kind, key) {
            self.set_optimizer_option(spec, key, value);
        }
    }

    /// Whether `key` is an option of the optimizer `kind`; reports it when it is unknown or
    /// belongs to another optimizer.
    fn option_applies(&mut self, kind: OptimizerKind, key: &ast::Ident) -> bool {
        const OPTIONS: [&str; 10] = [
            "init",
            "iterations",
            "batch",
            "acquisition",
            "kernel",
            "design",
            "beta",
            "candidates",
            "rho",
            "model",
        ];
        let applicable = match key.name.as_str() {
            "iterations" | "batch" => true,
            "init" | "acquisition" | "kernel" | "design" | "beta" | "candidates" => {
                kind != OptimizerKind::Random
            }
            "rho" | "model" => kind == OptimizerKind::Parego,
            _ => {
                self.err(Error::UnknownName {
                    what: "optimizer option",
                    name: key.name.clone(),
                    span: key.span.miette(),
                    help: did_you_mean(&key.name, OPTIONS)
                        .or_else(|| Some(format!("options: {}", OPTIONS.join(", ")))),
                });
                return false;
            }
        };
        if !applicable {
            self.err(Error::OptionNotApplicable {
                name: key.name.clone(),
                optimizer: kind.keyword().into(),
                span: key.span.miette(),
                help: Some(match key.name.as_str() {
                    "rho" => "rho is ParEGO's scalarisation weight".into(),
                    "model" => "model chooses what ParEGO's GPs model".into(),
                    _ => "random search takes only `iterations` and `batch`".into(),
                }),
            });
        }
        applicable
    }

    /// Checks an applicable option's value and sets it.
    fn set_optimizer_option(
        &mut self,
        spec: &mut OptimizerSpec,
        key: &ast::Ident,
        value: &ast::Value,
    ) {
        let what = format!("optimizer option '{}'", key.name);
        match key.name.as_str() {
            "init" | "iterations" | "candidates" | "batch" => {
                let Some(q) = self.quantity_value(value, &what) else {
                    return;
                };
                let (lo, hi) = match key.name.as_str() {
                    "init" => (0, 100_000),
                    "iterations" => (0, 1_000_000),
                    "batch" => (1, MAX_BATCH),
                    _ => (1, 10_000_000),
                };
                if let Some(v) = self.integer(q, &what, lo, hi) {
                    match key.name.as_str() {
                        "init" => spec.init = v as usize,
                        "iterations" => spec.iterations = v as usize,
                        "batch" => spec.batch = v as usize,
                        _ => spec.candidates = v as usize,
                    }
                }
            }
            "beta" | "rho" => {
                let Some(q) = self.quantity_value(value, &what) else {
                    return;
                };
                let hi = if key.name == "beta" { 100.0 } else { 1.0 };
                if let Some(v) = self.number_in(q, &what, 0.0, hi, true) {
                    if key.name == "beta" {
                        spec.beta = v;
                    } else {
                        spec.rho = v;
                    }
                }
            }
            "acquisition" => {
                if let Some(a) =
                    self.keyword_value(value, &what, &key.name, AcquisitionKind::KEYWORDS)
                {
                    spec.acquisition = a;
                }
            }
            "kernel" => {
                if let Some(k) = self.keyword_value(value, &what, &key.name, KernelKind::KEYWORDS) {
                    spec.kernel = k;
                }
            }
            "model" => {
                if let Some(m) = self.keyword_value(value, &what, &key.name, ParegoModel::KEYWORDS)
                {
                    spec.model = m;
                }
            }
            _ => {
                if let Some(d) =
                    self.keyword_value(value, &what, &key.name, InitialDesign::KEYWORDS)
                {
                    spec.design = d;
                }
            }
        }
    }

    /// An option whose value is one of `table`'s keywords (named like the option).
    fn keyword_value<T: Copy>(
        &mut self,
        value: &ast::Value,
        what: &str,
        option: &str,
        table: &[(&str, T)],
    ) -> Option<T> {
        let id = self.name_value(value, what)?;
        self.choice(&id, option, table)
    }
}
