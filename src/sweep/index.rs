//! `DIR/index.json`: for each override set of a sweep, its log, status, exit code and reason.
//!
//! Every update takes an exclusive `flock` on `DIR/index.lock`, reads the index, changes the
//! entries it owns and writes the whole file to a temporary name that is then renamed over
//! `index.json`, so several `--task` processes finishing at once (a Slurm array on one shared
//! directory) never lose each other's entries, and a reader never sees half a file.

use std::fs::File;
use std::io::Write as _;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::{LogState, Sweep};

/// How a run of the sweep stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Not started (yet).
    Pending,
    /// Started and not known to have stopped: a task killed outright (SIGKILL, a node lost)
    /// leaves this, with its log cut short.
    Running,
    Finished,
    /// Stopped by SIGINT/SIGTERM; the log is finished as interrupted.
    Interrupted,
    /// The run stopped on an error (instability, write error); the log is finished.
    Failed,
    /// `wavetank run` refused the case before writing anything (exit 2).
    Refused,
    /// The run's process died without finishing its log (killed by a signal it could not
    /// handle, or crashed).
    Killed,
}

impl RunStatus {
    /// The name `index.json` uses.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Pending => "pending",
            RunStatus::Running => "running",
            RunStatus::Finished => "finished",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Failed => "failed",
            RunStatus::Refused => "refused",
            RunStatus::Killed => "killed",
        }
    }
}

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    pub index: usize,
    /// Key path → value.
    pub overrides: Map<String, Value>,
    /// The log's file name, in the index's directory.
    pub log: String,
    pub status: RunStatus,
    /// The exit code of `wavetank run`, when it exited.
    pub exit_code: Option<i32>,
    /// Why it did not finish, from the run's own error line.
    pub reason: Option<String>,
    /// Wall seconds of the run's process.
    pub wall_seconds: Option<f64>,
    /// When the run was continued with `wavetank resume` from a cut-short or interrupted log
    /// (kept as `<stem>.previous.mcap`) rather than started again: that log's file name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resumed_from: Option<String>,
    /// The simulated time, s, of the checkpoint it was resumed from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resumed_at_t: Option<f64>,
}

/// The whole index.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Index {
    pub sweep: String,
    pub sweep_file: String,
    /// The keys the sweep varies.
    pub varied: Vec<String>,
    pub runs: Vec<Entry>,
}

impl Index {
    pub fn path(dir: &Path) -> PathBuf {
        dir.join("index.json")
    }

    /// Read `DIR/index.json`.
    pub fn read(dir: &Path) -> Result<Index, String> {
        let p = Self::path(dir);
        let text =
            std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
    }

    /// The index of `sweep` as its logs in `dir` say: a finished log is `finished`, any other
    /// existing log is what it says (cut short: `running`), a missing one `pending`.
    fn from_logs(sweep: &Sweep, dir: &Path) -> Index {
        let runs = sweep
            .runs
            .iter()
            .map(|r| {
                let status = match LogState::of(&dir.join(r.log_name())) {
                    LogState::Missing => RunStatus::Pending,
                    LogState::CutShort => RunStatus::Running,
                    LogState::Closed(s) => match s.as_str() {
                        "finished" => RunStatus::Finished,
                        "interrupted" => RunStatus::Interrupted,
                        _ => RunStatus::Failed,
                    },
                };
                Entry {
                    index: r.index,
                    overrides: r.overrides.iter().cloned().collect(),
                    log: r.log_name(),
                    status,
                    exit_code: None,
                    reason: None,
                    wall_seconds: None,
                    resumed_from: None,
                    resumed_at_t: None,
                }
            })
            .collect();
        Index {
            sweep: sweep.name.clone(),
            sweep_file: sweep.file.display().to_string(),
            varied: sweep.varied_keys(),
            runs,
        }
    }

    /// Under the lock: read the index (or build it from the logs), keep what an earlier index
    /// recorded for runs whose log is the same, apply `change`, and write it atomically.
    pub fn update(
        dir: &Path,
        sweep: &Sweep,
        change: impl FnOnce(&mut Index),
    ) -> std::io::Result<Index> {
        let _lock = Lock::take(&dir.join("index.lock"))?;
        let mut index = Self::from_logs(sweep, dir);
        if let Ok(old) = Self::read(dir) {
            for e in &mut index.runs {
                let Some(o) = old.runs.iter().find(|o| o.log == e.log) else {
                    continue;
                };
                // A closed log is the truth about how its run ended; otherwise the old entry
                // knows what a log cannot show (refused, killed, a task still running), unless
                // it claims a closed log that is no longer there.
                let from_log = e.status;
                let log_closed = matches!(
                    from_log,
                    RunStatus::Finished | RunStatus::Interrupted | RunStatus::Failed
                );
                let old_claims_log = matches!(
                    o.status,
                    RunStatus::Finished | RunStatus::Interrupted | RunStatus::Failed
                );
                let index_today = e.index;
                *e = o.clone();
                e.index = index_today;
                if log_closed || old_claims_log {
                    e.status = from_log;
                }
            }
        }
        change(&mut index);
        let tmp = dir.join(format!(".index.json.{}.tmp", std::process::id()));
        {
            let mut f = File::create(&tmp)?;
            f.write_all(serde_json::to_string_pretty(&index)?.as_bytes())?;
            f.write_all(b"\n")?;
            f.sync_all()?;
        }
        std::fs::rename(&tmp, Self::path(dir))?;
        Ok(index)
    }
}

/// An exclusive `flock(2)` held until dropped (closing the file releases it).
struct Lock(File);

impl Lock {
    fn take(path: &Path) -> std::io::Result<Lock> {
        let f = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(path)?;
        // SAFETY: flock on a file descriptor this process owns; no memory is involved.
        if unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(Lock(f))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // SAFETY: as above; the lock would also go with the descriptor.
        unsafe { libc::flock(self.0.as_raw_fd(), libc::LOCK_UN) };
    }
}
