//! `wavetank bench`: time the solver on the flap flume of the DualSPHysics peer
//! (`../shared/peers/dualsphysics/`) at a few particle counts, so the two compare directly.
//!
//! Each size is built as a case file would be (JSON through [`Case::from_json_with_sets`], so
//! the scheme's preset resolves as for a file) and run by [`run_with_log`], the loop of
//! `wavetank run`: without `--with-log` it logs to [`NoLog`], which still takes every sample
//! on its clock but encodes and writes nothing. Each size runs in a fresh child process (this
//! binary with the hidden `--single` flag), so the peak resident memory it reports
//! (`VmHWM`) is that size's own, not the largest so far.

use std::process::{Command, Stdio};
use std::sync::atomic::AtomicUsize;

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::case::{set_field, Case};
use crate::check::Resources;
use crate::cli::BenchArgs;
use crate::error::CaseError;
use crate::log::sink::NoLog;
use crate::log::writer::{LogWriter, RunInfo};
use crate::run::{run_with_log, Outcome, Progress, RunOptions, RunReport};
use crate::simulation::Simulation;
use crate::timing::PhaseTimes;
use crate::utc;

use super::{Ended, Refused};

/// The sizes timed when no `--particles` is given.
const DEFAULT_PARTICLES: [u64; 4] = [10_000, 30_000, 100_000, 300_000];
/// The simulated window timed when neither `--steps` nor `--sim-time` is given, s.
const DEFAULT_SIM_TIME: f64 = 0.15;
/// The case's duration under `--steps`: far more than any step count reaches, so the run
/// ends at the step limit.
const STEPS_HORIZON: f64 = 3600.0;

/// One size's figures, as `bench --json` prints them (DESIGN.md §4, plus the extra keys).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BenchResult {
    /// Fluid particles.
    pub particles: usize,
    pub wall_particles: usize,
    pub steps: u64,
    /// Wall time of the run (the loop of `wavetank run`, from the first sample to the end), s.
    pub seconds: f64,
    /// Fluid particles × steps / seconds.
    pub particle_steps_per_second: f64,
    /// (Fluid + wall particles) × steps / seconds, as DualSPHysics counts.
    pub particle_steps_per_second_all: f64,
    /// Peak resident memory of the process (`VmHWM`) over fluid + wall particles; `null`
    /// where the system does not say.
    pub bytes_per_particle: Option<f64>,
    pub threads: usize,
    pub scheme: String,
    /// The `--set` changes to the flume, in the order given (empty for the preset as it is).
    #[serde(default)]
    pub set: Vec<String>,
    /// Seconds per phase ([`PhaseTimes`]); they sum to at most `seconds`.
    pub phases: PhaseTimes,
    /// Rate evaluations per step (1 for the leapfrog, 2 for the symplectic scheme).
    pub evaluations_per_step: f64,
    /// Wall nanoseconds per fluid particle-step.
    pub ns_per_particle_step: f64,
    /// Whether the run wrote a real log.
    pub with_log: bool,
    /// Particle spacing, m.
    pub dp: f64,
    /// Simulated seconds the steps covered.
    pub sim_time: f64,
}

/// Time every size, each in a child process, and print the table or the JSON.
pub fn bench(args: &BenchArgs) -> Result<Ended, Refused> {
    let sizes: Vec<u64> = if args.particles.is_empty() {
        DEFAULT_PARTICLES.to_vec()
    } else {
        args.particles.clone()
    };
    // Every size is checked before any runs, so bad input is refused at once.
    for &n in &sizes {
        let case = flume(n, args)?;
        if let Some(why) = Resources::estimate(&case).refusal(None) {
            return Err(Refused::BadInput(format!(
                "--particles {n}: the case {why}"
            )));
        }
    }
    if args.single {
        let [n] = sizes[..] else {
            return Err(Refused::BadInput(
                "--single: measures exactly one --particles".into(),
            ));
        };
        let r = measure(n, args)?;
        crate::outln!("{}", serde_json::to_string(&r).expect("results serialise"));
        return Ok(Ended::Ok);
    }
    let mut results = Vec::new();
    for &n in &sizes {
        if !args.json {
            eprintln!("bench: {n} particles…");
        }
        results.push(in_child(n, args)?);
    }
    if args.json {
        crate::outln!("{}", json!({ "results": results }));
    } else {
        crate::out!("{}", table(&results));
    }
    Ok(Ended::Ok)
}

/// Case keys that `bench --set` may not change, with the flag that sets each: the size, the
/// length of the run and the scheme are the benchmark's own parameters.
const OWN_KEYS: [(&str, &str); 3] = [
    ("resolution", "--particles"),
    ("duration", "--steps or --sim-time"),
    ("scheme", "--scheme"),
];

/// The peer's flap flume with about `n` fluid particles: 6 m long, 0.5 m of water, 0.8 m
/// walls, a flap of amplitude 0.0365 m (H = 0.06 m by Eq. 15) and period 1.2 s ramped over
/// one period, a vertical end wall, no beach and no absorber; then the `--set` changes.
fn flume(n: u64, args: &BenchArgs) -> Result<Case, Refused> {
    for set in &args.set {
        let Some((root, _)) = set_field(set) else {
            continue; // malformed: applying it below says why
        };
        if let Some((_, flag)) = OWN_KEYS.iter().find(|(k, _)| *k == root) {
            return Err(Refused::BadInput(format!(
                "--set {set}: bench sets `{root}` itself; use {flag}"
            )));
        }
    }
    let (length, depth) = (6.0, 0.5);
    let dp = (length * depth / n as f64).sqrt();
    let duration = match args.steps {
        Some(_) => STEPS_HORIZON,
        None => args.sim_time.unwrap_or(DEFAULT_SIM_TIME),
    };
    let case = json!({
        "name": "bench",
        "description": "the DualSPHysics peer's flap flume (wavetank bench)",
        "tank": {"length": length, "height": 0.8, "water_depth": depth},
        "wavemaker": {"kind": "flap", "amplitude": 0.0365, "period": 1.2, "ramp": 1.2},
        "resolution": {"dp": dp},
        "scheme": args.scheme,
        "physics": {},
        "duration": duration,
        "gauges": [{"name": "G1", "x": 1.0}, {"name": "G2", "x": 2.0}, {"name": "G3", "x": 3.0}],
        "output": {"gauge_rate": 100.0, "surface_rate": 20.0, "snapshot_rate": 2.0, "energy_rate": 20.0}
    });
    Case::from_json_with_sets(&case.to_string(), &args.set).map_err(|e| {
        // A malformed `--set` names its expression itself; a value it set that the case
        // refuses is named by the last `--set` of that field.
        if matches!(e, CaseError::Set { .. }) {
            return Refused::BadInput(e.to_string());
        }
        let field = e.field();
        let set_by = field.and_then(|f| {
            args.set
                .iter()
                .rev()
                .find(|s| set_field(s).is_some_and(|(_, g)| g == f))
        });
        let flag = match (set_by, field) {
            (Some(set), _) => format!("--set {set}"),
            (None, Some("scheme")) => "--scheme".to_string(),
            _ => format!("--particles {n}"),
        };
        Refused::BadInput(format!("{flag}: {e}"))
    })
}

/// Run this binary on one size and read back its result line.
fn in_child(n: u64, args: &BenchArgs) -> Result<BenchResult, Refused> {
    let exe = std::env::current_exe()
        .map_err(|e| Refused::CannotStart(format!("cannot find this program to re-run it: {e}")))?;
    let mut cmd = Command::new(exe);
    cmd.args(["bench", "--single", "--particles", &n.to_string()]);
    cmd.args(["--scheme", &args.scheme]);
    for set in &args.set {
        cmd.args(["--set", set]);
    }
    if let Some(s) = args.steps {
        cmd.args(["--steps", &s.to_string()]);
    }
    if let Some(t) = args.sim_time {
        cmd.args(["--sim-time", &t.to_string()]);
    }
    if let Some(t) = args.threads {
        cmd.args(["--threads", &t.to_string()]);
    }
    if args.with_log {
        cmd.arg("--with-log");
    }
    let out = cmd
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| Refused::CannotStart(format!("cannot start the benchmark of {n}: {e}")))?;
    if !out.status.success() {
        return Err(Refused::CannotStart(format!(
            "the benchmark of {n} particles failed ({})",
            out.status
        )));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| {
        Refused::CannotStart(format!(
            "the benchmark of {n} particles printed no result: {e}"
        ))
    })
}

/// Time one size in this process.
fn measure(n: u64, args: &BenchArgs) -> Result<BenchResult, Refused> {
    if let Some(t) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t as usize)
            .build_global()
            .map_err(|e| Refused::BadInput(format!("--threads: {e}")))?;
    }
    let case = flume(n, args)?;
    let sim = Simulation::new(&case).map_err(|e| Refused::BadInput(format!("--scheme: {e}")))?;
    let walls = sim.wall_particles().map_or(0, |w| w.len());
    let stop = AtomicUsize::new(0);
    let opts = RunOptions {
        stop: &stop,
        progress: Progress::Quiet,
        max_steps: args.steps,
    };
    let report = if args.with_log {
        logged_run(sim, &opts, &case)?
    } else {
        run_with_log(sim, &opts, NoLog)
    };
    let failure = match &report.outcome {
        Outcome::Finished => None,
        Outcome::Failed(e) => Some(e.to_string()),
        Outcome::LogFailed { message, .. } => Some(message.clone()),
        Outcome::Interrupted(sig) => Some(format!("stopped by signal {sig}")),
    };
    if let Some(why) = failure {
        return Err(Refused::CannotStart(format!(
            "the run of {n} particles stopped at t = {:.4} s: {why}",
            report.end_t
        )));
    }
    let fluid = report.particles;
    let steps = report.steps;
    let seconds = report.wall_seconds.max(1e-9);
    let rate = fluid as f64 * steps as f64 / seconds;
    Ok(BenchResult {
        particles: fluid,
        wall_particles: walls,
        steps,
        seconds,
        particle_steps_per_second: rate,
        particle_steps_per_second_all: (fluid + walls) as f64 * steps as f64 / seconds,
        bytes_per_particle: peak_resident_bytes().map(|b| b as f64 / (fluid + walls) as f64),
        threads: rayon::current_num_threads(),
        scheme: args.scheme.clone(),
        set: args.set.clone(),
        phases: report.phases,
        evaluations_per_step: report.evaluations as f64 / steps.max(1) as f64,
        ns_per_particle_step: 1e9 / rate,
        with_log: args.with_log,
        dp: case.resolution.dp,
        sim_time: report.end_t,
    })
}

/// A real run with the default logging, to a temporary file removed afterwards.
fn logged_run(sim: Simulation, opts: &RunOptions, case: &Case) -> Result<RunReport, Refused> {
    let path = std::env::temp_dir().join(format!("wavetank-bench-{}.mcap", std::process::id()));
    let info = RunInfo {
        started_utc: utc::now().iso8601(),
        threads: rayon::current_num_threads(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    let log = LogWriter::create(&path, true, case, info)
        .map_err(|e| Refused::CannotStart(format!("--with-log: {e}")))?;
    let report = run_with_log(sim, opts, log);
    let _ = std::fs::remove_file(&path);
    Ok(report)
}

/// `VmHWM` of /proc/self/status (the process's peak resident memory), bytes.
fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The readable table: one row per size, then the phases as shares of the time.
fn table(results: &[BenchResult]) -> String {
    let mut s = format!(
        "{:>8} {:>6} {:>6} {:>8} {:>11} {:>10} {:>5} {:>7} {:>8} {:>7}  {:>5} {:>5} {:>5} {:>5} {:>5}\n",
        "fluid", "wall", "steps", "seconds", "fluid p·s/s", "all p·s/s", "evals", "ns/p·s",
        "B/part", "threads", "neigh", "wallp", "pairs", "integ", "sampl"
    );
    for r in results {
        let share = |x: f64| format!("{:.0}%", 100.0 * x / r.seconds);
        let p = &r.phases;
        s += &format!(
            "{:>8} {:>6} {:>6} {:>8.2} {:>11.3e} {:>10.3e} {:>5} {:>7.0} {:>8} {:>7}  {:>5} {:>5} {:>5} {:>5} {:>5}\n",
            r.particles,
            r.wall_particles,
            r.steps,
            r.seconds,
            r.particle_steps_per_second,
            r.particle_steps_per_second_all,
            r.evaluations_per_step,
            r.ns_per_particle_step,
            r.bytes_per_particle.map_or("-".into(), |b| format!("{b:.0}")),
            r.threads,
            share(p.neighbours),
            share(p.wall_pressure),
            share(p.pair_loop),
            share(p.integration),
            share(p.sampling),
        );
    }
    let first = results.first();
    s += &format!(
        "scheme {}{}, {} log; p·s/s: particle-steps per second; B/part: peak resident bytes \
         per particle (fluid + wall, each size in its own process); phases as % of seconds: \
         neighbour search and reordering, wall-particle pressure, pair loop, integration, sampling\n",
        first.map_or("?", |r| r.scheme.as_str()),
        first
            .filter(|r| !r.set.is_empty())
            .map_or(String::new(), |r| format!(" with --set {}", r.set.join(" --set "))),
        if first.is_some_and(|r| r.with_log) { "with a" } else { "no" },
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn args(extra: &[&str]) -> BenchArgs {
        let cli = crate::cli::Cli::try_parse_from(
            ["wavetank", "bench"].iter().chain(extra.iter()).copied(),
        )
        .unwrap();
        match cli.command {
            crate::cli::Command::Bench(a) => a,
            c => panic!("expected bench, got {c:?}"),
        }
    }

    /// The flume resolves through the scheme presets like a case file, and its lattice has
    /// about the particles asked for.
    #[test]
    fn the_flume_has_about_the_particles_asked_for() {
        for scheme in ["modern", "paper"] {
            let a = args(&["--scheme", scheme, "--steps", "1"]);
            let case = flume(3000, &a).unwrap();
            let sim = Simulation::new(&case).unwrap();
            let n = sim.particles.len() as f64;
            assert!((n / 3000.0 - 1.0).abs() < 0.1, "{scheme}: {n}");
            assert_eq!(sim.wall_particles().is_some(), scheme == "modern");
        }
        assert_eq!(flume(3000, &args(&[])).unwrap().duration, DEFAULT_SIM_TIME);
    }

    #[test]
    fn an_unknown_scheme_is_refused_by_its_flag() {
        let e = flume(3000, &args(&["--scheme", "ancient"])).unwrap_err();
        assert!(e.to_string().starts_with("--scheme"), "{e}");
    }

    /// `--set` reaches the flume's case, and what it may not change or sets wrongly is refused
    /// by its flag.
    #[test]
    fn a_set_changes_the_flume_and_bad_ones_are_refused_by_their_flag() {
        let off = [
            "--scheme",
            "consistent",
            "--set",
            "physics.correction_near_walls=false",
        ];
        assert!(
            !flume(3000, &args(&off))
                .unwrap()
                .physics
                .correction_near_walls
        );
        assert!(
            flume(3000, &args(&off[..2]))
                .unwrap()
                .physics
                .correction_near_walls
        );
        for (set, names) in [
            ("resolution.dp=0.01", "--particles"),
            ("duration=2", "--steps"),
            ("scheme=paper", "--scheme"),
            ("physics.cfl=-1", "--set physics.cfl=-1"),
            ("physics", "--set physics"),
            ("gauges.1.x=99", "--set gauges.1.x=99"),
        ] {
            let e = flume(3000, &args(&["--set", set])).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("--set {set}")) && e.contains(names),
                "{set}: {e}"
            );
        }
    }

    /// A few steps without a log: the evaluations counted are the integrator's (the modern
    /// preset's leapfrog makes one per step), and the phases fit in the run's time.
    #[test]
    fn a_short_measure_counts_its_evaluations_and_phases() {
        let a = args(&["--steps", "3"]);
        let r = measure(1500, &a).unwrap();
        assert_eq!(r.steps, 3);
        assert_eq!(r.evaluations_per_step, 1.0);
        assert!(r.phases.total() <= r.seconds && r.phases.pair_loop > 0.0);
        assert!(!r.with_log);
    }
}
