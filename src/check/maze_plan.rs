//! `plan { ... }`: the maze plan's options.

use super::*;

/// The most candidate steps a plan may score (`candidates × steps`): 50 times the paper's
/// 10,000 × 4, and about 160 MB of the planner's memory.
const MAX_PLANNED_STEPS: usize = 2_000_000;

impl Cx {
    /// The `plan` statement's options.
    pub(super) fn plan_of(&mut self, s: &Slots) -> Option<MazePlan> {
        s.plan.and_then(|st| match &st.kind {
            K::Plan(settings) => self.plan(settings),
            _ => None,
        })
    }

    /// A plan needs a maze terrain and a `data from` source.
    pub(super) fn plan_needs(
        &mut self,
        e: &ast::ExperimentAst,
        s: &Slots,
        evaluator: &EvaluatorSpec,
    ) {
        let Some(st) = s.plan else { return };
        let declares_maze = matches!(s.robot.map(|r| &r.kind), Some(K::Robot { settings, .. })
            if settings.iter().any(|s| s.key.name == "terrain" && matches!(s.value, ast::Value::Maze(_))));
        let robot_failed = declares_maze || s.failed("robot");
        if !robot_failed
            && !matches!(evaluator, EvaluatorSpec::Hexapod(r) if matches!(r.terrain, Terrain::Maze(_)))
        {
            self.err(Error::Conflict {
                what: "a plan needs a maze".into(),
                span: st.keyword.miette(),
                label: "plan without a maze".into(),
                help: Some(
                    "write `robot hexapod { terrain = maze { wall ... start ... goal ... } }`"
                        .into(),
                ),
            });
        }
        if s.data.is_none() && !self.suppress_missing {
            self.err(Error::Missing {
                experiment: e.name.name.clone(),
                what: "data source for its plan",
                span: e.name.span.miette(),
                help: "add e.g. `data from \"curve.flik\"`: the plan learns primitives from those trials".into(),
            });
        }
    }

    pub(super) fn plan(&mut self, settings: &[ast::Setting]) -> Option<MazePlan> {
        let mut spec = MazePlan::DEFAULT;
        let mut seen: BTreeMap<&str, ast::Span> = BTreeMap::new();
        for s in settings {
            if let Some(first) = seen.get(s.key.name.as_str()) {
                let first = *first;
                self.err(Error::Duplicate {
                    what: "plan option",
                    name: s.key.name.clone(),
                    span: s.key.span.miette(),
                    first: first.miette(),
                });
                continue;
            }
            seen.insert(&s.key.name, s.key.span);
            self.plan_option(&mut spec, &s.key, &s.value);
        }
        Some(spec)
    }

    /// After the plan's options and the overrides: candidates × steps is capped at
    /// [`MAX_PLANNED_STEPS`], since the planner scores every candidate's steps at once
    /// (about 80 bytes each).
    pub(super) fn plan_size(&mut self, plan: &MazePlan, span: ast::Span) {
        let shots = plan.steps.saturating_mul(plan.candidates);
        if shots > MAX_PLANNED_STEPS {
            self.err(Error::Conflict {
                what: format!(
                    "plan: candidates × steps = {} × {} = {shots} candidate steps, more than \
                     the planner holds ({MAX_PLANNED_STEPS})",
                    plan.candidates, plan.steps
                ),
                span: span.miette(),
                label: "too many candidate steps".into(),
                help: Some(format!(
                    "lower candidates or steps so their product is at most \
                     {MAX_PLANNED_STEPS}; the paper's plan is 10000 × 4"
                )),
            });
        }
    }

    /// One `plan { KEY = VALUE }` option (or `--set plan.KEY=VALUE`).
    pub(super) fn plan_option(
        &mut self,
        spec: &mut MazePlan,
        key: &ast::Ident,
        value: &ast::Value,
    ) {
        let (lo, hi) = match key.name.as_str() {
            "steps" => (1, 100),
            "candidates" => (1, MAX_PLANNED_STEPS as u64),
            "grid" => (2, 1000),
            "refine" => (0, 1000),
            "risk" => (0, 0),
            _ => {
                self.err(Error::UnknownName {
                    what: "plan option",
                    name: key.name.clone(),
                    span: key.span.miette(),
                    help: did_you_mean(&key.name, MazePlan::OPTIONS).or_else(|| {
                        Some(format!("plan options: {}", MazePlan::OPTIONS.join(", ")))
                    }),
                });
                return;
            }
        };
        let what = format!("plan option '{}'", key.name);
        let Some(q) = self.quantity_value(value, &what) else {
            return;
        };
        if key.name == "risk" {
            if let Some(v) = self.probability_open(q, &what) {
                spec.risk = v;
            }
            return;
        }
        if let Some(v) = self.integer(q, &what, lo, hi) {
            match key.name.as_str() {
                "steps" => spec.steps = v as usize,
                "candidates" => spec.candidates = v as usize,
                "refine" => spec.refine = v as usize,
                _ => spec.grid = v as usize,
            }
        }
    }

    /// A probability strictly inside (0, 1) (the plan's risk level).
    fn probability_open(&mut self, q: &ast::Quantity, what: &str) -> Option<f64> {
        let (v, _) = self.quantity(q, what, Dim::None, Unit::None)?;
        if !(v > 0.0 && v < 1.0) {
            self.err(Error::OutOfRange {
                what: what.to_string(),
                value: fmt_num(v),
                range: "(0, 1)".into(),
                span: q.span.miette(),
            });
            return None;
        }
        Some(v)
    }
}
