//! Syntax: `.flik` text → spanned [`Ast`]. Nothing semantic happens here; pest types never
//! leave this module.
//!
//! Parsing is guarded (bracket nesting and expression length are bounded before pest or the
//! tree builder recurse) and recovering: when the whole file does not parse, each top-level
//! item and each statement of an experiment body is parsed on its own so that every syntax
//! error in the file is reported, not just the first.
//!
//! | concern | module |
//! |---|---|
//! | the public entry points, the pest parser (`grammar/flik.pest`), the limits | this file |
//! | the AST types | [`ast`] |
//! | the nesting guard and the code scanner | `guard` |
//! | error recovery: items and statements parsed one by one | `recover` |
//! | syntax diagnostics from pest errors | `errors` |
//! | pest glue: children, spans, identifiers | `pairs` |
//! | statements, experiments, gait tables | `statements` |
//! | values: quantities, points, ranges, lists, intervals, settings, the maze | `values` |
//! | expressions | `expr` |

pub mod ast;
mod errors;
mod expr;
mod guard;
mod pairs;
mod recover;
mod statements;
mod values;

pub use ast::*;

use crate::diag::{did_you_mean, Diagnostics, Error, SourceFile};
use errors::{pest_error, pest_error_in, shift};
use expr::build_expr;
use guard::{nesting_guard, Scanner};
use pairs::{ident, internal, next, sp, trimmed_len, B};
use pest::iterators::{Pair, Pairs};
use pest::Parser as _;
use recover::{first_word, recover, STATEMENT_KEYWORDS};
use statements::{build_experiment, build_gait_table, build_statement};
use std::sync::Arc;
use values::{
    build_interval, build_item_value, build_point, build_quantity, build_range, build_settings,
    build_string, build_value, build_values,
};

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
