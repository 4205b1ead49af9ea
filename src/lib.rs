//! flik: a declarative experiment language for learning legged locomotion.
//!
//! ```text
//!  .flik text ──parse──▶ AST (spans) ──check──▶ Spec (typed, validated)
//!             ──plan──▶ Studies (sweep × repeat, each with its seed)
//!             ──run───▶ Evaluator ⇄ Optimizer loop, every trial appended to trials.jsonl
//!                       (the maze: a stage of the same run, `run::maze`)
//!             ──report─▶ summary.json, CSV tables, SVG figures
//! ```
//!
//! | stage / subsystem | module |
//! |---|---|
//! | load: every file the front end reads (specs, `data from`) | [`load`] |
//! | parse: text → spanned AST | [`syntax`] |
//! | check: AST → validated [`spec::Spec`] | [`check`] |
//! | the validated IR, the keyword vocabulary and defaults | [`spec`] |
//! | the trial record and `trials.jsonl` reading and writing | [`trials`] |
//! | plan: studies, repeats, seeds | [`run::plan`] |
//! | run: the run folder, executor, log, resume, Ctrl-C, the maze stage | [`run`] |
//! | summary, CSV, SVG | [`report`] (figure data in `run::outputs` for now) |
//! | diagnostics | [`diag`] |
//! | the command line | [`cli`] |
//! | CPG controller | [`cpg`] |
//! | rapier3d hexapod | [`sim`] |
//! | Gaussian processes | [`gp`] |
//! | BO, cBO, ParEGO, random; Pareto dominance and hypervolume | [`opt`] |
//! | evaluators: hexapod, external command, benchmarks | [`eval`] |
//! | learned motor primitives, maze planning (pure) | [`primitives`] |
//! | shard slicing and merge checks | [`shard`] |
//!
//! Imports go down the layers only (tests/layers.rs checks it).

pub mod check;
pub mod cli;
pub mod cpg;
pub mod diag;
pub mod eval;
pub mod gp;
pub mod load;
pub mod opt;
pub mod primitives;
pub mod report;
pub mod run;
pub mod shard;
pub mod sim;
pub mod spec;
pub mod syntax;
pub mod trials;
