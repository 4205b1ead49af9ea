//! The guard run before anything recursive sees the text: bracket nesting bounded by
//! [`MAX_NESTING`](super::MAX_NESTING), and the scanner that walks code outside comments and
//! strings (also used by error recovery).

use super::*;

/// Rejects nesting deeper than [`MAX_NESTING`] before anything recursive sees the text.
pub(super) fn nesting_guard(text: &str) -> Option<Error> {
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
pub(super) struct Scanner<'a> {
    chars: std::iter::Peekable<std::str::CharIndices<'a>>,
}

impl<'a> Scanner<'a> {
    pub(super) fn new(text: &'a str) -> Self {
        Scanner {
            chars: text.char_indices().peekable(),
        }
    }
    pub(super) fn next_code_char(&mut self) -> Option<(usize, char)> {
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
