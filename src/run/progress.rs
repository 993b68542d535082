//! Progress on stderr while a run steps: a bar on a terminal, a plain line every ten seconds
//! otherwise (a log file or CI keeps readable output), or nothing.

use std::cell::Cell;
use std::time::{Duration, Instant};

use crate::simulation::Simulation;

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Nothing.
    Quiet,
    /// An indicatif bar (on a terminal).
    Bar,
    /// A plain line every ten seconds (not a terminal).
    Lines,
}

/// Progress on stderr: a bar on a terminal, plain lines otherwise.
pub(super) struct ProgressView {
    mode: Progress,
    bar: Option<indicatif::ProgressBar>,
    last_line: Cell<Instant>,
    duration: f64,
}

impl ProgressView {
    pub(super) fn new(mode: Progress, duration: f64) -> Self {
        let bar = (mode == Progress::Bar).then(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} t = {msg} [{elapsed_precise} elapsed, ETA {eta}]",
                )
                .expect("a valid template"),
            );
            b
        });
        Self {
            mode,
            bar,
            last_line: Cell::new(Instant::now()),
            duration,
        }
    }

    pub(super) fn update(&self, sim: &Simulation, elapsed: Duration) {
        let frac = (sim.t / self.duration).clamp(0.0, 1.0);
        let rate = sim.step as f64 / elapsed.as_secs_f64().max(1e-9);
        let msg = format!("{:.3} / {:.3} s, {:.0} steps/s", sim.t, self.duration, rate);
        match self.mode {
            Progress::Quiet => {}
            Progress::Bar => {
                if sim.step.is_multiple_of(20) {
                    if let Some(b) = &self.bar {
                        b.set_position((frac * 1000.0) as u64);
                        b.set_message(msg);
                    }
                }
            }
            Progress::Lines => {
                if self.last_line.get().elapsed() >= Duration::from_secs(10) {
                    self.last_line.set(Instant::now());
                    let eta = elapsed.as_secs_f64() * (1.0 - frac) / frac.max(1e-9);
                    eprintln!("t = {msg}, {:.0} % done, ETA {eta:.0} s", frac * 100.0);
                }
            }
        }
    }

    pub(super) fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
