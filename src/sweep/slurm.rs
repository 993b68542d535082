//! `wavetank sweep SWEEP.json --emit-slurm FILE`: a Slurm job array with one task per run.
//! Array task i runs `wavetank sweep SWEEP.json --task i` into the shared output directory,
//! where the index is updated under its lock (see `index`).

use std::path::Path;

use crate::check::Resources;

use super::Sweep;

/// Fluid particles one thread handles well: below this, a second thread mostly waits (the
/// pair loop of a few thousand particles is shorter than the fork-join overhead of a step).
const PARTICLES_PER_THREAD: f64 = 4000.0;
/// Memory asked above the estimate (the estimate is of the solver's state; the allocator and
/// page cache of the log writer come on top).
const MEMORY_MARGIN: f64 = 1.5;
/// The smallest memory request, MB.
const MIN_MEMORY_MB: f64 = 256.0;

/// What each array task asks for: the largest run of the sweep decides, since every task of
/// an array asks the same.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlurmTask {
    pub cpus: usize,
    pub memory_mb: u64,
}

impl SlurmTask {
    /// CPUs from the largest run's particle count (one per `PARTICLES_PER_THREAD`, at least 1,
    /// at most `max_cpus`), memory from its estimate with a margin.
    pub fn for_sweep(sweep: &Sweep, max_cpus: usize) -> SlurmTask {
        let res: Vec<Resources> = sweep
            .runs
            .iter()
            .map(|r| Resources::estimate(&r.case))
            .collect();
        let fluid = res.iter().map(|r| r.fluid_particles).fold(0.0, f64::max);
        let memory = res.iter().map(|r| r.memory_bytes).fold(0.0, f64::max);
        let cpus = ((fluid / PARTICLES_PER_THREAD).ceil() as usize).clamp(1, max_cpus.max(1));
        let memory_mb = (memory * MEMORY_MARGIN / 1e6).max(MIN_MEMORY_MB).ceil() as u64;
        SlurmTask { cpus, memory_mb }
    }
}

/// The job-array script. Paths are written as given: pass absolute ones, since the tasks run
/// wherever Slurm starts them.
pub fn slurm_script(
    sweep: &Sweep,
    task: SlurmTask,
    exe: &Path,
    sweep_file: &Path,
    out_dir: &Path,
) -> String {
    let n = sweep.runs.len();
    let q = |p: &Path| shell_quote(&p.display().to_string());
    format!(
        "#!/bin/bash\n\
         # Sweep `{name}`: {n} runs, one per array task, written by `wavetank sweep --emit-slurm`.\n\
         # Each task runs exactly one case into the shared directory below and records it in\n\
         # its index.json under a lock; a task whose log is already finished does nothing, so\n\
         # the array can be resubmitted after a failure. Submit with: sbatch {script_hint}\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --mem={mem}M\n\
         #SBATCH --output={out}/slurm-%A_%a.out\n\
         set -euo pipefail\n\
         # On a cluster, load the modules the binary needs here (none for a static build).\n\
         exec {exe} sweep {sweep_file} --out-dir {outq} --task \"$SLURM_ARRAY_TASK_ID\" \
         --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n",
        name = sweep.name,
        script_hint = "FILE",
        last = n.saturating_sub(1),
        cpus = task.cpus,
        mem = task.memory_mb,
        out = out_dir.display(),
        exe = q(exe),
        sweep_file = q(sweep_file),
        outq = q(out_dir),
    )
}

/// Single-quote a path for the shell.
fn shell_quote(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+,:=".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}
