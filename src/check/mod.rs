//! Check: spanned [`Ast`] → validated [`Spec`]. Resolves names (gaits, metrics, parameters,
//! contexts, options), converts units, validates ranges, counts and combinations, applies
//! `--set` overrides, and collects every error it finds.
//!
//! Conventions the checker enforces (see README "Language tour"):
//! - a value without a unit takes its name's natural unit: `freq` rad/s, `phase` and gait
//!   phases rad, `slope` deg, `target_x`/`target_y` and maze coordinates mm, times s;
//! - parameters, contexts and objectives see values in their declared (display) unit; an
//!   objective may not add or subtract two names whose units differ (`dx - target_x` needs the
//!   target in mm, the metrics' unit).

mod budget;
mod compare;
mod constraints;
mod context;
mod evaluator;
mod figures;
mod gait;
mod maze_plan;
mod objectives;
mod optimizer;
mod overrides;
mod params;
mod reuse;
mod robot;
mod slots;
pub mod units;
mod values;

use budget::RunSettings;
use context::Contexts;
use evaluator::EvalKind;
use gait::FreePhases;
pub use objectives::expr_text;
pub use overrides::{parse_override, Override, OVERRIDE_KEYS};
pub use reuse::{check_reuse, DataSource};
use slots::Slots;
use values::{fmt_num, fmt_q, value_kind};

use crate::diag::{did_you_mean, Diagnostics, Error, SourceFile};
use crate::spec::{self, *};
use crate::syntax::{self, ast, Ast, Item, StatementKind as K};
use std::collections::BTreeMap;
use std::sync::Arc;
use units::*;

/// Checks a parsed file, applying overrides to every experiment.
pub fn check(ast: &Ast, overrides: &[Override]) -> Result<Spec, Diagnostics> {
    check_recovering(ast, overrides, false).map_err(Diagnostics::dedup)
}

/// [`check`] after a recovering parse: with `syntax_failed`, "the file has no experiment" is
/// not reported (the syntax errors say why). Errors are not deduplicated.
pub fn check_recovering(
    ast: &Ast,
    overrides: &[Override],
    syntax_failed: bool,
) -> Result<Spec, Diagnostics> {
    let mut cx = Cx {
        src: ast.source.clone(),
        diags: Diagnostics::new(),
        tables: BTreeMap::new(),
        suppress_missing: false,
        applied: vec![false; overrides.len()],
    };
    // Shared gait tables first (order-independent).
    for item in &ast.items {
        if let Item::GaitTable(t) = item {
            cx.gait_table(t);
        }
    }
    let mut experiments = Vec::new();
    let mut names: BTreeMap<String, ast::Span> = BTreeMap::new();
    for item in &ast.items {
        if let Item::Experiment(e) = item {
            // A duplicate is reported and still checked, so its own errors show too.
            cx.first_occurrence(&mut names, "experiment", &e.name);
            cx.suppress_missing = e.incomplete;
            if let Some(x) = cx.experiment(e, overrides) {
                experiments.push(x);
            }
        }
    }
    let any_incomplete = ast
        .items
        .iter()
        .any(|i| matches!(i, Item::Experiment(e) if e.incomplete));
    if names.is_empty() && cx.diags.is_empty() && !any_incomplete && !syntax_failed {
        let end = ast.source.text.len();
        cx.err(Error::Conflict {
            what: "the file has no experiment".into(),
            span: crate::diag::span(0, end.min(1)),
            label: "expected 'experiment NAME { ... }'".into(),
            help: Some("see specs/walk_straight.flik for a complete example".into()),
        });
    }
    if cx.diags.is_empty() && !names.is_empty() {
        cx.unapplied_overrides(overrides);
    }
    if cx.diags.is_empty() {
        Ok(Spec { experiments })
    } else {
        Err(cx.diags)
    }
}

struct Cx {
    src: Arc<SourceFile>,
    diags: Diagnostics,
    /// Gait tables visible to the experiment being checked.
    tables: BTreeMap<String, ([f64; 6], ast::Span)>,
    suppress_missing: bool,
    /// Per `--set` override: whether some experiment of the file took it.
    applied: Vec<bool>,
}

impl Cx {
    fn err(&mut self, e: Error) {
        self.diags.push(&self.src, e);
    }

    /// Records `ident` in `seen` (name → span of its first occurrence) and returns true the
    /// first time; a name seen before is reported as a duplicate of that first occurrence
    /// (`what` names the kind: "parameter", "figure", ...) and false returned.
    fn first_occurrence(
        &mut self,
        seen: &mut BTreeMap<String, ast::Span>,
        what: &'static str,
        ident: &ast::Ident,
    ) -> bool {
        if let Some(first) = seen.get(&ident.name) {
            let first = *first;
            self.err(Error::Duplicate {
                what,
                name: ident.name.clone(),
                span: ident.span.miette(),
                first: first.miette(),
            });
            return false;
        }
        seen.insert(ident.name.clone(), ident.span);
        true
    }

    pub(super) fn experiment(
        &mut self,
        e: &ast::ExperimentAst,
        overrides: &[Override],
    ) -> Option<Experiment> {
        let saved_tables = self.tables.clone();
        let errors_before = self.diags.len();
        let x = self.experiment_inner(e, overrides);
        self.tables = saved_tables;
        if self.diags.len() > errors_before {
            None
        } else {
            x
        }
    }

    /// One experiment: each statement family in turn, in the order their errors are reported.
    fn experiment_inner(
        &mut self,
        e: &ast::ExperimentAst,
        overrides: &[Override],
    ) -> Option<Experiment> {
        let s = self.slots(e);
        let eval_kind = self.eval_kind(&s);
        let (gaits, free) = self.gaits(&s, eval_kind);
        let (params, param_spans) = self.params(e, &s, eval_kind, free.as_ref());
        let ctx = self.contexts(&s, eval_kind, &param_spans);
        let mut used_contexts = Vec::new();
        let evaluator = self.evaluator(&s, eval_kind, &ctx.names, &mut used_contexts);
        let objectives = self.objectives(&s, eval_kind, &ctx, &params, &mut used_contexts);
        let constraints = self.constraints(&s, &params);
        let mut opt = self.optimizer_of(&s);
        let mut run = self.run_settings(&s);
        let mut plan = self.plan_of(&s);
        let reuse = self.reuse_of(&s);
        self.plan_needs(e, &s, &evaluator);
        // A plan experiment without an optimizer runs none: `--set optimizer.…` given for
        // the other experiments of its file does not apply to it (as `plan.…` does not
        // apply to those without a plan).
        let runs_no_optimizer = s.optimizer.is_none() && s.plan.is_some();
        for (i, ov) in overrides.iter().enumerate() {
            let for_optimizer = ov.key == "design" || ov.key.starts_with("optimizer.");
            if runs_no_optimizer && for_optimizer {
                continue;
            }
            let applies = if for_optimizer {
                opt.is_some()
            } else if ov.key.starts_with("plan.") {
                plan.is_some()
            } else {
                true
            };
            if let Some(a) = self.applied.get_mut(i) {
                *a |= applies;
            }
            self.apply_override(ov, &mut opt, &mut plan, &mut run);
        }
        if let (Some(p), Some(st)) = (&plan, s.plan) {
            self.plan_size(p, st.span);
        }
        self.missing_statements(e, &s);
        self.optimizer_fit(&s, opt.as_ref());
        let compare = self.compares(&s, &ctx);
        let feeds = figures::Feeds {
            opt: opt.as_ref().map(|o| o.kind),
            has_plan: s.plan.is_some(),
            // Unknown (an error already reported) counts as present: no second error.
            has_test: ctx.spec.as_ref().is_none_or(|c| !c.test.is_empty()),
            has_compare: !compare.is_empty() || !s.compares.is_empty(),
        };
        let figures = self.figures(&s, &feeds);
        Some(Experiment {
            name: e.name.name.clone(),
            evaluator,
            gaits,
            params,
            context: ctx.spec,
            constraints,
            objectives,
            optimizer: opt?,
            trial_seconds: run.trial_seconds,
            repeat: run.repeat,
            seed: run.seed,
            compare,
            reuse,
            plan,
            figures,
            on_failure: run.on_failure,
            timeout_seconds: run.timeout_seconds,
        })
    }

    /// Statements every experiment needs (not reported for a file with syntax errors).
    fn missing_statements(&mut self, e: &ast::ExperimentAst, s: &Slots) {
        if self.suppress_missing {
            return;
        }
        let has_plan = s.plan.is_some();
        let missing = |what: &'static str, help: &str| Error::Missing {
            experiment: e.name.name.clone(),
            what,
            span: e.name.span.miette(),
            help: help.into(),
        };
        let mut errors = Vec::new();
        if s.params.is_empty() {
            errors.push(missing("parameters", "add e.g. `param freq in [1, 60]`"));
        }
        if s.optimizer.is_none() && !has_plan {
            errors.push(missing(
                "optimizer",
                "add e.g. `optimizer bo { init = 10, iterations = 40 }`",
            ));
        }
        if s.objectives.is_empty() && !has_plan {
            errors.push(missing(
                "objective",
                "add a `maximize EXPR` or `minimize EXPR` line",
            ));
        }
        for error in errors {
            self.err(error);
        }
    }
}
