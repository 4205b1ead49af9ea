//! Mutation testing: valid specs with bytes, tokens and lines deleted, inserted, replaced or
//! swapped. Whatever the input, `load_bytes` must not panic, and every rejection must carry a
//! location inside the input. 2 × 5,000 cases.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use miette::Diagnostic;
use proptest::prelude::*;

fn specs() -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for dir in ["specs", "examples/specs"] {
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "flik"))
            .collect();
        files.sort();
        out.extend(files.iter().map(|p| std::fs::read(p).unwrap()));
    }
    out
}

const TOKENS: &[&str] = &[
    "experiment",
    "robot",
    "hexapod",
    "gait",
    "each",
    "free",
    "gait_table",
    "param",
    "in",
    "context",
    "train",
    "test",
    "step",
    "constraint",
    "maximize",
    "minimize",
    "optimizer",
    "bo",
    "cbo",
    "parego",
    "random",
    "design",
    "trial",
    "repeat",
    "seed",
    "compare",
    "at",
    "data",
    "from",
    "plan",
    "figure",
    "on_failure",
    "timeout",
    "evaluator",
    "command",
    "benchmark",
    "maze",
    "wall",
    "start",
    "goal",
    "radius",
    "heading",
    "terrain",
    "incline",
    "polar",
    "{",
    "}",
    "[",
    "]",
    "(",
    ")",
    ",",
    "=",
    "..",
    "->",
    "<=",
    ">=",
    "+",
    "-",
    "*",
    "/",
    "^",
    "deg",
    "rad",
    "mm",
    "cm",
    "cm/s",
    "s",
    "Hz",
    "#",
    "\"",
    "pi",
    "0",
    "1e999",
    "-1",
    "0.5",
    "\n",
    "\t",
    "\u{0}",
    "é",
    "speed",
    "slope",
    "target_x",
    "amp",
    "freq",
];

#[derive(Debug, Clone)]
enum Mutation {
    DeleteByte(usize),
    InsertByte(usize, u8),
    ReplaceByte(usize, u8),
    DeleteRange(usize, usize),
    InsertToken(usize, usize),
    ReplaceWord(usize, usize),
    SwapLines(usize, usize),
    DuplicateLine(usize),
}

fn apply(mut text: Vec<u8>, muts: &[Mutation]) -> Vec<u8> {
    for m in muts {
        let n = text.len().max(1);
        match *m {
            Mutation::DeleteByte(i) => {
                if !text.is_empty() {
                    text.remove(i % n);
                }
            }
            Mutation::InsertByte(i, b) => text.insert(i % (text.len() + 1), b),
            Mutation::ReplaceByte(i, b) => {
                if !text.is_empty() {
                    text[i % n] = b;
                }
            }
            Mutation::DeleteRange(i, len) => {
                let a = i % n;
                let b = (a + len % 64).min(text.len());
                if a < b {
                    text.drain(a..b);
                }
            }
            Mutation::InsertToken(i, t) => {
                let at = i % (text.len() + 1);
                let tok = format!(" {} ", TOKENS[t % TOKENS.len()]);
                text.splice(at..at, tok.into_bytes());
            }
            Mutation::ReplaceWord(i, t) => {
                // Replace the word around i (bytes of [A-Za-z0-9_]) with a token.
                if text.is_empty() {
                    continue;
                }
                let mut a = i % n;
                let is_word = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
                while a > 0 && is_word(text[a - 1]) {
                    a -= 1;
                }
                let mut b = a;
                while b < text.len() && is_word(text[b]) {
                    b += 1;
                }
                let tok = TOKENS[t % TOKENS.len()].as_bytes().to_vec();
                text.splice(a..b, tok);
            }
            Mutation::SwapLines(a, b) => {
                let mut lines: Vec<Vec<u8>> =
                    text.split(|c| *c == b'\n').map(<[u8]>::to_vec).collect();
                let len = lines.len();
                lines.swap(a % len, b % len);
                text = lines.join(&b'\n');
            }
            Mutation::DuplicateLine(a) => {
                let mut lines: Vec<Vec<u8>> =
                    text.split(|c| *c == b'\n').map(<[u8]>::to_vec).collect();
                let len = lines.len();
                let l = lines[a % len].clone();
                lines.insert(a % len, l);
                text = lines.join(&b'\n');
            }
        }
    }
    text
}

fn byte_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteByte),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::InsertByte(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::ReplaceByte(i, b)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, l)| Mutation::DeleteRange(i, l)),
    ]
}

fn token_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<usize>()).prop_map(|(i, t)| Mutation::InsertToken(i, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, t)| Mutation::ReplaceWord(i, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        any::<usize>().prop_map(Mutation::DuplicateLine),
    ]
}

/// Loads the mutated text; a rejection must be located inside the input and render.
fn check_one(text: &[u8]) -> Result<(), TestCaseError> {
    match flik::load::load_bytes("m.flik", text, &[]) {
        Ok(_) => Ok(()),
        Err(diags) => {
            prop_assert!(!diags.is_empty());
            prop_assert_eq!(diags.exit_code(), 1);
            for item in &diags.items {
                let src = item.source.as_ref();
                prop_assert!(src.is_some(), "unlocated: {:?}", item.error);
                let src = src.unwrap();
                let labels: Vec<_> = item.error.labels().map(|l| l.collect()).unwrap_or_default();
                prop_assert!(!labels.is_empty(), "no span: {:?}", item.error);
                for l in labels {
                    prop_assert!(
                        l.offset() + l.len() <= src.text.len(),
                        "span {}+{} outside {} bytes: {:?}",
                        l.offset(),
                        l.len(),
                        src.text.len(),
                        item.error
                    );
                }
            }
            let rendered = diags.to_string();
            prop_assert!(rendered.contains("--> m.flik:"), "{}", rendered);
            Ok(())
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 5_000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn byte_mutations_never_panic(which in any::<usize>(), muts in prop::collection::vec(byte_mutation(), 1..6)) {
        let all = specs();
        let text = apply(all[which % all.len()].clone(), &muts);
        check_one(&text)?;
    }

    #[test]
    fn token_and_line_mutations_never_panic(which in any::<usize>(), muts in prop::collection::vec(token_mutation(), 1..6)) {
        let all = specs();
        let text = apply(all[which % all.len()].clone(), &muts);
        check_one(&text)?;
    }
}
