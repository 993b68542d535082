//! The `wavetank` binary: parses the command line, runs the command, and is the only place
//! that turns a result into an exit code (0 ok, 1 run failure, 2 bad input, 130/143 signals).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;

use clap::Parser;

use wavetank::case::Case;
use wavetank::check::{CaseSummary, Resources};
use wavetank::cli::{CaseArgs, CheckArgs, Cli, Command, RunArgs};
use wavetank::error::CaseError;
use wavetank::log_writer::{LogWriter, RunInfo};
use wavetank::run::{self, signal_name, Outcome, Progress, RunOptions};
use wavetank::utc;

const EXIT_FAILURE: u8 = 1;
const EXIT_BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check(args) => check(&args),
        Command::Run(args) => run_case(&args),
    }
}

fn load(args: &CaseArgs) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(&args.case).map_err(|e| CaseError::Io {
        path: args.case.display().to_string(),
        message: e.to_string(),
    })?;
    Case::from_json_with_sets(&text, &args.sets())
}

fn bad_input(path: &Path, e: &CaseError) -> ExitCode {
    eprintln!("error: {}: {e}", path.display());
    ExitCode::from(EXIT_BAD_INPUT)
}

fn check(args: &CheckArgs) -> ExitCode {
    let case = match load(&args.case) {
        Ok(c) => c,
        Err(e) => return bad_input(&args.case.case, &e),
    };
    let res = Resources::estimate(&case);
    // `check` builds the case to time it: refuse one that would not fit in memory.
    if let Some(why) = res.refusal(None).filter(|_| !args.force) {
        eprintln!(
            "error: {}: the case {why}; {} (use --force to try anyway)",
            args.case.case.display(),
            res.render()
        );
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    print!("{}", CaseSummary::of(&case).render(&case));
    println!("  {}", res.render());
    let dir = Path::new("runs");
    let dir = if dir.is_dir() { dir } else { Path::new(".") };
    if let Some(why) = res.refusal(Some(dir)) {
        println!("  warning: `run` would refuse this case: it {why}");
    }
    ExitCode::SUCCESS
}

fn run_case(args: &RunArgs) -> ExitCode {
    let case = match load(&args.case) {
        Ok(c) => c,
        Err(e) => return bad_input(&args.case.case, &e),
    };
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
    if args.out.is_none() {
        if let Err(e) = std::fs::create_dir_all(&dir) {
            eprintln!("error: cannot create {}: {e}", dir.display());
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    } else if !dir.is_dir() {
        eprintln!("error: --out: directory {} does not exist", dir.display());
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    if out.exists() && !args.force {
        eprintln!(
            "error: --out: {} exists (use --force to overwrite)",
            out.display()
        );
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    let res = Resources::estimate(&case);
    if let Some(why) = res.refusal(Some(&dir)) {
        if args.force {
            eprintln!("warning: the case {why}; running anyway (--force)");
        } else {
            eprintln!(
                "error: {}: the case {why}; {} (use --force to run anyway)",
                args.case.case.display(),
                res.render()
            );
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    }
    if let Some(n) = args.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
        {
            eprintln!("error: --threads: {e}");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    }
    // Handlers first, so a signal while the log is being created still finishes it. A second
    // signal while the run is finishing only sets the flag again: the log is finished once.
    let stop = Arc::new(AtomicUsize::new(0));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        if let Err(e) = signal_hook::flag::register_usize(sig, Arc::clone(&stop), sig as usize) {
            eprintln!("error: cannot install the signal handler: {e}");
            return ExitCode::from(EXIT_FAILURE);
        }
    }
    let progress = if args.quiet {
        Progress::Quiet
    } else if std::io::stderr().is_terminal() {
        Progress::Bar
    } else {
        Progress::Lines
    };
    if progress != Progress::Quiet {
        eprintln!("{}", res.render());
    }
    let info = RunInfo {
        started_utc: started.iso8601(),
        threads: rayon::current_num_threads(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    // An output that cannot be written is bad input, refused before anything runs.
    let log = match LogWriter::create(&out, args.force, &case, info) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: --out: {e}");
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    let opts = RunOptions {
        stop: &stop,
        progress,
    };
    let r = run::run_with_log(&case, &opts, log);
    let rate = r.particles as f64 * r.steps as f64 / r.wall_seconds.max(1e-9);
    let code = match &r.outcome {
        Outcome::Finished => {
            eprintln!(
                "finished t = {:.3} s: {} steps, {} particles, {:.1} s wall ({:.2e} particle-steps/s)",
                r.end_t, r.steps, r.particles, r.wall_seconds, rate
            );
            ExitCode::SUCCESS
        }
        Outcome::Interrupted(sig) => {
            eprintln!(
                "interrupted by {} at t = {:.3} s (step {}); log finished",
                signal_name(*sig),
                r.end_t,
                r.steps
            );
            ExitCode::from(128 + *sig as u8)
        }
        Outcome::Failed(e) => {
            eprintln!("error: run stopped: {e}; log finished");
            ExitCode::from(EXIT_FAILURE)
        }
        Outcome::LogFailed { message, flushed_t } => {
            let kept = match flushed_t {
                Some(t) => format!(
                    "the data up to t = {t:.3} s were flushed before the failure and stay readable \
                     (`wavetank-analyze info {}` reads to the last complete chunk)",
                    r.path.display()
                ),
                None => "no data had been flushed yet".to_string(),
            };
            eprintln!(
                "error: run stopped at t = {:.3} s (step {}): {message}; {kept}",
                r.end_t, r.steps
            );
            ExitCode::from(EXIT_FAILURE)
        }
    };
    println!("{}", r.path.display());
    code
}
