//! Statement slotting: sorts an experiment's statements into the slots each statement family
//! reads, reporting a repeated single-use statement (`robot`, `optimizer`, `seed`, ...).

use super::*;

type S = ast::Statement;

/// An experiment's statements by kind, in file order. Single-use statements keep the first.
#[derive(Default)]
pub(super) struct Slots<'a> {
    pub robot: Option<&'a S>,
    pub evaluator: Option<&'a S>,
    pub gait: Option<&'a S>,
    pub params: Vec<&'a S>,
    pub context: Option<&'a S>,
    pub constraints: Vec<&'a S>,
    pub objectives: Vec<&'a S>,
    pub optimizer: Option<&'a S>,
    pub design: Option<&'a S>,
    pub compares: Vec<&'a S>,
    pub figures: Vec<&'a S>,
    pub plan: Option<&'a S>,
    pub data: Option<&'a S>,
    pub trial: Option<&'a ast::Quantity>,
    pub repeat: Option<&'a ast::Quantity>,
    pub seed: Option<&'a ast::Quantity>,
    pub timeout: Option<&'a ast::Quantity>,
    pub on_failure: Option<&'a ast::Ident>,
    /// Statement words whose line failed to parse (their follow-on errors are suppressed).
    pub failed: &'a [String],
}

impl<'a> Slots<'a> {
    /// Whether a statement starting with `word` failed to parse.
    pub fn failed(&self, word: &str) -> bool {
        self.failed.iter().any(|w| w == word)
    }
}

impl Cx {
    /// Sorts `e`'s statements into [`Slots`]; gait tables declared inside are registered here.
    pub(super) fn slots<'a>(&mut self, e: &'a ast::ExperimentAst) -> Slots<'a> {
        let mut seen: BTreeMap<&'static str, ast::Span> = BTreeMap::new();
        let mut s = Slots {
            failed: &e.failed,
            ..Slots::default()
        };
        for st in &e.statements {
            if let Some(key) = single_use(&st.kind) {
                if !self.singleton(&mut seen, key, st) {
                    continue;
                }
            }
            match &st.kind {
                K::Robot { .. } => s.robot = Some(st),
                K::EvaluatorCommand(_) | K::EvaluatorBenchmark(_) => s.evaluator = Some(st),
                K::GaitTable(t) => self.gait_table(t),
                K::Gait(_) => s.gait = Some(st),
                K::Param { .. } => s.params.push(st),
                K::Context(_) => s.context = Some(st),
                K::Constraint { .. } => s.constraints.push(st),
                K::Objective { .. } => s.objectives.push(st),
                K::Optimizer { .. } => s.optimizer = Some(st),
                K::Design(_) => s.design = Some(st),
                K::Trial(q) => s.trial = Some(q),
                K::Repeat(q) => s.repeat = Some(q),
                K::Seed(q) => s.seed = Some(q),
                K::Timeout(q) => s.timeout = Some(q),
                K::OnFailure(id) => s.on_failure = Some(id),
                K::Compare { .. } => s.compares.push(st),
                K::Data { .. } => s.data = Some(st),
                K::Plan(_) => s.plan = Some(st),
                K::Figure { .. } => s.figures.push(st),
            }
        }
        s
    }

    fn singleton(
        &mut self,
        seen: &mut BTreeMap<&'static str, ast::Span>,
        key: &'static str,
        st: &ast::Statement,
    ) -> bool {
        if let Some(first) = seen.get(key) {
            let first = *first;
            self.err(Error::Duplicate {
                what: "statement",
                name: key.to_string(),
                span: st.keyword.miette(),
                first: first.miette(),
            });
            false
        } else {
            seen.insert(key, st.keyword);
            true
        }
    }
}

/// The statement's key when it may appear only once per experiment.
fn single_use(kind: &ast::StatementKind) -> Option<&'static str> {
    Some(match kind {
        K::Robot { .. } => "robot",
        K::EvaluatorCommand(_) | K::EvaluatorBenchmark(_) => "evaluator",
        K::Gait(_) => "gait",
        K::Context(_) => "context",
        K::Optimizer { .. } => "optimizer",
        K::Design(_) => "design",
        K::Trial(_) => "trial",
        K::Repeat(_) => "repeat",
        K::Seed(_) => "seed",
        K::Timeout(_) => "timeout",
        K::OnFailure(_) => "on_failure",
        K::Data { .. } => "data",
        K::Plan(_) => "plan",
        K::GaitTable(_)
        | K::Param { .. }
        | K::Constraint { .. }
        | K::Objective { .. }
        | K::Compare { .. }
        | K::Figure { .. } => return None,
    })
}
