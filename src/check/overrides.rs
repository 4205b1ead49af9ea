//! `--set key=value` overrides: parsing against their own source, and applying them after
//! the statements.

use super::*;

/// A `--set key=value` override, parsed against its own source so errors point into it.
#[derive(Debug, Clone)]
pub struct Override {
    pub source: Arc<SourceFile>,
    pub key: String,
    pub key_span: ast::Span,
    pub value: ast::Value,
}

/// Keys `--set` accepts.
pub const OVERRIDE_KEYS: [&str; 20] = [
    "repeat",
    "seed",
    "trial",
    "timeout",
    "on_failure",
    "design",
    "optimizer.init",
    "optimizer.iterations",
    "optimizer.acquisition",
    "optimizer.kernel",
    "optimizer.design",
    "optimizer.beta",
    "optimizer.candidates",
    "optimizer.rho",
    "optimizer.batch",
    "optimizer.model",
    "plan.steps",
    "plan.candidates",
    "plan.risk",
    "plan.refine",
];
pub(super) const PLAN_GRID_KEY: &str = "plan.grid";

/// Parses the `index`-th (1-based) `--set` argument `key=value`.
pub fn parse_override(index: usize, arg: &str) -> Result<Override, Diagnostics> {
    let source = SourceFile::new(format!("--set #{index}"), arg);
    let fail = |error: Error| Diagnostics::one(Some(source.clone()), error);
    let Some(eq) = arg.find('=') else {
        return Err(fail(Error::BadSet {
            message: "expected key=value".into(),
            span: crate::diag::span(0, arg.len()),
            label: "no '=' here".into(),
            help: Some("e.g. --set repeat=3 or --set optimizer.iterations=10".into()),
        }));
    };
    let key = arg[..eq].trim();
    let key_start = arg[..eq].find(key).unwrap_or(0);
    let key_span = ast::Span::new(key_start, key_start + key.len());
    if !OVERRIDE_KEYS.contains(&key) && key != PLAN_GRID_KEY {
        return Err(fail(Error::BadSet {
            message: format!("unknown key '{key}'"),
            span: key_span.miette(),
            label: "not a settable key".into(),
            help: did_you_mean(key, OVERRIDE_KEYS.iter().copied().chain([PLAN_GRID_KEY])).or_else(
                || {
                    Some(format!(
                        "keys: {}, {PLAN_GRID_KEY}",
                        OVERRIDE_KEYS.join(", ")
                    ))
                },
            ),
        }));
    }
    if arg[eq + 1..].trim().is_empty() {
        return Err(fail(Error::BadSet {
            message: format!("no value for '{key}'"),
            span: crate::diag::span(eq, eq + 1),
            label: "value missing after '='".into(),
            help: None,
        }));
    }
    let value = syntax::parse_value(&source, eq + 1).map_err(fail)?;
    Ok(Override {
        source,
        key: key.to_string(),
        key_span,
        value,
    })
}

impl Cx {
    /// Reports each `--set` that no experiment of the file took (`plan.…` in a file without
    /// a plan, `optimizer.…` or `design` in one whose experiments run no optimizer), so a
    /// setting never vanishes silently.
    pub(super) fn unapplied_overrides(&mut self, overrides: &[Override]) {
        for (ov, applied) in overrides.iter().zip(self.applied.clone()) {
            if applied {
                continue;
            }
            let (label, help) = if ov.key.starts_with("plan.") {
                (
                    "no experiment in this file has a `plan { … }`",
                    "`plan.…` keys set a maze experiment's plan; drop this --set, or run the maze's file",
                )
            } else {
                (
                    "no experiment in this file runs an optimizer",
                    "`optimizer.…` and `design` set an experiment's optimizer; drop this --set",
                )
            };
            let saved = std::mem::replace(&mut self.src, ov.source.clone());
            self.err(Error::BadSet {
                message: format!("'{}' applies to no experiment of the file", ov.key),
                span: ov.key_span.miette(),
                label: label.into(),
                help: Some(help.into()),
            });
            self.src = saved;
        }
    }

    /// Applies one `--set`, its errors pointing into the override's own source.
    pub(super) fn apply_override(
        &mut self,
        ov: &Override,
        opt: &mut Option<OptimizerSpec>,
        plan: &mut Option<MazePlan>,
        run: &mut RunSettings,
    ) {
        let saved = std::mem::replace(&mut self.src, ov.source.clone());
        self.apply_override_value(ov, opt, plan, run);
        self.src = saved;
    }

    fn apply_override_value(
        &mut self,
        ov: &Override,
        opt: &mut Option<OptimizerSpec>,
        plan: &mut Option<MazePlan>,
        run: &mut RunSettings,
    ) {
        let key = ast::Ident {
            name: ov.key.rsplit('.').next().unwrap_or(&ov.key).to_string(),
            span: ov.key_span,
        };
        let v = &ov.value;
        match ov.key.as_str() {
            "repeat" => {
                if let Some(q) = self.quantity_value(v, "repeat") {
                    if let Some(n) = self.integer(q, "repeat", 1, 100_000) {
                        run.repeat = n as usize;
                    }
                }
            }
            "seed" => {
                if let Some(q) = self.quantity_value(v, "seed") {
                    if let Some(n) = self.integer(q, "seed", 0, u64::MAX) {
                        run.seed = n;
                    }
                }
            }
            "trial" => {
                if let Some(q) = self.quantity_value(v, "the trial length") {
                    if let Some(s) = self.seconds(q, "the trial length", 3600.0) {
                        run.trial_seconds = s;
                    }
                }
            }
            "timeout" => {
                if let Some(q) = self.quantity_value(v, "the timeout") {
                    if let Some(s) = self.seconds(q, "the timeout", 86_400.0) {
                        run.timeout_seconds = s;
                    }
                }
            }
            "on_failure" => {
                if let Some(id) = self.name_value(v, "on_failure") {
                    if let Some(f) = self.choice(&id, "on_failure", FailurePolicy::KEYWORDS) {
                        run.on_failure = f;
                    }
                }
            }
            k if k == "design" || k.starts_with("optimizer.") => {
                if let Some(o) = opt.as_mut() {
                    self.optimizer_option(o, &key, v);
                }
            }
            k if k.starts_with("plan.") => {
                if let Some(p) = plan.as_mut() {
                    self.plan_option(p, &key, v);
                }
            }
            _ => {}
        }
    }
}
