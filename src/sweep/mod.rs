//! Sweeps (DESIGN.md §4, end): one base case and overrides by key path, expanded into many runs
//! that `wavetank sweep` runs several at once, each into a log whose name is fixed by its
//! override set, so a sweep stopped half-way picks up where it was.
//!
//! - `expand`: the sweep file → [`Sweep`], every expanded case validated before anything runs;
//! - `index`: `DIR/index.json`, what each run's log is and how it ended, updated under a lock;
//! - `log_state`: whether a run's log exists and is finished (its last `run` record);
//! - `slurm`: the job-array script of `--emit-slurm`.

mod expand;
mod index;
mod log_state;
mod slurm;

#[cfg(test)]
mod tests;

pub use expand::{is_sweep_file, Sweep, SweepError, SweepRun};
pub use index::{Entry, Index, RunStatus};
pub use log_state::LogState;
pub use slurm::{slurm_script, SlurmTask};
