//! `wavetank-analyze` as a library: the log reader, the analyses and the commands, so tests
//! (tests/reader_props.rs) can drive them in-process. The binary (src/main.rs) only parses the
//! command line and turns results into exit codes: 0 success, 1 logs differ or the analysis
//! failed, 2 bad input or a corrupt file.

pub mod case_info;
pub mod cli;
pub mod dam_break;
pub mod diff;
pub mod error;
mod fit;
mod glob;
pub mod info;
pub mod log_reader;
mod plots;
mod reflection;
pub mod report;
pub mod study;

/// What a command concluded, when it ran to the end.
pub enum Outcome {
    Ok,
    /// Logs differ, or nothing could be measured.
    Failed,
}

/// Run one parsed command line.
pub fn run(cli: cli::Cli) -> anyhow::Result<Outcome> {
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
        cli::Command::Study { dir, json, plots } => study::run(&dir, json, plots.as_deref()),
    }
}
