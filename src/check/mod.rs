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

pub mod units;

use crate::diag::{did_you_mean, Diagnostics, Error, SourceFile};
use crate::spec::{self, *};
use crate::syntax::{self, ast, Ast, Item, StatementKind as K};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use units::*;

/// A `--set key=value` override, parsed against its own source so errors point into it.
#[derive(Debug, Clone)]
pub struct Override {
    pub source: Arc<SourceFile>,
    pub key: String,
    pub key_span: ast::Span,
    pub value: ast::Value,
}

/// Keys `--set` accepts.
pub const OVERRIDE_KEYS: [&str; 16] = [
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
    "plan.steps",
    "plan.candidates",
];
const PLAN_GRID_KEY: &str = "plan.grid";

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

/// Reads, parses and checks a spec file, applying `--set` arguments.
pub fn load(path: &Path, sets: &[String]) -> Result<(Spec, Arc<SourceFile>), Diagnostics> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| {
        Diagnostics::one(
            None,
            Error::Io {
                path: name.clone(),
                reason: e.to_string(),
            },
        )
    })?;
    let (spec, source) = load_bytes(&name, &bytes, sets)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let errors = check_reuse(&spec, &source, dir);
    if errors.is_empty() {
        Ok((spec, source))
    } else {
        Err(errors)
    }
}

/// `data from "FILE"`: the file must exist next to the spec, check cleanly, contain the named
/// (or a single) experiment, and declare the same parameters as the reusing experiment.
fn check_reuse(spec: &Spec, source: &Arc<SourceFile>, dir: &Path) -> Diagnostics {
    let mut diags = Diagnostics::new();
    let Ok(ast) = syntax::parse(&source.name, &source.text) else {
        return diags;
    };
    for item in &ast.items {
        let Item::Experiment(e) = item else { continue };
        let Some(x) = spec.experiments.iter().find(|x| x.name == e.name.name) else {
            continue;
        };
        for st in &e.statements {
            let K::Data { path, experiment } = &st.kind else {
                continue;
            };
            let mut fail = |message: String, label: &str, span: ast::Span| {
                diags.push(
                    source,
                    Error::Reuse {
                        message,
                        span: span.miette(),
                        label: label.to_string(),
                    },
                );
            };
            let file = dir.join(&path.value);
            let Ok(bytes) = std::fs::read(&file) else {
                fail(
                    format!("cannot read '{}'", file.display()),
                    "no such file next to this spec",
                    path.span,
                );
                continue;
            };
            let other = match load_bytes(&file.display().to_string(), &bytes, &[]) {
                Ok((other, _)) => other,
                Err(d) => {
                    fail(
                        format!(
                            "'{}' has {} error(s); run `flik check {}`",
                            path.value,
                            d.len(),
                            file.display()
                        ),
                        "does not check",
                        path.span,
                    );
                    continue;
                }
            };
            let names: Vec<&str> = other.experiments.iter().map(|o| o.name.as_str()).collect();
            let source_exp = match experiment {
                Some(id) => match other.experiments.iter().find(|o| o.name == id.name) {
                    Some(o) => o,
                    None => {
                        fail(
                            format!(
                                "'{}' has no experiment '{}' (it has: {})",
                                path.value,
                                id.name,
                                names.join(", ")
                            ),
                            "not in that file",
                            id.span,
                        );
                        continue;
                    }
                },
                None if other.experiments.len() == 1 => &other.experiments[0],
                None => {
                    fail(
                        format!(
                            "'{}' has several experiments ({}); name one",
                            path.value,
                            names.join(", ")
                        ),
                        "which experiment?",
                        path.span,
                    );
                    continue;
                }
            };
            let mine: Vec<&str> = x.params.iter().map(|p| p.name.as_str()).collect();
            let theirs: Vec<&str> = source_exp.params.iter().map(|p| p.name.as_str()).collect();
            if mine != theirs {
                fail(
                    format!(
                        "parameters differ from '{}': here [{}], there [{}]",
                        source_exp.name,
                        mine.join(", "),
                        theirs.join(", ")
                    ),
                    "reused trials must have the same parameters",
                    st.span,
                );
            }
        }
    }
    diags
}

/// [`load`] on bytes already read (tests, fuzzing).
pub fn load_bytes(
    name: &str,
    bytes: &[u8],
    sets: &[String],
) -> Result<(Spec, Arc<SourceFile>), Diagnostics> {
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let at = e.valid_up_to();
            let lossy = String::from_utf8_lossy(bytes).into_owned();
            let source = SourceFile::new(name, lossy);
            return Err(Diagnostics::one(
                Some(source),
                Error::InvalidUtf8 {
                    span: crate::diag::span(at, at + 1),
                },
            ));
        }
    };
    let mut diags = Diagnostics::new();
    let mut overrides = Vec::new();
    for (i, s) in sets.iter().enumerate() {
        match parse_override(i + 1, s) {
            Ok(o) => overrides.push(o),
            Err(d) => diags.extend(d),
        }
    }
    let (ast, syntax_errors) = syntax::parse_recovering(name, text);
    diags.extend(syntax_errors);
    match check_inner(&ast, &overrides, !diags.is_empty()) {
        Ok(spec) if diags.is_empty() => Ok((spec, ast.source.clone())),
        Ok(_) => Err(diags),
        Err(d) => {
            diags.extend(d);
            Err(dedup(diags))
        }
    }
}

/// Checks a parsed file, applying overrides to every experiment.
pub fn check(ast: &Ast, overrides: &[Override]) -> Result<Spec, Diagnostics> {
    check_inner(ast, overrides, false).map_err(dedup)
}

fn dedup(d: Diagnostics) -> Diagnostics {
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Diagnostics::new();
    for item in d.items {
        let key = format!(
            "{}|{}|{:?}",
            item.source.as_ref().map_or("", |s| s.name.as_str()),
            item.error,
            miette::Diagnostic::labels(&item.error)
                .and_then(|mut l| l.next())
                .map(|l| l.offset())
        );
        if seen.insert(key) {
            out.items.push(item);
        }
    }
    out
}

fn check_inner(
    ast: &Ast,
    overrides: &[Override],
    syntax_failed: bool,
) -> Result<Spec, Diagnostics> {
    let mut cx = Cx {
        src: ast.source.clone(),
        diags: Diagnostics::new(),
        tables: BTreeMap::new(),
        suppress_missing: false,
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
            if let Some(first) = names.get(&e.name.name) {
                cx.err(Error::Duplicate {
                    what: "experiment",
                    name: e.name.name.clone(),
                    span: e.name.span.miette(),
                    first: first.miette(),
                });
            } else {
                names.insert(e.name.name.clone(), e.name.span);
            }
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
}

/// What the evaluator accepts, for name resolution.
#[derive(Clone, Copy, PartialEq)]
enum EvalKind {
    Hexapod,
    Command,
    Benchmark(Benchmark),
}

fn fmt_num(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == r.trunc() && r.abs() < 1e15 {
        format!("{}", r as i64)
    } else {
        format!("{r}")
    }
}

fn fmt_q(v: f64, unit: Unit) -> String {
    if unit == Unit::None {
        fmt_num(v)
    } else {
        format!("{} {}", fmt_num(v), unit.symbol())
    }
}

impl Cx {
    fn err(&mut self, e: Error) {
        self.diags.push(&self.src, e);
    }

    // ------------------------------------------------------------ constants and quantities

    /// Evaluates a constant expression (numbers, pi, + - * / ^, sin, cos, sqrt, abs).
    fn constant(&mut self, e: &ast::Expr) -> Option<f64> {
        use ast::ExprKind as E;
        let v = match &e.kind {
            E::Num(v) => *v,
            E::Var(name) if name == "pi" => std::f64::consts::PI,
            E::Var(name) => {
                self.err(Error::UnknownName {
                    what: "constant",
                    name: name.clone(),
                    span: e.span.miette(),
                    help: Some("only numbers, pi and sin/cos/sqrt/abs may appear here".into()),
                });
                return None;
            }
            E::Neg(x) => -self.constant(x)?,
            E::Bin(op, a, b) => {
                let (a, b) = (self.constant(a), self.constant(b));
                let (a, b) = (a?, b?);
                match op {
                    ast::BinOpAst::Add => a + b,
                    ast::BinOpAst::Sub => a - b,
                    ast::BinOpAst::Mul => a * b,
                    ast::BinOpAst::Div => a / b,
                    ast::BinOpAst::Pow => a.powf(b),
                }
            }
            E::Call(f, args) => {
                let func: fn(f64) -> f64 = match f.name.as_str() {
                    "sin" => f64::sin,
                    "cos" => f64::cos,
                    "sqrt" => f64::sqrt,
                    "abs" => f64::abs,
                    _ => {
                        self.err(Error::UnknownName {
                            what: "function",
                            name: f.name.clone(),
                            span: f.span.miette(),
                            help: did_you_mean(&f.name, ["sin", "cos", "sqrt", "abs"]),
                        });
                        return None;
                    }
                };
                let x = self.unitless_arg(&f.name, args, e.span)?;
                func(x)
            }
        };
        if !v.is_finite() {
            self.err(Error::NotFinite {
                span: e.span.miette(),
                value: format!("{v}"),
            });
            return None;
        }
        Some(v)
    }

    fn unitless_arg(&mut self, fname: &str, args: &[ast::Arg], span: ast::Span) -> Option<f64> {
        match args {
            [ast::Arg::Quantity(q)] if q.unit.is_none() => self.constant(&q.expr),
            _ => {
                self.err(Error::WrongCount {
                    what: format!("{fname}()"),
                    expected: "one plain number".into(),
                    found: args.len(),
                    span: span.miette(),
                });
                None
            }
        }
    }

    /// A quantity's value in its written unit (or `default` when none is written), checking
    /// the dimension.
    fn quantity(
        &mut self,
        q: &ast::Quantity,
        what: &str,
        want: Dim,
        default: Unit,
    ) -> Option<(f64, Unit)> {
        let v = self.constant(&q.expr);
        let unit = match &q.unit {
            None => default,
            Some(u) => {
                let unit = unit_from_symbol(&u.symbol);
                if dim(unit) != want {
                    self.err(Error::UnitMismatch {
                        what: what.to_string(),
                        expected: want.describe().to_string(),
                        found: u.symbol.clone(),
                        span: u.span.miette(),
                        help: match want {
                            Dim::None => Some("remove the unit".into()),
                            _ => None,
                        },
                    });
                    return None;
                }
                unit
            }
        };
        Some((v?, unit))
    }

    /// A quantity converted to `unit` (same dimension).
    fn quantity_as(&mut self, q: &ast::Quantity, what: &str, unit: Unit) -> Option<f64> {
        let (v, u) = self.quantity(q, what, dim(unit), unit)?;
        Some(v * u.scale() / unit.scale())
    }

    /// A range; the unit is the lower bound's (or the upper's, or `default`). For names without
    /// a fixed dimension (`want == None` and `free`), the written unit decides.
    fn range(
        &mut self,
        r: &ast::RangeAst,
        what: &str,
        want: Option<Dim>,
        default: Unit,
    ) -> Option<(f64, f64, Unit)> {
        let written =
            r.lo.unit
                .as_ref()
                .or(r.hi.unit.as_ref())
                .map(|u| unit_from_symbol(&u.symbol));
        let want = want.unwrap_or_else(|| written.map_or(Dim::None, dim));
        let unit = match written {
            Some(u) if dim(u) == want => u,
            _ => default,
        };
        let unit = if dim(unit) == want { unit } else { Unit::None };
        let lo = self.quantity_as(&r.lo, what, unit);
        let hi = self.quantity_as(&r.hi, what, unit);
        let (lo, hi) = (lo?, hi?);
        if lo >= hi {
            self.err(Error::EmptyRange {
                lo: fmt_q(lo, unit),
                hi: fmt_q(hi, unit),
                span: r.span.miette(),
            });
            return None;
        }
        Some((lo, hi, unit))
    }

    fn integer(&mut self, q: &ast::Quantity, what: &str, lo: u64, hi: u64) -> Option<u64> {
        let (v, _) = self.quantity(q, what, Dim::None, Unit::None)?;
        self.integer_value(v, q.span, what, lo, hi)
    }

    fn integer_value(
        &mut self,
        v: f64,
        span: ast::Span,
        what: &str,
        lo: u64,
        hi: u64,
    ) -> Option<u64> {
        if v.fract() != 0.0 {
            self.err(Error::NotInteger {
                what: what.to_string(),
                value: fmt_num(v),
                span: span.miette(),
            });
            return None;
        }
        if v < lo as f64 || v > hi as f64 {
            self.err(Error::OutOfRange {
                what: what.to_string(),
                value: fmt_num(v),
                range: format!("{lo}..={hi}"),
                span: span.miette(),
            });
            return None;
        }
        Some(v as u64)
    }

    fn number_in(
        &mut self,
        q: &ast::Quantity,
        what: &str,
        lo: f64,
        hi: f64,
        lo_open: bool,
    ) -> Option<f64> {
        let (v, _) = self.quantity(q, what, Dim::None, Unit::None)?;
        if v > hi || v < lo || (lo_open && v == lo) {
            self.err(Error::OutOfRange {
                what: what.to_string(),
                value: fmt_num(v),
                range: format!(
                    "{}{}, {}]",
                    if lo_open { "(" } else { "[" },
                    fmt_num(lo),
                    fmt_num(hi)
                ),
                span: q.span.miette(),
            });
            return None;
        }
        Some(v)
    }

    /// A time in seconds within (0, max].
    fn seconds(&mut self, q: &ast::Quantity, what: &str, max: f64) -> Option<f64> {
        let v = self.quantity_as(q, what, Unit::Second)?;
        if v <= 0.0 || v > max {
            self.err(Error::OutOfRange {
                what: what.to_string(),
                value: format!("{} s", fmt_num(v)),
                range: format!("(0 s, {} s]", fmt_num(max)),
                span: q.span.miette(),
            });
            return None;
        }
        Some(v)
    }

    fn name_value(&mut self, v: &ast::Value, what: &str) -> Option<ast::Ident> {
        match v {
            ast::Value::Quantity(q) => match q.as_name() {
                Some(n) => Some(n),
                None => {
                    self.err(Error::WrongKind {
                        what: what.to_string(),
                        expected: "a name".into(),
                        found: "a number".into(),
                        span: q.span.miette(),
                    });
                    None
                }
            },
            other => {
                self.err(Error::WrongKind {
                    what: what.to_string(),
                    expected: "a name".into(),
                    found: value_kind(other).into(),
                    span: other.span().miette(),
                });
                None
            }
        }
    }

    fn quantity_value<'a>(&mut self, v: &'a ast::Value, what: &str) -> Option<&'a ast::Quantity> {
        match v {
            ast::Value::Quantity(q) => Some(q),
            other => {
                self.err(Error::WrongKind {
                    what: what.to_string(),
                    expected: "a number".into(),
                    found: value_kind(other).into(),
                    span: other.span().miette(),
                });
                None
            }
        }
    }

    fn choice<T: Copy>(
        &mut self,
        id: &ast::Ident,
        option: &str,
        choices: &[(&str, T)],
    ) -> Option<T> {
        if let Some((_, v)) = choices.iter().find(|(n, _)| *n == id.name) {
            return Some(*v);
        }
        let names: Vec<&str> = choices.iter().map(|(n, _)| *n).collect();
        self.err(Error::BadChoice {
            option: option.to_string(),
            name: id.name.clone(),
            span: id.span.miette(),
            choices: names.join(", "),
            help: did_you_mean(&id.name, names.iter().copied()),
        });
        None
    }

    // ------------------------------------------------------------ gait tables

    fn gait_table(&mut self, t: &ast::GaitTableAst) {
        if let Some(phases) = self.table_phases(t) {
            if builtin_gaits().iter().any(|(n, _)| *n == t.name.name) || t.name.name == "free" {
                self.err(Error::NameClash {
                    name: t.name.name.clone(),
                    first_kind: "built-in gait",
                    second_kind: "gait table",
                    span: t.name.span.miette(),
                });
            } else if let Some((_, first)) = self.tables.get(&t.name.name) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "gait table",
                    name: t.name.name.clone(),
                    span: t.name.span.miette(),
                    first: first.miette(),
                });
            } else {
                self.tables
                    .insert(t.name.name.clone(), (phases, t.name.span));
            }
        }
    }

    fn table_phases(&mut self, t: &ast::GaitTableAst) -> Option<[f64; 6]> {
        if t.phases.len() != 6 {
            self.err(Error::WrongCount {
                what: format!("gait table '{}'", t.name.name),
                expected: "6 phases (FL, ML, BL, BR, MR, FR)".into(),
                found: t.phases.len(),
                span: t.span.miette(),
            });
            return None;
        }
        let mut out = [0.0; 6];
        let mut ok = true;
        for (slot, q) in out.iter_mut().zip(&t.phases) {
            match self.quantity_as(q, "a gait phase", Unit::Rad) {
                Some(v) => *slot = v,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    fn gait_by_name(
        &mut self,
        id: &ast::Ident,
        free_params: &mut Option<([String; 6], ast::Span)>,
    ) -> Option<Gait> {
        if let Some((_, phases)) = builtin_gaits().iter().find(|(n, _)| *n == id.name) {
            return Some(Gait::Table {
                name: id.name.clone(),
                phases: *phases,
            });
        }
        if let Some((phases, _)) = self.tables.get(&id.name) {
            return Some(Gait::Table {
                name: id.name.clone(),
                phases: *phases,
            });
        }
        if id.name == "free" {
            let names = FREE_PHASE_PARAMS.map(String::from);
            *free_params = Some((names.clone(), id.span));
            return Some(Gait::Free {
                name: "free".into(),
                phase_params: names,
            });
        }
        let mut candidates: Vec<String> =
            builtin_gaits().iter().map(|(n, _)| n.to_string()).collect();
        candidates.extend(self.tables.keys().cloned());
        candidates.push("free".into());
        self.err(Error::UnknownName {
            what: "gait",
            name: id.name.clone(),
            span: id.span.miette(),
            help: did_you_mean(&id.name, candidates.iter().map(String::as_str)).or_else(|| {
                Some(format!(
                    "gaits: {}; declare others with `gait_table NAME [6 phases]`",
                    candidates.join(", ")
                ))
            }),
        });
        None
    }

    // ------------------------------------------------------------ experiments

    fn experiment(&mut self, e: &ast::ExperimentAst, overrides: &[Override]) -> Option<Experiment> {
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

    fn singleton(
        &mut self,
        seen: &mut BTreeMap<&'static str, ast::Span>,
        key: &'static str,
        st: &ast::Statement,
    ) -> bool {
        if let Some(first) = seen.get(key) {
            let first = *first;
            self.err(Error::Duplicate {
                what: "statement",
                name: key.to_string(),
                span: st.keyword.miette(),
                first: first.miette(),
            });
            false
        } else {
            seen.insert(key, st.keyword);
            true
        }
    }

    fn experiment_inner(
        &mut self,
        e: &ast::ExperimentAst,
        overrides: &[Override],
    ) -> Option<Experiment> {
        use ast::Statement as S;
        let failed = |word: &str| e.failed.iter().any(|w| w == word);
        let mut seen: BTreeMap<&'static str, ast::Span> = BTreeMap::new();
        let mut robot: Option<&S> = None;
        let mut evaluator: Option<&S> = None;
        let mut gait: Option<&S> = None;
        let mut params: Vec<&S> = Vec::new();
        let mut context: Option<&S> = None;
        let mut constraints: Vec<&S> = Vec::new();
        let mut objectives: Vec<&S> = Vec::new();
        let mut optimizer: Option<&S> = None;
        let mut design: Option<&S> = None;
        let mut compares: Vec<&S> = Vec::new();
        let mut figures: Vec<&S> = Vec::new();
        let mut plan: Option<&S> = None;
        let mut data: Option<&S> = None;
        let (mut trial, mut repeat, mut seed, mut on_failure, mut timeout) =
            (None, None, None, None, None);
        for st in &e.statements {
            match &st.kind {
                K::Robot { .. } => {
                    if self.singleton(&mut seen, "robot", st) {
                        robot = Some(st);
                    }
                }
                K::EvaluatorCommand(_) | K::EvaluatorBenchmark(_) => {
                    if self.singleton(&mut seen, "evaluator", st) {
                        evaluator = Some(st);
                    }
                }
                K::GaitTable(t) => self.gait_table(t),
                K::Gait(_) => {
                    if self.singleton(&mut seen, "gait", st) {
                        gait = Some(st);
                    }
                }
                K::Param { .. } => params.push(st),
                K::Context(_) => {
                    if self.singleton(&mut seen, "context", st) {
                        context = Some(st);
                    }
                }
                K::Constraint { .. } => constraints.push(st),
                K::Objective { .. } => objectives.push(st),
                K::Optimizer { .. } => {
                    if self.singleton(&mut seen, "optimizer", st) {
                        optimizer = Some(st);
                    }
                }
                K::Design(_) => {
                    if self.singleton(&mut seen, "design", st) {
                        design = Some(st);
                    }
                }
                K::Trial(q) => {
                    if self.singleton(&mut seen, "trial", st) {
                        trial = Some(q);
                    }
                }
                K::Repeat(q) => {
                    if self.singleton(&mut seen, "repeat", st) {
                        repeat = Some(q);
                    }
                }
                K::Seed(q) => {
                    if self.singleton(&mut seen, "seed", st) {
                        seed = Some(q);
                    }
                }
                K::Timeout(q) => {
                    if self.singleton(&mut seen, "timeout", st) {
                        timeout = Some(q);
                    }
                }
                K::OnFailure(id) => {
                    if self.singleton(&mut seen, "on_failure", st) {
                        on_failure = Some(id);
                    }
                }
                K::Compare { .. } => compares.push(st),
                K::Data { .. } => {
                    if self.singleton(&mut seen, "data", st) {
                        data = Some(st);
                    }
                }
                K::Plan(_) => {
                    if self.singleton(&mut seen, "plan", st) {
                        plan = Some(st);
                    }
                }
                K::Figure { .. } => figures.push(st),
            }
        }

        // Evaluator.
        if let (Some(r), Some(ev)) = (robot, evaluator) {
            self.err(Error::Conflict {
                what: "an experiment has either a robot or an evaluator, not both".into(),
                span: ev.keyword.miette(),
                label: "evaluator here".into(),
                help: Some(format!(
                    "remove this line or the robot on line {}",
                    self.src.line_col(r.span.start).0
                )),
            });
        }
        let eval_kind = match evaluator.map(|s| &s.kind) {
            Some(K::EvaluatorCommand(_)) => EvalKind::Command,
            Some(K::EvaluatorBenchmark(id)) => {
                match self.choice(
                    id,
                    "benchmark",
                    &[
                        ("branin", Benchmark::Branin),
                        ("hartmann6", Benchmark::Hartmann6),
                        ("zdt1", Benchmark::Zdt1),
                        ("hartmann3", Benchmark::Hartmann3),
                        ("ackley", Benchmark::Ackley),
                        ("rosenbrock", Benchmark::Rosenbrock),
                        ("styblinski_tang", Benchmark::StyblinskiTang),
                        ("zdt2", Benchmark::Zdt2),
                        ("zdt3", Benchmark::Zdt3),
                        ("branin_currin", Benchmark::BraninCurrin),
                        ("dtlz2", Benchmark::Dtlz2),
                    ],
                ) {
                    Some(b) => EvalKind::Benchmark(b),
                    None => EvalKind::Command,
                }
            }
            _ if e.failed.iter().any(|w| w == "evaluator") => EvalKind::Command,
            _ => EvalKind::Hexapod,
        };

        // Gait(s).
        let mut free_params: Option<([String; 6], ast::Span)> = None;
        let mut gaits = Vec::new();
        if let Some(st) = gait {
            if eval_kind != EvalKind::Hexapod {
                self.err(Error::Conflict {
                    what: "gaits apply to the built-in hexapod only".into(),
                    span: st.keyword.miette(),
                    label: "gait with an external evaluator".into(),
                    help: Some("remove the gait line".into()),
                });
            }
            if let K::Gait(g) = &st.kind {
                match g {
                    ast::GaitAst::Named(id) => {
                        gaits.extend(self.gait_by_name(id, &mut free_params))
                    }
                    ast::GaitAst::Each(ids) => {
                        let mut names: BTreeMap<&str, ast::Span> = BTreeMap::new();
                        for id in ids {
                            if let Some(first) = names.get(id.name.as_str()) {
                                let first = *first;
                                self.err(Error::Duplicate {
                                    what: "gait",
                                    name: id.name.clone(),
                                    span: id.span.miette(),
                                    first: first.miette(),
                                });
                                continue;
                            }
                            names.insert(&id.name, id.span);
                            gaits.extend(self.gait_by_name(id, &mut free_params));
                        }
                    }
                    ast::GaitAst::Free { span, params } => {
                        let names: [String; 6] = match params {
                            None => FREE_PHASE_PARAMS.map(String::from),
                            Some(ids) if ids.len() == 6 => {
                                std::array::from_fn(|i| ids[i].name.clone())
                            }
                            Some(ids) => {
                                self.err(Error::WrongCount {
                                    what: "a free gait".into(),
                                    expected: "6 phase parameters (FL, ML, BL, BR, MR, FR)".into(),
                                    found: ids.len(),
                                    span: span.miette(),
                                });
                                FREE_PHASE_PARAMS.map(String::from)
                            }
                        };
                        free_params = Some((names.clone(), *span));
                        gaits.push(Gait::Free {
                            name: "free".into(),
                            phase_params: names,
                        });
                    }
                }
            }
        } else if eval_kind == EvalKind::Hexapod {
            gaits = vec![Gait::Table {
                name: "tripod".into(),
                phases: builtin_gaits()[0].1,
            }];
        }

        // Parameters.
        let mut out_params: Vec<Param> = Vec::new();
        let mut param_spans: BTreeMap<String, ast::Span> = BTreeMap::new();
        for st in &params {
            let K::Param { name, range } = &st.kind else {
                continue;
            };
            if let Some(first) = param_spans.get(&name.name) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "parameter",
                    name: name.name.clone(),
                    span: name.span.miette(),
                    first: first.miette(),
                });
                continue;
            }
            param_spans.insert(name.name.clone(), name.span);
            let (want, default) = match eval_kind {
                EvalKind::Hexapod => {
                    if let Some((_, d, u)) = HEXAPOD_PARAMS.iter().find(|(n, _, _)| *n == name.name)
                    {
                        (Some(*d), *u)
                    } else if free_params
                        .as_ref()
                        .is_some_and(|(names, _)| names.contains(&name.name))
                    {
                        (Some(Dim::Angle), Unit::Rad)
                    } else {
                        let mut known: Vec<&str> =
                            HEXAPOD_PARAMS.iter().map(|(n, _, _)| *n).collect();
                        if let Some((names, _)) = &free_params {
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
                        continue;
                    }
                }
                _ => (None, Unit::None),
            };
            let what = format!("parameter '{}'", name.name);
            if let Some((lo, hi, unit)) = self.range(range, &what, want, default) {
                if eval_kind == EvalKind::Hexapod
                    && name.name.starts_with("amp")
                    && (lo < 0.0 || hi > 1.0)
                {
                    self.err(Error::OutOfRange {
                        what: format!("the range of '{}'", name.name),
                        value: format!("[{}, {}]", fmt_num(lo), fmt_num(hi)),
                        range: "[0, 1] (a fraction of the legs' travel)".into(),
                        span: range.span.miette(),
                    });
                }
                out_params.push(Param {
                    name: name.name.clone(),
                    lo,
                    hi,
                    unit,
                });
            }
        }
        if eval_kind == EvalKind::Hexapod && param_spans.contains_key("amp") {
            for side in ["amp_l", "amp_r"] {
                if let Some(s) = param_spans.get(side) {
                    let s = *s;
                    self.err(Error::Conflict {
                        what: format!("'amp' sets both sides; '{side}' cannot be a parameter too"),
                        span: s.miette(),
                        label: "also set by 'amp'".into(),
                        help: Some("use either amp, or amp_l and amp_r".into()),
                    });
                }
            }
        }
        if let Some((names, span)) = &free_params {
            for n in names {
                if !param_spans.contains_key(n) && !self.suppress_missing {
                    self.err(Error::MissingPhaseParam {
                        name: n.clone(),
                        span: span.miette(),
                    });
                }
            }
        }
        if let EvalKind::Benchmark(b) = eval_kind {
            self.benchmark_params(b, &out_params, &params, e);
        }

        // Context.
        let mut ctx_spec: Option<ContextSpec> = None;
        let mut ctx_ast: Option<&ast::ContextAst> = None;
        if let Some(st) = context {
            if let K::Context(c) = &st.kind {
                ctx_ast = Some(c);
                ctx_spec = self.context(c, eval_kind);
            }
        }
        let ctx_dims: Vec<ContextDim> = ctx_spec
            .as_ref()
            .map(|c| c.dims.clone())
            .unwrap_or_default();
        // Names declared as contexts, even when the context itself had errors (no follow-ons).
        let mut ctx_names: Vec<String> = ctx_ast
            .map(|c| c.dims.iter().map(|(n, _)| n.name.clone()).collect())
            .unwrap_or_default();
        if e.failed.iter().any(|w| w == "context") {
            ctx_names.extend(HEXAPOD_CONTEXTS.iter().map(|(n, _, _)| n.to_string()));
        }
        for d in &ctx_dims {
            if param_spans.contains_key(&d.name) {
                if let Some(c) = ctx_ast {
                    self.err(Error::NameClash {
                        name: d.name.clone(),
                        first_kind: "parameter",
                        second_kind: "context",
                        span: c.name.span.miette(),
                    });
                }
            }
        }

        // Evaluator spec (terrain needs the contexts).
        let mut used_contexts: Vec<String> = Vec::new();
        let evaluator_spec = match (evaluator.map(|s| &s.kind), eval_kind) {
            (Some(K::EvaluatorCommand(s)), _) => {
                if s.value.trim().is_empty() {
                    self.err(Error::WrongKind {
                        what: "the evaluator command".into(),
                        expected: "a command line".into(),
                        found: "an empty string".into(),
                        span: s.span.miette(),
                    });
                }
                EvaluatorSpec::Command {
                    command: s.value.clone(),
                }
            }
            (_, EvalKind::Benchmark(b)) => EvaluatorSpec::Benchmark(b),
            _ => EvaluatorSpec::Hexapod(self.robot(robot, &ctx_names, &mut used_contexts)),
        };

        // Objectives.
        let metrics: Vec<(String, Unit)> = match eval_kind {
            EvalKind::Hexapod => HEXAPOD_METRICS
                .iter()
                .map(|(n, u)| (n.to_string(), *u))
                .collect(),
            EvalKind::Benchmark(Benchmark::Dtlz2) => ["f1", "f2", "f3"]
                .iter()
                .map(|n| (n.to_string(), Unit::None))
                .collect(),
            EvalKind::Benchmark(
                Benchmark::Zdt1 | Benchmark::Zdt2 | Benchmark::Zdt3 | Benchmark::BraninCurrin,
            ) => vec![("f1".into(), Unit::None), ("f2".into(), Unit::None)],
            EvalKind::Benchmark(_) => vec![("y".into(), Unit::None)],
            EvalKind::Command => Vec::new(),
        };
        let mut out_objectives = Vec::new();
        for st in &objectives {
            let K::Objective { sense, expr } = &st.kind else {
                continue;
            };
            let mut names = Vec::new();
            if let Some(x) = self.objective_expr(
                expr,
                eval_kind,
                &metrics,
                &ctx_names,
                &out_params,
                &mut names,
            ) {
                self.unit_consistency(expr, &metrics, &ctx_dims);
                for n in names {
                    if ctx_names.contains(&n) && !used_contexts.contains(&n) {
                        used_contexts.push(n);
                    }
                }
                out_objectives.push(Objective {
                    sense: match sense {
                        ast::SenseAst::Maximize => Sense::Maximize,
                        ast::SenseAst::Minimize => Sense::Minimize,
                    },
                    text: expr_text(&x),
                    expr: x,
                });
            }
        }
        let usage_failed = failed("robot") || failed("maximize") || failed("minimize");
        if eval_kind == EvalKind::Hexapod && !usage_failed {
            if let Some(c) = ctx_ast {
                for d in &ctx_dims {
                    if !used_contexts.contains(&d.name) {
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
        }

        // Constraints.
        let mut out_constraints = Vec::new();
        for st in &constraints {
            let K::Constraint { lhs, op, rhs } = &st.kind else {
                continue;
            };
            if let Some(c) = self.constraint(lhs, *op, rhs, &out_params, st.span) {
                out_constraints.push(c);
            }
        }

        // Optimizer.
        let mut opt = match optimizer.map(|s| &s.kind) {
            Some(K::Optimizer { kind, settings }) => self.optimizer(kind, settings),
            _ => None,
        };
        let opt_span = optimizer.map(|s| s.span);
        if let (Some(st), Some(o)) = (design, opt.as_mut()) {
            if let K::Design(id) = &st.kind {
                if let Some(d) = self.choice(id, "design", DESIGNS) {
                    o.design = d;
                }
            }
        }
        let has_plan = plan.is_some();
        if opt.is_none() && optimizer.is_none() && has_plan {
            opt = Some(OptimizerSpec {
                kind: OptimizerKind::Random,
                init: 0,
                iterations: 0,
                ..default_optimizer(OptimizerKind::Random)
            });
        }

        // Budget and run settings.
        let mut trial_seconds = trial
            .and_then(|q| self.seconds(q, "the trial length", 3600.0))
            .unwrap_or(5.0);
        let mut repeat_n = repeat
            .and_then(|q| self.integer(q, "repeat", 1, 100_000))
            .unwrap_or(1) as usize;
        let mut seed_n = seed
            .and_then(|q| self.integer(q, "seed", 0, u64::MAX))
            .unwrap_or(0);
        let mut timeout_s = timeout
            .and_then(|q| self.seconds(q, "the timeout", 86_400.0))
            .unwrap_or(30.0);
        let mut failure = on_failure
            .and_then(|id| self.choice(id, "on_failure", FAILURES))
            .unwrap_or(FailurePolicy::Penalize);

        // Plan and reuse.
        let mut plan_spec = plan.and_then(|st| match &st.kind {
            K::Plan(settings) => self.plan(settings),
            _ => None,
        });
        let reuse = data.and_then(|st| match &st.kind {
            K::Data { path, experiment } => {
                if path.value.trim().is_empty() {
                    self.err(Error::Reuse {
                        message: "`data from` needs a file".into(),
                        span: path.span.miette(),
                        label: "empty path".into(),
                    });
                    None
                } else {
                    Some(Reuse {
                        path: path.value.clone(),
                        experiment: experiment.as_ref().map(|i| i.name.clone()),
                    })
                }
            }
            _ => None,
        });
        if let Some(st) = plan {
            let declares_maze = matches!(robot.map(|r| &r.kind), Some(K::Robot { settings, .. })
                if settings.iter().any(|s| s.key.name == "terrain" && matches!(s.value, ast::Value::Maze(_))));
            let robot_failed = declares_maze || e.failed.iter().any(|w| w == "robot");
            if !robot_failed
                && !matches!(&evaluator_spec, EvaluatorSpec::Hexapod(r) if matches!(r.terrain, Terrain::Maze(_)))
            {
                self.err(Error::Conflict {
                    what: "a plan needs a maze".into(),
                    span: st.keyword.miette(),
                    label: "plan without a maze".into(),
                    help: Some(
                        "write `robot hexapod { terrain = maze { wall ... start ... goal ... } }`"
                            .into(),
                    ),
                });
            }
            if data.is_none() && !self.suppress_missing {
                self.err(Error::Missing {
                    experiment: e.name.name.clone(),
                    what: "data source for its plan",
                    span: e.name.span.miette(),
                    help: "add e.g. `data from \"curve.flik\"`: the plan learns primitives from those trials".into(),
                });
            }
        }

        // Overrides.
        for ov in overrides {
            let saved = std::mem::replace(&mut self.src, ov.source.clone());
            self.apply_override(
                ov,
                &mut opt,
                &mut plan_spec,
                &mut trial_seconds,
                &mut repeat_n,
                &mut seed_n,
                &mut timeout_s,
                &mut failure,
            );
            self.src = saved;
        }

        // Requirements.
        if !self.suppress_missing {
            if params.is_empty() {
                self.err(Error::Missing {
                    experiment: e.name.name.clone(),
                    what: "parameters",
                    span: e.name.span.miette(),
                    help: "add e.g. `param freq in [1, 60]`".into(),
                });
            }
            if optimizer.is_none() && !has_plan {
                self.err(Error::Missing {
                    experiment: e.name.name.clone(),
                    what: "optimizer",
                    span: e.name.span.miette(),
                    help: "add e.g. `optimizer bo { init = 10, iterations = 40 }`".into(),
                });
            }
            if objectives.is_empty() && !has_plan {
                self.err(Error::Missing {
                    experiment: e.name.name.clone(),
                    what: "objective",
                    span: e.name.span.miette(),
                    help: "add a `maximize EXPR` or `minimize EXPR` line".into(),
                });
            }
        }
        if let (Some(o), Some(span)) = (&opt, opt_span) {
            let n = objectives.len();
            let name = kind_name(o.kind);
            let bad = match o.kind {
                OptimizerKind::Parego => (n < 2).then_some("2 or more"),
                OptimizerKind::Ehvi => (!(2..=3).contains(&n)).then_some("2 or 3"),
                _ => (n != 1 && (n > 1 || !self.suppress_missing)).then_some("exactly 1"),
            };
            let objective_failed = failed("maximize") || failed("minimize");
            if let Some(expected) = bad.filter(|_| !objective_failed) {
                if n > 0 || !self.suppress_missing {
                    self.err(Error::ObjectiveCount {
                        optimizer: name.into(),
                        expected,
                        found: n,
                        span: span.miette(),
                        help: if o.kind == OptimizerKind::Parego {
                            "add another `maximize`/`minimize` line, or use bo".into()
                        } else {
                            "for several objectives use `optimizer parego { ... }`".into()
                        },
                    });
                }
            }
            if o.kind == OptimizerKind::Cbo && context.is_none() && !failed("context") {
                self.err(Error::CboWithoutContext {
                    span: span.miette(),
                });
            }
            if o.kind != OptimizerKind::Cbo {
                if let Some(c) = context {
                    self.err(Error::ContextWithoutCbo {
                        optimizer: name.into(),
                        span: c.keyword.miette(),
                    });
                }
            }
            if o.trials() == 0 && !has_plan {
                self.err(Error::OutOfRange {
                    what: "the trial budget (init + iterations)".into(),
                    value: "0".into(),
                    range: "at least 1".into(),
                    span: span.miette(),
                });
            }
        }

        // Comparisons.
        let mut out_compares = Vec::new();
        for st in &compares {
            let K::Compare { optimizer: o, at } = &st.kind else {
                continue;
            };
            if let Some(c) = self.compare(o, at, ctx_ast, ctx_spec.as_ref(), st) {
                out_compares.push(c);
            }
        }

        // Figures.
        let mut out_figures = Vec::new();
        let mut fig_spans: BTreeMap<String, ast::Span> = BTreeMap::new();
        for st in &figures {
            let K::Figure { kind, settings } = &st.kind else {
                continue;
            };
            if let Some(first) = fig_spans.get(&kind.name) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "figure",
                    name: kind.name.clone(),
                    span: kind.span.miette(),
                    first: first.miette(),
                });
                continue;
            }
            fig_spans.insert(kind.name.clone(), kind.span);
            if let Some(f) = self.figure(kind, settings, opt.as_ref().map(|o| o.kind), has_plan) {
                out_figures.push(f);
            }
        }

        let optimizer = opt?;
        Some(Experiment {
            name: e.name.name.clone(),
            evaluator: evaluator_spec,
            gaits,
            params: out_params,
            context: ctx_spec,
            constraints: out_constraints,
            objectives: out_objectives,
            optimizer,
            trial_seconds,
            repeat: repeat_n,
            seed: seed_n,
            compare: out_compares,
            reuse,
            plan: plan_spec,
            figures: out_figures,
            on_failure: failure,
            timeout_seconds: timeout_s,
        })
    }

    fn benchmark_params(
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
                benchmark: format!("{b:?}").to_lowercase(),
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

    fn robot(
        &mut self,
        robot: Option<&ast::Statement>,
        ctx: &[String],
        used: &mut Vec<String>,
    ) -> RobotSpec {
        let mut spec = RobotSpec {
            model: "hexapod".into(),
            terrain: Terrain::Flat,
            overrides: BTreeMap::new(),
        };
        let Some(K::Robot { model, settings }) = robot.map(|s| &s.kind) else {
            return spec;
        };
        if model.name != "hexapod" {
            self.err(Error::UnknownName {
                what: "robot model",
                name: model.name.clone(),
                span: model.span.miette(),
                help: did_you_mean(&model.name, ["hexapod"]).or_else(|| {
                    Some("the built-in robot is 'hexapod'; use `evaluator command \"...\"` for others".into())
                }),
            });
        }
        let mut seen: BTreeMap<&str, ast::Span> = BTreeMap::new();
        for s in settings {
            if let Some(first) = seen.get(s.key.name.as_str()) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "robot setting",
                    name: s.key.name.clone(),
                    span: s.key.span.miette(),
                    first: first.miette(),
                });
                continue;
            }
            seen.insert(&s.key.name, s.key.span);
            if s.key.name == "terrain" {
                if let Some(t) = self.terrain(&s.value, ctx, used) {
                    spec.terrain = t;
                }
                continue;
            }
            let Some((_, d, u)) = HEXAPOD_OVERRIDES.iter().find(|(n, _, _)| *n == s.key.name)
            else {
                let known: Vec<&str> = std::iter::once("terrain")
                    .chain(HEXAPOD_OVERRIDES.iter().map(|(n, _, _)| *n))
                    .collect();
                self.err(Error::UnknownName {
                    what: "robot setting",
                    name: s.key.name.clone(),
                    span: s.key.span.miette(),
                    help: did_you_mean(&s.key.name, known.iter().copied())
                        .or_else(|| Some(format!("settings: {}", known.join(", ")))),
                });
                continue;
            };
            let what = format!("robot setting '{}'", s.key.name);
            if let Some(q) = self.quantity_value(&s.value, &what) {
                if let Some((v, unit)) = self.quantity(q, &what, *d, *u) {
                    let v = v * unit.scale();
                    if v < 0.0 {
                        self.err(Error::OutOfRange {
                            what,
                            value: fmt_num(v),
                            range: "[0, ∞)".into(),
                            span: q.span.miette(),
                        });
                    } else {
                        spec.overrides.insert(s.key.name.clone(), v);
                    }
                }
            }
        }
        spec
    }

    fn terrain(
        &mut self,
        v: &ast::Value,
        ctx: &[String],
        used: &mut Vec<String>,
    ) -> Option<Terrain> {
        const TERRAINS: [&str; 3] = ["flat", "incline", "maze"];
        match v {
            ast::Value::Maze(m) => self.maze(m).map(Terrain::Maze),
            ast::Value::Quantity(q) => {
                if let Some(id) = q.as_name() {
                    if id.name == "flat" {
                        return Some(Terrain::Flat);
                    }
                    self.err(Error::UnknownName {
                        what: "terrain",
                        name: id.name.clone(),
                        span: id.span.miette(),
                        help: did_you_mean(&id.name, TERRAINS).or_else(|| {
                            Some("terrains: flat, incline(ANGLE or CONTEXT), maze { ... }".into())
                        }),
                    });
                    return None;
                }
                if let (ast::ExprKind::Call(f, args), None) = (&q.expr.kind, &q.unit) {
                    if f.name != "incline" {
                        self.err(Error::UnknownName {
                            what: "terrain",
                            name: f.name.clone(),
                            span: f.span.miette(),
                            help: did_you_mean(&f.name, TERRAINS),
                        });
                        return None;
                    }
                    let [ast::Arg::Quantity(a)] = args.as_slice() else {
                        self.err(Error::WrongCount {
                            what: "incline()".into(),
                            expected: "one angle or context name".into(),
                            found: args.len(),
                            span: q.span.miette(),
                        });
                        return None;
                    };
                    if let Some(id) = a.as_name() {
                        if id.name != "pi" {
                            if ctx.contains(&id.name) {
                                used.push(id.name.clone());
                                return Some(Terrain::Incline(spec::Quantity::Context(id.name)));
                            }
                            self.err(Error::UnknownName {
                                what: "context",
                                name: id.name.clone(),
                                span: id.span.miette(),
                                help: did_you_mean(&id.name, ctx.iter().map(String::as_str))
                                    .or_else(|| {
                                        Some(format!(
                                        "declare it: `context {} in [0 deg, 30 deg] train [...]`",
                                        id.name
                                    ))
                                    }),
                            });
                            return None;
                        }
                    }
                    if a.unit.is_none() {
                        self.err(Error::UnitMismatch {
                            what: "an incline angle".into(),
                            expected: Dim::Angle.describe().into(),
                            found: "a plain number".into(),
                            span: a.span.miette(),
                            help: Some("write e.g. incline(12 deg)".into()),
                        });
                        return None;
                    }
                    let angle = self.quantity_as(a, "an incline angle", Unit::Rad)?;
                    if angle.abs() >= std::f64::consts::FRAC_PI_2 {
                        self.err(Error::OutOfRange {
                            what: "the incline angle".into(),
                            value: fmt_q(angle.to_degrees(), Unit::Deg),
                            range: "(-90 deg, 90 deg)".into(),
                            span: a.span.miette(),
                        });
                        return None;
                    }
                    return Some(Terrain::Incline(spec::Quantity::Fixed(angle)));
                }
                self.err(Error::WrongKind {
                    what: "terrain".into(),
                    expected: "flat, incline(...) or maze { ... }".into(),
                    found: "a number".into(),
                    span: q.span.miette(),
                });
                None
            }
            other => {
                self.err(Error::WrongKind {
                    what: "terrain".into(),
                    expected: "flat, incline(...) or maze { ... }".into(),
                    found: value_kind(other).into(),
                    span: other.span().miette(),
                });
                None
            }
        }
    }

    fn point2(&mut self, p: &ast::Point, what: &str) -> Option<Point2> {
        if p.coords.len() != 2 {
            self.err(Error::WrongCount {
                what: what.to_string(),
                expected: "2 coordinates (x, y)".into(),
                found: p.coords.len(),
                span: p.span.miette(),
            });
            return None;
        }
        let x = self.quantity_as(&p.coords[0], what, Unit::Millimetre);
        let y = self.quantity_as(&p.coords[1], what, Unit::Millimetre);
        Some(Point2 { x: x?, y: y? })
    }

    fn maze(&mut self, m: &ast::MazeAst) -> Option<Maze> {
        let mut ok = true;
        let mut walls = Vec::new();
        for (pts, _) in &m.walls {
            let pts: Vec<Option<Point2>> =
                pts.iter().map(|p| self.point2(p, "a wall point")).collect();
            for w in pts.windows(2) {
                match (w[0], w[1]) {
                    (Some(a), Some(b)) => walls.push(Segment { a, b }),
                    _ => ok = false,
                }
            }
        }
        if m.walls.is_empty() && !self.suppress_missing {
            self.err(Error::WrongCount {
                what: "a maze".into(),
                expected: "at least one wall".into(),
                found: 0,
                span: m.span.miette(),
            });
            ok = false;
        }
        let start = match m.starts.as_slice() {
            [(p, heading, _)] => {
                let (xy, h) = if p.coords.len() == 3 && heading.is_none() {
                    let x = self.quantity_as(&p.coords[0], "the start", Unit::Millimetre);
                    let y = self.quantity_as(&p.coords[1], "the start", Unit::Millimetre);
                    let h = self.quantity_as(&p.coords[2], "the start heading", Unit::Rad);
                    (x.zip(y).map(|(x, y)| Point2 { x, y }), h)
                } else {
                    let xy = self.point2(p, "the start");
                    let h = match heading {
                        Some(q) => self.quantity_as(q, "the start heading", Unit::Rad),
                        None => Some(0.0),
                    };
                    (xy, h)
                };
                xy.zip(h).map(|(p, h)| Pose2 {
                    x: p.x,
                    y: p.y,
                    heading: h,
                })
            }
            list => {
                self.err(Error::WrongCount {
                    what: "a maze".into(),
                    expected: "exactly one start".into(),
                    found: list.len(),
                    span: list.get(1).map_or(m.span, |s| s.2).miette(),
                });
                None
            }
        };
        let goal = match m.goals.as_slice() {
            [(p, r, _)] => {
                let c = self.point2(p, "the goal");
                let radius = self.quantity_as(r, "the goal radius", Unit::Millimetre);
                if let Some(rv) = radius {
                    if rv <= 0.0 {
                        self.err(Error::OutOfRange {
                            what: "the goal radius".into(),
                            value: fmt_q(rv, Unit::Millimetre),
                            range: "(0 mm, ∞)".into(),
                            span: r.span.miette(),
                        });
                        ok = false;
                    }
                }
                c.zip(radius)
                    .map(|(center, radius)| Goal { center, radius })
            }
            list => {
                self.err(Error::WrongCount {
                    what: "a maze".into(),
                    expected: "exactly one goal".into(),
                    found: list.len(),
                    span: list.get(1).map_or(m.span, |s| s.2).miette(),
                });
                None
            }
        };
        if !ok {
            return None;
        }
        Some(Maze {
            walls,
            start: start?,
            goal: goal?,
        })
    }

    fn context(&mut self, c: &ast::ContextAst, eval: EvalKind) -> Option<ContextSpec> {
        let mut dims = Vec::new();
        let mut ok = true;
        let mut seen: BTreeMap<&str, ast::Span> = BTreeMap::new();
        for (name, range) in &c.dims {
            if let Some(first) = seen.get(name.name.as_str()) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "context dimension",
                    name: name.name.clone(),
                    span: name.span.miette(),
                    first: first.miette(),
                });
                ok = false;
                continue;
            }
            seen.insert(&name.name, name.span);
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
    fn context_point(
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
    fn polar(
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

    fn context_values(
        &mut self,
        v: &ast::Values,
        dims: &[ContextDim],
        what: &str,
    ) -> Option<Vec<Vec<f64>>> {
        let points: Vec<(Vec<f64>, ast::Span)> = match v {
            ast::Values::List(items, _) => {
                let mut out = Vec::new();
                let mut ok = true;
                for it in items {
                    match self.context_point(it, dims, what) {
                        Some(ps) => out.extend(ps.into_iter().map(|p| (p, it.span()))),
                        None => ok = false,
                    }
                }
                if !ok {
                    return None;
                }
                out
            }
            ast::Values::One(q) => self
                .context_point(&ast::ItemValue::Quantity(q.clone()), dims, what)?
                .into_iter()
                .map(|p| (p, q.span))
                .collect(),
            ast::Values::Interval(iv) => {
                if dims.len() != 1 {
                    self.err(Error::WrongCount {
                        what: "an interval of contexts".into(),
                        expected: "a 1-D context".into(),
                        found: dims.len(),
                        span: iv.span.miette(),
                    });
                    return None;
                }
                let d = &dims[0];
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
                if step <= 0.0 || lo > hi {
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
                (0..n as usize)
                    .map(|i| (vec![lo + step * i as f64], iv.span))
                    .collect()
            }
        };
        let mut ok = true;
        for (p, span) in &points {
            for (v, d) in p.iter().zip(dims) {
                let tol = 1e-9 * (d.hi - d.lo).abs().max(1.0);
                if *v < d.lo - tol || *v > d.hi + tol {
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

    fn objective_expr(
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
                    let mut cands: Vec<&str> = metrics.iter().map(|(m, _)| m.as_str()).collect();
                    cands.extend(ctx.iter().map(String::as_str));
                    let help = did_you_mean(n, cands.iter().copied()).or_else(|| {
                        Some(if params.iter().any(|p| &p.name == n) {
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
                        name: n.clone(),
                        span: e.span.miette(),
                        help,
                    });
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
                match args.as_slice() {
                    [ast::Arg::Quantity(q)] if q.unit.is_none() => Expr::Call(
                        func,
                        Box::new(self.objective_expr(&q.expr, eval, metrics, ctx, params, names)?),
                    ),
                    [ast::Arg::Quantity(q)] => {
                        let u = q.unit.as_ref().map_or(q.span, |u| u.span);
                        self.err(Error::UnitMismatch {
                            what: "an objective".into(),
                            expected: "plain numbers".into(),
                            found: q.unit.as_ref().map_or(String::new(), |u| u.symbol.clone()),
                            span: u.miette(),
                            help: Some(
                                "objectives are in the metrics' own units; remove the unit".into(),
                            ),
                        });
                        return None;
                    }
                    _ => {
                        self.err(Error::WrongCount {
                            what: format!("{}()", f.name),
                            expected: "one argument".into(),
                            found: args.len(),
                            span: e.span.miette(),
                        });
                        return None;
                    }
                }
            }
        })
    }

    /// `a ± b` where both sides are (abs/neg of) names with known, different units.
    fn unit_consistency(&mut self, e: &ast::Expr, metrics: &[(String, Unit)], ctx: &[ContextDim]) {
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

    fn constraint(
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
    fn linear(&mut self, e: &ast::Expr, params: &[Param]) -> Option<(BTreeMap<usize, f64>, f64)> {
        use ast::ExprKind as E;
        let nonlinear = |cx: &mut Cx, why: &str| {
            cx.err(Error::NonLinear {
                span: e.span.miette(),
                reason: why.to_string(),
            });
        };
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
                let (at, ac) = self.linear(a, params)?;
                let (bt, bc) = self.linear(b, params)?;
                match op {
                    ast::BinOpAst::Add | ast::BinOpAst::Sub => {
                        let s = if *op == ast::BinOpAst::Add { 1.0 } else { -1.0 };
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
                            nonlinear(self, "a product of parameters");
                            return None;
                        }
                    }
                    ast::BinOpAst::Div => {
                        if !bt.is_empty() {
                            nonlinear(self, "division by a parameter");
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
                            nonlinear(self, "a power of a parameter");
                            return None;
                        }
                        (BTreeMap::new(), ac.powf(bc))
                    }
                }
            }
            E::Call(..) => {
                nonlinear(self, "a function call");
                return None;
            }
        })
    }

    fn optimizer(&mut self, kind: &ast::Ident, settings: &[ast::Setting]) -> Option<OptimizerSpec> {
        let k = self.choice(kind, "optimizer", KINDS)?;
        let mut spec = default_optimizer(k);
        let mut seen: BTreeMap<&str, ast::Span> = BTreeMap::new();
        for s in settings {
            if let Some(first) = seen.get(s.key.name.as_str()) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "optimizer option",
                    name: s.key.name.clone(),
                    span: s.key.span.miette(),
                    first: first.miette(),
                });
                continue;
            }
            seen.insert(&s.key.name, s.key.span);
            self.optimizer_option(&mut spec, &s.key, &s.value);
        }
        Some(spec)
    }

    fn optimizer_option(&mut self, spec: &mut OptimizerSpec, key: &ast::Ident, value: &ast::Value) {
        const OPTIONS: [&str; 8] = [
            "init",
            "iterations",
            "acquisition",
            "kernel",
            "design",
            "beta",
            "candidates",
            "rho",
        ];
        let k = spec.kind;
        let applicable = match key.name.as_str() {
            "iterations" => true,
            "init" | "acquisition" | "kernel" | "design" | "beta" | "candidates" => {
                k != OptimizerKind::Random
            }
            "rho" => k == OptimizerKind::Parego,
            _ => {
                self.err(Error::UnknownName {
                    what: "optimizer option",
                    name: key.name.clone(),
                    span: key.span.miette(),
                    help: did_you_mean(&key.name, OPTIONS)
                        .or_else(|| Some(format!("options: {}", OPTIONS.join(", ")))),
                });
                return;
            }
        };
        if !applicable {
            self.err(Error::OptionNotApplicable {
                name: key.name.clone(),
                optimizer: kind_name(k).into(),
                span: key.span.miette(),
                help: Some(match key.name.as_str() {
                    "rho" => "rho is ParEGO's scalarisation weight".into(),
                    _ => "random search takes only `iterations`".into(),
                }),
            });
            return;
        }
        let what = format!("optimizer option '{}'", key.name);
        match key.name.as_str() {
            "init" | "iterations" | "candidates" => {
                let Some(q) = self.quantity_value(value, &what) else {
                    return;
                };
                let (lo, hi) = match key.name.as_str() {
                    "init" => (0, 100_000),
                    "iterations" => (0, 1_000_000),
                    _ => (1, 10_000_000),
                };
                if let Some(v) = self.integer(q, &what, lo, hi) {
                    match key.name.as_str() {
                        "init" => spec.init = v as usize,
                        "iterations" => spec.iterations = v as usize,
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
                if let Some(id) = self.name_value(value, &what) {
                    if let Some(a) = self.choice(
                        &id,
                        "acquisition",
                        &[
                            ("ei", AcquisitionKind::Ei),
                            ("ucb", AcquisitionKind::Ucb),
                            ("pi", AcquisitionKind::Pi),
                        ],
                    ) {
                        spec.acquisition = a;
                    }
                }
            }
            "kernel" => {
                if let Some(id) = self.name_value(value, &what) {
                    if let Some(a) = self.choice(
                        &id,
                        "kernel",
                        &[("matern52", KernelKind::Matern52), ("se", KernelKind::Se)],
                    ) {
                        spec.kernel = a;
                    }
                }
            }
            _ => {
                if let Some(id) = self.name_value(value, &what) {
                    if let Some(d) = self.choice(&id, "design", DESIGNS) {
                        spec.design = d;
                    }
                }
            }
        }
    }

    fn plan(&mut self, settings: &[ast::Setting]) -> Option<PlanSpec> {
        let mut spec = PlanSpec {
            steps: 4,
            candidates: 10_000,
            grid: 9,
        };
        let mut seen: BTreeMap<&str, ast::Span> = BTreeMap::new();
        for s in settings {
            if let Some(first) = seen.get(s.key.name.as_str()) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "plan option",
                    name: s.key.name.clone(),
                    span: s.key.span.miette(),
                    first: first.miette(),
                });
                continue;
            }
            seen.insert(&s.key.name, s.key.span);
            self.plan_option(&mut spec, &s.key, &s.value);
        }
        Some(spec)
    }

    fn plan_option(&mut self, spec: &mut PlanSpec, key: &ast::Ident, value: &ast::Value) {
        let (lo, hi) = match key.name.as_str() {
            "steps" => (1, 100),
            "candidates" => (1, 10_000_000),
            "grid" => (2, 1000),
            _ => {
                self.err(Error::UnknownName {
                    what: "plan option",
                    name: key.name.clone(),
                    span: key.span.miette(),
                    help: did_you_mean(&key.name, ["steps", "candidates", "grid"])
                        .or_else(|| Some("plan options: steps, candidates, grid".into())),
                });
                return;
            }
        };
        let what = format!("plan option '{}'", key.name);
        let Some(q) = self.quantity_value(value, &what) else {
            return;
        };
        if let Some(v) = self.integer(q, &what, lo, hi) {
            match key.name.as_str() {
                "steps" => spec.steps = v as usize,
                "candidates" => spec.candidates = v as usize,
                _ => spec.grid = v as usize,
            }
        }
    }

    fn figure(
        &mut self,
        kind: &ast::Ident,
        settings: &[ast::Setting],
        opt: Option<OptimizerKind>,
        has_plan: bool,
    ) -> Option<FigureSpec> {
        let k = self.choice(kind, "figure", FIGURES)?;
        let needs = match k {
            FigureKind::ParetoFront => {
                (!matches!(opt, Some(OptimizerKind::Parego | OptimizerKind::Ehvi)))
                    .then_some("optimizer parego or ehvi")
            }
            FigureKind::ContextGeneralisation | FigureKind::CompareCurve => {
                (opt != Some(OptimizerKind::Cbo)).then_some("optimizer cbo")
            }
            FigureKind::AccuracyMap | FigureKind::MazePath => (!has_plan).then_some("a plan"),
            _ => None,
        };
        if let Some(needs) = needs {
            self.err(Error::Conflict {
                what: format!("figure {} needs {needs}", kind.name),
                span: kind.span.miette(),
                label: format!("needs {needs}"),
                help: None,
            });
        }
        let mut spec = FigureSpec {
            kind: k,
            stat: Stat::Median,
            band: 0.65,
        };
        for s in settings {
            match s.key.name.as_str() {
                "stat" => {
                    if let Some(id) = self.name_value(&s.value, "stat") {
                        if let Some(st) = self.choice(
                            &id,
                            "stat",
                            &[("median", Stat::Median), ("mean", Stat::Mean)],
                        ) {
                            spec.stat = st;
                        }
                    }
                }
                "band" => {
                    let Some(q) = self.quantity_value(&s.value, "band") else {
                        continue;
                    };
                    if let Some(id) = q.as_name() {
                        let pct = id
                            .name
                            .strip_prefix('p')
                            .and_then(|d| d.parse::<u32>().ok());
                        match pct {
                            Some(p) if (1..100).contains(&p) => spec.band = f64::from(p) / 100.0,
                            _ => self.err(Error::WrongKind {
                                what: "band".into(),
                                expected: "a percentile like p65, or a number in (0, 1)".into(),
                                found: format!("'{}'", id.name),
                                span: id.span.miette(),
                            }),
                        }
                    } else if let Some(v) = self.number_in(q, "band", 0.0, 1.0, true) {
                        spec.band = v;
                    }
                }
                _ => self.err(Error::UnknownName {
                    what: "figure option",
                    name: s.key.name.clone(),
                    span: s.key.span.miette(),
                    help: did_you_mean(&s.key.name, ["stat", "band"])
                        .or_else(|| Some("figure options: stat, band".into())),
                }),
            }
        }
        needs.is_none().then_some(spec)
    }

    fn compare(
        &mut self,
        o: &ast::Ident,
        at: &[(ast::Ident, ast::ItemValue)],
        ctx_ast: Option<&ast::ContextAst>,
        ctx: Option<&ContextSpec>,
        st: &ast::Statement,
    ) -> Option<Compare> {
        let kind = self.choice(
            o,
            "compare",
            &[("bo", OptimizerKind::Bo), ("random", OptimizerKind::Random)],
        )?;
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
        let mut values: Vec<Option<f64>> = vec![None; ctx.dims.len()];
        let mut ok = true;
        for (name, v) in at {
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
        if !ok {
            return None;
        }
        let mut out = Vec::new();
        for (v, d) in values.iter().zip(&ctx.dims) {
            match v {
                Some(x) => {
                    let tol = 1e-9 * (d.hi - d.lo).abs().max(1.0);
                    if *x < d.lo - tol || *x > d.hi + tol {
                        self.err(Error::OutOfRange {
                            what: format!("the comparison context for '{}'", d.name),
                            value: fmt_q(*x, d.unit),
                            range: format!("[{}, {}]", fmt_q(d.lo, d.unit), fmt_q(d.hi, d.unit)),
                            span: st.span.miette(),
                        });
                        return None;
                    }
                    out.push(*x);
                }
                None => {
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
                        found: at.len(),
                        span: st.span.miette(),
                    });
                    return None;
                }
            }
        }
        Some(Compare {
            optimizer: kind,
            at: out,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn apply_override(
        &mut self,
        ov: &Override,
        opt: &mut Option<OptimizerSpec>,
        plan: &mut Option<PlanSpec>,
        trial: &mut f64,
        repeat: &mut usize,
        seed: &mut u64,
        timeout: &mut f64,
        failure: &mut FailurePolicy,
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
                        *repeat = n as usize;
                    }
                }
            }
            "seed" => {
                if let Some(q) = self.quantity_value(v, "seed") {
                    if let Some(n) = self.integer(q, "seed", 0, u64::MAX) {
                        *seed = n;
                    }
                }
            }
            "trial" => {
                if let Some(q) = self.quantity_value(v, "the trial length") {
                    if let Some(s) = self.seconds(q, "the trial length", 3600.0) {
                        *trial = s;
                    }
                }
            }
            "timeout" => {
                if let Some(q) = self.quantity_value(v, "the timeout") {
                    if let Some(s) = self.seconds(q, "the timeout", 86_400.0) {
                        *timeout = s;
                    }
                }
            }
            "on_failure" => {
                if let Some(id) = self.name_value(v, "on_failure") {
                    if let Some(f) = self.choice(&id, "on_failure", FAILURES) {
                        *failure = f;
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

const KINDS: &[(&str, OptimizerKind)] = &[
    ("random", OptimizerKind::Random),
    ("bo", OptimizerKind::Bo),
    ("cbo", OptimizerKind::Cbo),
    ("parego", OptimizerKind::Parego),
    ("ehvi", OptimizerKind::Ehvi),
];
const DESIGNS: &[(&str, InitialDesign)] = &[
    ("sobol", InitialDesign::Sobol),
    ("lhs", InitialDesign::Lhs),
    ("random", InitialDesign::Random),
];
const FAILURES: &[(&str, FailurePolicy)] = &[
    ("skip", FailurePolicy::Skip),
    ("penalize", FailurePolicy::Penalize),
    ("abort", FailurePolicy::Abort),
];
/// Figure kinds by name (snake_case of [`FigureKind`]).
pub const FIGURES: &[(&str, FigureKind)] = &[
    ("learning_curve", FigureKind::LearningCurve),
    ("pareto_front", FigureKind::ParetoFront),
    ("context_generalisation", FigureKind::ContextGeneralisation),
    ("compare_curve", FigureKind::CompareCurve),
    ("accuracy_map", FigureKind::AccuracyMap),
    ("maze_path", FigureKind::MazePath),
    ("cpg_trace", FigureKind::CpgTrace),
    ("gait_pattern", FigureKind::GaitPattern),
];

fn kind_name(k: OptimizerKind) -> &'static str {
    KINDS.iter().find(|(_, v)| *v == k).map_or("?", |(n, _)| n)
}

/// Defaults: bo/cbo/parego init 10, iterations 40, ei, matern52, sobol, beta 2,
/// candidates 2000, rho 0.05; random init 0.
pub fn default_optimizer(kind: OptimizerKind) -> OptimizerSpec {
    OptimizerSpec {
        kind,
        init: if kind == OptimizerKind::Random { 0 } else { 10 },
        iterations: 40,
        acquisition: AcquisitionKind::Ei,
        kernel: KernelKind::Matern52,
        design: InitialDesign::Sobol,
        rho: 0.05,
        beta: 2.0,
        candidates: 2000,
    }
}

fn value_kind(v: &ast::Value) -> &'static str {
    match v {
        ast::Value::Maze(_) => "a maze",
        ast::Value::Str(_) => "a string",
        ast::Value::Point(_) => "a point",
        ast::Value::Quantity(_) => "a value",
    }
}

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
