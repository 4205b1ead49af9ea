//! The command line: `flik check FILE…`, `flik run FILE …` (with `--shard`) and
//! `flik merge OUT DIR…` (clap derive). Diagnostics go to
//! stderr; the return value is the process exit code (0 ok, 1 spec errors, 2 usage errors).

use crate::diag::{exit, Diagnostics};
use crate::spec::Spec;
use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::{Path, PathBuf};

const EXAMPLES: &str = "\
Examples:
  flik check specs/*.flik
  flik run specs/walk_straight.flik --set repeat=3 --set optimizer.iterations=10
  flik run specs/maze.flik --out runs/maze --jobs 2 --seed 7
  flik run specs/curve.flik --shard 2/3 --out runs/curve-shards/1
  flik merge runs/curve runs/curve-shards/0 runs/curve-shards/1 runs/curve-shards/2

--set keys: repeat, seed, trial, timeout, on_failure, design, optimizer.init,
  optimizer.iterations, optimizer.acquisition, optimizer.kernel, optimizer.design,
  optimizer.beta, optimizer.candidates, optimizer.rho, optimizer.batch, optimizer.model,
  plan.steps, plan.candidates, plan.risk, plan.refine, plan.grid";

/// flik: a declarative experiment language for learning legged locomotion.
#[derive(Debug, Parser)]
#[command(name = "flik", version, about, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Parse and check spec files; report every error.
    Check {
        /// Spec files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Check a spec file and run its experiments.
    Run {
        /// The spec file.
        file: PathBuf,
        /// Output folder (default runs/<experiment>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Base seed (overrides the spec's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Threads of the run: separate (study, repeat) units and the points of a batch
        /// (`optimizer { batch = q }`) run at once, and an optimizer's independent parts use
        /// idle threads (default: number of CPUs; at most 1024).
        #[arg(long, default_value_t = 0, value_parser = jobs_parser())]
        jobs: usize,
        /// Override a setting, e.g. --set repeat=3 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
        /// Ignore existing trials in the output folder and start over.
        #[arg(long)]
        fresh: bool,
        /// Run only one shard of the units: `i/n` (1-based), `slurm` (the array task) or
        /// `k8s/N` (an Indexed Job of N completions); merge the folders with `flik merge`.
        #[arg(long, value_name = "i/n|slurm|k8s/N")]
        shard: Option<crate::shard::ShardArg>,
        /// Run only this experiment of the file, into the folder a run of the whole file
        /// gives it.
        #[arg(long, value_name = "NAME")]
        experiment: Option<String>,
    },
    /// Merge the folders of a sharded run into the folder an unsharded run writes.
    Merge {
        /// The merged run's folder (new, empty, or a previous merge of the same run).
        out: PathBuf,
        /// Every shard's folder, in any order.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Workers replaying the shards (default: number of CPUs; at most 1024).
        #[arg(long, default_value_t = 0, value_parser = jobs_parser())]
        jobs: usize,
        /// Discard another run in OUT instead of refusing it.
        #[arg(long)]
        fresh: bool,
        /// No summary line.
        #[arg(long)]
        quiet: bool,
    },
}

/// `--jobs`: 0 (one per CPU) to [`MAX_JOBS`]; each job is a thread, and thousands of them
/// only slow a run down.
fn jobs_parser() -> clap::builder::RangedU64ValueParser<usize> {
    clap::builder::RangedU64ValueParser::<usize>::new().range(0..=MAX_JOBS)
}

/// The most `--jobs` accepted.
const MAX_JOBS: u64 = 1024;

/// `flik run` arguments after parsing (`jobs` 0 = number of CPUs).
#[derive(Debug, Clone, PartialEq)]
pub struct RunArgs {
    pub file: PathBuf,
    pub out: Option<PathBuf>,
    pub seed: Option<u64>,
    pub jobs: usize,
    pub sets: Vec<String>,
    pub quiet: bool,
    pub fresh: bool,
    /// The resolved `--shard`.
    pub shard: Option<crate::shard::Shard>,
    /// `--experiment`: only this experiment of the file.
    pub experiment: Option<String>,
}

/// Entry point for the binary: parses `std::env::args`.
pub fn main() -> i32 {
    if let Err(e) = crate::run::interrupt::install_handler() {
        eprintln!("flik: cannot catch Ctrl-C ({e}); an interrupted run still resumes");
    }
    run(std::env::args_os())
}

/// Runs the CLI on the given arguments (first = program name) and returns the exit code.
pub fn run<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                exit::USAGE
            } else {
                exit::OK
            };
        }
    };
    match cli.command {
        Command::Check { files } => check_files(&files),
        Command::Merge {
            out,
            dirs,
            jobs,
            fresh,
            quiet,
        } => merge(&out, &dirs, jobs, fresh, quiet),
        Command::Run {
            file,
            out,
            seed,
            jobs,
            sets,
            quiet,
            fresh,
            shard,
            experiment,
        } => {
            let shard = match shard.map(|arg| arg.resolve(|k| std::env::var(k).ok())) {
                None => None,
                Some(Ok(shard)) => Some(shard),
                Some(Err(e)) => {
                    eprintln!("flik run: {e}");
                    return exit::USAGE;
                }
            };
            let opts = RunArgs {
                file,
                out,
                seed,
                jobs,
                sets,
                quiet,
                fresh,
                shard,
                experiment,
            };
            match crate::load::load(&opts.file, &opts.sets) {
                Ok((mut spec, _)) => {
                    // --seed replaces every experiment's base seed (exact u64, no float trip).
                    if let Some(seed) = opts.seed {
                        for e in &mut spec.experiments {
                            e.seed = seed;
                        }
                    }
                    dispatch_run(spec, &opts.file.clone(), &opts)
                }
                Err(d) => report(&d),
            }
        }
    }
}

/// `flik merge OUT DIR…` (docs/sharding.md).
fn merge(out: &Path, dirs: &[PathBuf], jobs: usize, fresh: bool, quiet: bool) -> i32 {
    let options = crate::run::shard::MergeOptions { jobs, fresh };
    match crate::run::shard::merge(out, dirs, &options) {
        Ok(e) => {
            if !quiet {
                println!(
                    "{}: {} shards merged: {} trials ({} failed) in {:.1} s -> {}",
                    e.experiment,
                    dirs.len(),
                    e.trials,
                    e.failed,
                    e.wall_seconds,
                    e.out_dir.display()
                );
            }
            exit::OK
        }
        Err(e @ crate::run::RunError::Interrupted { .. }) => {
            eprintln!("flik merge: {e}");
            crate::run::interrupt::EXIT_CODE
        }
        Err(e) => {
            eprintln!("flik merge: {e}");
            exit::RUN
        }
    }
}

fn report(d: &Diagnostics) -> i32 {
    let _ = write!(std::io::stderr(), "{d}");
    d.exit_code()
}

fn check_files(files: &[PathBuf]) -> i32 {
    let mut code = exit::OK;
    for f in files {
        match crate::load::load(f, &[]) {
            Ok((spec, _)) => {
                let names: Vec<&str> = spec.experiments.iter().map(|e| e.name.as_str()).collect();
                println!("{}: ok ({})", f.display(), names.join(", "));
            }
            Err(d) => code = code.max(report(&d)),
        }
    }
    code
}

/// Hands a checked spec to the interpreter (`flik::run::run_shard`) and prints one line per
/// experiment run; an experiment whose kind the interpreter lacks exits 3.
pub fn dispatch_run(spec: Spec, path: &Path, opts: &RunArgs) -> i32 {
    let options = crate::run::RunOptions {
        out: opts.out.clone(),
        seed: opts.seed,
        jobs: opts.jobs,
        quiet: opts.quiet,
        fresh: opts.fresh,
        overrides_text: opts.sets.clone(),
        experiment: opts.experiment.clone(),
    };
    match crate::run::run_shard(&spec, path, &options, opts.shard) {
        Ok(report) => {
            let of_shard = opts
                .shard
                .map(|s| format!(" (shard {s})"))
                .unwrap_or_default();
            for e in &report.experiments {
                let mut line = format!(
                    "{}{of_shard}: {} trials ({} new, {} failed) in {:.1} s -> {}",
                    e.experiment,
                    e.trials,
                    e.new_trials,
                    e.failed,
                    e.wall_seconds,
                    e.out_dir.display()
                );
                for (study, n) in e.failed_by_study.iter().filter(|(_, n)| **n > 0) {
                    line.push_str(&format!("\n  {study}: {n} failed"));
                }
                for stop in &e.stops {
                    line.push_str(&format!(
                        "\n  {} repeat {} stopped at trial {}: {}",
                        stop.study, stop.repeat, stop.trial, stop.reason
                    ));
                }
                if !opts.quiet {
                    println!("{line}");
                }
            }
            exit::OK
        }
        Err(crate::run::RunError::NotBuilt { experiment, what }) => {
            eprintln!("flik run: experiment '{experiment}': {what} is not built yet");
            exit::NOT_BUILT
        }
        Err(e @ crate::run::RunError::UnknownExperiment { .. }) => {
            eprintln!("flik run: {e}");
            exit::USAGE
        }
        Err(e @ crate::run::RunError::Interrupted { .. }) => {
            eprintln!("flik run: {e}");
            crate::run::interrupt::EXIT_CODE
        }
        Err(e) => {
            eprintln!("flik run: {e}");
            exit::RUN
        }
    }
}
