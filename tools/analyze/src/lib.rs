//! `wavetank-analyze` as a library: the log reader, the analyses and the commands, so tests
//! (tests/reader_props.rs) can drive them in-process. The binary (src/main.rs) only parses the
//! command line and turns results into exit codes: 0 success, 1 logs differ or the analysis
//! failed, 2 bad input or a corrupt file.

pub mod case_info;
pub mod catalogue;
pub mod cli;
pub mod dam_break;
pub mod diff;
pub mod error;
pub mod export;
mod fit;
mod glob;
pub mod html;
pub mod info;
pub mod log_reader;
pub mod metric_diff;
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
        cli::Command::Info { log, json } => info::run(&log, json),
        cli::Command::Report {
            log,
            json,
            plots,
            html,
            window,
        } => report::run(&log, json, plots.as_deref(), window, html.as_deref()),
        cli::Command::Diff {
            a,
            b,
            rtol,
            atol,
            topic,
            metrics,
            metric_tol,
            json,
        } => {
            if metrics {
                metric_diff::run(&a, &b, &metric_tol, json)
            } else {
                diff::run(&a, &b, rtol, atol, &topic, json)
            }
        }
        cli::Command::Catalogue { dir, db } => catalogue::run(&dir, db.as_deref()),
        cli::Command::Query {
            dir,
            clause,
            db,
            view,
            columns,
            json,
            csv,
        } => {
            let format = match (json, csv) {
                (true, _) => catalogue::OutputFormat::Json,
                (_, true) => catalogue::OutputFormat::Csv,
                _ => catalogue::OutputFormat::Table,
            };
            catalogue::query(
                &dir,
                db.as_deref(),
                clause.as_deref(),
                &view,
                columns.as_deref(),
                format,
            )
        }
        cli::Command::Export { format, log, dir } => export::run(format, &log, &dir),
        cli::Command::Study {
            dir,
            json,
            plots,
            html,
        } => study::run(&dir, json, plots.as_deref(), html.as_deref()),
        cli::Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut cmd = cli::Cli::command();
            clap_complete::generate(shell, &mut cmd, "wavetank-analyze", &mut std::io::stdout());
            Ok(Outcome::Ok)
        }
    }
}
