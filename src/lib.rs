//! flik: a declarative experiment language for learning legged locomotion.
//!
//! ```text
//!  FILE ──load──▶ bytes ──parse──▶ AST (spans) ──check──▶ Spec (typed, validated)
//!       ──plan──▶ Studies (sweep × repeat, each with its seed)
//!       ──run───▶ Evaluator ⇄ Optimizer loop, every trial a record appended to trials.jsonl
//!                 (the maze: a stage of the same run, `run::maze`)
//!       ──summarize──▶ Summary (best values, fronts) and every figure's data
//!       ──report─▶ summary.json, CSV tables, SVG figures
//! ```
//!
//! | stage | module |
//! |---|---|
//! | load: every file the front end reads (specs, `data from`) | [`load`] |
//! | parse: text → spanned AST | [`syntax`] |
//! | check: AST → validated [`spec::Spec`] | [`check`] |
//! | plan: studies, repeats, seeds | [`run::plan`] |
//! | run: the run folder, executor, pool, progress, resume, Ctrl-C, the maze stage | [`run`] |
//! | summarize: records → typed Summary and figure data | [`summarize`] |
//! | report: draws and writes (SVG, CSV, JSON); figure statistics | [`report`] |
//!
//! | subsystem | module |
//! |---|---|
//! | the validated IR, the keyword vocabulary and defaults | [`spec`] |
//! | the trial record and `trials.jsonl` reading and writing | [`trials`] |
//! | diagnostics | [`diag`] |
//! | the command line | [`cli`] |
//! | CPG controller | [`cpg`] |
//! | rapier3d hexapod | [`sim`] |
//! | Gaussian processes | [`gp`] |
//! | BO, cBO, ParEGO, EHVI, random; Pareto dominance and hypervolume | [`opt`] |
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
pub mod summarize;
pub mod syntax;
pub mod trials;
