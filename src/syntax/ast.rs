//! The spanned syntax tree: the shape of the text, nothing resolved. Spans are byte offsets
//! into the source the tree was parsed from.

// Trees are small and short-lived; boxing variants would only add noise.
#![allow(clippy::large_enum_variant)]

use crate::diag::SourceFile;
use std::fmt;
use std::sync::Arc;

/// Byte range `start..end` in the source.
#[derive(Clone, Copy, PartialEq, Eq, Default)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }
    pub fn to(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
    pub fn miette(self) -> miette::SourceSpan {
        crate::diag::span(self.start, self.end)
    }
}

impl fmt::Debug for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

/// A name with its span.
#[derive(Clone, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

impl fmt::Debug for Ident {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}@{:?}", self.name, self.span)
    }
}

/// A parsed file.
#[derive(Debug, Clone)]
pub struct Ast {
    pub source: Arc<SourceFile>,
    pub items: Vec<Item>,
}

#[derive(Debug, Clone)]
pub enum Item {
    Experiment(ExperimentAst),
    GaitTable(GaitTableAst),
}

#[derive(Debug, Clone)]
pub struct ExperimentAst {
    pub name: Ident,
    pub statements: Vec<Statement>,
    pub span: Span,
    /// Some statements failed to parse (recovery mode): the checker skips "missing" errors.
    pub incomplete: bool,
    /// First words of the statements that failed to parse (recovery mode), so the checker
    /// can avoid follow-on errors (e.g. a broken `evaluator` line).
    pub failed: Vec<String>,
}

#[derive(Debug, Clone)]
pub struct GaitTableAst {
    pub name: Ident,
    pub phases: Vec<Quantity>,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub struct Statement {
    pub kind: StatementKind,
    /// The statement's keyword (for "defined twice" labels).
    pub keyword: Span,
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SenseAst {
    Maximize,
    Minimize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CmpOp {
    Le,
    Ge,
}

#[derive(Debug, Clone)]
pub enum StatementKind {
    Robot {
        model: Ident,
        settings: Vec<Setting>,
    },
    EvaluatorCommand(StringLit),
    EvaluatorBenchmark(Ident),
    GaitTable(GaitTableAst),
    Gait(GaitAst),
    Param {
        name: Ident,
        range: RangeAst,
    },
    Context(ContextAst),
    Constraint {
        lhs: Expr,
        op: CmpOp,
        rhs: Expr,
    },
    Objective {
        sense: SenseAst,
        expr: Expr,
    },
    Optimizer {
        kind: Ident,
        settings: Vec<Setting>,
    },
    Design(Ident),
    Trial(Quantity),
    Repeat(Quantity),
    Seed(Quantity),
    Compare {
        optimizer: Ident,
        at: Vec<(Ident, ItemValue)>,
    },
    Data {
        path: StringLit,
        experiment: Option<Ident>,
    },
    Plan(Vec<Setting>),
    Figure {
        kind: Ident,
        settings: Vec<Setting>,
    },
    OnFailure(Ident),
    Timeout(Quantity),
}

#[derive(Debug, Clone)]
pub struct StringLit {
    /// Unescaped contents.
    pub value: String,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub enum GaitAst {
    Named(Ident),
    Each(Vec<Ident>),
    /// `gait free` (`None`: default names) or `gait free(p1, ..., p6)`.
    Free {
        span: Span,
        params: Option<Vec<Ident>>,
    },
}

#[derive(Debug, Clone)]
pub struct RangeAst {
    pub lo: Quantity,
    pub hi: Quantity,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub struct ContextAst {
    pub name: Ident,
    /// One entry for `context slope in [..]` (named like the context), several for
    /// `context target (target_x in [..], target_y in [..])`.
    pub dims: Vec<(Ident, RangeAst)>,
    /// True when dimensions were listed in parentheses.
    pub grouped: bool,
    pub train: Option<Values>,
    pub test: Option<Values>,
    pub span: Span,
}

/// A set of context values.
#[derive(Debug, Clone)]
pub enum Values {
    List(Vec<ItemValue>, Span),
    Interval(Interval),
    /// One quantity or a call like `polar(4 cm, -45 deg .. 45 deg, 5)`.
    One(Quantity),
}

#[derive(Debug, Clone)]
pub struct Interval {
    pub lo: Quantity,
    pub hi: Quantity,
    pub step: Option<Quantity>,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub enum ItemValue {
    Point(Point),
    Quantity(Quantity),
}

impl ItemValue {
    pub fn span(&self) -> Span {
        match self {
            ItemValue::Point(p) => p.span,
            ItemValue::Quantity(q) => q.span,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Point {
    pub coords: Vec<Quantity>,
    pub span: Span,
}

/// An expression with an optional unit (`30 deg`, `-pi`, `slope`, `polar(4 cm, 10 deg)`).
#[derive(Debug, Clone)]
pub struct Quantity {
    pub expr: Expr,
    pub unit: Option<UnitAst>,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub struct UnitAst {
    pub symbol: String,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub struct Setting {
    pub key: Ident,
    pub value: Value,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub enum Value {
    Maze(MazeAst),
    Str(StringLit),
    Point(Point),
    Quantity(Quantity),
}

impl Value {
    pub fn span(&self) -> Span {
        match self {
            Value::Maze(m) => m.span,
            Value::Str(s) => s.span,
            Value::Point(p) => p.span,
            Value::Quantity(q) => q.span,
        }
    }
}

#[derive(Debug, Clone)]
pub struct MazeAst {
    pub walls: Vec<(Vec<Point>, Span)>,
    pub starts: Vec<(Point, Option<Quantity>, Span)>,
    pub goals: Vec<(Point, Quantity, Span)>,
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOpAst {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug, Clone)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub enum ExprKind {
    /// The literal as written and its value.
    Num(f64),
    Var(String),
    Neg(Box<Expr>),
    Bin(BinOpAst, Box<Expr>, Box<Expr>),
    Call(Ident, Vec<Arg>),
}

#[derive(Debug, Clone)]
pub enum Arg {
    Point(Point),
    Interval(Interval),
    Quantity(Quantity),
}

impl Arg {
    pub fn span(&self) -> Span {
        match self {
            Arg::Point(p) => p.span,
            Arg::Interval(i) => i.span,
            Arg::Quantity(q) => q.span,
        }
    }
}

impl Expr {
    /// The name when the expression is a bare name.
    pub fn as_var(&self) -> Option<&str> {
        match &self.kind {
            ExprKind::Var(v) => Some(v),
            _ => None,
        }
    }
}

impl Quantity {
    /// `Some(name)` for a bare name without a unit (`slope`, `ei`, `p65`).
    pub fn as_name(&self) -> Option<Ident> {
        match (&self.expr.kind, &self.unit) {
            (ExprKind::Var(v), None) => Some(Ident {
                name: v.clone(),
                span: self.expr.span,
            }),
            _ => None,
        }
    }
}
