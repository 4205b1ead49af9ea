//! flik: a declarative experiment language for learning legged locomotion.
//!
//! ```text
//!  .flik text ──parse──▶ AST (spans) ──check──▶ Spec (typed, validated)
//!             ──plan──▶ Studies (sweep × repeat, each with its seed)
//!             ──run───▶ Evaluator ⇄ Optimizer loop, every trial appended to trials.jsonl
//!             ──report─▶ summary.json, CSV tables, SVG figures
//! ```
//!
//! | stage / subsystem | module |
//! |---|---|
//! | text → spanned AST | [`syntax`] |
//! | AST → validated [`spec::Spec`] | [`check`] |
//! | diagnostics | [`diag`] |
//! | CPG controller | [`cpg`] |
//! | rapier3d hexapod | [`sim`] |
//! | Gaussian processes | [`gp`] |
//! | BO, cBO, ParEGO, random | [`opt`] |
//! | learned motor primitives, maze planning | [`primitives`] |
//! | interpreter: plan, run, log, resume | [`run`] |
//! | summary, CSV, SVG | [`report`] |
//! | shard slicing and merge checks | [`shard`] |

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
