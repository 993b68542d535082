//! `wavetank run CASE`: everything refused before the run (output path, machine size,
//! threads), then the run itself with signal handling and progress, and the closing report.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;

use crate::check::Resources;
use crate::cli::RunArgs;
use crate::log::writer::{LogWriter, RunInfo};
use crate::run::{
    run_with_log, signal_name, stop_on_signals, Outcome, Progress, RunOptions, RunReport,
};
use crate::simulation::Simulation;
use crate::utc;

use super::{bad_case, load, Ended, Refused};

/// Run the case and print how it ended on stderr, then the log's path on stdout (also after a
/// failure: the log is finished and readable). Nothing is written when it is refused.
pub fn run(args: &RunArgs) -> Result<Ended, Refused> {
    let case = load(&args.case)?;
    let started = utc::now();
    let out = match &args.out {
        Some(p) => p.clone(),
        None => PathBuf::from("runs").join(format!("{}-{}.mcap", case.name, started.compact())),
    };
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    // The default folder is made on demand; a folder the user named must exist, so a typo
    // does not scatter logs.
    if args.out.is_none() {
        std::fs::create_dir_all(&dir)
            .map_err(|e| Refused::BadInput(format!("cannot create {}: {e}", dir.display())))?;
    } else if !dir.is_dir() {
        return Err(Refused::BadInput(format!(
            "--out: directory {} does not exist",
            dir.display()
        )));
    }
    if out.exists() && !args.force {
        return Err(Refused::BadInput(format!(
            "--out: {} exists (use --force to overwrite)",
            out.display()
        )));
    }
    let res = Resources::estimate(&case);
    if let Some(why) = res.refusal(Some(&dir)) {
        if !args.force {
            return Err(Refused::BadInput(format!(
                "{}: the case {why}; {} (use --force to run anyway)",
                args.case.case.display(),
                res.render()
            )));
        }
        eprintln!("warning: the case {why}; running anyway (--force)");
    }
    if let Some(w) = crate::geometry::depth_warning(&case) {
        eprintln!("warning: {w}");
    }
    let (stop, progress) = start(args.threads, args.quiet)?;
    if progress != Progress::Quiet {
        eprintln!("{}", res.render());
    }
    let info = RunInfo {
        started_utc: started.iso8601(),
        threads: rayon::current_num_threads(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    // A case the solver cannot build and an output that cannot be written are bad input,
    // refused before anything is written.
    let sim = Simulation::new(&case).map_err(|e| bad_case(&args.case.case, e))?;
    let log = LogWriter::create(&out, args.force, &case, info)
        .map_err(|e| Refused::BadInput(format!("--out: {e}")))?;
    let opts = RunOptions {
        stop: &stop,
        progress,
        max_steps: None,
    };
    let r = run_with_log(sim, &opts, log);
    let ended = report(&r, &out);
    crate::outln!("{}", out.display());
    Ok(ended)
}

/// What `run` and `resume` set up before the run: the thread pool, the signal handlers (first,
/// so a signal while the log is being created still finishes it; the first signal sent is the
/// one the run stops on, and the log is finished once) and the progress display.
pub(super) fn start(
    threads: Option<u16>,
    quiet: bool,
) -> Result<(Arc<AtomicUsize>, Progress), Refused> {
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
            .map_err(|e| Refused::BadInput(format!("--threads: {e}")))?;
    }
    // Handlers first, so a signal while the log is being created still finishes it.
    let stop = stop_on_signals()
        .map_err(|e| Refused::CannotStart(format!("cannot install the signal handler: {e}")))?;
    let progress = if quiet {
        Progress::Quiet
    } else if std::io::stderr().is_terminal() {
        Progress::Bar
    } else {
        Progress::Lines
    };
    Ok((stop, progress))
}

/// Say on stderr how the run ended; how the command ended.
pub(super) fn report(r: &RunReport, out: &Path) -> Ended {
    let rate = r.particles as f64 * r.steps as f64 / r.wall_seconds.max(1e-9);
    match &r.outcome {
        Outcome::Finished => {
            eprintln!(
                "finished t = {:.3} s: {} steps, {} particles, {:.1} s wall ({:.2e} particle-steps/s)",
                r.end_t, r.steps, r.particles, r.wall_seconds, rate
            );
            Ended::Ok
        }
        Outcome::Interrupted(sig) => {
            eprintln!(
                "interrupted by {} at t = {:.3} s (step {}); log finished",
                signal_name(*sig),
                r.end_t,
                r.steps
            );
            Ended::Interrupted(*sig)
        }
        Outcome::Failed(e) => {
            eprintln!("error: run stopped: {e}; log finished");
            Ended::RunFailed
        }
        Outcome::LogFailed { message, flushed_t } => {
            let kept = match flushed_t {
                Some(t) => format!(
                    "the data up to t = {t:.3} s were flushed before the failure and stay readable \
                     (`wavetank-analyze info {}` reads to the last complete chunk)",
                    out.display()
                ),
                None => "no data had been flushed yet".to_string(),
            };
            eprintln!(
                "error: run stopped at t = {:.3} s (step {}): {message}; {kept}",
                r.end_t, r.steps
            );
            Ended::RunFailed
        }
    }
}
