//! `data from "FILE" [experiment NAME]`: the statement, and whether the file's experiment
//! fits the reusing one. Reading and checking the file is [`crate::load`]'s job; the checker
//! is handed the result as a [`DataSource`].

use super::*;

/// A `data from` file as the loader found it.
#[derive(Debug, Clone)]
pub enum DataSource {
    /// `file` (the path as resolved next to the spec) could not be read.
    Unreadable { file: String },
    /// `file` was read but does not check (`errors` diagnostics).
    Invalid { file: String, errors: usize },
    /// The file checked cleanly.
    Checked(Spec),
}

impl Cx {
    /// The `data from` statement (its file is checked by [`check_reuse`]).
    pub(super) fn reuse_of(&mut self, s: &Slots) -> Option<Reuse> {
        let K::Data { path, experiment } = &s.data?.kind else {
            return None;
        };
        if path.value.trim().is_empty() {
            self.err(Error::Reuse {
                message: "`data from` needs a file".into(),
                span: path.span.miette(),
                label: "empty path".into(),
            });
            return None;
        }
        Some(Reuse {
            path: path.value.clone(),
            experiment: experiment.as_ref().map(|i| i.name.clone()),
        })
    }
}

/// `data from "FILE"`: the file (looked up in `sources` by the path as written) must check
/// cleanly, contain the named (or a single) experiment, and declare the same parameters as
/// the reusing experiment.
pub fn check_reuse(spec: &Spec, ast: &Ast, sources: &BTreeMap<String, DataSource>) -> Diagnostics {
    let mut diags = Diagnostics::new();
    for item in &ast.items {
        let Item::Experiment(e) = item else { continue };
        let Some(x) = spec.experiments.iter().find(|x| x.name == e.name.name) else {
            continue;
        };
        for st in &e.statements {
            let K::Data { path, experiment } = &st.kind else {
                continue;
            };
            let Some(source) = sources.get(&path.value) else {
                continue;
            };
            if let Err((message, label, span)) = reuse_fits(x, st, path, experiment, source) {
                diags.push(
                    &ast.source,
                    Error::Reuse {
                        message,
                        span: span.miette(),
                        label: label.to_string(),
                    },
                );
            }
        }
    }
    diags
}

type Misfit = (String, &'static str, ast::Span);

/// Whether experiment `x`'s `data from` statement `st` fits its loaded `source`.
fn reuse_fits(
    x: &Experiment,
    st: &ast::Statement,
    path: &ast::StringLit,
    experiment: &Option<ast::Ident>,
    source: &DataSource,
) -> Result<(), Misfit> {
    let other = match source {
        DataSource::Unreadable { file } => {
            return Err((
                format!("cannot read '{file}'"),
                "no such file next to this spec",
                path.span,
            ))
        }
        DataSource::Invalid { file, errors } => {
            return Err((
                format!(
                    "'{}' has {errors} error(s); run `flik check {file}`",
                    path.value
                ),
                "does not check",
                path.span,
            ))
        }
        DataSource::Checked(other) => other,
    };
    let names: Vec<&str> = other.experiments.iter().map(|o| o.name.as_str()).collect();
    let source_exp = match experiment {
        Some(id) => other
            .experiments
            .iter()
            .find(|o| o.name == id.name)
            .ok_or_else(|| {
                (
                    format!(
                        "'{}' has no experiment '{}' (it has: {})",
                        path.value,
                        id.name,
                        names.join(", ")
                    ),
                    "not in that file",
                    id.span,
                )
            })?,
        None if other.experiments.len() == 1 => &other.experiments[0],
        None => {
            return Err((
                format!(
                    "'{}' has several experiments ({}); name one",
                    path.value,
                    names.join(", ")
                ),
                "which experiment?",
                path.span,
            ))
        }
    };
    let mine: Vec<&str> = x.params.iter().map(|p| p.name.as_str()).collect();
    let theirs: Vec<&str> = source_exp.params.iter().map(|p| p.name.as_str()).collect();
    if mine != theirs {
        return Err((
            format!(
                "parameters differ from '{}': here [{}], there [{}]",
                source_exp.name,
                mine.join(", "),
                theirs.join(", ")
            ),
            "reused trials must have the same parameters",
            st.span,
        ));
    }
    source_runs_what_the_plan_needs(x, path, source_exp)
}

/// The source must run its own trials (which also rules out a file reusing itself, or two
/// files reusing each other), and a `plan` learns its primitives from simulated steps of the
/// built-in hexapod, and its accuracy map compares against the source's cBO policy over a
/// 2-D target context: caught here, not after the source has run.
fn source_runs_what_the_plan_needs(
    x: &Experiment,
    path: &ast::StringLit,
    source: &Experiment,
) -> Result<(), Misfit> {
    if source.reuse.is_some() || source.plan.is_some() {
        return Err((
            format!(
                "'{}' experiment '{}' reuses data or plans a maze itself; `data from` needs an \
                 experiment that runs its own trials (e.g. specs/curve.flik)",
                path.value, source.name
            ),
            "not an experiment that runs trials",
            path.span,
        ));
    }
    if x.plan.is_none() {
        return Ok(());
    }
    if !matches!(source.evaluator, EvaluatorSpec::Hexapod(_)) {
        return Err((
            format!(
                "'{}' experiment '{}' does not run the built-in hexapod; a plan learns its \
                 primitives from the robot's simulated steps",
                path.value, source.name
            ),
            "not a hexapod experiment",
            path.span,
        ));
    }
    let target_cbo = source.optimizer.kind == OptimizerKind::Cbo
        && source.context.as_ref().is_some_and(|c| c.dims.len() == 2);
    if !target_cbo {
        return Err((
            format!(
                "a plan's accuracy map compares g with '{}''s cBO policy, so '{}' must be a \
                 cbo experiment over a 2-D target context, as in specs/curve.flik",
                source.name, source.name
            ),
            "not a cBO study over a 2-D target",
            path.span,
        ));
    }
    Ok(())
}
