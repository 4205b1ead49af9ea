//! Diagnostics: every error a spec, its file or a `--set` argument can have, with codes,
//! spans, help, exit codes, and a deterministic plain-text renderer.
//!
//! Errors are `thiserror` + `miette::Diagnostic` enums (so they carry `flik::E0xx` codes,
//! `#[label]` spans and `#[help]` suggestions). Rendering is done here, not by miette's
//! graphical handler, so output is stable across terminals and snapshot-friendly:
//!
//! ```text
//! error[flik::E010]: unknown gait 'rippel'
//!   --> specs/x.flik:3:11
//!    |
//!  3 |   gait rippel
//!    |        ^^^^^^ not a gait
//!    |
//!    = help: did you mean 'ripple'?
//! ```

use miette::{Diagnostic, SourceSpan};
use std::fmt;
use std::sync::Arc;
use thiserror::Error;

/// Process exit codes.
pub mod exit {
    pub const OK: i32 = 0;
    /// The spec (or a `--set` value) has errors.
    pub const SPEC: i32 = 1;
    /// Bad command-line usage or an unreadable file.
    pub const USAGE: i32 = 2;
    /// A stage that is not built yet.
    pub const NOT_BUILT: i32 = 3;
    /// The run itself failed (I/O, a refused resume, an evaluator that cannot start).
    pub const RUN: i32 = 4;
}

/// Name prefix of `--set` argument sources; errors in them are usage errors (exit 2).
pub const SET_SOURCE_PREFIX: &str = "--set #";

/// A text that diagnostics point into: a spec file, or one `--set` argument.
pub struct SourceFile {
    /// What the renderer prints before `:line:col` (a path, or `--set #2`).
    pub name: String,
    pub text: String,
}

impl SourceFile {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Arc<SourceFile> {
        Arc::new(SourceFile {
            name: name.into(),
            text: text.into(),
        })
    }

    /// 1-based line and column (in characters) of a byte offset, clamped to the text.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = floor_char_boundary(&self.text, offset.min(self.text.len()));
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = self.text[line_start..offset].chars().count() + 1;
        (line, col)
    }
}

impl fmt::Debug for SourceFile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "SourceFile({:?})", self.name)
    }
}

fn floor_char_boundary(text: &str, mut offset: usize) -> usize {
    while offset > 0 && !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// Whether an error is the spec's fault (exit 1) or the command line's (exit 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorClass {
    Spec,
    Usage,
}

/// Every error flik reports before running anything.
#[derive(Debug, Error, Diagnostic)]
pub enum Error {
    #[error("syntax error: {message}")]
    #[diagnostic(code(flik::E001))]
    Syntax {
        message: String,
        #[label("{label}")]
        span: SourceSpan,
        label: String,
        #[help]
        help: Option<String>,
    },
    #[error("the file is not valid UTF-8")]
    #[diagnostic(
        code(flik::E002),
        help("flik files are UTF-8 text; is this a binary file?")
    )]
    InvalidUtf8 {
        #[label("invalid byte here")]
        span: SourceSpan,
    },
    #[error("brackets nested {depth} deep (at most {limit} allowed)")]
    #[diagnostic(code(flik::E003))]
    TooDeep {
        depth: usize,
        limit: usize,
        #[label("too deep from here")]
        span: SourceSpan,
    },
    #[error("expression has {count} operands (at most {limit} allowed)")]
    #[diagnostic(code(flik::E004), help("split the expression or simplify it"))]
    TooLong {
        count: usize,
        limit: usize,
        #[label("this expression")]
        span: SourceSpan,
    },
    #[error("unknown {what} '{name}'")]
    #[diagnostic(code(flik::E010))]
    UnknownName {
        /// "gait", "metric", "parameter", "option", ...
        what: &'static str,
        name: String,
        #[label("not a known {what}")]
        span: SourceSpan,
        #[help]
        help: Option<String>,
    },
    #[error("'{name}' is not a valid value for {option}")]
    #[diagnostic(code(flik::E011))]
    BadChoice {
        option: String,
        name: String,
        #[label("expected one of: {choices}")]
        span: SourceSpan,
        choices: String,
        #[help]
        help: Option<String>,
    },
    #[error("{what} must be {expected}, found {found}")]
    #[diagnostic(code(flik::E012))]
    WrongKind {
        what: String,
        expected: String,
        found: String,
        #[label("expected {expected}")]
        span: SourceSpan,
    },
    #[error("unit mismatch: {what} takes {expected}, not {found}")]
    #[diagnostic(code(flik::E020))]
    UnitMismatch {
        what: String,
        expected: String,
        found: String,
        #[label("{found}")]
        span: SourceSpan,
        #[help]
        help: Option<String>,
    },
    #[error("'{left}' is in {left_unit} but '{right}' is in {right_unit}")]
    #[diagnostic(
        code(flik::E021),
        help("objectives see metrics and contexts in their own units; declare the context in the metric's unit")
    )]
    MixedUnits {
        left: String,
        left_unit: String,
        right: String,
        right_unit: String,
        #[label("adds {left_unit} and {right_unit}")]
        span: SourceSpan,
    },
    #[error("empty range: {lo} is not below {hi}")]
    #[diagnostic(code(flik::E022), help("write the smaller bound first"))]
    EmptyRange {
        lo: String,
        hi: String,
        #[label("empty")]
        span: SourceSpan,
    },
    #[error("{what} {value} is outside {range}")]
    #[diagnostic(code(flik::E023))]
    OutOfRange {
        what: String,
        value: String,
        range: String,
        #[label("outside {range}")]
        span: SourceSpan,
    },
    #[error("{what} must be a whole number, found {value}")]
    #[diagnostic(code(flik::E024))]
    NotInteger {
        what: String,
        value: String,
        #[label("not a whole number")]
        span: SourceSpan,
    },
    #[error("this number is not finite")]
    #[diagnostic(
        code(flik::E025),
        help("numbers must be finite; check for overflow or division by zero")
    )]
    NotFinite {
        #[label("evaluates to {value}")]
        span: SourceSpan,
        value: String,
    },
    #[error("{what} '{name}' is defined twice")]
    #[diagnostic(code(flik::E030))]
    Duplicate {
        what: &'static str,
        name: String,
        #[label("defined again here")]
        span: SourceSpan,
        #[label("first defined here")]
        first: SourceSpan,
    },
    #[error("experiment '{experiment}' has no {what}")]
    #[diagnostic(code(flik::E031))]
    Missing {
        experiment: String,
        what: &'static str,
        #[label("this experiment")]
        span: SourceSpan,
        #[help]
        help: String,
    },
    #[error("{optimizer} takes {expected} objective(s), found {found}")]
    #[diagnostic(code(flik::E032))]
    ObjectiveCount {
        optimizer: String,
        expected: &'static str,
        found: usize,
        #[label("{optimizer}")]
        span: SourceSpan,
        #[help]
        help: String,
    },
    #[error("contexts need the contextual optimizer (cbo), not {optimizer}")]
    #[diagnostic(
        code(flik::E033),
        help("write `optimizer cbo {{ ... }}`, or remove the context")
    )]
    ContextWithoutCbo {
        optimizer: String,
        #[label("a context")]
        span: SourceSpan,
    },
    #[error("cbo needs a context")]
    #[diagnostic(
        code(flik::E034),
        help(
            "add e.g. `context slope in [0 deg, 30 deg] train [5 deg, 10 deg, 15 deg]`, or use bo"
        )
    )]
    CboWithoutContext {
        #[label("contextual optimizer")]
        span: SourceSpan,
    },
    #[error("{what}")]
    #[diagnostic(code(flik::E035))]
    Conflict {
        what: String,
        #[label("{label}")]
        span: SourceSpan,
        label: String,
        #[help]
        help: Option<String>,
    },
    #[error("constraint is not linear in the parameters")]
    #[diagnostic(
        code(flik::E036),
        help("write sums of `number * param` on each side, e.g. `amp_l + amp_r <= 1.5`")
    )]
    NonLinear {
        #[label("{reason}")]
        span: SourceSpan,
        reason: String,
    },
    #[error("constraint excludes every point of the parameter box")]
    #[diagnostic(code(flik::E037), help("{min}"))]
    Infeasible {
        min: String,
        #[label("never satisfied")]
        span: SourceSpan,
    },
    #[error("{what} needs {expected}, found {found}")]
    #[diagnostic(code(flik::E038))]
    WrongCount {
        what: String,
        expected: String,
        found: usize,
        #[label("{found} here")]
        span: SourceSpan,
    },
    #[error("context '{name}' is never used")]
    #[diagnostic(code(flik::E039))]
    UnusedContext {
        name: String,
        #[label("declared here")]
        span: SourceSpan,
        #[help]
        help: String,
    },
    #[error("the free gait's phase parameter '{name}' is not declared")]
    #[diagnostic(code(flik::E040), help("add `param {name} in [0, 2 * pi]`"))]
    MissingPhaseParam {
        name: String,
        #[label("free gait")]
        span: SourceSpan,
    },
    #[error("'{name}' is not used by {optimizer}")]
    #[diagnostic(code(flik::E041))]
    OptionNotApplicable {
        name: String,
        optimizer: String,
        #[label("not a {optimizer} option")]
        span: SourceSpan,
        #[help]
        help: Option<String>,
    },
    #[error("benchmark {benchmark} takes parameters {expected}")]
    #[diagnostic(code(flik::E042))]
    BenchmarkParams {
        benchmark: String,
        expected: String,
        #[label("{found}")]
        span: SourceSpan,
        found: String,
    },
    #[error("'{name}' is both a {first_kind} and a {second_kind}")]
    #[diagnostic(code(flik::E043), help("rename one of them"))]
    NameClash {
        name: String,
        first_kind: &'static str,
        second_kind: &'static str,
        #[label("clashes")]
        span: SourceSpan,
    },
    #[error("bad --set argument: {message}")]
    #[diagnostic(code(flik::E050))]
    BadSet {
        message: String,
        #[label("{label}")]
        span: SourceSpan,
        label: String,
        #[help]
        help: Option<String>,
    },
    #[error("cannot read '{path}': {reason}")]
    #[diagnostic(code(flik::E051))]
    Io { path: String, reason: String },
    #[error("{message}")]
    #[diagnostic(code(flik::E052))]
    Reuse {
        message: String,
        #[label("{label}")]
        span: SourceSpan,
        label: String,
    },
}

impl Error {
    pub fn class(&self) -> ErrorClass {
        match self {
            Error::BadSet { .. } | Error::Io { .. } => ErrorClass::Usage,
            _ => ErrorClass::Spec,
        }
    }
}

/// An error with the text it points into.
#[derive(Debug)]
pub struct Located {
    pub source: Option<Arc<SourceFile>>,
    pub error: Error,
}

/// Every error found, in order. `Display` renders the full report.
#[derive(Debug, Default)]
pub struct Diagnostics {
    pub items: Vec<Located>,
}

impl Diagnostics {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn one(source: Option<Arc<SourceFile>>, error: Error) -> Self {
        Diagnostics {
            items: vec![Located { source, error }],
        }
    }
    pub fn push(&mut self, source: &Arc<SourceFile>, error: Error) {
        self.items.push(Located {
            source: Some(source.clone()),
            error,
        });
    }
    pub fn extend(&mut self, other: Diagnostics) {
        self.items.extend(other.items);
    }
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
    pub fn len(&self) -> usize {
        self.items.len()
    }
    /// Drops repeats of an error already reported at the same place.
    pub fn dedup(self) -> Diagnostics {
        let mut seen = std::collections::BTreeSet::new();
        let mut out = Diagnostics::new();
        for item in self.items {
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
    /// 2 when any error is a usage error, 1 for spec errors, 0 when empty.
    pub fn exit_code(&self) -> i32 {
        if self.items.is_empty() {
            exit::OK
        } else if self.items.iter().any(|l| {
            l.error.class() == ErrorClass::Usage
                || l.source
                    .as_ref()
                    .is_some_and(|s| s.name.starts_with(SET_SOURCE_PREFIX))
        }) {
            exit::USAGE
        } else {
            exit::SPEC
        }
    }
    /// Codes of the errors, in order (for tests).
    pub fn codes(&self) -> Vec<String> {
        self.items
            .iter()
            .map(|l| l.error.code().map(|c| c.to_string()).unwrap_or_default())
            .collect()
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, item) in self.items.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            render(f, item)?;
        }
        if self.items.len() > 1 {
            writeln!(f)?;
            writeln!(f, "{} errors", self.items.len())?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

/// Longest stretch of a source line shown; longer lines are cut around the span.
const MAX_SHOWN: usize = 100;

fn render(f: &mut fmt::Formatter<'_>, item: &Located) -> fmt::Result {
    let err = &item.error;
    let code = err.code().map(|c| c.to_string()).unwrap_or_default();
    writeln!(f, "error[{code}]: {err}")?;
    let mut labels: Vec<miette::LabeledSpan> =
        err.labels().map(|l| l.collect()).unwrap_or_default();
    labels.sort_by_key(|l| l.offset());
    match &item.source {
        Some(src) if !labels.is_empty() => {
            // The location line names the first label in reading order.
            let (line, col) = src.line_col(labels[0].offset());
            writeln!(f, "  --> {}:{}:{}", src.name, line, col)?;
            let width = labels
                .iter()
                .map(|l| src.line_col(l.offset()).0.to_string().len())
                .max()
                .unwrap_or(1);
            let pad = " ".repeat(width);
            writeln!(f, " {pad} |")?;
            for label in &labels {
                render_label(f, src, label, &pad)?;
            }
            if let Some(help) = err.help() {
                writeln!(f, " {pad} |")?;
                writeln!(f, " {pad} = help: {help}")?;
            }
        }
        Some(src) => {
            writeln!(f, "  --> {}", src.name)?;
            if let Some(help) = err.help() {
                writeln!(f, "   = help: {help}")?;
            }
        }
        None => {
            if let Some(help) = err.help() {
                writeln!(f, "   = help: {help}")?;
            }
        }
    }
    Ok(())
}

fn render_label(
    f: &mut fmt::Formatter<'_>,
    src: &SourceFile,
    label: &miette::LabeledSpan,
    pad: &str,
) -> fmt::Result {
    let text = &src.text;
    let start = floor_char_boundary(text, label.offset().min(text.len()));
    let end = floor_char_boundary(text, (label.offset() + label.len()).min(text.len()));
    let (line, col) = src.line_col(start);
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line_text: Vec<char> = text[line_start..line_end]
        .chars()
        .map(|c| if c == '\t' || c.is_control() { ' ' } else { c })
        .collect();
    let col0 = col - 1;
    // Underline only up to the end of the first line of the span.
    let span_chars = text[start..end.min(line_end).max(start)]
        .chars()
        .count()
        .max(1);
    let (from, to) = if line_text.len() <= MAX_SHOWN {
        (0, line_text.len())
    } else {
        let from = col0.saturating_sub(MAX_SHOWN / 3).min(line_text.len());
        (from, (from + MAX_SHOWN).min(line_text.len()))
    };
    let mut shown: String = line_text[from..to].iter().collect();
    let mut caret_at = col0 - from;
    if from > 0 {
        shown.insert_str(0, "...");
        caret_at += 3;
    }
    if to < line_text.len() {
        shown.push_str("...");
    }
    let carets = span_chars.min(MAX_SHOWN);
    let line_no = format!("{line:>w$}", w = pad.len());
    writeln!(f, " {line_no} | {}", shown.trim_end())?;
    let marker = if label.primary() || label.label().is_some() {
        "^"
    } else {
        "-"
    };
    let text = label.label().unwrap_or("");
    writeln!(
        f,
        " {pad} | {}{} {}",
        " ".repeat(caret_at),
        marker.repeat(carets),
        text
    )
    .map(|_| ())
}

/// A span from byte offsets.
pub fn span(start: usize, end: usize) -> SourceSpan {
    SourceSpan::new(start.into(), end.saturating_sub(start))
}

/// Levenshtein edit distance (in characters).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev_diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1)
                .min(row[j] + 1)
                .min(prev_diag + usize::from(ca != *cb));
            prev_diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// The closest candidate within a distance that scales with the name's length.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    let limit = (name.chars().count() / 3).max(1) + 1;
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit && *d > 0)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| format!("did you mean '{c}'?"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("rippel", "ripple"), 2);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("tripod", "tripod"), 0);
        assert_eq!(
            did_you_mean("rippel", ["tripod", "ripple", "wave"]).as_deref(),
            Some("did you mean 'ripple'?")
        );
        assert_eq!(did_you_mean("zzzzzz", ["tripod", "ripple"]), None);
    }

    #[test]
    fn line_col_counts_chars() {
        let src = SourceFile::new("f", "ab\nçd e");
        assert_eq!(src.line_col(0), (1, 1));
        assert_eq!(src.line_col(3), (2, 1));
        assert_eq!(src.line_col(6), (2, 3));
        assert_eq!(src.line_col(1000), (2, 5));
    }
}
