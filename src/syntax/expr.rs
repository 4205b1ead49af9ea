//! The tree of expressions: sums, products, negation, powers (right-associative), calls and
//! atoms, with the operand count bounded by [`MAX_OPERANDS`](super::MAX_OPERANDS) so the
//! tree stays shallow.

use super::*;

/// Builds an expression, bounding the number of operands so the tree stays shallow.
pub(super) fn build_expr(pair: Pair<'_, Rule>, off: usize) -> B<Expr> {
    let span = sp(&pair, off);
    let mut count = 0usize;
    let e = expr_sum(pair, off, &mut count)?;
    if count > MAX_OPERANDS {
        return Err(Error::TooLong {
            count,
            limit: MAX_OPERANDS,
            span: span.miette(),
        });
    }
    Ok(e)
}

pub(super) fn too_long(count: &mut usize, span: ast::Span) -> B<()> {
    *count += 1;
    if *count > MAX_OPERANDS * 4 {
        // Stop building early; the caller reports the length.
        return Err(Error::TooLong {
            count: *count,
            limit: MAX_OPERANDS,
            span: span.miette(),
        });
    }
    Ok(())
}

pub(super) fn fold_left<'a>(
    pair: Pair<'a, Rule>,
    off: usize,
    count: &mut usize,
    operand: fn(Pair<'a, Rule>, usize, &mut usize) -> B<Expr>,
) -> B<Expr> {
    let mut inner = pair.into_inner();
    let mut acc = operand(next(&mut inner, off)?, off, count)?;
    while let Some(op) = inner.next() {
        let rhs = operand(next(&mut inner, off)?, off, count)?;
        let op = match op.as_str() {
            "+" => BinOpAst::Add,
            "-" => BinOpAst::Sub,
            "*" => BinOpAst::Mul,
            _ => BinOpAst::Div,
        };
        let span = acc.span.to(rhs.span);
        acc = Expr {
            kind: ExprKind::Bin(op, Box::new(acc), Box::new(rhs)),
            span,
        };
    }
    Ok(acc)
}

pub(super) fn expr_sum(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
    fold_left(pair, off, count, expr_term)
}

pub(super) fn expr_term(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
    fold_left(pair, off, count, expr_unary)
}

pub(super) fn expr_unary(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
    let span = sp(&pair, off);
    let mut negs = Vec::new();
    let mut base = None;
    for p in pair.into_inner() {
        match p.as_rule() {
            Rule::neg => negs.push(sp(&p, off)),
            _ => base = Some(expr_power(p, off, count)?),
        }
    }
    let mut e = base.ok_or_else(|| internal(span.start))?;
    for n in negs.into_iter().rev() {
        too_long(count, span)?;
        let s = n.to(e.span);
        e = Expr {
            kind: ExprKind::Neg(Box::new(e)),
            span: s,
        };
    }
    Ok(e)
}

pub(super) fn expr_power(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
    let mut atoms = Vec::new();
    for p in pair.into_inner() {
        if p.as_rule() != Rule::pow_op {
            atoms.push(expr_atom(p, off, count)?);
        }
    }
    let mut acc = atoms.pop().ok_or_else(|| internal(off))?;
    while let Some(base) = atoms.pop() {
        let span = base.span.to(acc.span);
        acc = Expr {
            kind: ExprKind::Bin(BinOpAst::Pow, Box::new(base), Box::new(acc)),
            span,
        };
    }
    Ok(acc)
}

pub(super) fn expr_atom(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
    let span = sp(&pair, off);
    too_long(count, span)?;
    Ok(match pair.as_rule() {
        Rule::number => Expr {
            kind: ExprKind::Num(pair.as_str().parse::<f64>().unwrap_or(f64::NAN)),
            span,
        },
        Rule::ident => Expr {
            kind: ExprKind::Var(pair.as_str().to_string()),
            span,
        },
        Rule::call => {
            let mut inner = pair.into_inner();
            let name = ident(&next(&mut inner, off)?, off);
            let mut args = Vec::new();
            for a in inner {
                let aspan = sp(&a, off);
                let mut ai = a.into_inner();
                let first = next(&mut ai, off)?;
                args.push(match first.as_rule() {
                    Rule::point => Arg::Point(build_point(first, off)?),
                    _ => {
                        let q = build_quantity(first, off)?;
                        match ai.next() {
                            Some(tail) => Arg::Interval(build_interval(q, tail, aspan, off)?),
                            None => Arg::Quantity(q),
                        }
                    }
                });
            }
            Expr {
                kind: ExprKind::Call(name, args),
                span,
            }
        }
        Rule::expr => expr_sum(pair, off, count)?,
        _ => return Err(internal(span.start)),
    })
}
