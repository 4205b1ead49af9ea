//! `robot` / `evaluator` statements: who evaluates a trial, and which names it accepts.

use super::*;

/// What the evaluator accepts, for name resolution.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum EvalKind {
    Hexapod,
    Command,
    Benchmark(Benchmark),
}

impl Cx {
    /// The evaluator's kind; a robot and an evaluator together are an error.
    pub(super) fn eval_kind(&mut self, s: &Slots) -> EvalKind {
        if let (Some(r), Some(ev)) = (s.robot, s.evaluator) {
            self.err(Error::Conflict {
                what: "an experiment has either a robot or an evaluator, not both".into(),
                span: ev.keyword.miette(),
                label: "evaluator here".into(),
                help: Some(format!(
                    "remove this line or the robot on line {}",
                    self.src.line_col(r.span.start).0
                )),
            });
        }
        match s.evaluator.map(|st| &st.kind) {
            Some(K::EvaluatorCommand(_)) => EvalKind::Command,
            Some(K::EvaluatorBenchmark(id)) => {
                match self.choice(id, "benchmark", Benchmark::KEYWORDS) {
                    Some(b) => EvalKind::Benchmark(b),
                    None => EvalKind::Command,
                }
            }
            _ if s.failed("evaluator") => EvalKind::Command,
            _ => EvalKind::Hexapod,
        }
    }

    /// The evaluator spec; the robot's terrain may use context names (recorded in `used`).
    pub(super) fn evaluator(
        &mut self,
        s: &Slots,
        eval_kind: EvalKind,
        ctx_names: &[String],
        used: &mut Vec<String>,
    ) -> EvaluatorSpec {
        match (s.evaluator.map(|st| &st.kind), eval_kind) {
            (Some(K::EvaluatorCommand(cmd)), _) => {
                if cmd.value.trim().is_empty() {
                    self.err(Error::WrongKind {
                        what: "the evaluator command".into(),
                        expected: "a command line".into(),
                        found: "an empty string".into(),
                        span: cmd.span.miette(),
                    });
                }
                EvaluatorSpec::Command {
                    command: cmd.value.clone(),
                }
            }
            (_, EvalKind::Benchmark(b)) => EvaluatorSpec::Benchmark(b),
            _ => EvaluatorSpec::Hexapod(self.robot(s.robot, ctx_names, used)),
        }
    }
}
