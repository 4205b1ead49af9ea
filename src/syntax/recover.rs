//! Error recovery: when the whole file does not parse, split it into top-level items and
//! experiment bodies into statements (at lines starting with a keyword, at bracket depth 0)
//! and parse each piece alone, so every syntax error in the file is reported.

use super::*;

pub(super) const STATEMENT_KEYWORDS: [&str; 21] = [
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
pub(super) fn first_word(line: &str) -> &str {
    let t = line.trim_start();
    let end = t
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(t.len());
    &t[..end]
}

/// Lines with their byte offsets and the bracket depth at their first character.
pub(super) fn lines_with_depth(text: &str) -> Vec<(usize, &str, usize)> {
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
pub(super) fn recover(text: &str) -> (Vec<Item>, Vec<Error>) {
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
pub(super) fn strip_comments_prefix(chunk: &str) -> String {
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

/// One experiment chunk `text[s..e]`: its head, then each statement of its body alone, then
/// whatever follows its closing brace.
pub(super) fn recover_experiment(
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
    let close = closing_brace(&text[body_start..e]).map(|pos| body_start + pos);
    let Some(close) = close else {
        errors.push(Error::Syntax {
            message: "this experiment's '{' is never closed".into(),
            span: crate::diag::span(body_start - 1, body_start),
            label: "unclosed".into(),
            help: Some("add '}' after the experiment's last statement".into()),
        });
        return;
    };
    let (statements, incomplete, failed) =
        body_statements(&text[body_start..close], body_start, errors);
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

/// Where the brace closing an experiment body is (`body` starts just after its `{`).
fn closing_brace(body: &str) -> Option<usize> {
    let mut depth = 1usize;
    let mut scan = Scanner::new(body);
    while let Some((pos, c)) = scan.next_code_char() {
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => {
                depth -= 1;
                if depth == 0 {
                    return Some(pos);
                }
            }
            _ => {}
        }
    }
    None
}

/// An experiment body's statements, split at lines that begin with a statement keyword at
/// depth 0 and parsed one piece at a time; also whether a piece failed, and the first word
/// of each that did.
fn body_statements(
    body: &str,
    body_start: usize,
    errors: &mut Vec<Error>,
) -> (Vec<Statement>, bool, Vec<String>) {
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
    (statements, incomplete, failed)
}

/// The statements of one `statement_only` parse, appended to `out`.
fn push_statements(
    mut pairs: Pairs<'_, Rule>,
    offset: usize,
    out: &mut Vec<Statement>,
) -> Result<(), Error> {
    let top = next(&mut pairs, offset)?;
    for p in top.into_inner() {
        if p.as_rule() != Rule::EOI {
            out.push(build_statement(p, offset)?);
        }
    }
    Ok(())
}

/// `statement*` alone (a recovery piece may hold several statements on one line).
pub(super) fn parse_statements(piece: &str, offset: usize) -> Result<Vec<Statement>, Error> {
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
            Ok(pairs) => {
                push_statements(pairs, offset + rest_start, &mut out)?;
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
                        Ok(pairs) => {
                            push_statements(pairs, offset + rest_start, &mut out)?;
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
