//! `figure KIND { ... }`: figure kinds, what each needs, statistics and bands.

use super::*;

/// What an experiment gives its figures: each kind needs some of it.
pub(super) struct Feeds {
    pub(super) opt: Option<OptimizerKind>,
    pub(super) has_plan: bool,
    /// The context has `test` values (the generalisation figure's x axis).
    pub(super) has_test: bool,
    /// A `compare` statement (the comparison curve's second study).
    pub(super) has_compare: bool,
}

impl Cx {
    /// The `figure` statements; each kind at most once.
    pub(super) fn figures(&mut self, s: &Slots, feeds: &Feeds) -> Vec<FigureSpec> {
        let mut out = Vec::new();
        let mut spans: BTreeMap<String, ast::Span> = BTreeMap::new();
        for st in &s.figures {
            let K::Figure { kind, settings } = &st.kind else {
                continue;
            };
            if !self.first_occurrence(&mut spans, "figure", kind) {
                continue;
            }
            out.extend(self.figure(kind, settings, feeds));
        }
        out
    }

    pub(super) fn figure(
        &mut self,
        kind: &ast::Ident,
        settings: &[ast::Setting],
        feeds: &Feeds,
    ) -> Option<FigureSpec> {
        let k = self.choice(kind, "figure", FigureKind::KEYWORDS)?;
        let cbo = feeds.opt == Some(OptimizerKind::Cbo);
        let needs = match k {
            FigureKind::ParetoFront => {
                (!matches!(feeds.opt, Some(OptimizerKind::Parego | OptimizerKind::Ehvi)))
                    .then_some("optimizer parego or ehvi")
            }
            FigureKind::ContextGeneralisation if !cbo => Some("optimizer cbo"),
            FigureKind::ContextGeneralisation => (!feeds.has_test)
                .then_some("`test` context values (e.g. `test 0 deg .. 30 deg step 1 deg`)"),
            FigureKind::CompareCurve if !cbo => Some("optimizer cbo"),
            FigureKind::CompareCurve => (!feeds.has_compare)
                .then_some("a `compare` statement (e.g. `compare bo at slope = 12 deg`)"),
            FigureKind::AccuracyMap | FigureKind::MazePath => (!feeds.has_plan).then_some("a plan"),
            _ => None,
        };
        if let Some(needs) = needs {
            self.err(Error::Conflict {
                what: format!("figure {} needs {needs}", kind.name),
                span: kind.span.miette(),
                label: format!("needs {needs}"),
                help: None,
            });
        }
        let mut spec = FigureSpec {
            kind: k,
            stat: Stat::Median,
            band: 0.65,
        };
        for s in settings {
            match s.key.name.as_str() {
                "stat" => {
                    if let Some(id) = self.name_value(&s.value, "stat") {
                        if let Some(st) = self.choice(&id, "stat", Stat::KEYWORDS) {
                            spec.stat = st;
                        }
                    }
                }
                "band" => {
                    let Some(q) = self.quantity_value(&s.value, "band") else {
                        continue;
                    };
                    if let Some(id) = q.as_name() {
                        let pct = id
                            .name
                            .strip_prefix('p')
                            .and_then(|d| d.parse::<u32>().ok());
                        match pct {
                            Some(p) if (1..100).contains(&p) => spec.band = f64::from(p) / 100.0,
                            _ => self.err(Error::WrongKind {
                                what: "band".into(),
                                expected: "a percentile like p65, or a number in (0, 1)".into(),
                                found: format!("'{}'", id.name),
                                span: id.span.miette(),
                            }),
                        }
                    } else if let Some(v) = self.number_in(q, "band", 0.0, 1.0, true) {
                        spec.band = v;
                    }
                }
                _ => self.err(Error::UnknownName {
                    what: "figure option",
                    name: s.key.name.clone(),
                    span: s.key.span.miette(),
                    help: did_you_mean(&s.key.name, ["stat", "band"])
                        .or_else(|| Some("figure options: stat, band".into())),
                }),
            }
        }
        needs.is_none().then_some(spec)
    }
}
