//! Progress reporting on stderr: an indicatif bar per study on a terminal (trials done, best
//! so far, ETA), plain lines at most every few seconds per study otherwise, nothing when
//! quiet. Never part of any output file.

use super::log::TrialRecord;
use super::plan::Plan;
use crate::spec::Sense;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const PLAIN_EVERY: Duration = Duration::from_secs(5);

pub struct Progress {
    mode: Mode,
    sense: Option<Sense>,
    studies: Vec<Mutex<StudyProgress>>,
}

enum Mode {
    Quiet,
    Bars(Vec<ProgressBar>),
    Plain,
}

struct StudyProgress {
    name: String,
    done: usize,
    total: usize,
    best: Option<f64>,
    last_line: Option<Instant>,
}

impl Progress {
    pub fn new(plan: &Plan, first_sense: Option<Sense>, quiet: bool) -> Self {
        let studies: Vec<Mutex<StudyProgress>> = plan
            .studies
            .iter()
            .map(|s| {
                Mutex::new(StudyProgress {
                    name: s.name.clone(),
                    done: 0,
                    total: s.trials * s.seeds.len(),
                    best: None,
                    last_line: None,
                })
            })
            .collect();
        let mode = if quiet {
            Mode::Quiet
        } else if std::io::stderr().is_terminal() {
            let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
            let style =
                ProgressStyle::with_template("{prefix:>24} [{bar:30}] {pos}/{len} {msg} eta {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> ");
            let bars = plan
                .studies
                .iter()
                .map(|s| {
                    let bar = multi.add(ProgressBar::new((s.trials * s.seeds.len()) as u64));
                    bar.set_style(style.clone());
                    bar.set_prefix(s.name.clone());
                    bar
                })
                .collect();
            Mode::Bars(bars)
        } else {
            Mode::Plain
        };
        Self {
            mode,
            sense: first_sense,
            studies,
        }
    }

    pub fn trial_done(&self, study: usize, record: &TrialRecord, replayed: bool) {
        if matches!(self.mode, Mode::Quiet) {
            return;
        }
        let Some(slot) = self.studies.get(study) else {
            return;
        };
        let mut state = slot.lock().unwrap_or_else(|p| p.into_inner());
        state.done += 1;
        if let (Some(value), Some(sense)) = (record.objectives.first(), self.sense) {
            let better = match (state.best, sense) {
                (None, _) => true,
                (Some(b), Sense::Maximize) => *value > b,
                (Some(b), Sense::Minimize) => *value < b,
            };
            if better {
                state.best = Some(*value);
            }
        }
        let best = state
            .best
            .map_or_else(|| "best -".to_string(), |b| format!("best {}", short(b)));
        match &self.mode {
            Mode::Bars(bars) => {
                if let Some(bar) = bars.get(study) {
                    if replayed {
                        bar.inc(1);
                        bar.reset_eta();
                    } else {
                        bar.inc(1);
                    }
                    bar.set_message(best);
                    if state.done == state.total {
                        bar.finish();
                    }
                }
            }
            Mode::Plain => {
                let due = state.last_line.is_none_or(|t| t.elapsed() >= PLAIN_EVERY)
                    || state.done == state.total;
                if due && !replayed {
                    state.last_line = Some(Instant::now());
                    let mut err = std::io::stderr().lock();
                    let _ = writeln!(
                        err,
                        "{}: {}/{} trials, {best}",
                        state.name, state.done, state.total
                    );
                }
            }
            Mode::Quiet => {}
        }
    }

    pub fn finish(&self) {
        if let Mode::Bars(bars) = &self.mode {
            for bar in bars {
                bar.abandon();
            }
        }
    }
}

/// A value for a progress line: four decimals, or four significant digits in exponent form
/// when that would print a long string of digits.
fn short(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}
