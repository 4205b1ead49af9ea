//! `gait` statements and `gait NAME [...]` tables: built-in, declared and free gaits.

use super::*;

/// The free gait's six phase parameter names and the span of its `gait free`.
pub(super) type FreePhases = ([String; 6], ast::Span);

impl Cx {
    /// The experiment's gait(s): one per `gait each` entry, the free gait (with its phase
    /// parameters), or tripod by default for the hexapod.
    pub(super) fn gaits(
        &mut self,
        s: &Slots,
        eval_kind: EvalKind,
    ) -> (Vec<Gait>, Option<FreePhases>) {
        let mut free = None;
        let mut gaits = Vec::new();
        let Some(st) = s.gait else {
            if eval_kind == EvalKind::Hexapod {
                gaits.push(Gait::Table {
                    name: defaults::GAIT.into(),
                    phases: builtin_gaits()[0].1,
                });
            }
            return (gaits, free);
        };
        if eval_kind != EvalKind::Hexapod {
            self.err(Error::Conflict {
                what: "gaits apply to the built-in hexapod only".into(),
                span: st.keyword.miette(),
                label: "gait with an external evaluator".into(),
                help: Some("remove the gait line".into()),
            });
        }
        let K::Gait(g) = &st.kind else {
            return (gaits, free);
        };
        match g {
            ast::GaitAst::Named(id) => gaits.extend(self.gait_by_name(id, &mut free)),
            ast::GaitAst::Each(ids) => {
                let mut names: BTreeMap<String, ast::Span> = BTreeMap::new();
                for id in ids {
                    if !self.first_occurrence(&mut names, "gait", id) {
                        continue;
                    }
                    gaits.extend(self.gait_by_name(id, &mut free));
                }
            }
            ast::GaitAst::Free { span, params } => {
                let names = self.free_phase_names(*span, params.as_deref());
                free = Some((names.clone(), *span));
                gaits.push(Gait::Free {
                    name: "free".into(),
                    phase_params: names,
                });
            }
        }
        (gaits, free)
    }

    /// `gait free` or `gait free(p1, ..., p6)`: the six phase parameter names.
    fn free_phase_names(&mut self, span: ast::Span, params: Option<&[ast::Ident]>) -> [String; 6] {
        match params {
            None => FREE_PHASE_PARAMS.map(String::from),
            Some(ids) if ids.len() == 6 => std::array::from_fn(|i| ids[i].name.clone()),
            Some(ids) => {
                self.err(Error::WrongCount {
                    what: "a free gait".into(),
                    expected: "6 phase parameters (FL, ML, BL, BR, MR, FR)".into(),
                    found: ids.len(),
                    span: span.miette(),
                });
                FREE_PHASE_PARAMS.map(String::from)
            }
        }
    }

    pub(super) fn gait_table(&mut self, t: &ast::GaitTableAst) {
        if let Some(phases) = self.table_phases(t) {
            if builtin_gaits().iter().any(|(n, _)| *n == t.name.name) || t.name.name == "free" {
                self.err(Error::NameClash {
                    name: t.name.name.clone(),
                    first_kind: "built-in gait",
                    second_kind: "gait table",
                    span: t.name.span.miette(),
                });
            } else if let Some((_, first)) = self.tables.get(&t.name.name) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "gait table",
                    name: t.name.name.clone(),
                    span: t.name.span.miette(),
                    first: first.miette(),
                });
            } else {
                self.tables
                    .insert(t.name.name.clone(), (phases, t.name.span));
            }
        }
    }

    pub(super) fn table_phases(&mut self, t: &ast::GaitTableAst) -> Option<[f64; 6]> {
        if t.phases.len() != 6 {
            self.err(Error::WrongCount {
                what: format!("gait table '{}'", t.name.name),
                expected: "6 phases (FL, ML, BL, BR, MR, FR)".into(),
                found: t.phases.len(),
                span: t.span.miette(),
            });
            return None;
        }
        let mut out = [0.0; 6];
        let mut ok = true;
        for (slot, q) in out.iter_mut().zip(&t.phases) {
            match self.quantity_as(q, "a gait phase", Unit::Rad) {
                Some(v) => *slot = v,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    pub(super) fn gait_by_name(
        &mut self,
        id: &ast::Ident,
        free_params: &mut Option<FreePhases>,
    ) -> Option<Gait> {
        if let Some((_, phases)) = builtin_gaits().iter().find(|(n, _)| *n == id.name) {
            return Some(Gait::Table {
                name: id.name.clone(),
                phases: *phases,
            });
        }
        if let Some((phases, _)) = self.tables.get(&id.name) {
            return Some(Gait::Table {
                name: id.name.clone(),
                phases: *phases,
            });
        }
        if id.name == "free" {
            let names = FREE_PHASE_PARAMS.map(String::from);
            *free_params = Some((names.clone(), id.span));
            return Some(Gait::Free {
                name: "free".into(),
                phase_params: names,
            });
        }
        let mut candidates: Vec<String> =
            builtin_gaits().iter().map(|(n, _)| n.to_string()).collect();
        candidates.extend(self.tables.keys().cloned());
        candidates.push("free".into());
        self.err(Error::UnknownName {
            what: "gait",
            name: id.name.clone(),
            span: id.span.miette(),
            help: did_you_mean(&id.name, candidates.iter().map(String::as_str)).or_else(|| {
                Some(format!(
                    "gaits: {}; declare others with `gait_table NAME [6 phases]`",
                    candidates.join(", ")
                ))
            }),
        });
        None
    }
}
