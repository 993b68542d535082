//! Command-line interface of DESIGN.md §4 (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "wavetank",
    version,
    about = "A 2D SPH numerical wave tank with a flap wavemaker"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a case and log every channel to one MCAP file.
    Run(RunArgs),
    /// Validate a case and print the numbers to know before a long run.
    Check(CheckArgs),
}

/// A case file and the overrides `run` and `check` share.
#[derive(Debug, Args)]
pub struct CaseArgs {
    /// The case file (JSON).
    pub case: PathBuf,
    /// Override the duration, s.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Override the particle spacing resolution.dp, m.
    #[arg(long, allow_negative_numbers = true)]
    pub dp: Option<f64>,
    /// Override any case value by key path, e.g. --set wavemaker.period=1.2 (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Build and time the case even if it needs more memory than the machine has available.
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub case: CaseArgs,
    /// Output file (default runs/<case name>-<UTC start>.mcap).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing output file, and run even if the estimated memory or log size
    /// exceeds what the machine has.
    #[arg(long)]
    pub force: bool,
    /// Worker threads (default: all cores). The log is identical whatever the count.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

impl CaseArgs {
    /// Every override as `--set` expressions, in the order they apply.
    pub fn sets(&self) -> Vec<String> {
        let mut sets = self.set.clone();
        if let Some(d) = self.duration {
            sets.push(format!("duration={d}"));
        }
        if let Some(dp) = self.dp {
            sets.push(format!("resolution.dp={dp}"));
        }
        sets
    }
}
