//! Load: all file I/O of the front end. Reads a `.flik` file (or takes its bytes), decodes
//! it, parses `--set` arguments, parses and checks it, then reads and checks every
//! `data from "FILE"` it names and hands the results to [`check::check_reuse`]. The checker
//! itself never reads a file.
//!
//! Entry points: [`load`] (a path) and [`load_bytes`] (bytes already read, for tests and
//! fuzzing; `data from` files are not read).

use crate::check::{self, DataSource};
use crate::diag::{Diagnostics, Error, SourceFile};
use crate::spec::Spec;
use crate::syntax::{self, Ast, Item, StatementKind};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Reads, parses and checks a spec file, applying `--set` arguments, and checks its
/// `data from` files (paths relative to the spec's folder).
pub fn load(path: &Path, sets: &[String]) -> Result<(Spec, Arc<SourceFile>), Diagnostics> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| {
        Diagnostics::one(
            None,
            Error::Io {
                path: name.clone(),
                reason: e.to_string(),
            },
        )
    })?;
    let (spec, ast) = front_end(&name, &bytes, sets)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let errors = check::check_reuse(&spec, &ast, &data_sources(&ast, dir));
    if errors.is_empty() {
        Ok((spec, ast.source.clone()))
    } else {
        Err(errors)
    }
}

/// [`load`] on bytes already read (tests, fuzzing). `data from` files are not read.
pub fn load_bytes(
    name: &str,
    bytes: &[u8],
    sets: &[String],
) -> Result<(Spec, Arc<SourceFile>), Diagnostics> {
    front_end(name, bytes, sets).map(|(spec, ast)| (spec, ast.source.clone()))
}

/// Decode, parse (recovering, so one run reports every syntax error) and check.
fn front_end(name: &str, bytes: &[u8], sets: &[String]) -> Result<(Spec, Ast), Diagnostics> {
    // A UTF-8 byte-order mark (some Windows editors write one) is not part of the text.
    let bytes = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes);
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let at = e.valid_up_to();
            let lossy = String::from_utf8_lossy(bytes).into_owned();
            let source = SourceFile::new(name, lossy);
            return Err(Diagnostics::one(
                Some(source),
                Error::InvalidUtf8 {
                    span: crate::diag::span(at, at + 1),
                },
            ));
        }
    };
    let mut diags = Diagnostics::new();
    let mut overrides = Vec::new();
    for (i, s) in sets.iter().enumerate() {
        match check::parse_override(i + 1, s) {
            Ok(o) => overrides.push(o),
            Err(d) => diags.extend(d),
        }
    }
    let (ast, syntax_errors) = syntax::parse_recovering(name, text);
    diags.extend(syntax_errors);
    match check::check_recovering(&ast, &overrides, !diags.is_empty()) {
        Ok(spec) if diags.is_empty() => Ok((spec, ast)),
        Ok(_) => Err(diags),
        Err(d) => {
            diags.extend(d);
            Err(diags.dedup())
        }
    }
}

/// Reads and checks each `data from` file named in `ast`, keyed by the path as written.
fn data_sources(ast: &Ast, dir: &Path) -> BTreeMap<String, DataSource> {
    let mut sources = BTreeMap::new();
    for item in &ast.items {
        let Item::Experiment(e) = item else { continue };
        for st in &e.statements {
            let StatementKind::Data { path, .. } = &st.kind else {
                continue;
            };
            if sources.contains_key(&path.value) {
                continue;
            }
            let file = dir.join(&path.value);
            let shown = file.display().to_string();
            let source = match std::fs::read(&file) {
                Err(_) => DataSource::Unreadable { file: shown },
                Ok(bytes) => match load_bytes(&shown, &bytes, &[]) {
                    Ok((spec, _)) => DataSource::Checked(spec),
                    Err(d) => DataSource::Invalid {
                        file: shown,
                        errors: d.len(),
                    },
                },
            };
            sources.insert(path.value.clone(), source);
        }
    }
    sources
}
