//! `wavetank-analyze`: replays wavetank MCAP logs (DESIGN.md §3) and measures the waves against
//! linear theory (§5). It never runs the solver. Only this file turns results into exit codes:
//! 0 success, 1 logs differ or the analysis failed, 2 bad input or a corrupt file.

mod case_info;
mod cli;
mod dam_break;
mod diff;
mod error;
mod fit;
mod glob;
mod info;
mod log_reader;
mod plots;
mod reflection;
mod report;

use std::process::ExitCode;

use clap::Parser;

/// What a command concluded, when it ran to the end.
pub enum Outcome {
    Ok,
    /// Logs differ, or nothing could be measured.
    Failed,
}

fn run(cli: cli::Cli) -> anyhow::Result<Outcome> {
    match cli.command {
        cli::Command::Info { log } => info::run(&log),
        cli::Command::Report {
            log,
            json,
            plots,
            window,
        } => report::run(&log, json, plots.as_deref(), window),
        cli::Command::Diff {
            a,
            b,
            rtol,
            atol,
            topic,
        } => diff::run(&a, &b, rtol, atol, topic.as_deref()),
    }
}

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::Failed) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            // Every error that reaches here is about the input: a file that cannot be read,
            // is not MCAP, is corrupt, or a bad argument. Analysis failures are an Outcome.
            ExitCode::from(2)
        }
    }
}
