//! Command line of `wavetank-analyze` (DESIGN.md §4).

use std::path::PathBuf;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "wavetank-analyze",
    version,
    about = "Replays wavetank MCAP logs and measures the waves against linear theory",
    after_help = "Exit codes: 0 success, 1 logs differ / analysis failed, 2 bad input or corrupt file."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Channels, message counts, time span, the case, run status, truncation.
    Info {
        /// The log to describe.
        log: PathBuf,
    },
    /// Period, height, wavelength, reflection, decay and energy against linear theory.
    Report {
        log: PathBuf,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Write SVG figures into this directory (created if missing).
        #[arg(long, value_name = "DIR")]
        plots: Option<PathBuf>,
        /// Analysis window T0:T1 in seconds, replacing the one worked out from the case.
        #[arg(long, value_name = "T0:T1", value_parser = parse_window)]
        window: Option<(f64, f64)>,
    },
    /// Compare two logs; exit 1 when they differ beyond tolerance.
    Diff {
        a: PathBuf,
        b: PathBuf,
        /// Relative tolerance: |a − b| ≤ atol + rtol · max(|a|, |b|).
        #[arg(long, default_value_t = 1e-9, value_name = "R")]
        rtol: f64,
        /// Absolute tolerance.
        #[arg(long, default_value_t = 1e-12, value_name = "A")]
        atol: f64,
        /// Compare only topics matching this glob (`*` any run of characters, `?` one).
        #[arg(long, value_name = "GLOB")]
        topic: Option<String>,
    },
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
