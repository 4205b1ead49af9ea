//! Value readers shared by every statement family: constant expressions, quantities in
//! their units, ranges, integers, seconds, names and keyword choices.

use super::*;

pub(super) fn fmt_num(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == r.trunc() && r.abs() < 1e15 {
        format!("{}", r as i64)
    } else {
        format!("{r}")
    }
}

pub(super) fn fmt_q(v: f64, unit: Unit) -> String {
    if unit == Unit::None {
        fmt_num(v)
    } else {
        format!("{} {}", fmt_num(v), unit.symbol())
    }
}

pub(super) fn value_kind(v: &ast::Value) -> &'static str {
    match v {
        ast::Value::Maze(_) => "a maze",
        ast::Value::Str(_) => "a string",
        ast::Value::Point(_) => "a point",
        ast::Value::Quantity(_) => "a value",
    }
}

impl Cx {
    /// Evaluates a constant expression (numbers, pi, + - * / ^, sin, cos, sqrt, abs).
    pub(super) fn constant(&mut self, e: &ast::Expr) -> Option<f64> {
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

    pub(super) fn unitless_arg(
        &mut self,
        fname: &str,
        args: &[ast::Arg],
        span: ast::Span,
    ) -> Option<f64> {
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
    pub(super) fn quantity(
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
    pub(super) fn quantity_as(&mut self, q: &ast::Quantity, what: &str, unit: Unit) -> Option<f64> {
        let (v, u) = self.quantity(q, what, dim(unit), unit)?;
        Some(v * u.scale() / unit.scale())
    }

    /// A range; the unit is the lower bound's (or the upper's, or `default`). For names without
    /// a fixed dimension (`want == None` and `free`), the written unit decides.
    pub(super) fn range(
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

    pub(super) fn integer(
        &mut self,
        q: &ast::Quantity,
        what: &str,
        lo: u64,
        hi: u64,
    ) -> Option<u64> {
        // A plain integer literal is read exactly from its text: through f64 a seed above
        // 2^53 would lose its last bits, and one above u64::MAX would saturate.
        if let (ast::ExprKind::Num(_), None) = (&q.expr.kind, &q.unit) {
            let text = self.src.text.get(q.expr.span.start..q.expr.span.end);
            if let Some(digits) =
                text.filter(|t| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()))
            {
                return match digits.parse::<u64>() {
                    Ok(n) if (lo..=hi).contains(&n) => Some(n),
                    _ => {
                        self.err(Error::OutOfRange {
                            what: what.to_string(),
                            value: match digits.trim_start_matches('0') {
                                "" => "0".to_string(),
                                shown => shown.to_string(),
                            },
                            range: format!("{lo}..={hi}"),
                            span: q.span.miette(),
                        });
                        None
                    }
                };
            }
        }
        let (v, _) = self.quantity(q, what, Dim::None, Unit::None)?;
        self.integer_value(v, q.span, what, lo, hi)
    }

    pub(super) fn integer_value(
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
        // `u64::MAX as f64` rounds up to 2^64, so the top of a u64 range is exclusive there.
        let above = v > hi as f64 || (hi == u64::MAX && v >= 18_446_744_073_709_551_616.0);
        if v < lo as f64 || above {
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

    pub(super) fn number_in(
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
    pub(super) fn seconds(&mut self, q: &ast::Quantity, what: &str, max: f64) -> Option<f64> {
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

    pub(super) fn name_value(&mut self, v: &ast::Value, what: &str) -> Option<ast::Ident> {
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

    pub(super) fn quantity_value<'a>(
        &mut self,
        v: &'a ast::Value,
        what: &str,
    ) -> Option<&'a ast::Quantity> {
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

    pub(super) fn choice<T: Copy>(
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
}
