//! Command line of `wavetank-analyze` (DESIGN.md §4).

use std::path::PathBuf;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "wavetank-analyze",
    version = wavetank::VERSION_WITH_REVISION,
    about = "Replays wavetank MCAP logs and measures the waves against linear theory",
    after_help = "Exit codes: 0 success, 1 logs differ / analysis failed, 2 bad input or corrupt file.\n\
                  `wavetank-analyze COMMAND --help` gives each command's examples."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Channels, message counts, time span, the case, run status, truncation.
    #[command(after_help = INFO_HELP)]
    Info {
        /// The log to describe.
        log: PathBuf,
        /// Print one JSON object instead of the text (keys in tools/analyze/README.md).
        #[arg(long)]
        json: bool,
    },
    /// Period, height, wavelength, reflection, decay and energy against linear theory.
    #[command(after_help = REPORT_HELP)]
    Report {
        log: PathBuf,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Write SVG figures into this directory (created if missing).
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Write one self-contained HTML page (figures, tables, case, provenance) to FILE.
        #[arg(long, value_name = "FILE")]
        html: Option<PathBuf>,
        /// Analysis window T0:T1 in seconds, replacing the one worked out from the case.
        #[arg(long, value_name = "T0:T1", value_parser = parse_window)]
        window: Option<(f64, f64)>,
    },
    /// A sweep's table (one row per run against linear theory) and figures, from DIR/index.json.
    #[command(after_help = STUDY_HELP)]
    Study {
        /// The sweep's output directory (holding index.json and the logs).
        dir: PathBuf,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Write the SVG figures into this directory (created if missing).
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Write the study as one self-contained HTML page (table, figures, runs' provenance).
        #[arg(long, value_name = "FILE")]
        html: Option<PathBuf>,
    },
    /// Compare two logs; exit 1 when they differ beyond tolerance.
    #[command(after_help = DIFF_HELP)]
    Diff {
        a: PathBuf,
        b: PathBuf,
        /// Relative tolerance: |a − b| ≤ atol + rtol · max(|a|, |b|).
        #[arg(
            long,
            default_value_t = 1e-9,
            value_name = "R",
            conflicts_with = "metrics"
        )]
        rtol: f64,
        /// Absolute tolerance.
        #[arg(
            long,
            default_value_t = 1e-12,
            value_name = "A",
            conflicts_with = "metrics"
        )]
        atol: f64,
        /// Compare only topics matching this glob (`*` any run of characters, `?` one);
        /// repeatable: a topic matching any of them is compared.
        #[arg(long, value_name = "GLOB", conflicts_with = "metrics")]
        topic: Vec<String>,
        /// Compare the report's metrics (gauge heights and periods, wavelength, decay,
        /// reflection) instead of the channels; exit 1 when one moved beyond its tolerance.
        #[arg(long)]
        metrics: bool,
        /// Override a metric's tolerance (with --metrics): height=0.01, period=0.002,
        /// wavelength=0.004 (relative), decay=0.5 (%/λ), reflection=0.01 (absolute).
        #[arg(long, value_name = "NAME=VALUE", value_parser = parse_metric_tol, requires = "metrics")]
        metric_tol: Vec<(String, f64)>,
        /// Print one JSON object instead of the text: the channels compared (keys in
        /// tools/analyze/README.md), or with --metrics each metric with both values, the
        /// difference and the tolerance.
        #[arg(long)]
        json: bool,
    },
    /// Write a log's channels as files for other tools: `vtk` (the /particles snapshots as a
    /// ParaView .pvd series of .vtp files) or `csv` (gauges, flap, energy, solver tables).
    #[command(after_help = EXPORT_HELP)]
    Export {
        format: crate::export::Format,
        log: PathBuf,
        /// Output directory (created if missing); files are named after the log.
        dir: PathBuf,
    },
    /// Index every log under DIR into an SQLite catalogue (incremental; the database is a cache).
    #[command(after_help = CATALOGUE_HELP)]
    Catalogue {
        dir: PathBuf,
        /// The database (default DIR/.wavetank-catalogue.sqlite).
        #[arg(long, value_name = "FILE")]
        db: Option<PathBuf>,
    },
    /// Find runs by parameter or result: index DIR, then select from a view of the catalogue.
    #[command(after_help = QUERY_HELP)]
    Query {
        dir: PathBuf,
        /// A WHERE, ORDER BY or LIMIT clause, e.g. "WHERE wavemaker_period > 1.0 ORDER BY path".
        clause: Option<String>,
        /// The database (default DIR/.wavetank-catalogue.sqlite).
        #[arg(long, value_name = "FILE")]
        db: Option<PathBuf>,
        /// The view: catalogue (every run present), latest (per case), validation, gauge_rows,
        /// runs (the table, removed rows and JSON texts included).
        #[arg(long, default_value = "catalogue", value_name = "NAME")]
        view: String,
        /// Only these columns, comma separated.
        #[arg(long, value_name = "A,B,…")]
        columns: Option<String>,
        /// Print a JSON array of objects.
        #[arg(long, conflicts_with = "csv")]
        json: bool,
        /// Print CSV.
        #[arg(long)]
        csv: bool,
    },
    /// Print a shell completion script to stdout.
    #[command(after_help = COMPLETIONS_HELP)]
    Completions {
        /// The shell: bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
}

// The text after each command's options: examples (the logs are what `wavetank run` writes
// for the repository's cases, tests/golden/golden.mcap is committed), then the exit codes.

const INFO_HELP: &str = "\
Examples:
  wavetank-analyze info tests/golden/golden.mcap
  wavetank-analyze info tests/golden/golden.mcap --json

Exit codes: 0 success (a truncated log is described, with a warning on stderr),
2 the file cannot be read or is not MCAP.";

const REPORT_HELP: &str = "\
Examples:
  wavetank run cases/quickstart.json --out runs/quickstart.mcap
  wavetank-analyze report runs/quickstart.mcap
  wavetank-analyze report runs/quickstart.mcap --json --window 4:8
  wavetank-analyze report runs/quickstart.mcap --plots runs/figs --html runs/quickstart.html

Exit codes: 0 success, 1 nothing could be measured, 2 bad input or a corrupt file.";

const STUDY_HELP: &str = "\
Examples:
  wavetank sweep cases/studies/stroke.json
  wavetank-analyze study runs/stroke --plots runs/stroke/figs
  wavetank-analyze study runs/stroke --json

Exit codes: 0 success, 1 no run could be measured, 2 bad input (no index.json).";

const DIFF_HELP: &str = "\
Examples:
  wavetank-analyze diff tests/golden/golden.mcap runs/new.mcap
  wavetank-analyze diff a.mcap b.mcap --topic '/gauges/*' --topic /flap --rtol 1e-6
  wavetank-analyze diff a.mcap b.mcap --json
  wavetank-analyze diff a.mcap b.mcap --metrics --metric-tol height=0.02

Exit codes: 0 equal within tolerance, 1 the logs differ, 2 bad input (a truncated log,
a file that is not MCAP, a bad tolerance).";

const EXPORT_HELP: &str = "\
Examples:
  wavetank-analyze export vtk tests/golden/golden.mcap runs/golden-vtk   # open the .pvd in ParaView
  wavetank-analyze export csv tests/golden/golden.mcap runs/golden-csv

Exit codes: 0 success (a truncated log is exported up to its cut, with a warning),
2 bad input or a corrupt file.";

const CATALOGUE_HELP: &str = "\
Examples:
  wavetank-analyze catalogue runs
  wavetank-analyze catalogue runs --db runs/catalogue.sqlite

Exit codes: 0 success, 2 bad input (DIR missing, a database that is not a catalogue).";

const QUERY_HELP: &str = "\
Examples:
  wavetank-analyze query runs
  wavetank-analyze query runs \"WHERE wavemaker_period > 1.0 ORDER BY path\" --columns path,status
  wavetank-analyze query runs --view validation --csv

Exit codes: 0 success, 2 bad input (a bad clause, view or column).";

const COMPLETIONS_HELP: &str = "\
Examples:
  wavetank-analyze completions bash > ~/.local/share/bash-completion/completions/wavetank-analyze
  wavetank-analyze completions zsh > ~/.zfunc/_wavetank-analyze

Exit codes: 0 success, 2 an unknown shell.";

/// `NAME=VALUE` with VALUE a number (the name is checked against the metrics later).
pub fn parse_metric_tol(s: &str) -> Result<(String, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=VALUE, got `{s}`"))?;
    let x: f64 = v
        .trim()
        .parse()
        .map_err(|_| format!("`{v}` is not a number"))?;
    Ok((k.trim().to_string(), x))
}

/// `T0:T1` with T0 < T1, both finite.
pub fn parse_window(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("expected T0:T1, got `{s}`"))?;
    let t0: f64 = a
        .trim()
        .parse()
        .map_err(|_| format!("T0 `{a}` is not a number"))?;
    let t1: f64 = b
        .trim()
        .parse()
        .map_err(|_| format!("T1 `{b}` is not a number"))?;
    if !(t0.is_finite() && t1.is_finite() && t0 < t1 && t0 >= 0.0) {
        return Err(format!("the window needs 0 ≤ T0 < T1, got {t0}:{t1}"));
    }
    Ok((t0, t1))
}

#[cfg(test)]
mod tests {
    use clap::error::ErrorKind;
    use clap::Parser;

    use super::*;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("wavetank-analyze").chain(args.iter().copied()))
    }

    #[test]
    fn study_takes_a_directory_json_and_plots() {
        match parse(&["study", "runs/stroke", "--json", "--plots", "figs"])
            .unwrap()
            .command
        {
            Command::Study {
                dir, json, plots, ..
            } => {
                assert_eq!(dir, PathBuf::from("runs/stroke"));
                assert!(json);
                assert_eq!(plots, Some(PathBuf::from("figs")));
            }
            c => panic!("parsed as {c:?}"),
        }
        assert!(parse(&["study"]).is_err());
    }

    #[test]
    fn report_takes_its_flags_and_a_window() {
        let cli = parse(&[
            "report", "run.mcap", "--json", "--plots", "figs", "--window", "1.5:3", "--html",
            "r.html",
        ])
        .unwrap();
        match cli.command {
            Command::Report {
                log,
                json,
                plots,
                html,
                window,
            } => {
                assert_eq!(log, PathBuf::from("run.mcap"));
                assert!(json);
                assert_eq!(plots, Some(PathBuf::from("figs")));
                assert_eq!(html, Some(PathBuf::from("r.html")));
                assert_eq!(window, Some((1.5, 3.0)));
            }
            c => panic!("parsed as {c:?}"),
        }
        match parse(&["report", "run.mcap"]).unwrap().command {
            Command::Report {
                json,
                plots,
                html,
                window,
                ..
            } => assert!(!json && plots.is_none() && html.is_none() && window.is_none()),
            c => panic!("parsed as {c:?}"),
        }
    }

    #[test]
    fn diff_has_the_documented_default_tolerances() {
        match parse(&["diff", "a.mcap", "b.mcap"]).unwrap().command {
            Command::Diff {
                rtol,
                atol,
                topic,
                json,
                ..
            } => {
                assert_eq!((rtol, atol), (1e-9, 1e-12));
                assert!(topic.is_empty() && !json);
            }
            c => panic!("parsed as {c:?}"),
        }
        match parse(&[
            "diff",
            "a.mcap",
            "b.mcap",
            "--rtol",
            "1e-6",
            "--atol",
            "0",
            "--topic",
            "/gauges/*",
            "--topic",
            "/flap",
            "--json",
        ])
        .unwrap()
        .command
        {
            Command::Diff {
                a,
                b,
                rtol,
                atol,
                topic,
                json,
                ..
            } => {
                assert_eq!((a, b), (PathBuf::from("a.mcap"), PathBuf::from("b.mcap")));
                assert_eq!((rtol, atol), (1e-6, 0.0));
                assert_eq!(topic, ["/gauges/*", "/flap"]);
                assert!(json);
            }
            c => panic!("parsed as {c:?}"),
        }
        assert!(matches!(
            parse(&["info", "run.mcap"]).unwrap().command,
            Command::Info { json: false, .. }
        ));
        assert!(matches!(
            parse(&["info", "run.mcap", "--json"]).unwrap().command,
            Command::Info { json: true, .. }
        ));
    }

    #[test]
    fn export_takes_a_format_a_log_and_a_directory() {
        match parse(&["export", "vtk", "run.mcap", "out"])
            .unwrap()
            .command
        {
            Command::Export { format, log, dir } => {
                assert_eq!(format, crate::export::Format::Vtk);
                assert_eq!(
                    (log, dir),
                    (PathBuf::from("run.mcap"), PathBuf::from("out"))
                );
            }
            c => panic!("parsed as {c:?}"),
        }
        assert!(matches!(
            parse(&["export", "csv", "run.mcap", "out"])
                .unwrap()
                .command,
            Command::Export {
                format: crate::export::Format::Csv,
                ..
            }
        ));
        let e = parse(&["export", "hdf5", "run.mcap", "out"]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::InvalidValue);
        let e = parse(&["export", "csv", "run.mcap"]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::MissingRequiredArgument);
    }

    #[test]
    fn catalogue_query_and_metric_diff_take_their_flags() {
        match parse(&["catalogue", "runs", "--db", "c.sqlite"])
            .unwrap()
            .command
        {
            Command::Catalogue { dir, db } => {
                assert_eq!(dir, PathBuf::from("runs"));
                assert_eq!(db, Some(PathBuf::from("c.sqlite")));
            }
            c => panic!("parsed as {c:?}"),
        }
        match parse(&["query", "runs", "WHERE wavemaker_period > 1", "--csv"])
            .unwrap()
            .command
        {
            Command::Query {
                clause,
                view,
                json,
                csv,
                columns,
                ..
            } => {
                assert_eq!(clause.as_deref(), Some("WHERE wavemaker_period > 1"));
                assert_eq!(view, "catalogue");
                assert!(csv && !json && columns.is_none());
            }
            c => panic!("parsed as {c:?}"),
        }
        assert_eq!(
            parse(&["query", "runs", "--json", "--csv"])
                .unwrap_err()
                .kind(),
            ErrorKind::ArgumentConflict
        );
        match parse(&[
            "diff",
            "a.mcap",
            "b.mcap",
            "--metrics",
            "--metric-tol",
            "height=0.02",
            "--metric-tol",
            "decay = 1",
            "--json",
        ])
        .unwrap()
        .command
        {
            Command::Diff {
                metrics,
                metric_tol,
                json,
                ..
            } => {
                assert!(metrics && json);
                assert_eq!(
                    metric_tol,
                    [("height".to_string(), 0.02), ("decay".to_string(), 1.0)]
                );
            }
            c => panic!("parsed as {c:?}"),
        }
        for args in [
            &["diff", "a", "b", "--metric-tol", "height=1"][..],
            &["diff", "a", "b", "--metrics", "--topic", "/flap"][..],
            &["diff", "a", "b", "--metrics", "--rtol", "0.1"][..],
            &["diff", "a", "b", "--metrics", "--metric-tol", "height"][..],
            &["diff", "a", "b", "--metrics", "--metric-tol", "height=x"][..],
        ] {
            let e = parse(args).expect_err(&format!("{args:?} was accepted"));
            assert!(e.use_stderr(), "{args:?}");
        }
    }

    #[test]
    fn bad_windows_are_refused_as_invalid_values() {
        for w in [
            "3:1", "2:2", "-1:2", "a:2", "1:b", "5", "", "1:inf", "nan:2",
        ] {
            // `--window=…` so that a leading minus reaches the value parser.
            let arg = format!("--window={w}");
            let e = parse(&["report", "run.mcap", &arg])
                .expect_err(&format!("--window {w:?} was accepted"));
            assert_eq!(e.kind(), ErrorKind::ValueValidation, "--window {w:?}: {e}");
            // main exits 2 (bad input) for errors clap prints to stderr.
            assert!(e.use_stderr());
        }
        assert_eq!(parse_window(" 0 : 2.5 "), Ok((0.0, 2.5)));
    }

    #[test]
    fn missing_or_unknown_arguments_are_refused() {
        for (args, kind) in [
            (&["report"][..], ErrorKind::MissingRequiredArgument),
            (&["diff", "a.mcap"][..], ErrorKind::MissingRequiredArgument),
            (
                &["diff", "a", "b", "--rtol", "x"][..],
                ErrorKind::ValueValidation,
            ),
            (
                &["report", "r.mcap", "--jsn"][..],
                ErrorKind::UnknownArgument,
            ),
            (&["plot", "r.mcap"][..], ErrorKind::InvalidSubcommand),
        ] {
            let e = parse(args).expect_err(&format!("{args:?} was accepted"));
            assert_eq!(e.kind(), kind, "{args:?}: {e}");
            assert!(e.use_stderr());
        }
        // No subcommand: clap shows the help on stderr, an error all the same.
        assert!(parse(&[]).unwrap_err().use_stderr());
        // --help is not an error: main exits 0.
        assert!(!parse(&["--help"]).unwrap_err().use_stderr());
    }
}
