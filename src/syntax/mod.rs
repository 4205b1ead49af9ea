//! Syntax: `.flik` text → spanned [`Ast`]. Nothing semantic happens here; pest types never
//! leave this module.
//!
//! Parsing is guarded (bracket nesting and expression length are bounded before pest or the
//! tree builder recurse) and recovering: when the whole file does not parse, each top-level
//! item and each statement of an experiment body is parsed on its own so that every syntax
//! error in the file is reported, not just the first.

pub mod ast;

pub use ast::*;

use crate::diag::{did_you_mean, Diagnostics, Error, SourceFile};
use pest::iterators::{Pair, Pairs};
use pest::Parser as _;
use std::sync::Arc;

mod parser {
    #[derive(pest_derive::Parser)]
    #[grammar = "../grammar/flik.pest"]
    pub struct FlikParser;
}
use parser::{FlikParser, Rule};

/// Deepest bracket nesting accepted (pest and the tree builder recurse per level).
pub const MAX_NESTING: usize = 64;
/// Most operands in one expression (the tree is as deep as its operator chain).
pub const MAX_OPERANDS: usize = 256;
/// Most pest rule calls per parse: a backstop against inputs that make the PEG backtrack
/// heavily (legitimate specs take a few thousand; a 1 MB comment about three million).
pub const MAX_PARSER_CALLS: usize = 10_000_000;

fn limit_parser_calls() {
    pest::set_call_limit(std::num::NonZeroUsize::new(MAX_PARSER_CALLS));
}

/// Parses a whole file; every syntax error in it is reported.
pub fn parse(path: &str, text: &str) -> Result<Ast, Diagnostics> {
    let (ast, diags) = parse_recovering(path, text);
    if diags.is_empty() {
        Ok(ast)
    } else {
        Err(diags)
    }
}

/// Parses what it can: the tree of everything that parsed, plus all syntax errors.
/// Experiments with a broken statement are marked `incomplete`.
pub fn parse_recovering(path: &str, text: &str) -> (Ast, Diagnostics) {
    limit_parser_calls();
    let source = SourceFile::new(path, text);
    let mut diags = Diagnostics::new();
    let mut ast = Ast {
        source: source.clone(),
        items: Vec::new(),
    };
    if let Some(err) = nesting_guard(text) {
        diags.push(&source, err);
        return (ast, diags);
    }
    match parse_file(text, 0) {
        Ok(items) => ast.items = items,
        Err(first) => {
            let (items, errors) = recover(text);
            ast.items = items;
            if errors.is_empty() {
                diags.push(&source, first);
            } else {
                for e in errors {
                    diags.push(&source, e);
                }
            }
        }
    }
    (ast, diags)
}

/// Parses a `--set` value (`10`, `ei`, `0.5 s`, `[5 deg, 10 deg]`) from its own source.
pub fn parse_value(source: &Arc<SourceFile>, start: usize) -> Result<Value, Error> {
    limit_parser_calls();
    let text = &source.text[start..];
    if let Some(e) = nesting_guard(text) {
        return Err(shift(e, start));
    }
    let mut pairs =
        FlikParser::parse(Rule::value_only, text).map_err(|e| pest_error(e, text, start))?;
    let top = next(&mut pairs, start)?;
    let mut inner = top.into_inner();
    build_value(next(&mut inner, start)?, start)
}

/// Rejects nesting deeper than [`MAX_NESTING`] before anything recursive sees the text.
fn nesting_guard(text: &str) -> Option<Error> {
    let mut depth = 0usize;
    let mut scan = Scanner::new(text);
    while let Some((pos, c)) = scan.next_code_char() {
        match c {
            '(' | '[' | '{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    let mut max = depth;
                    let mut d = depth;
                    while let Some((_, c)) = scan.next_code_char() {
                        match c {
                            '(' | '[' | '{' => {
                                d += 1;
                                max = max.max(d);
                            }
                            ')' | ']' | '}' => d = d.saturating_sub(1),
                            _ => {}
                        }
                    }
                    return Some(Error::TooDeep {
                        depth: max,
                        limit: MAX_NESTING,
                        span: crate::diag::span(pos, pos + 1),
                    });
                }
            }
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

/// Walks characters outside comments and strings.
struct Scanner<'a> {
    chars: std::iter::Peekable<std::str::CharIndices<'a>>,
}

impl<'a> Scanner<'a> {
    fn new(text: &'a str) -> Self {
        Scanner {
            chars: text.char_indices().peekable(),
        }
    }
    fn next_code_char(&mut self) -> Option<(usize, char)> {
        let (pos, c) = self.chars.next()?;
        match c {
            '#' => {
                for (_, c) in self.chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
                Some((pos, '\n'))
            }
            '"' => {
                while let Some((_, c)) = self.chars.next() {
                    match c {
                        '\\' => {
                            self.chars.next();
                        }
                        '"' | '\n' => break,
                        _ => {}
                    }
                }
                Some((pos, '"'))
            }
            _ => Some((pos, c)),
        }
    }
}

fn parse_file(text: &str, offset: usize) -> Result<Vec<Item>, Error> {
    let mut pairs = FlikParser::parse(Rule::file, text).map_err(|e| pest_error(e, text, offset))?;
    let file = next(&mut pairs, offset)?;
    let mut items = Vec::new();
    for pair in file.into_inner() {
        match pair.as_rule() {
            Rule::experiment => items.push(Item::Experiment(build_experiment(pair, offset)?)),
            Rule::gait_table => items.push(Item::GaitTable(build_gait_table(pair, offset)?)),
            _ => {}
        }
    }
    Ok(items)
}

const STATEMENT_KEYWORDS: [&str; 21] = [
    "robot",
    "evaluator",
    "gait_table",
    "gait",
    "param",
    "context",
    "constraint",
    "maximize",
    "minimize",
    "optimizer",
    "design",
    "trial",
    "repeat",
    "seed",
    "compare",
    "data",
    "plan",
    "figure",
    "on_failure",
    "timeout",
    "experiment",
];

/// The first word of a line, when the line starts with a name.
fn first_word(line: &str) -> &str {
    let t = line.trim_start();
    let end = t
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(t.len());
    &t[..end]
}

/// Lines with their byte offsets and the bracket depth at their first character.
fn lines_with_depth(text: &str) -> Vec<(usize, &str, usize)> {
    let mut out = Vec::new();
    let mut depth_at = vec![0usize; text.len() + 1];
    let mut depth = 0usize;
    let mut scan = Scanner::new(text);
    let mut last = 0;
    while let Some((pos, c)) = scan.next_code_char() {
        for d in depth_at.iter_mut().take(pos + 1).skip(last) {
            *d = depth;
        }
        last = pos + 1;
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    for d in depth_at.iter_mut().skip(last) {
        *d = depth;
    }
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        out.push((start, line, depth_at[start]));
        start += line.len();
    }
    out
}

/// Error recovery: split into top-level items at lines starting with `experiment` or
/// `gait_table` (at bracket depth 0), then split experiment bodies at lines starting with a
/// statement keyword, and parse each piece alone.
fn recover(text: &str) -> (Vec<Item>, Vec<Error>) {
    let lines = lines_with_depth(text);
    let mut starts: Vec<usize> = vec![0];
    for (off, line, depth) in &lines {
        let w = first_word(line);
        if *depth == 0 && *off > 0 && (w == "experiment" || w == "gait_table") {
            starts.push(*off);
        }
    }
    starts.push(text.len());
    let mut items = Vec::new();
    let mut errors = Vec::new();
    for win in starts.windows(2) {
        let (s, e) = (win[0], win[1]);
        let chunk = &text[s..e];
        match first_word(&strip_comments_prefix(chunk)) {
            "experiment" => recover_experiment(text, s, e, &mut items, &mut errors),
            _ => match parse_file(chunk, s) {
                Ok(mut more) => items.append(&mut more),
                Err(err) => errors.push(err),
            },
        }
    }
    (items, errors)
}

/// The chunk with leading blank and comment lines removed (to find its first word).
fn strip_comments_prefix(chunk: &str) -> String {
    let mut rest = chunk;
    loop {
        let t = rest.trim_start();
        if let Some(after) = t.strip_prefix('#') {
            rest = after.find('\n').map_or("", |i| &after[i..]);
        } else {
            return t.to_string();
        }
    }
}

fn recover_experiment(
    text: &str,
    s: usize,
    e: usize,
    items: &mut Vec<Item>,
    errors: &mut Vec<Error>,
) {
    let chunk = &text[s..e];
    let head = match FlikParser::parse(Rule::experiment_head, chunk) {
        Ok(mut p) => match p.next() {
            Some(h) => h,
            None => return,
        },
        Err(err) => {
            errors.push(pest_error(err, chunk, s));
            return;
        }
    };
    let head_span = head.as_span();
    let body_start = s + head_span.end();
    let name = head
        .into_inner()
        .find(|p| p.as_rule() == Rule::ident)
        .map(|p| ident(&p, s));
    // Find the brace closing the experiment.
    let mut depth = 1usize;
    let mut close = None;
    let mut scan = Scanner::new(&text[body_start..e]);
    while let Some((pos, c)) = scan.next_code_char() {
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => {
                depth -= 1;
                if depth == 0 {
                    close = Some(body_start + pos);
                    break;
                }
            }
            _ => {}
        }
    }
    let Some(close) = close else {
        errors.push(Error::Syntax {
            message: "this experiment's '{' is never closed".into(),
            span: crate::diag::span(body_start - 1, body_start),
            label: "unclosed".into(),
            help: Some("add '}' after the experiment's last statement".into()),
        });
        return;
    };
    // Statements: split at lines that begin with a statement keyword at depth 0.
    let body = &text[body_start..close];
    let mut cuts = vec![0usize];
    for (off, line, depth) in lines_with_depth(body) {
        if off > 0 && depth == 0 && STATEMENT_KEYWORDS.contains(&first_word(line)) {
            cuts.push(off);
        }
    }
    cuts.push(body.len());
    let mut statements = Vec::new();
    let mut incomplete = false;
    let mut failed = Vec::new();
    for w in cuts.windows(2) {
        let piece = &body[w[0]..w[1]];
        let off = body_start + w[0];
        match parse_statements(piece, off) {
            Ok(mut st) => statements.append(&mut st),
            Err(err) => {
                incomplete = true;
                failed.push(first_word(&strip_comments_prefix(piece)).to_string());
                errors.push(err);
            }
        }
    }
    if let Some(name) = name {
        items.push(Item::Experiment(ExperimentAst {
            name,
            statements,
            span: ast::Span::new(s + head_span.start(), close + 1),
            incomplete,
            failed,
        }));
    }
    // Whatever follows the closing brace in this chunk.
    let rest = &text[close + 1..e];
    match parse_file(rest, close + 1) {
        Ok(mut more) => items.append(&mut more),
        Err(err) => errors.push(err),
    }
}

/// `statement*` alone (a recovery piece may hold several statements on one line).
fn parse_statements(piece: &str, offset: usize) -> Result<Vec<Statement>, Error> {
    // Wrap as an experiment body: `statement_only` takes exactly one, so loop over a file-ish
    // parse by trying one statement at a time.
    let mut out = Vec::new();
    let mut rest_start = 0;
    loop {
        let rest = &piece[rest_start..];
        if strip_comments_prefix(rest).is_empty() {
            return Ok(out);
        }
        match FlikParser::parse(Rule::statement_only, rest) {
            Ok(mut pairs) => {
                let top = next(&mut pairs, offset + rest_start)?;
                for p in top.into_inner() {
                    if p.as_rule() != Rule::EOI {
                        out.push(build_statement(p, offset + rest_start)?);
                    }
                }
                return Ok(out);
            }
            Err(err) => {
                // Several statements on one line: parse the longest prefix that is one.
                let at = match err.location {
                    pest::error::InputLocation::Pos(p) => p,
                    pest::error::InputLocation::Span((a, _)) => a,
                };
                let word = first_word(&rest[at.min(rest.len())..]);
                if at > 0 && STATEMENT_KEYWORDS.contains(&word) && rest.is_char_boundary(at) {
                    match FlikParser::parse(Rule::statement_only, &rest[..at]) {
                        Ok(mut pairs) => {
                            let top = next(&mut pairs, offset + rest_start)?;
                            for p in top.into_inner() {
                                if p.as_rule() != Rule::EOI {
                                    out.push(build_statement(p, offset + rest_start)?);
                                }
                            }
                            rest_start += at;
                            continue;
                        }
                        Err(_) => return Err(pest_error_in(err, rest, offset + rest_start, true)),
                    }
                }
                return Err(pest_error_in(err, rest, offset + rest_start, true));
            }
        }
    }
}

// ---------------------------------------------------------------- pest errors

fn rule_description(rule: Rule) -> Option<String> {
    let name = format!("{rule:?}");
    if let Some(kw) = name.strip_prefix("kw_") {
        return Some(format!("'{kw}'"));
    }
    Some(
        match rule {
            Rule::EOI => "end of file",
            Rule::ident | Rule::name => "a name",
            Rule::number => "a number",
            Rule::unit => "a unit (deg, rad, s, ms, Hz, rad/s, mm, cm, cm/s, mm/s)",
            Rule::string => "a string in double quotes",
            Rule::expr | Rule::term | Rule::unary | Rule::power | Rule::call | Rule::arg => {
                "an expression"
            }
            Rule::quantity | Rule::value | Rule::item_value | Rule::values => "a value",
            Rule::add_op | Rule::mul_op | Rule::pow_op => "an operator",
            Rule::neg => "'-'",
            Rule::cmp_op => "'<=' or '>='",
            Rule::range => "a range like [0, 1]",
            Rule::point => "a point like (0 mm, 40 mm)",
            Rule::list => "a list like [1, 2]",
            Rule::interval_tail => "'..'",
            Rule::settings => "settings in braces",
            Rule::setting => "a setting 'name = value'",
            Rule::experiment | Rule::experiment_head => "'experiment'",
            Rule::gait_table => "'gait_table'",
            Rule::maze => "'maze'",
            Rule::context_dims => "context dimensions in parentheses",
            Rule::context_dim => "a context dimension 'name in [lo, hi]'",
            Rule::context_train => "'train'",
            Rule::context_test => "'test'",
            Rule::compare_at => "a context value 'name = value'",
            Rule::gait_each => "'each'",
            Rule::gait_free => "'free'",
            Rule::evaluator_command => "'command'",
            Rule::evaluator_benchmark => "'benchmark'",
            _ => return None,
        }
        .to_string(),
    )
}

fn pest_error(err: pest::error::Error<Rule>, input: &str, offset: usize) -> Error {
    pest_error_in(err, input, offset, false)
}

/// `piece`: the input is one statement (recovery), so its end is the statement's end.
fn pest_error_in(err: pest::error::Error<Rule>, input: &str, offset: usize, piece: bool) -> Error {
    let (pos, end) = match err.location {
        pest::error::InputLocation::Pos(p) => (p, p),
        pest::error::InputLocation::Span((a, b)) => (a, b),
    };
    let (message, keywords) = match &err.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => {
            let mut seen: Vec<String> = Vec::new();
            let mut keywords: Vec<String> = Vec::new();
            let mut statement_kws = 0;
            for r in positives {
                let name = format!("{r:?}");
                if let Some(kw) = name.strip_prefix("kw_") {
                    keywords.push(kw.to_string());
                    if STATEMENT_KEYWORDS.contains(&kw) {
                        statement_kws += 1;
                    }
                }
                let d = if *r == Rule::EOI && piece {
                    Some("the next statement".to_string())
                } else {
                    rule_description(*r)
                };
                if let Some(d) = d {
                    if !seen.contains(&d) {
                        seen.push(d);
                    }
                }
            }
            if statement_kws > 4 {
                seen.retain(|d| !STATEMENT_KEYWORDS.iter().any(|k| *d == format!("'{k}'")));
                seen.insert(
                    0,
                    "a statement (robot, gait, param, maximize, optimizer, ...)".into(),
                );
            }
            let msg = match seen.len() {
                0 => "unexpected input".to_string(),
                1 => format!("expected {}", seen[0]),
                _ => {
                    let last = seen.pop().unwrap_or_default();
                    format!("expected {} or {}", seen.join(", "), last)
                }
            };
            (msg, keywords)
        }
        pest::error::ErrorVariant::CustomError { message } => (
            format!("the input is too complex to parse ({message})"),
            Vec::new(),
        ),
    };
    // The text at the error: the word there, or one character.
    let (label, word_len, word) = match input.get(pos..) {
        Some(rest) if !rest.is_empty() => {
            let w = first_word(rest);
            if !w.is_empty() && rest.starts_with(w) {
                (format!("unexpected '{w}'"), w.len(), Some(w.to_string()))
            } else {
                let c = rest.chars().next().unwrap_or(' ');
                let shown = if c == '\n' {
                    "end of line".to_string()
                } else {
                    format!("'{}'", c.escape_default())
                };
                (format!("unexpected {shown}"), c.len_utf8(), None)
            }
        }
        _ => ("unexpected end of file".to_string(), 0, None),
    };
    // At the end of a statement piece, point at its last character rather than the next line.
    let rest_blank = input.get(pos..).is_none_or(|r| trimmed_len(r) == 0);
    let (pos, label, end) = if piece && rest_blank {
        let stop = trimmed_len(input);
        let last = input[..stop].chars().next_back().map_or(0, char::len_utf8);
        (
            stop - last,
            "the statement ends here, incomplete".to_string(),
            stop,
        )
    } else {
        (pos, label, end.max(pos + word_len))
    };
    let help = word.and_then(|w| {
        did_you_mean(&w, keywords.iter().map(String::as_str))
            .or_else(|| did_you_mean(&w, STATEMENT_KEYWORDS))
    });
    Error::Syntax {
        message,
        span: crate::diag::span(offset + pos, offset + end),
        label,
        help,
    }
}

fn shift(err: Error, by: usize) -> Error {
    match err {
        Error::TooDeep { depth, limit, span } => Error::TooDeep {
            depth,
            limit,
            span: crate::diag::span(span.offset() + by, span.offset() + by + span.len()),
        },
        other => other,
    }
}

// ---------------------------------------------------------------- tree building

type B<T> = Result<T, Error>;

fn internal(offset: usize) -> Error {
    Error::Syntax {
        message: "internal parser error (please report)".into(),
        span: crate::diag::span(offset, offset),
        label: "here".into(),
        help: None,
    }
}

fn next<'a>(it: &mut Pairs<'a, Rule>, offset: usize) -> B<Pair<'a, Rule>> {
    it.next().ok_or_else(|| internal(offset))
}

/// A pair's span without the whitespace and comments pest's implicit skipping leaves at its end.
fn sp(pair: &Pair<'_, Rule>, offset: usize) -> ast::Span {
    let s = pair.as_span();
    let len = trimmed_len(pair.as_str());
    ast::Span::new(s.start() + offset, s.start() + len + offset)
}

fn trimmed_len(text: &str) -> usize {
    let mut t = text.trim_end();
    loop {
        let line_start = t.rfind('\n').map_or(0, |i| i + 1);
        let mut in_string = false;
        let mut cut = None;
        let mut chars = t[line_start..].char_indices();
        while let Some((i, c)) = chars.next() {
            match c {
                '\\' if in_string => {
                    chars.next();
                }
                '"' => in_string = !in_string,
                '#' if !in_string => {
                    cut = Some(line_start + i);
                    break;
                }
                _ => {}
            }
        }
        match cut {
            Some(c) => t = t[..c].trim_end(),
            None => return t.len(),
        }
    }
}

fn ident(pair: &Pair<'_, Rule>, offset: usize) -> Ident {
    Ident {
        name: pair.as_str().to_string(),
        span: sp(pair, offset),
    }
}

fn build_experiment(pair: Pair<'_, Rule>, off: usize) -> B<ExperimentAst> {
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

fn build_gait_table(pair: Pair<'_, Rule>, off: usize) -> B<GaitTableAst> {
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

fn build_statement(pair: Pair<'_, Rule>, off: usize) -> B<Statement> {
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
    let kind = match rule {
        Rule::robot_stmt => {
            let model = ident(&next(&mut inner, off)?, off);
            let settings = match inner.next() {
                Some(s) => build_settings(s, off)?,
                None => Vec::new(),
            };
            StatementKind::Robot { model, settings }
        }
        Rule::evaluator_stmt => {
            // kw is the whole `evaluator` keyword; the next pair is command or benchmark.
            let which = next(&mut inner, off)?;
            let r = which.as_rule();
            let mut w = which.into_inner();
            let _kw2 = next(&mut w, off)?;
            let arg = next(&mut w, off)?;
            if r == Rule::evaluator_command {
                StatementKind::EvaluatorCommand(build_string(&arg, off))
            } else {
                StatementKind::EvaluatorBenchmark(ident(&arg, off))
            }
        }
        Rule::gait_stmt => {
            let g = next(&mut inner, off)?;
            let gspan = sp(&g, off);
            match g.as_rule() {
                Rule::gait_each => {
                    let names = g
                        .into_inner()
                        .filter(|p| p.as_rule() == Rule::ident)
                        .map(|p| ident(&p, off))
                        .collect();
                    StatementKind::Gait(GaitAst::Each(names))
                }
                Rule::gait_free => {
                    let names: Vec<Ident> = g
                        .into_inner()
                        .filter(|p| p.as_rule() == Rule::ident)
                        .map(|p| ident(&p, off))
                        .collect();
                    StatementKind::Gait(GaitAst::Free {
                        span: gspan,
                        params: if names.is_empty() { None } else { Some(names) },
                    })
                }
                _ => StatementKind::Gait(GaitAst::Named(ident(&g, off))),
            }
        }
        Rule::param_stmt => {
            let name = ident(&next(&mut inner, off)?, off);
            let _in = next(&mut inner, off)?;
            let range = build_range(next(&mut inner, off)?, off)?;
            StatementKind::Param { name, range }
        }
        Rule::context_stmt => {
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
            StatementKind::Context(ContextAst {
                name,
                dims,
                grouped,
                train,
                test,
                span,
            })
        }
        Rule::constraint_stmt => {
            let lhs = build_expr(next(&mut inner, off)?, off)?;
            let op = next(&mut inner, off)?;
            let op = if op.as_str() == "<=" {
                CmpOp::Le
            } else {
                CmpOp::Ge
            };
            let rhs = build_expr(next(&mut inner, off)?, off)?;
            StatementKind::Constraint { lhs, op, rhs }
        }
        Rule::objective_stmt => {
            let sense = if kw.as_rule() == Rule::kw_maximize {
                SenseAst::Maximize
            } else {
                SenseAst::Minimize
            };
            let expr = build_expr(next(&mut inner, off)?, off)?;
            StatementKind::Objective { sense, expr }
        }
        Rule::optimizer_stmt => {
            let kind = ident(&next(&mut inner, off)?, off);
            let settings = match inner.next() {
                Some(s) => build_settings(s, off)?,
                None => Vec::new(),
            };
            StatementKind::Optimizer { kind, settings }
        }
        Rule::design_stmt => StatementKind::Design(ident(&next(&mut inner, off)?, off)),
        Rule::trial_stmt => StatementKind::Trial(build_quantity(next(&mut inner, off)?, off)?),
        Rule::repeat_stmt => StatementKind::Repeat(build_quantity(next(&mut inner, off)?, off)?),
        Rule::seed_stmt => StatementKind::Seed(build_quantity(next(&mut inner, off)?, off)?),
        Rule::timeout_stmt => StatementKind::Timeout(build_quantity(next(&mut inner, off)?, off)?),
        Rule::compare_stmt => {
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
            StatementKind::Compare { optimizer, at }
        }
        Rule::data_stmt => {
            let _from = next(&mut inner, off)?;
            let path = build_string(&next(&mut inner, off)?, off);
            let experiment = inner
                .find(|p| p.as_rule() == Rule::ident)
                .map(|p| ident(&p, off));
            StatementKind::Data { path, experiment }
        }
        Rule::plan_stmt => StatementKind::Plan(build_settings(next(&mut inner, off)?, off)?),
        Rule::figure_stmt => {
            let kind = ident(&next(&mut inner, off)?, off);
            let settings = match inner.next() {
                Some(s) => build_settings(s, off)?,
                None => Vec::new(),
            };
            StatementKind::Figure { kind, settings }
        }
        Rule::on_failure_stmt => StatementKind::OnFailure(ident(&next(&mut inner, off)?, off)),
        _ => return Err(internal(span.start)),
    };
    Ok(Statement {
        kind,
        keyword,
        span,
    })
}

fn build_string(pair: &Pair<'_, Rule>, off: usize) -> StringLit {
    let raw = pair.as_str();
    let body = &raw[1..raw.len().saturating_sub(1).max(1)];
    let mut value = String::with_capacity(body.len());
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => value.push('\n'),
                Some('t') => value.push('\t'),
                Some(other) => value.push(other),
                None => {}
            }
        } else {
            value.push(c);
        }
    }
    StringLit {
        value,
        span: sp(pair, off),
    }
}

fn build_settings(pair: Pair<'_, Rule>, off: usize) -> B<Vec<Setting>> {
    let mut out = Vec::new();
    for s in pair.into_inner() {
        let span = sp(&s, off);
        let mut si = s.into_inner();
        let key = ident(&next(&mut si, off)?, off);
        let value = build_value(next(&mut si, off)?, off)?;
        out.push(Setting { key, value, span });
    }
    Ok(out)
}

fn build_value(pair: Pair<'_, Rule>, off: usize) -> B<Value> {
    let p = next(&mut pair.into_inner(), off)?;
    Ok(match p.as_rule() {
        Rule::maze => Value::Maze(build_maze(p, off)?),
        Rule::string => Value::Str(build_string(&p, off)),
        Rule::point => Value::Point(build_point(p, off)?),
        _ => Value::Quantity(build_quantity(p, off)?),
    })
}

fn build_item_value(pair: Pair<'_, Rule>, off: usize) -> B<ItemValue> {
    let p = next(&mut pair.into_inner(), off)?;
    Ok(match p.as_rule() {
        Rule::point => ItemValue::Point(build_point(p, off)?),
        _ => ItemValue::Quantity(build_quantity(p, off)?),
    })
}

fn build_values(pair: Pair<'_, Rule>, off: usize) -> B<Values> {
    let span = sp(&pair, off);
    let mut inner = pair.into_inner();
    let p = next(&mut inner, off)?;
    if p.as_rule() == Rule::list {
        let lspan = sp(&p, off);
        let mut items = Vec::new();
        for i in p.into_inner() {
            items.push(build_item_value(i, off)?);
        }
        return Ok(Values::List(items, lspan));
    }
    let q = build_quantity(p, off)?;
    Ok(match inner.next() {
        Some(tail) => Values::Interval(build_interval(q, tail, span, off)?),
        None => Values::One(q),
    })
}

/// An interval from its first quantity and its `.. hi [step s]` tail.
fn build_interval(lo: Quantity, tail: Pair<'_, Rule>, span: ast::Span, off: usize) -> B<Interval> {
    let mut inner = tail.into_inner();
    let hi = build_quantity(next(&mut inner, off)?, off)?;
    let step = match inner.next() {
        Some(_kw) => Some(build_quantity(next(&mut inner, off)?, off)?),
        None => None,
    };
    Ok(Interval { lo, hi, step, span })
}

fn build_range(pair: Pair<'_, Rule>, off: usize) -> B<RangeAst> {
    let span = sp(&pair, off);
    let mut inner = pair.into_inner();
    let lo = build_quantity(next(&mut inner, off)?, off)?;
    let hi = build_quantity(next(&mut inner, off)?, off)?;
    Ok(RangeAst { lo, hi, span })
}

fn build_point(pair: Pair<'_, Rule>, off: usize) -> B<Point> {
    let span = sp(&pair, off);
    let mut coords = Vec::new();
    for q in pair.into_inner() {
        coords.push(build_quantity(q, off)?);
    }
    Ok(Point { coords, span })
}

fn build_quantity(pair: Pair<'_, Rule>, off: usize) -> B<Quantity> {
    let span = sp(&pair, off);
    let mut inner = pair.into_inner();
    let expr = build_expr(next(&mut inner, off)?, off)?;
    let unit = inner.next().map(|u| UnitAst {
        symbol: u.as_str().to_string(),
        span: sp(&u, off),
    });
    Ok(Quantity { expr, unit, span })
}

fn build_maze(pair: Pair<'_, Rule>, off: usize) -> B<MazeAst> {
    let span = sp(&pair, off);
    let mut maze = MazeAst {
        walls: Vec::new(),
        starts: Vec::new(),
        goals: Vec::new(),
        span,
    };
    for item in pair.into_inner() {
        let ispan = sp(&item, off);
        let rule = item.as_rule();
        let mut ii = item.into_inner();
        match rule {
            Rule::maze_wall => {
                let _kw = next(&mut ii, off)?;
                let mut pts = Vec::new();
                for p in ii {
                    pts.push(build_point(p, off)?);
                }
                maze.walls.push((pts, ispan));
            }
            Rule::maze_start => {
                let _kw = next(&mut ii, off)?;
                let p = build_point(next(&mut ii, off)?, off)?;
                let heading = match ii.next() {
                    Some(_kw) => Some(build_quantity(next(&mut ii, off)?, off)?),
                    None => None,
                };
                maze.starts.push((p, heading, ispan));
            }
            Rule::maze_goal => {
                let _kw = next(&mut ii, off)?;
                let p = build_point(next(&mut ii, off)?, off)?;
                let _kw = next(&mut ii, off)?;
                let r = build_quantity(next(&mut ii, off)?, off)?;
                maze.goals.push((p, r, ispan));
            }
            _ => {}
        }
    }
    Ok(maze)
}

/// Builds an expression, bounding the number of operands so the tree stays shallow.
fn build_expr(pair: Pair<'_, Rule>, off: usize) -> B<Expr> {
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

fn too_long(count: &mut usize, span: ast::Span) -> B<()> {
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

fn fold_left<'a>(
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

fn expr_sum(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
    fold_left(pair, off, count, expr_term)
}

fn expr_term(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
    fold_left(pair, off, count, expr_unary)
}

fn expr_unary(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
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

fn expr_power(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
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

fn expr_atom(pair: Pair<'_, Rule>, off: usize, count: &mut usize) -> B<Expr> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_design_examples() {
        let text = r#"
experiment incline {
  robot hexapod { terrain = incline(slope) }
  gait  tripod
  param freq in [1, 60]
  param phase in [-pi, pi]
  param amp in [0, 1]
  context slope in [0 deg, 30 deg] train [5 deg, 10 deg, 15 deg] test 0 deg .. 30 deg step 1 deg
  maximize speed
  optimizer cbo { init = 10, iterations = 50 }
  compare bo at slope = 12 deg
}
"#;
        let ast = parse("x.flik", text).unwrap();
        assert_eq!(ast.items.len(), 1);
        let Item::Experiment(e) = &ast.items[0] else {
            panic!()
        };
        assert_eq!(e.statements.len(), 9);
    }

    #[test]
    fn reports_several_errors() {
        let text = "experiment a {\n  param x in [0 1]\n  trial 1 s\n  repeat\n}\n";
        let err = parse("x.flik", text).unwrap_err();
        assert_eq!(err.len(), 2, "{err}");
    }

    #[test]
    fn deep_nesting_is_rejected() {
        let text = format!(
            "experiment a {{ maximize {}x{} }}",
            "(".repeat(10_000),
            ")".repeat(10_000)
        );
        let err = parse("x.flik", &text).unwrap_err();
        assert_eq!(err.codes(), vec!["flik::E003"]);
    }

    #[test]
    fn long_expression_is_rejected() {
        let text = format!("experiment a {{ maximize x{} }}", " + x".repeat(5000));
        let err = parse("x.flik", &text).unwrap_err();
        assert_eq!(err.codes(), vec!["flik::E004"]);
    }
}
