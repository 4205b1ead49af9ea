//! Syntax diagnostics: pest's errors turned into [`Error::Syntax`] with a message naming what
//! was expected (in words, not rule names), a span on the offending word, and a did-you-mean
//! for misspelled keywords.

use super::*;

pub(super) fn rule_description(rule: Rule) -> Option<String> {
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

pub(super) fn pest_error(err: pest::error::Error<Rule>, input: &str, offset: usize) -> Error {
    pest_error_in(err, input, offset, false)
}

/// `piece`: the input is one statement (recovery), so its end is the statement's end.
pub(super) fn pest_error_in(
    err: pest::error::Error<Rule>,
    input: &str,
    offset: usize,
    piece: bool,
) -> Error {
    let (pos, end) = match err.location {
        pest::error::InputLocation::Pos(p) => (p, p),
        pest::error::InputLocation::Span((a, b)) => (a, b),
    };
    let (message, keywords) = match &err.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => expected(positives, piece),
        pest::error::ErrorVariant::CustomError { message } => (
            format!("the input is too complex to parse ({message})"),
            Vec::new(),
        ),
    };
    let (label, word_len, word) = unexpected_at(input, pos);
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

/// "expected X, Y or Z" from the rules pest wanted (many statement keywords: "a statement"),
/// and the keywords among them (for a did-you-mean).
fn expected(positives: &[Rule], piece: bool) -> (String, Vec<String>) {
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

/// The text at the error: its label, its length, and the word there (or one character).
fn unexpected_at(input: &str, pos: usize) -> (String, usize, Option<String>) {
    match input.get(pos..) {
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
    }
}

pub(super) fn shift(err: Error, by: usize) -> Error {
    match err {
        Error::TooDeep { depth, limit, span } => Error::TooDeep {
            depth,
            limit,
            span: crate::diag::span(span.offset() + by, span.offset() + by + span.len()),
        },
        other => other,
    }
}
