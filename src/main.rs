//! The `wavetank` binary: parses the command line, runs the command, and is the only place
//! that turns a result into an exit code (0 ok, 1 run failure, 2 bad input, 130/143 signals).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;

use clap::Parser;

use wavetank::case::Case;
use wavetank::check::CaseSummary;
use wavetank::cli::{CaseArgs, Cli, Command, RunArgs};
use wavetank::error::CaseError;
use wavetank::log_writer::RunInfo;
use wavetank::run::{self, Outcome, Progress, RunOptions};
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

fn check(args: &CaseArgs) -> ExitCode {
    match load(args) {
        Ok(case) => {
            print!("{}", CaseSummary::of(&case).render(&case));
            ExitCode::SUCCESS
        }
        Err(e) => bad_input(&args.case, &e),
    }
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
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        if args.out.is_none() {
            if let Err(e) = std::fs::create_dir_all(dir) {
                eprintln!("error: cannot create {}: {e}", dir.display());
                return ExitCode::from(EXIT_BAD_INPUT);
            }
        } else if !dir.is_dir() {
            eprintln!("error: --out: directory {} does not exist", dir.display());
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    }
    if out.exists() && !args.force {
        eprintln!(
            "error: --out: {} exists (use --force to overwrite)",
            out.display()
        );
        return ExitCode::from(EXIT_BAD_INPUT);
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
    let opts = RunOptions {
        out: &out,
        force: args.force,
        info: RunInfo {
            started_utc: started.iso8601(),
            threads: rayon::current_num_threads(),
            command: std::env::args().collect::<Vec<_>>().join(" "),
        },
        stop: &stop,
        progress,
    };
    match run::run(&case, &opts) {
        Ok(r) => {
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
                        "interrupted by signal {sig} at t = {:.3} s; log finished",
                        r.end_t
                    );
                    ExitCode::from(128 + *sig as u8)
                }
                Outcome::Failed(e) => {
                    eprintln!("error: run stopped: {e}; log finished");
                    ExitCode::from(EXIT_FAILURE)
                }
            };
            println!("{}", r.path.display());
            code
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(EXIT_FAILURE)
        }
    }
}
