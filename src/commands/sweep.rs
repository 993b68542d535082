//! `wavetank sweep SWEEP.json`: every run of a sweep, several at once, each as a child
//! `wavetank run` of this same executable (so one run's crash cannot take the sweep down),
//! into a log whose name is fixed by its override set; `DIR/index.json` says how each ended.
//!
//! A run whose log is finished is skipped, so a sweep re-run after a kill or Ctrl-C does only
//! what is missing; a run cut short or interrupted is continued from its last checkpoint with
//! `wavetank resume` when it can be continued exactly, and started again otherwise. SIGINT/SIGTERM are forwarded to the running children, which finish their
//! logs as interrupted; the sweep waits for them, records them, and exits 130/143.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crate::cli::SweepArgs;
use crate::run::{signal_name, stop_on_signals};
use crate::sweep::{slurm_script, Index, LogState, RunStatus, SlurmTask, Sweep, SweepRun};

use super::{Ended, Refused};

/// How often the sweep looks at its children and at the signal flag.
const POLL: Duration = Duration::from_millis(50);
/// CPUs an emitted array task asks for at most unless `--threads` says otherwise: a one-node
/// test cluster has 2, and a task asking for more than a node has waits forever.
const DEFAULT_MAX_TASK_CPUS: usize = 2;

pub fn sweep(args: &SweepArgs) -> Result<Ended, Refused> {
    let sweep = Sweep::load(&args.sweep).map_err(|e| Refused::BadInput(e.to_string()))?;
    let dir = args
        .out_dir
        .clone()
        .unwrap_or_else(|| sweep.default_out_dir());
    make_out_dir(&dir)?;
    if let Some(file) = &args.emit_slurm {
        return emit_slurm(args, &sweep, &dir, file);
    }
    let n = sweep.runs.len();
    let selected: Vec<usize> = match args.task {
        Some(i) if i < n => vec![i],
        Some(i) => {
            return Err(Refused::BadInput(format!(
                "--task {i}: the sweep {} has {n} runs, 0 to {}",
                sweep.name,
                n - 1
            )))
        }
        None => (0..n).collect(),
    };
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let (jobs, threads) = match args.task {
        Some(_) => (1, args.threads.map_or(cores, usize::from)),
        None => split_cores(cores, args.jobs, args.threads, selected.len()),
    };
    let stop = stop_on_signals()
        .map_err(|e| Refused::CannotStart(format!("cannot install the signal handler: {e}")))?;
    let exe = std::env::current_exe()
        .map_err(|e| Refused::CannotStart(format!("cannot find this executable: {e}")))?;
    let index_error = |e: std::io::Error| {
        Refused::CannotStart(format!("cannot write {}: {e}", Index::path(&dir).display()))
    };
    Index::update(&dir, &sweep, |_| {}).map_err(index_error)?;
    let todo: Vec<usize> = selected
        .iter()
        .copied()
        .filter(|&i| !LogState::of(&dir.join(sweep.runs[i].log_name())).is_finished())
        .collect();
    eprintln!(
        "sweep {}: {} of {} runs to do ({} finished already), {jobs} at once × {threads} threads, in {}",
        sweep.name,
        todo.len(),
        selected.len(),
        selected.len() - todo.len(),
        dir.display()
    );

    let mut queue = todo.into_iter();
    let mut running: Vec<Running> = Vec::new();
    let mut forwarded = 0;
    loop {
        let sig = stop.load(Ordering::SeqCst);
        if sig != 0 && forwarded == 0 {
            eprintln!(
                "{}: stopping the {} running runs (their logs finish as interrupted)",
                signal_name(sig as i32),
                running.len()
            );
            for r in &running {
                // SAFETY: kill(2) on the pid of a child this process started and has not reaped.
                unsafe { libc::kill(r.child.id() as libc::pid_t, sig as libc::c_int) };
            }
            forwarded = sig;
        }
        while sig == 0 && running.len() < jobs {
            let Some(i) = queue.next() else { break };
            let run = &sweep.runs[i];
            match start(&exe, &dir, run, threads) {
                Ok(Started { child, resumed }) => {
                    if let Some((from, t)) = &resumed {
                        eprintln!("run {i} ({}): resuming {from} from t = {t} s", run.label());
                    }
                    Index::update(&dir, &sweep, |idx| {
                        let e = &mut idx.runs[i];
                        (e.status, e.exit_code, e.reason, e.wall_seconds) =
                            (RunStatus::Running, None, None, None);
                        (e.resumed_from, e.resumed_at_t) = resumed.unzip();
                    })
                    .map_err(index_error)?;
                    running.push(Running {
                        index: i,
                        child,
                        started: Instant::now(),
                    });
                }
                Err(e) => {
                    eprintln!("run {i} ({}): cannot start: {e}", run.label());
                    Index::update(&dir, &sweep, |idx| {
                        let e2 = &mut idx.runs[i];
                        (e2.status, e2.exit_code, e2.reason) =
                            (RunStatus::Failed, None, Some(format!("cannot start: {e}")));
                    })
                    .map_err(index_error)?;
                }
            }
        }
        let mut still = Vec::with_capacity(running.len());
        for mut r in running {
            match r.child.try_wait() {
                Ok(None) => still.push(r),
                done => {
                    let run = &sweep.runs[r.index];
                    let (status, code, reason) = match done {
                        Ok(Some(s)) => outcome(s, &dir, run),
                        _ => (
                            RunStatus::Killed,
                            None,
                            Some("lost track of the process".into()),
                        ),
                    };
                    let wall = r.started.elapsed().as_secs_f64();
                    eprintln!(
                        "run {} ({}): {} after {wall:.1} s{}",
                        r.index,
                        run.label(),
                        status.as_str(),
                        reason
                            .as_deref()
                            .map_or(String::new(), |r| format!(": {r}"))
                    );
                    Index::update(&dir, &sweep, |idx| {
                        let e = &mut idx.runs[r.index];
                        (e.status, e.exit_code, e.reason, e.wall_seconds) =
                            (status, code, reason, Some(wall));
                    })
                    .map_err(index_error)?;
                }
            }
        }
        running = still;
        if running.is_empty() && (sig != 0 || queue.len() == 0) {
            break;
        }
        std::thread::sleep(POLL);
    }

    let index = Index::update(&dir, &sweep, |_| {}).map_err(index_error)?;
    catalogue(&exe, &dir);
    let done = selected
        .iter()
        .filter(|&&i| index.runs[i].status == RunStatus::Finished)
        .count();
    eprintln!(
        "sweep {}: {done} of {} runs finished; index {}",
        sweep.name,
        selected.len(),
        Index::path(&dir).display()
    );
    crate::outln!("{}", Index::path(&dir).display());
    let sig = stop.load(Ordering::SeqCst);
    Ok(if sig != 0 {
        Ended::Interrupted(sig as i32)
    } else if done == selected.len() {
        Ended::Ok
    } else {
        Ended::RunFailed
    })
}

/// A run's child process.
struct Running {
    index: usize,
    child: Child,
    started: Instant,
}

/// Add the sweep's logs to the catalogue of its directory (issue 15) with
/// `wavetank-analyze catalogue DIR`, the analyzer installed beside this executable: the solver
/// cannot link the analyzer (which depends on it), and a separate process keeps a catalogue
/// error from failing runs that finished. Indexing is incremental, so this costs little for
/// the logs already in it. An analyzer that is missing or fails is said on stderr only.
fn catalogue(exe: &Path, dir: &Path) {
    let analyzer = exe.with_file_name(format!("wavetank-analyze{}", std::env::consts::EXE_SUFFIX));
    if !analyzer.is_file() {
        eprintln!(
            "sweep: not catalogued: no {} beside this program (run `wavetank-analyze catalogue {}` later)",
            analyzer.display(),
            dir.display()
        );
        return;
    }
    match Command::new(&analyzer)
        .arg("catalogue")
        .arg(dir)
        .stdin(Stdio::null())
        .output()
    {
        Ok(o) if o.status.success() => {
            let said = String::from_utf8_lossy(&o.stdout);
            let said = said.trim();
            eprintln!(
                "sweep: catalogue {}",
                if said.is_empty() { "updated" } else { said }
            );
        }
        Ok(o) => eprintln!(
            "sweep: not catalogued: {} catalogue {} exited {:?}: {}",
            analyzer.display(),
            dir.display(),
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Err(e) => eprintln!(
            "sweep: not catalogued: cannot start {}: {e}",
            analyzer.display()
        ),
    }
}

/// `--jobs` × `--threads` fills the cores unless both are given; never more jobs than runs.
fn split_cores(
    cores: usize,
    jobs: Option<u16>,
    threads: Option<u16>,
    runs: usize,
) -> (usize, usize) {
    let runs = runs.max(1);
    match (jobs.map(usize::from), threads.map(usize::from)) {
        (Some(j), Some(t)) => (j.min(runs), t),
        (Some(j), None) => (j.min(runs), (cores / j.min(runs)).max(1)),
        (None, Some(t)) => ((cores / t).clamp(1, runs), t),
        (None, None) => {
            let j = cores.min(runs);
            (j, (cores / j).max(1))
        }
    }
}

/// The sweep's directory: made if missing, but only inside a directory that exists, so a
/// mistyped path does not scatter logs.
fn make_out_dir(dir: &Path) -> Result<(), Refused> {
    if dir.is_dir() {
        return Ok(());
    }
    let parent = dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if dir.parent() == Some(Path::new("runs")) {
        std::fs::create_dir_all(parent).ok();
    }
    if !parent.is_dir() {
        return Err(Refused::BadInput(format!(
            "--out-dir: {} does not exist",
            parent.display()
        )));
    }
    std::fs::create_dir(dir)
        .map_err(|e| Refused::BadInput(format!("--out-dir: cannot create {}: {e}", dir.display())))
}

/// How a run was started.
struct Started {
    child: Child,
    /// The set-aside log and the checkpoint time it is continued from, when resumed.
    resumed: Option<(String, f64)>,
}

/// Start one run: its resolved case beside its log, stderr into `<stem>.stderr.txt`, and
/// either `wavetank resume` of its cut-short log (see [`continuable`]) or `wavetank run`, with
/// the log's fixed name either way.
fn start(exe: &Path, dir: &Path, run: &SweepRun, threads: usize) -> std::io::Result<Started> {
    let case_file = dir.join(format!("{}.case.json", run.stem));
    std::fs::write(&case_file, serde_json::to_string_pretty(&run.case)?)?;
    let log = dir.join(run.log_name());
    let state = LogState::of(&log);
    let resume_at = continuable(&state, &log, run);
    let previous = dir.join(format!("{}.previous.mcap", run.stem));
    if !matches!(state, LogState::Missing) {
        // Kept rather than deleted (replacing an older one); never resumed in place, since
        // `wavetank resume` only reads the old file.
        std::fs::rename(&log, &previous)?;
    }
    let stderr = File::create(stderr_file(dir, run))?;
    let mut cmd = Command::new(exe);
    match resume_at {
        Some(_) => cmd.arg("resume").arg(&previous),
        None => cmd.arg("run").arg(&case_file),
    };
    let child = cmd
        .arg("--out")
        .arg(&log)
        .arg("--threads")
        .arg(threads.to_string())
        .arg("--quiet")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()?;
    let resumed = resume_at.map(|t| (format!("{}.previous.mcap", run.stem), t));
    Ok(Started { child, resumed })
}

/// The checkpoint time from which a not-finished log is continued, or `None` to start again.
///
/// Only a log cut short (killed, out of its allocation) or interrupted (SIGINT/SIGTERM) is
/// continued: its last checkpoint is a state of a run that was going well. A failed log is
/// started again, not continued: its last checkpoint is the state written at the failed stop
/// (DESIGN.md §3), and since runs are deterministic, continuing from any earlier one reaches the
/// same failure the same way; only a fresh run (after a fix of the case or the disk) can end
/// otherwise. The log must also hold a complete checkpoint this program continues exactly
/// (`resumable`: same version and revision, the case resolving alike) of this very run's case
/// and before its end; anything less is started again, as a sweep never mixes programs.
fn continuable(state: &LogState, log: &Path, run: &SweepRun) -> Option<f64> {
    match state {
        LogState::CutShort => {}
        LogState::Closed(s) if s == "interrupted" => {}
        _ => return None,
    }
    let found = super::resume::resumable(log).ok()?;
    let same_case = serde_json::from_str::<serde_json::Value>(&found.case_json).ok()
        == serde_json::from_str::<serde_json::Value>(&run.case.to_json_pretty()).ok();
    let before_end = found.checkpoint.t < run.case.duration - 1e-12;
    (found.mismatches.is_empty() && same_case && before_end).then_some(found.checkpoint.t)
}

fn stderr_file(dir: &Path, run: &SweepRun) -> PathBuf {
    dir.join(format!("{}.stderr.txt", run.stem))
}

/// How a child ended, with the reason from its last `error:` line.
fn outcome(
    status: ExitStatus,
    dir: &Path,
    run: &SweepRun,
) -> (RunStatus, Option<i32>, Option<String>) {
    use std::os::unix::process::ExitStatusExt;
    let said = std::fs::read_to_string(stderr_file(dir, run)).unwrap_or_default();
    let error = said
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("error: "))
        .map(str::to_string);
    let code = status.code();
    let st = match code {
        Some(0) => RunStatus::Finished,
        Some(130) | Some(143) => RunStatus::Interrupted,
        Some(2) => RunStatus::Refused,
        Some(_) => RunStatus::Failed,
        None => RunStatus::Killed,
    };
    let reason = match (st, code) {
        (RunStatus::Finished, _) => None,
        (RunStatus::Interrupted, Some(c)) => Some(format!(
            "stopped by {}; log finished as interrupted",
            signal_name(c - 128)
        )),
        (RunStatus::Killed, _) => Some(format!(
            "killed by signal {}; the log, if any, is cut short",
            status.signal().unwrap_or(0)
        )),
        _ => Some(error.unwrap_or_else(|| format!("exit code {code:?}"))),
    };
    (st, code, reason)
}

/// `--emit-slurm FILE`: the job-array script, with absolute paths (tasks start elsewhere).
fn emit_slurm(args: &SweepArgs, sweep: &Sweep, dir: &Path, file: &Path) -> Result<Ended, Refused> {
    let abs = |p: &Path, what: &str| {
        std::fs::canonicalize(p)
            .map_err(|e| Refused::BadInput(format!("{what}: {}: {e}", p.display())))
    };
    let exe = std::env::current_exe()
        .map_err(|e| Refused::CannotStart(format!("cannot find this executable: {e}")))?;
    let max_cpus = args.threads.map_or(DEFAULT_MAX_TASK_CPUS, usize::from);
    let task = SlurmTask::for_sweep(sweep, max_cpus);
    let script = slurm_script(
        sweep,
        task,
        &exe,
        &abs(&args.sweep, "the sweep file")?,
        &abs(dir, "--out-dir")?,
    );
    std::fs::write(file, script)
        .map_err(|e| Refused::BadInput(format!("--emit-slurm: {}: {e}", file.display())))?;
    eprintln!(
        "sweep {}: {} array tasks of {} CPU(s) and {} MB each; submit with `sbatch {}`",
        sweep.name,
        sweep.runs.len(),
        task.cpus,
        task.memory_mb,
        file.display()
    );
    crate::outln!("{}", file.display());
    Ok(Ended::Ok)
}

#[cfg(test)]
mod tests {
    use super::split_cores;

    #[test]
    fn jobs_times_threads_fill_the_cores() {
        assert_eq!(split_cores(8, None, None, 20), (8, 1));
        assert_eq!(split_cores(8, None, None, 3), (3, 2));
        assert_eq!(split_cores(8, Some(2), None, 20), (2, 4));
        assert_eq!(split_cores(8, None, Some(4), 20), (2, 4));
        assert_eq!(split_cores(2, None, Some(4), 20), (1, 4));
        assert_eq!(split_cores(8, Some(3), Some(3), 2), (2, 3));
    }
}
