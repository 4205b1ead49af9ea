//! Ctrl-C. The first SIGINT asks the run to stop: no new trial is started, the trials in
//! progress finish and are logged (an external evaluator runs in its own process group, so
//! the terminal's SIGINT does not reach it), and `flik run` reports "interrupted after N
//! trials; run the same command to resume" and exits 130. The log is then what a resumed
//! run replays, so resume stays exact. A second SIGINT exits at once (130), after killing
//! every external evaluator's process group (they would otherwise outlive flik); the log then
//! survives as after `kill -9` ([`super::log`]). SIGTERM keeps its default (the process ends
//! at once, the log as after `kill -9`): ctrlc's SIGTERM handling also takes SIGHUP, which
//! would undo `nohup`.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The exit code of an interrupted run (128 + SIGINT).
pub const EXIT_CODE: i32 = 130;

/// Whether a stop was asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// Asks the run to stop (what the Ctrl-C handler does).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Installs the Ctrl-C handler (once per process; the binary does this).
pub fn install_handler() -> Result<(), ctrlc::Error> {
    ctrlc::set_handler(|| {
        if requested() {
            crate::eval::command::kill_live_evaluators();
            std::process::exit(EXIT_CODE);
        }
        request();
        eprintln!(
            "flik: interrupting: finishing the trials in progress (Ctrl-C again to stop at once)"
        );
    })
}
