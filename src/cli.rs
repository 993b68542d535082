//! Command-line interface of DESIGN.md §4 (clap derive).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "wavetank",
    version = crate::VERSION_WITH_REVISION,
    about = "A 2D SPH numerical wave tank with a flap wavemaker",
    after_help = "Exit codes (DESIGN.md §4): 0 success, 1 run failure (including a run stopped as \
                  unstable), 2 bad input, 130 stopped by SIGINT, 143 stopped by SIGTERM.\n\
                  `wavetank COMMAND --help` gives each command's examples."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a case and log every channel to one MCAP file.
    #[command(after_help = RUN_HELP)]
    Run(RunArgs),
    /// Validate a case and print the numbers to know before a long run.
    #[command(after_help = CHECK_HELP)]
    Check(CheckArgs),
    /// Time the solver on the DualSPHysics peer's flap flume at a few particle counts.
    #[command(after_help = BENCH_HELP)]
    Bench(BenchArgs),
    /// Continue a run from the last checkpoint of its log into a new log.
    #[command(after_help = RESUME_HELP)]
    Resume(ResumeArgs),
    /// Run every case of a sweep file (a base case and overrides), several at once.
    #[command(after_help = SWEEP_HELP)]
    Sweep(SweepArgs),
    /// Print a shell completion script to stdout.
    #[command(after_help = COMPLETIONS_HELP)]
    Completions {
        /// The shell: bash, zsh, fish, elvish or powershell.
        shell: clap_complete::Shell,
    },
}

// The text after each command's options: examples that work from the repository's top folder,
// then the exit codes of DESIGN.md §4 that the command can end with.

const RUN_HELP: &str = "\
Examples:
  wavetank run cases/quickstart.json
  wavetank run cases/quickstart.json --duration 2 --out runs/short.mcap
  wavetank run cases/paper_flap.json --set wavemaker.period=1.2 --threads 2 --quiet

Exit codes: 0 finished, 1 run failed (e.g. stopped as unstable; its log is finished),
2 bad input (nothing written), 130 stopped by SIGINT, 143 stopped by SIGTERM
(the log is finished and can be resumed).";

const CHECK_HELP: &str = "\
Examples:
  wavetank check cases/quickstart.json
  wavetank check cases/paper_flap.json --dp 0.01
  wavetank check cases/studies/stroke.json     # a sweep file: every run and the totals

Exit codes: 0 the case is valid, 2 bad input (the message names the file and the field).";

const BENCH_HELP: &str = "\
Examples:
  wavetank bench --particles 10000 --steps 20
  wavetank bench --particles 10000 --particles 30000 --threads 2 --json

Exit codes: 0 success, 1 a benchmark could not run, 2 bad input.";

const RESUME_HELP: &str = "\
Examples:
  wavetank run cases/quickstart.json --duration 1 --out runs/a.mcap
  wavetank resume runs/a.mcap --duration 3 --out runs/a-longer.mcap

Exit codes: 0 finished, 1 run failed (its log is finished) or cannot continue,
2 bad input (nothing written), 130 stopped by SIGINT, 143 stopped by SIGTERM.";

const SWEEP_HELP: &str = "\
Examples:
  wavetank sweep cases/studies/stroke.json --jobs 2 --threads 1
  wavetank sweep cases/studies/stroke.json --emit-slurm runs/stroke.sh
  wavetank sweep cases/studies/stroke.json --task 0      # one Slurm array task

Exit codes: 0 every run finished, 1 a run failed, 2 bad input, 130 stopped by SIGINT,
143 stopped by SIGTERM.";

const COMPLETIONS_HELP: &str = "\
Examples:
  wavetank completions bash > ~/.local/share/bash-completion/completions/wavetank
  wavetank completions zsh > ~/.zfunc/_wavetank
  wavetank completions fish > ~/.config/fish/completions/wavetank.fish

Exit codes: 0 success, 2 an unknown shell.";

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

#[derive(Debug, Clone, Args)]
pub struct ResumeArgs {
    /// The log to continue (finished, interrupted, failed or killed); it is only read.
    pub log: PathBuf,
    /// Output file (default: beside the old log, <its name>-resumed-<UTC start>.mcap).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The new end time, s of simulated time (default: the case's duration).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Change a setting for the continuation, as `run --set` (repeatable); the new log
    /// records it.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
    /// Continue even if this program cannot continue the log exactly (another version or
    /// revision, or a case that resolves differently); the new log says so.
    #[arg(long)]
    pub allow_mismatch: bool,
    /// Overwrite an existing --out (never the old log).
    #[arg(long)]
    pub force: bool,
    /// Worker threads (default: all cores). The log is identical whatever the count.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

impl ResumeArgs {
    /// Continue `log` into `out` with its own settings: what a sweep does with a run that was
    /// cut short.
    pub fn continue_log(log: PathBuf, out: PathBuf) -> Self {
        ResumeArgs {
            log,
            out: Some(out),
            duration: None,
            set: Vec::new(),
            allow_mismatch: false,
            force: false,
            threads: None,
            quiet: true,
        }
    }

    /// The overrides for the continuation as `--set` expressions, in the order they apply.
    pub fn sets(&self) -> Vec<String> {
        let mut sets = self.set.clone();
        if let Some(d) = self.duration {
            sets.push(format!("duration={d}"));
        }
        sets
    }
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Fluid particles wanted (repeatable; default 10000, 30000, 100000, 300000). The spacing
    /// is dp = √(3 / N), so the actual count is near N.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub particles: Vec<u64>,
    /// Time exactly this many steps instead of a simulated window.
    #[arg(long, value_name = "S", conflicts_with = "sim_time",
          value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Simulated seconds to time, from t = 0 (default 0.15).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = positive_seconds)]
    pub sim_time: Option<f64>,
    /// The scheme, as a case file's `scheme`.
    #[arg(long, value_name = "NAME", default_value = "modern")]
    pub scheme: String,
    /// Change a setting of the flume as `run --set` does (repeatable), e.g. --set
    /// physics.correction_near_walls=false, to time an option against its preset. Not its size
    /// (--particles), its length of run (--steps, --sim-time) or its scheme (--scheme).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Time a real run, logging to a temporary file (deleted afterwards), instead of none.
    #[arg(long)]
    pub with_log: bool,
    /// Print `{"results": [...]}` (DESIGN.md §4) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Measure the one size given in this process and print its result as one JSON line:
    /// how `bench` runs each size in a fresh child, so each peak memory is its own.
    #[arg(long, hide = true, requires = "particles")]
    pub single: bool,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The sweep file (JSON): a base case and a `grid` and/or `list` of overrides.
    pub sweep: PathBuf,
    /// Runs at once (default: the cores divided by --threads).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub jobs: Option<u16>,
    /// Worker threads per run (default: the cores divided by --jobs). Logs are identical
    /// whatever the count.
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Directory of the logs and index.json (default runs/<sweep name>; created if its parent
    /// exists).
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Run exactly the run with this index (0-based), as one Slurm array task does.
    #[arg(long, value_name = "I", conflicts_with_all = ["jobs", "emit_slurm"])]
    pub task: Option<usize>,
    /// Write a Slurm job-array script (one task per run) to FILE instead of running.
    #[arg(long, value_name = "FILE")]
    pub emit_slurm: Option<PathBuf>,
}

/// A duration that must be a positive, finite number of seconds.
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(_) => Err("must be a positive number of seconds".into()),
        Err(e) => Err(e.to_string()),
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use clap::error::ErrorKind;
    use clap::CommandFactory;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("wavetank").chain(args.iter().copied()))
    }

    fn run(args: &[&str]) -> RunArgs {
        match parse(args).unwrap().command {
            Command::Run(a) => a,
            c => panic!("expected run, got {c:?}"),
        }
    }

    fn rejected(args: &[&str]) -> ErrorKind {
        parse(args).expect_err("should be rejected").kind()
    }

    #[test]
    fn the_command_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn a_full_run_command_line_parses() {
        let a = run(&[
            "run",
            "c.json",
            "--out",
            "o.mcap",
            "--force",
            "--threads",
            "3",
            "--quiet",
            "--duration",
            "2.5",
            "--dp",
            "0.01",
            "--set",
            "a.b=1",
            "--set",
            "c=x",
        ]);
        assert_eq!(a.case.case, PathBuf::from("c.json"));
        assert_eq!(a.out, Some(PathBuf::from("o.mcap")));
        assert!(a.force && a.quiet);
        assert_eq!(a.threads, Some(3));
        // --set first in the order given, then --duration and --dp, which therefore win.
        assert_eq!(
            a.case.sets(),
            ["a.b=1", "c=x", "duration=2.5", "resolution.dp=0.01"]
        );
    }

    #[test]
    fn a_full_resume_command_line_parses() {
        let cli = parse(&[
            "resume",
            "runs/a.mcap",
            "--out",
            "b.mcap",
            "--duration",
            "3",
            "--set",
            "physics.cfl=0.1",
            "--allow-mismatch",
            "--force",
            "--threads",
            "2",
            "--quiet",
        ])
        .unwrap();
        let Command::Resume(a) = cli.command else {
            panic!("expected resume");
        };
        assert_eq!(a.log, PathBuf::from("runs/a.mcap"));
        assert_eq!(a.out, Some(PathBuf::from("b.mcap")));
        assert_eq!(a.sets(), ["physics.cfl=0.1", "duration=3"]);
        assert!(a.allow_mismatch && a.force && a.quiet);
        assert_eq!(a.threads, Some(2));
        let Command::Resume(bare) = parse(&["resume", "a.mcap"]).unwrap().command else {
            panic!("expected resume");
        };
        assert!(bare.sets().is_empty() && !bare.allow_mismatch && !bare.force);
        assert_eq!(rejected(&["resume"]), ErrorKind::MissingRequiredArgument);
    }

    #[test]
    fn a_bare_run_has_the_defaults() {
        let a = run(&["run", "c.json"]);
        assert_eq!(
            (a.out, a.threads, a.force, a.quiet),
            (None, None, false, false)
        );
        assert!(a.case.sets().is_empty());
    }

    #[test]
    fn check_takes_the_case_overrides_and_force() {
        let Command::Check(a) = parse(&["check", "c.json", "--dp", "0.02", "--force"])
            .unwrap()
            .command
        else {
            panic!("expected check");
        };
        assert!(a.force);
        assert_eq!(a.case.sets(), ["resolution.dp=0.02"]);
    }

    /// A negative value reaches the case validation, which names the field, instead of being
    /// taken for an unknown flag.
    #[test]
    fn negative_overrides_are_values() {
        assert_eq!(
            run(&["run", "c.json", "--duration", "-1"]).case.duration,
            Some(-1.0)
        );
    }

    /// `--set` is checked by the case (`Case::from_json_with_sets`), which reports it with the
    /// case file's name and exit 2; the command line only collects it.
    #[test]
    fn set_expressions_are_collected_unchecked() {
        assert_eq!(run(&["run", "c.json", "--set", "foo"]).case.set, ["foo"]);
    }

    fn bench(args: &[&str]) -> BenchArgs {
        match parse(args).unwrap().command {
            Command::Bench(a) => a,
            c => panic!("expected bench, got {c:?}"),
        }
    }

    #[test]
    fn a_full_bench_command_line_parses() {
        let a = bench(&[
            "bench",
            "--particles",
            "1000",
            "--particles",
            "5000",
            "--steps",
            "7",
            "--scheme",
            "paper",
            "--set",
            "physics.cfl=0.2",
            "--set",
            "physics.shifting=true",
            "--threads",
            "2",
            "--with-log",
            "--json",
        ]);
        assert_eq!(a.particles, [1000, 5000]);
        assert_eq!((a.steps, a.sim_time, a.threads), (Some(7), None, Some(2)));
        assert_eq!(a.scheme, "paper");
        assert_eq!(a.set, ["physics.cfl=0.2", "physics.shifting=true"]);
        assert!(a.with_log && a.json && !a.single);
        let a = bench(&["bench", "--sim-time", "0.3"]);
        assert_eq!(a.sim_time, Some(0.3));
    }

    #[test]
    fn a_bare_bench_has_the_defaults() {
        let a = bench(&["bench"]);
        assert!(a.particles.is_empty());
        assert_eq!((a.steps, a.sim_time, a.threads), (None, None, None));
        assert_eq!(a.scheme, "modern");
        assert!(!a.with_log && !a.json && !a.single);
    }

    #[test]
    fn bad_bench_command_lines_name_the_flag() {
        for (args, flag) in [
            (&["bench", "--particles", "0"][..], "--particles"),
            (&["bench", "--steps", "0"][..], "--steps"),
            (&["bench", "--threads", "0"][..], "--threads"),
            (&["bench", "--sim-time", "-1"][..], "--sim-time"),
            (&["bench", "--sim-time", "0"][..], "--sim-time"),
            (&["bench", "--sim-time", "inf"][..], "--sim-time"),
            (&["bench", "--sim-time", "soon"][..], "--sim-time"),
        ] {
            let e = parse(args).expect_err("should be rejected");
            assert!(e.to_string().contains(flag), "{args:?}: {e}");
        }
        assert_eq!(
            rejected(&["bench", "--steps", "5", "--sim-time", "0.1"]),
            ErrorKind::ArgumentConflict
        );
        // As for `run --threads`, a negative count reads as a flag.
        assert_eq!(
            rejected(&["bench", "--particles", "-5"]),
            ErrorKind::UnknownArgument
        );
        assert_eq!(
            rejected(&["bench", "--single"]),
            ErrorKind::MissingRequiredArgument
        );
    }

    #[test]
    fn a_full_sweep_command_line_parses() {
        let Command::Sweep(a) = parse(&[
            "sweep",
            "s.json",
            "--jobs",
            "2",
            "--threads",
            "1",
            "--out-dir",
            "d",
            "--emit-slurm",
            "a.sh",
        ])
        .unwrap()
        .command
        else {
            panic!("expected sweep");
        };
        assert_eq!(a.sweep, PathBuf::from("s.json"));
        assert_eq!((a.jobs, a.threads, a.task), (Some(2), Some(1), None));
        assert_eq!(a.out_dir, Some(PathBuf::from("d")));
        assert_eq!(a.emit_slurm, Some(PathBuf::from("a.sh")));
        let Command::Sweep(a) = parse(&["sweep", "s.json", "--task", "3"]).unwrap().command else {
            panic!("expected sweep");
        };
        assert_eq!(a.task, Some(3));
    }

    #[test]
    fn bad_command_lines_are_rejected() {
        use ErrorKind::*;
        let cases: &[(&[&str], ErrorKind)] = &[
            (&[], DisplayHelpOnMissingArgumentOrSubcommand),
            (&["run"], MissingRequiredArgument),
            (&["check"], MissingRequiredArgument),
            (&["sweep"], MissingRequiredArgument),
            (&["sweep", "s.json", "--task", "-1"], UnknownArgument),
            (
                &["sweep", "s.json", "--task", "1", "--jobs", "2"],
                ArgumentConflict,
            ),
            (&["sweep", "s.json", "--jobs", "0"], ValueValidation),
            (&["run", "c.json", "--bogus"], UnknownArgument),
            // Only `run` writes a log or shows progress.
            (&["check", "c.json", "--quiet"], UnknownArgument),
            (&["check", "c.json", "--out", "o"], UnknownArgument),
            // Unlike --duration, --threads takes no negative numbers: -2 reads as a flag.
            (&["run", "c.json", "--threads", "-2"], UnknownArgument),
            (&["run", "c.json", "--threads"], InvalidValue),
            (&["run", "c.json", "--dp", "fine"], ValueValidation),
            (&["run", "a.json", "b.json"], UnknownArgument),
        ];
        for (args, kind) in cases {
            assert_eq!(rejected(args), *kind, "{args:?}");
        }
        for bad in ["0", "1025", "two", "1.5"] {
            let kind = rejected(&["run", "c.json", "--threads", bad]);
            assert!(
                matches!(kind, ValueValidation | InvalidValue),
                "--threads {bad}: {kind:?}"
            );
        }
    }
}
