//! The tree of statements: experiments, gait tables and every statement kind, each from its
//! pest pair.

use super::*;

pub(super) fn build_experiment(pair: Pair<'_, Rule>, off: usize) -> B<ExperimentAst> {
    let span = sp(&pair, off);
    let mut inner = pair.into_inner();
    let _kw = next(&mut inner, off)?;
    let name = ident(&next(&mut inner, off)?, off);
    let mut statements = Vec::new();
    for p in inner {
        statements.push(build_statement(p, off)?);
    }
    Ok(ExperimentAst {
        name,
        statements,
        span,
        incomplete: false,
        failed: Vec::new(),
    })
}

pub(super) fn build_gait_table(pair: Pair<'_, Rule>, off: usize) -> B<GaitTableAst> {
    let span = sp(&pair, off);
    let mut inner = pair.into_inner();
    let _kw = next(&mut inner, off)?;
    let name = ident(&next(&mut inner, off)?, off);
    let mut phases = Vec::new();
    for p in inner {
        phases.push(build_quantity(p, off)?);
    }
    Ok(GaitTableAst { name, phases, span })
}

pub(super) fn build_statement(pair: Pair<'_, Rule>, off: usize) -> B<Statement> {
    let span = sp(&pair, off);
    let rule = pair.as_rule();
    if rule == Rule::gait_table {
        let keyword = pair
            .clone()
            .into_inner()
            .next()
            .map_or(span, |k| sp(&k, off));
        return Ok(Statement {
            kind: StatementKind::GaitTable(build_gait_table(pair, off)?),
            keyword,
            span,
        });
    }
    let mut inner = pair.into_inner();
    let kw = next(&mut inner, off)?;
    let keyword = sp(&kw, off);
    let name = |inner: &mut Pairs<'_, Rule>| -> B<Ident> { Ok(ident(&next(inner, off)?, off)) };
    let quantity =
        |inner: &mut Pairs<'_, Rule>| -> B<Quantity> { build_quantity(next(inner, off)?, off) };
    let kind = match rule {
        Rule::robot_stmt => StatementKind::Robot {
            model: name(&mut inner)?,
            settings: optional_settings(&mut inner, off)?,
        },
        Rule::evaluator_stmt => evaluator(&mut inner, off)?,
        Rule::gait_stmt => StatementKind::Gait(gait(next(&mut inner, off)?, off)),
        Rule::param_stmt => {
            let name = name(&mut inner)?;
            let _in = next(&mut inner, off)?;
            let range = build_range(next(&mut inner, off)?, off)?;
            StatementKind::Param { name, range }
        }
        Rule::context_stmt => StatementKind::Context(context(inner, span, off)?),
        Rule::constraint_stmt => constraint(&mut inner, off)?,
        Rule::objective_stmt => {
            let sense = if kw.as_rule() == Rule::kw_maximize {
                SenseAst::Maximize
            } else {
                SenseAst::Minimize
            };
            let expr = build_expr(next(&mut inner, off)?, off)?;
            StatementKind::Objective { sense, expr }
        }
        Rule::optimizer_stmt => StatementKind::Optimizer {
            kind: name(&mut inner)?,
            settings: optional_settings(&mut inner, off)?,
        },
        Rule::design_stmt => StatementKind::Design(name(&mut inner)?),
        Rule::trial_stmt => StatementKind::Trial(quantity(&mut inner)?),
        Rule::repeat_stmt => StatementKind::Repeat(quantity(&mut inner)?),
        Rule::seed_stmt => StatementKind::Seed(quantity(&mut inner)?),
        Rule::timeout_stmt => StatementKind::Timeout(quantity(&mut inner)?),
        Rule::compare_stmt => compare(inner, off)?,
        Rule::data_stmt => data(inner, off)?,
        Rule::plan_stmt => StatementKind::Plan(build_settings(next(&mut inner, off)?, off)?),
        Rule::figure_stmt => StatementKind::Figure {
            kind: name(&mut inner)?,
            settings: optional_settings(&mut inner, off)?,
        },
        Rule::on_failure_stmt => StatementKind::OnFailure(name(&mut inner)?),
        _ => return Err(internal(span.start)),
    };
    Ok(Statement {
        kind,
        keyword,
        span,
    })
}

/// `{ key = value, ... }` when present, else none.
fn optional_settings(inner: &mut Pairs<'_, Rule>, off: usize) -> B<Vec<Setting>> {
    match inner.next() {
        Some(s) => build_settings(s, off),
        None => Ok(Vec::new()),
    }
}

/// `evaluator command "..."` or `evaluator benchmark NAME`.
fn evaluator(inner: &mut Pairs<'_, Rule>, off: usize) -> B<StatementKind> {
    // The keyword is the whole `evaluator`; the next pair is command or benchmark.
    let which = next(inner, off)?;
    let r = which.as_rule();
    let mut w = which.into_inner();
    let _kw2 = next(&mut w, off)?;
    let arg = next(&mut w, off)?;
    Ok(if r == Rule::evaluator_command {
        StatementKind::EvaluatorCommand(build_string(&arg, off))
    } else {
        StatementKind::EvaluatorBenchmark(ident(&arg, off))
    })
}

/// `gait NAME`, `gait each [A, B, ...]` or `gait free [(a, b, ...)]`.
fn gait(g: Pair<'_, Rule>, off: usize) -> GaitAst {
    let gspan = sp(&g, off);
    let names = |g: Pair<'_, Rule>| -> Vec<Ident> {
        g.into_inner()
            .filter(|p| p.as_rule() == Rule::ident)
            .map(|p| ident(&p, off))
            .collect()
    };
    match g.as_rule() {
        Rule::gait_each => GaitAst::Each(names(g)),
        Rule::gait_free => {
            let names = names(g);
            GaitAst::Free {
                span: gspan,
                params: if names.is_empty() { None } else { Some(names) },
            }
        }
        _ => GaitAst::Named(ident(&g, off)),
    }
}

/// `context NAME in [lo, hi]` or `context NAME (a in [..], b in [..])`, with optional
/// `train` and `test` values.
fn context(mut inner: Pairs<'_, Rule>, span: ast::Span, off: usize) -> B<ContextAst> {
    let name = ident(&next(&mut inner, off)?, off);
    let mut dims = Vec::new();
    let mut grouped = false;
    let mut train = None;
    let mut test = None;
    for p in inner {
        match p.as_rule() {
            Rule::kw_in => {}
            Rule::range => dims.push((name.clone(), build_range(p, off)?)),
            Rule::context_dims => {
                grouped = true;
                for d in p.into_inner() {
                    let mut di = d.into_inner();
                    let dn = ident(&next(&mut di, off)?, off);
                    let _in = next(&mut di, off)?;
                    let r = build_range(next(&mut di, off)?, off)?;
                    dims.push((dn, r));
                }
            }
            Rule::context_train | Rule::context_test => {
                let is_train = p.as_rule() == Rule::context_train;
                let mut vi = p.into_inner();
                let _kw = next(&mut vi, off)?;
                let v = build_values(next(&mut vi, off)?, off)?;
                if is_train {
                    train = Some(v);
                } else {
                    test = Some(v);
                }
            }
            _ => {}
        }
    }
    Ok(ContextAst {
        name,
        dims,
        grouped,
        train,
        test,
        span,
    })
}

/// `constraint LHS <= RHS` (or `>=`).
fn constraint(inner: &mut Pairs<'_, Rule>, off: usize) -> B<StatementKind> {
    let lhs = build_expr(next(inner, off)?, off)?;
    let op = next(inner, off)?;
    let op = if op.as_str() == "<=" {
        CmpOp::Le
    } else {
        CmpOp::Ge
    };
    let rhs = build_expr(next(inner, off)?, off)?;
    Ok(StatementKind::Constraint { lhs, op, rhs })
}

/// `compare OPT at name = value, ...`.
fn compare(mut inner: Pairs<'_, Rule>, off: usize) -> B<StatementKind> {
    let optimizer = ident(&next(&mut inner, off)?, off);
    let mut at = Vec::new();
    for p in inner {
        if p.as_rule() == Rule::compare_at {
            let mut ci = p.into_inner();
            let n = ident(&next(&mut ci, off)?, off);
            let v = build_item_value(next(&mut ci, off)?, off)?;
            at.push((n, v));
        }
    }
    Ok(StatementKind::Compare { optimizer, at })
}

/// `data from "file.flik" [experiment NAME]`.
fn data(mut inner: Pairs<'_, Rule>, off: usize) -> B<StatementKind> {
    let _from = next(&mut inner, off)?;
    let path = build_string(&next(&mut inner, off)?, off);
    let experiment = inner
        .find(|p| p.as_rule() == Rule::ident)
        .map(|p| ident(&p, off));
    Ok(StatementKind::Data { path, experiment })
}
