//! The language's founding examples, copied verbatim from the original design notes, are
//! accepted as written (docs/language.md is the reference; tests/lang_docs.rs checks its
//! examples).
#![allow(clippy::unwrap_used, clippy::expect_used)]

const DESIGN_EXAMPLES: &str = r#"# specs/walk_straight.flik — paper §VI-B
experiment walk_straight {
  robot   hexapod                       # the built-in simulated microrobot
  gait    each [tripod, ripple, wave, four_two]
  param   freq  in [1, 60]              # oscillator phase rate, rad/s (as in the paper's code)
  param   phase in [-pi, pi]            # vertical-horizontal phase difference
  param   amp_l in [0, 1]               # left / right amplitude scale
  param   amp_r in [0, 1]
  trial   1 s
  maximize speed - 0.1 * abs(drift)
  optimizer bo { init = 10, iterations = 40, acquisition = ei, kernel = matern52 }
  repeat  50
  figure  learning_curve { stat = median, band = p65 }
}

# specs/incline.flik — paper §VI-E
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

# a benchmark through the external evaluator protocol (§8)
experiment branin {
  evaluator command "python3 branin.py"
  param x1 in [-5, 10]
  param x2 in [0, 15]
  minimize y
  optimizer bo { init = 10, iterations = 40 }
  repeat 10
}
"#;

const RIG_TRADEOFF: &str = r#"experiment rig_tradeoff {
  evaluator command "python3 my_rig.py"
  param stride in [0.2, 1.0]
  param lift   in [0.1, 0.6]
  maximize speed
  minimize energy
  optimizer parego { init = 10, iterations = 90 }
  repeat 3
}
"#;

#[test]
fn design_examples_parse_and_check() {
    for text in [DESIGN_EXAMPLES, RIG_TRADEOFF] {
        let ast = flik::syntax::parse("design.flik", text).unwrap_or_else(|d| panic!("{d}"));
        flik::check::check(&ast, &[]).unwrap_or_else(|d| panic!("{d}"));
    }
}

#[test]
fn design_optimizer_forms_are_accepted() {
    let forms = [
        "optimizer random { iterations = 60 }",
        "optimizer bo { init = 10,\niterations = 40, acquisition = ei, kernel = matern52 }",
        "optimizer cbo { init = 10, iterations = 40, acquisition = ucb, kernel = se }",
        "optimizer parego { init = 10,\niterations = 90, rho = 0.05 }",
    ];
    for form in forms {
        let (ctx, objectives) = if form.contains("cbo") {
            ("robot hexapod { terrain = incline(slope) }\n  context slope in [0 deg, 30 deg] train [5 deg]\n", "maximize speed\n")
        } else if form.contains("parego") {
            ("", "maximize speed\n  minimize cot\n")
        } else {
            ("", "maximize speed\n")
        };
        let text = format!(
            "experiment x {{\n  {ctx}  param freq in [1, 60]\n  {objectives}  {form}\n}}\n"
        );
        let ast = flik::syntax::parse("form.flik", &text).unwrap_or_else(|d| panic!("{d}"));
        flik::check::check(&ast, &[]).unwrap_or_else(|d| panic!("{text}\n{d}"));
    }
}
