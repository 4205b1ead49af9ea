//! pest glue: walking a pair's children, spans without the trailing whitespace and comments
//! pest's implicit skipping leaves, identifiers, and the internal error for an unexpected
//! tree shape.

use super::*;

pub(super) type B<T> = Result<T, Error>;

pub(super) fn internal(offset: usize) -> Error {
    Error::Syntax {
        message: "internal parser error (please report)".into(),
        span: crate::diag::span(offset, offset),
        label: "here".into(),
        help: None,
    }
}

pub(super) fn next<'a>(it: &mut Pairs<'a, Rule>, offset: usize) -> B<Pair<'a, Rule>> {
    it.next().ok_or_else(|| internal(offset))
}

/// A pair's span without the whitespace and comments pest's implicit skipping leaves at its end.
pub(super) fn sp(pair: &Pair<'_, Rule>, offset: usize) -> ast::Span {
    let s = pair.as_span();
    let len = trimmed_len(pair.as_str());
    ast::Span::new(s.start() + offset, s.start() + len + offset)
}

pub(super) fn trimmed_len(text: &str) -> usize {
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

pub(super) fn ident(pair: &Pair<'_, Rule>, offset: usize) -> Ident {
    Ident {
        name: pair.as_str().to_string(),
        span: sp(pair, offset),
    }
}
