//! `wavetank-analyze`: replays wavetank MCAP logs (DESIGN.md §3) and measures the waves against
//! linear theory (§5). It never runs the solver. Only this file turns results into exit codes:
//! 0 success, 1 logs differ or the analysis failed, 2 bad input or a corrupt file.

use std::process::ExitCode;

use clap::Parser;
use wavetank_analyze::{cli, run, Outcome};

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
