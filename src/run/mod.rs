//! A run: step the simulation, sample every channel on its own clock, write them to the log
//! (or, for `bench`, to no log: [`crate::log::sink`]), show progress, and finish the log
//! properly however the run ends.
//!
//! [`run_with_log`] is the loop and the ending; `clock` decides when samples are due and how
//! long the next step may be so it lands on them, `sampler` turns the state into messages,
//! `progress` is what the user sees on stderr meanwhile, `checkpoint` packs the state for
//! `/checkpoint` and [`resume_with_log`] continues from one.

mod checkpoint;
mod clock;
mod progress;
mod sampler;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::integrator::Instability;
use crate::log::messages;
use crate::log::sink::Sink;
use crate::log::writer::{LogError, RunStatus};
use crate::simulation::{Simulation, SolverState};
use crate::timing::{Lap, PhaseTimes};

pub use checkpoint::unpack as unpack_checkpoint;

use clock::Clocks;
pub use progress::Progress;
use progress::ProgressView;
use sampler::Sampler;

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Finished,
    /// Stopped by this signal number (SIGINT or SIGTERM).
    Interrupted(i32),
    Failed(Instability),
    /// Writing the log failed (disk full, I/O error): the run was stopped there. `flushed_t`
    /// is the simulation time up to which the file holds every message (its last complete
    /// chunk), `None` if nothing was flushed.
    LogFailed {
        message: String,
        flushed_t: Option<f64>,
    },
}

/// What the caller decides about a run (the log, already created, is passed apart).
pub struct RunOptions<'a> {
    /// Set by a signal handler to the signal number; 0 while running.
    pub stop: &'a AtomicUsize,
    pub progress: Progress,
    /// End the run after this many steps, if it has not ended before (`bench --steps`).
    pub max_steps: Option<u64>,
}

/// The result of a run: how it ended and figures for the user.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub outcome: Outcome,
    pub end_t: f64,
    pub steps: u64,
    pub particles: usize,
    pub wall_seconds: f64,
    /// Where the wall time went (within `wall_seconds`).
    pub phases: PhaseTimes,
    /// Rate evaluations the integrator made.
    pub evaluations: u64,
}

/// Run a built simulation to its case's end (or `opts.max_steps`), a signal, or an
/// instability, logging to `log` (both made by the caller, so a case the solver cannot build and an output that cannot be
/// written are refused before anything runs). Never
/// fails: a write error mid-run stops the run and is reported as [`Outcome::LogFailed`] (what
/// was flushed before it stays readable).
pub fn run_with_log<L: Sink + Send>(sim: Simulation, opts: &RunOptions, log: L) -> RunReport {
    // The loop runs on a worker of the thread pool, so each parallel loop of a step starts on
    // threads that are awake: started from outside the pool, every one of them (a dozen a
    // step) would first wake a sleeping worker.
    rayon::scope(|_| run_loop(sim, opts, log, None))
}

/// Continue a run from `checkpoint` as if it had never stopped: `sim` already holds the
/// checkpoint's solver state ([`Simulation::restore_state`] of [`unpack_checkpoint`]), and
/// `log` already holds the old log's messages up to the checkpoint. The samplers and clocks
/// take up where the checkpoint left them, so the same case gives the same messages a run
/// without the stop would have written.
pub fn resume_with_log<L: Sink + Send>(
    sim: Simulation,
    checkpoint: &messages::Checkpoint,
    opts: &RunOptions,
    log: L,
) -> RunReport {
    rayon::scope(|_| run_loop(sim, opts, log, Some(checkpoint)))
}

fn run_loop<L: Sink>(
    mut sim: Simulation,
    opts: &RunOptions,
    mut log: L,
    resumed: Option<&messages::Checkpoint>,
) -> RunReport {
    let started = Instant::now();
    let mut lap = Lap::start();
    let mut out = Sampler::new(&mut sim);
    let mut clocks = Clocks::new(&sim.case.output);
    let bar = ProgressView::new(opts.progress, sim.case.duration);
    let duration = sim.case.duration;
    let log_failed = |e: LogError, log: &L| Outcome::LogFailed {
        message: e.to_string(),
        flushed_t: log.flushed_t(),
    };
    let checkpointing = sim.case.output.checkpoint_interval.is_some();
    // With checkpoints: the state before the step being taken (a failed step's checkpoint is
    // of the last good state), and the step of the last checkpoint written.
    let mut before = SolverState::default();
    let mut last_checkpoint = None;
    let mut outcome = match resumed {
        Some(c) => {
            checkpoint::restore_run(c, &mut out, &mut clocks);
            last_checkpoint = Some(c.step);
            None
        }
        None => match out.sample_due(&mut sim, &mut clocks, &mut log, true) {
            Ok(()) => None,
            Err(e) => Some(log_failed(e, &log)),
        },
    };
    sim.phases.sampling += lap.split();
    while outcome.is_none() {
        let signal = opts.stop.load(Ordering::Relaxed);
        if signal != 0 {
            outcome = Some(Outcome::Interrupted(signal as i32));
            break;
        }
        if sim.t >= duration - 1e-12 || opts.max_steps.is_some_and(|n| sim.step >= n) {
            outcome = Some(Outcome::Finished);
            break;
        }
        // Land exactly on the next sample time (or the end), never overshoot it.
        let target = clocks.next_time().min(duration);
        let (dt, landing) = clock::step_towards(sim.t, target, sim.stable_dt());
        if checkpointing {
            sim.save_state(&mut before);
        }
        if let Err(e) = sim.advance(dt) {
            outcome = Some(Outcome::Failed(e));
            break;
        }
        if landing {
            sim.t = target;
        }
        let mut lap = Lap::start();
        let mut sampled = out.sample_due(&mut sim, &mut clocks, &mut log, false);
        if sampled.is_ok() && clocks.checkpoint.due(sim.t) {
            clocks.checkpoint.tick(sim.t);
            sim.save_state(&mut before);
            let c = checkpoint::pack(&before, &out, &clocks);
            sampled = write_checkpoint(&mut log, &c);
            last_checkpoint = Some(sim.step);
        }
        sim.phases.sampling += lap.split();
        if let Err(e) = sampled {
            outcome = Some(log_failed(e, &log));
            break;
        }
        bar.update(&sim, started.elapsed());
    }
    bar.finish();
    let outcome = outcome.expect("the loop only ends with an outcome");
    if matches!(outcome, Outcome::Interrupted(_)) && opts.progress != Progress::Quiet {
        eprintln!(
            "stopping at t = {:.4} s: finishing the log (further signals are ignored)",
            sim.t
        );
    }
    // The checkpoint of a stop, unless one of that very state was just written: of the state
    // reached (finished, interrupted: the loop stopped between steps), or of the last good
    // state before a failed step. It goes before the stop's event and final samples, so a
    // resumed log holds exactly the messages of a run that did not stop.
    // (Without checkpoints no state is copied: the copy would be the run's peak of memory.)
    let stop_state = match &outcome {
        _ if !checkpointing => None,
        Outcome::Finished | Outcome::Interrupted(_) => {
            sim.save_state(&mut before);
            Some(&before)
        }
        Outcome::Failed(_) => Some(&before),
        Outcome::LogFailed { .. } => None,
    };
    let stop_checkpoint = stop_state
        .filter(|s| last_checkpoint != Some(s.step))
        .map(|s| checkpoint::pack(s, &out, &clocks));
    let ended = finish_log(&mut sim, &mut out, log, outcome, stop_checkpoint.as_ref());
    let outcome = match ended {
        Ok(o) => o,
        Err((e, flushed_t)) => Outcome::LogFailed {
            message: e.to_string(),
            flushed_t,
        },
    };
    RunReport {
        outcome,
        end_t: sim.t,
        steps: sim.step,
        particles: sim.particles.len(),
        wall_seconds: started.elapsed().as_secs_f64(),
        phases: sim.phases,
        evaluations: sim.evaluations,
    }
}

/// The last samples, the `/events` record of why the run stopped, the final `run` record, and
/// the summary and footer. After a write error nothing more is attempted (the writer refuses
/// anyway): the file keeps its complete chunks.
fn finish_log<L: Sink>(
    sim: &mut Simulation,
    out: &mut Sampler,
    mut log: L,
    outcome: Outcome,
    checkpoint: Option<&messages::Checkpoint>,
) -> Result<Outcome, (LogError, Option<f64>)> {
    let status = match &outcome {
        Outcome::Finished => RunStatus::Finished,
        Outcome::Interrupted(_) => RunStatus::Interrupted,
        Outcome::Failed(_) => RunStatus::Failed,
        Outcome::LogFailed { .. } => return Ok(outcome),
    };
    let mut write = || -> Result<(), LogError> {
        if let Some(c) = checkpoint {
            write_checkpoint(&mut log, c)?;
        }
        match &outcome {
            Outcome::Failed(e) => {
                out.event(&mut log, sim.t, messages::log_level::ERROR, &e.to_string())?;
            }
            Outcome::Interrupted(sig) => {
                let msg = format!(
                    "stopped by signal {sig} ({}) at t = {:.4} s, step {}",
                    signal_name(*sig),
                    sim.t,
                    sim.step
                );
                out.event(&mut log, sim.t, messages::log_level::WARNING, &msg)?;
            }
            _ => {}
        }
        out.final_samples(sim, &mut log)
    };
    let mut lap = Lap::start();
    let written = write();
    sim.phases.sampling += lap.split();
    if let Err(e) = written {
        return Err((e, log.flushed_t()));
    }
    let flushed = log.flushed_t();
    log.finish(status, sim.t).map_err(|e| (e, flushed))?;
    sim.phases.sampling += lap.split();
    Ok(outcome)
}

/// Write a checkpoint and flush it, so a run killed after this keeps it.
fn write_checkpoint<L: Sink>(log: &mut L, c: &messages::Checkpoint) -> Result<(), LogError> {
    log.write(messages::TOPIC_CHECKPOINT, c.t, c)?;
    log.flush()
}

/// A flag that SIGINT or SIGTERM sets to its signal number, which the run and the sweep poll
/// between steps. The first signal wins: a second that arrives before the flag is read (on a
/// loaded machine both may be pending at once) leaves it as it is, so the exit status names the
/// signal that was sent first, and a second signal while the log is finishing changes nothing.
pub fn stop_on_signals() -> std::io::Result<Arc<AtomicUsize>> {
    stop_on(&[signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM])
}

/// [`stop_on_signals`] for any set of signals.
fn stop_on(signals: &[libc::c_int]) -> std::io::Result<Arc<AtomicUsize>> {
    let stop = Arc::new(AtomicUsize::new(0));
    for &sig in signals {
        let flag = Arc::clone(&stop);
        // SAFETY: the handler only does an atomic compare-and-swap, which is async-signal-safe:
        // it neither allocates nor locks.
        unsafe {
            signal_hook::low_level::register(sig, move || {
                let _ = flag.compare_exchange(0, sig as usize, Ordering::SeqCst, Ordering::SeqCst);
            })
        }?;
    }
    Ok(stop)
}

/// The usual name of the signals a run stops on.
pub fn signal_name(sig: i32) -> &'static str {
    match sig {
        2 => "SIGINT",
        15 => "SIGTERM",
        _ => "signal",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;
    use crate::log::writer::{LogWriter, RunInfo};
    use std::io::{self, Seek, Write};
    use std::path::Path;
    use std::sync::{Arc, Mutex};

    /// Two signals handled before the run looks at the flag (a step can take longer than the
    /// gap between them): the flag keeps the first. SIGUSR1 and SIGUSR2 stand in for SIGINT and
    /// SIGTERM, so that Ctrl-C still stops the tests.
    #[test]
    fn the_first_of_two_signals_is_the_one_kept() {
        let stop = stop_on(&[libc::SIGUSR1, libc::SIGUSR2]).unwrap();
        // raise(3) runs the handler before it returns. SAFETY: raising a signal whose handler
        // is installed just above; the handler only swaps an atomic.
        assert_eq!(unsafe { libc::raise(libc::SIGUSR2) }, 0);
        assert_eq!(stop.load(Ordering::SeqCst), libc::SIGUSR2 as usize);
        assert_eq!(unsafe { libc::raise(libc::SIGUSR1) }, 0);
        assert_eq!(stop.load(Ordering::SeqCst), libc::SIGUSR2 as usize);
    }

    /// A disk that fills up: accepts `limit` bytes, then fails every write with ENOSPC.
    struct FullDisk {
        bytes: Arc<Mutex<Vec<u8>>>,
        limit: usize,
    }

    impl Write for FullDisk {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            let mut bytes = self.bytes.lock().unwrap();
            let room = self.limit.saturating_sub(bytes.len());
            if room == 0 {
                return Err(io::Error::from_raw_os_error(28));
            }
            let n = room.min(b.len());
            bytes.extend_from_slice(&b[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FullDisk {
        fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
            let len = self.bytes.lock().unwrap().len() as u64;
            match pos {
                io::SeekFrom::Current(0) | io::SeekFrom::End(0) => Ok(len),
                io::SeekFrom::Start(p) if p == len => Ok(len),
                _ => Err(io::Error::other("the log writer never seeks back")),
            }
        }
    }

    fn tiny(sets: &[&str]) -> Case {
        let json = include_str!("../../tests/cases/tiny.json");
        let sets: Vec<String> = ["duration=0.5", "output.flush_interval=0.000001"]
            .iter()
            .chain(sets)
            .map(|s| s.to_string())
            .collect();
        Case::from_json_with_sets(json, &sets).unwrap()
    }

    fn info() -> RunInfo {
        RunInfo {
            started_utc: "2000-01-01T00:00:00Z".into(),
            threads: 1,
            command: "test".into(),
        }
    }

    /// Run `case` on a disk of `limit` bytes with the stop flag preset to `signal` (0: none).
    fn run_on_disk(case: &Case, limit: usize, signal: usize) -> (RunReport, Arc<Mutex<Vec<u8>>>) {
        let bytes = Arc::new(Mutex::new(Vec::new()));
        let disk = FullDisk {
            bytes: Arc::clone(&bytes),
            limit,
        };
        let path = Path::new("disk.mcap");
        let log = LogWriter::new(disk, path, case, info()).unwrap();
        let stop = AtomicUsize::new(signal);
        let opts = RunOptions {
            stop: &stop,
            progress: Progress::Quiet,
            max_steps: None,
        };
        let sim = Simulation::new(case).unwrap();
        (run_with_log(sim, &opts, log), bytes)
    }

    /// The disk fills mid-run: the run stops with the OS error, no panic, and every message up
    /// to the reported flushed time is in the bytes written.
    #[test]
    fn a_full_disk_stops_the_run_and_keeps_what_was_flushed() {
        let case = tiny(&[]);
        let (r, bytes) = run_on_disk(&case, 16_000, 0);
        let Outcome::LogFailed { message, flushed_t } = &r.outcome else {
            panic!("expected a log failure, got {:?}", r.outcome);
        };
        assert!(message.contains("No space left on device"), "{message}");
        let flushed = flushed_t.expect("some data were flushed");
        assert!(
            flushed > 0.0 && flushed <= r.end_t && r.end_t < case.duration,
            "flushed {flushed}, stopped {}",
            r.end_t
        );
        let bytes = bytes.lock().unwrap();
        assert_eq!(bytes.len(), 16_000);
        let mut last = None;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            match m {
                Ok(m) => last = Some(m.log_time),
                Err(_) => break,
            }
        }
        assert_eq!(last, Some(messages::seconds_to_nanos(flushed)));
    }

    /// The same run with room to spare finishes, and a stop flag set before the first step
    /// ends it as interrupted at t = 0 with every channel written once.
    #[test]
    fn a_stop_before_the_first_step_still_finishes_the_log() {
        let case = tiny(&[]);
        let (r, bytes) = run_on_disk(&case, usize::MAX, 15);
        assert_eq!(r.outcome, Outcome::Interrupted(15));
        assert_eq!((r.end_t, r.steps), (0.0, 0));
        let bytes = bytes.lock().unwrap();
        let summary = mcap::read::Summary::read(&bytes)
            .unwrap()
            .expect("finished");
        assert!(summary.stats.unwrap().message_count > 0);
    }
}
