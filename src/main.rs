//! The `wavetank` binary: parses the command line, runs the command (`wavetank::commands`),
//! and is the only place that turns how it ended into an exit code.

use std::process::ExitCode;

use clap::{CommandFactory, Parser};

use wavetank::cli::{Cli, Command};
use wavetank::commands::{self, Ended, Refused};

/// A run that started and failed (its log is finished and readable).
const EXIT_FAILURE: u8 = 1;
/// Bad input, refused before anything was written.
const EXIT_BAD_INPUT: u8 = 2;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Check(args) => commands::check(args),
        Command::Run(args) => commands::run(args),
        Command::Bench(args) => commands::bench(args),
        Command::Resume(args) => commands::resume(args),
        Command::Sweep(args) => commands::sweep(args),
        Command::Completions { shell } => {
            clap_complete::generate(
                *shell,
                &mut Cli::command(),
                "wavetank",
                &mut std::io::stdout(),
            );
            Ok(Ended::Ok)
        }
    };
    match result {
        Ok(Ended::Ok) => ExitCode::SUCCESS,
        Ok(Ended::RunFailed) => ExitCode::from(EXIT_FAILURE),
        // The shell's convention: 128 + the signal number (130 SIGINT, 143 SIGTERM).
        Ok(Ended::Interrupted(sig)) => ExitCode::from(128 + sig as u8),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(match e {
                Refused::BadInput(_) => EXIT_BAD_INPUT,
                Refused::CannotStart(_) => EXIT_FAILURE,
            })
        }
    }
}
