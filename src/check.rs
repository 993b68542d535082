//! `wavetank check`: the derived numbers a user needs before a long run.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use crate::case::{Boundary, Case, PressureGradient, Viscosity};
use crate::error::CaseError;
use crate::physics::pairwise::PairSums;
use crate::physics::rates::{Lagged, Moments, Neighbour, Rate, Support};
use crate::physics::shifting::SupportSums;
use crate::physics::wall_particles::WallParticles;
use crate::simulation::Simulation;
use crate::theory::WaveTheory;
use crate::wavemaker::flap_lean;

/// Bytes per particle of a `/particles` snapshot before compression (base64 of 36 bytes).
const SNAPSHOT_BYTES_PER_PARTICLE: f64 = 48.0;
/// Bytes of an MCAP message record and its index entry besides the payload.
const MESSAGE_OVERHEAD: f64 = 31.0 + 16.0;
/// Memory a run needs whatever its size: the binary, thread stacks, zstd contexts, the
/// 1 MiB chunk buffers.
const FIXED_MEMORY: f64 = 16.0 * 1024.0 * 1024.0;
/// Steps timed to estimate the run time.
const CALIBRATION_STEPS: u64 = 10;

/// Derived figures of a case.
#[derive(Debug, Clone)]
pub struct CaseSummary {
    pub particles: usize,
    pub smoothing_length: f64,
    pub sound_speed: f64,
    pub dt: f64,
    pub steps: f64,
    pub theory: Option<WaveTheory>,
    /// (gauge name, x, window start, window end, periods inside).
    pub windows: Vec<(String, f64, f64, f64, f64)>,
    pub seconds_per_step: f64,
    pub log_bytes: f64,
}

impl CaseSummary {
    /// Build the case and time a few steps to estimate the run.
    pub fn of(case: &Case) -> Result<Self, CaseError> {
        let mut sim = Simulation::new(case)?;
        let dt = sim.stable_dt();
        let start = Instant::now();
        for _ in 0..CALIBRATION_STEPS {
            let dt = sim.stable_dt();
            if sim.advance(dt).is_err() {
                break;
            }
        }
        let seconds_per_step = start.elapsed().as_secs_f64() / CALIBRATION_STEPS as f64;
        let theory = WaveTheory::for_case(case);
        let xr = case.reflect_x();
        let windows = case
            .gauges
            .iter()
            .map(|g| match &theory {
                Some(th) => {
                    let (t0, t1) = th.gauge_window(g.x, xr);
                    let t1 = t1.min(case.duration);
                    (
                        g.name.clone(),
                        g.x,
                        t0,
                        t1,
                        ((t1 - t0) / th.period).max(0.0),
                    )
                }
                None => (g.name.clone(), g.x, f64::NAN, f64::NAN, 0.0),
            })
            .collect();
        let n = sim.particles.len() as f64 + sim.wall_particles().map_or(0, |w| w.len()) as f64;
        let log_bytes = Resources::log_bytes(case, n);
        Ok(CaseSummary {
            particles: sim.particles.len(),
            smoothing_length: sim.h,
            sound_speed: sim.eos.c0,
            dt,
            steps: (case.duration / dt).ceil(),
            theory,
            windows,
            seconds_per_step,
            log_bytes,
        })
    }

    /// The human-readable summary.
    pub fn render(&self, case: &Case) -> String {
        let mut s = String::new();
        let dp = case.resolution.dp;
        let _ = writeln!(s, "case {} ({:?} scheme), valid", case.name, case.scheme);
        let _ = writeln!(s, "  particles           {}", self.particles);
        let _ = writeln!(
            s,
            "  h' = {:.4} m (h'/dp = {}), c0 = {} m/s, dt = {:.3e} s, ~{:.0} steps",
            self.smoothing_length, case.physics.h_over_dp, self.sound_speed, self.dt, self.steps
        );
        if let Some(th) = &self.theory {
            let _ = writeln!(
                s,
                "  kh = {:.3}, λ = {:.4} m (shallow-water {:.4} m), c = {:.3} m/s, c_g = {:.3} m/s",
                th.kh, th.wavelength, th.wavelength_shallow, th.celerity, th.group_velocity
            );
            let _ = writeln!(
                s,
                "  expected H = {:.5} m (Eq. 15, H/S = {:.4}); H/L = {:.4}, H/dp = {:.2}, λ/dp = {:.0}, Ursell = {:.2}",
                th.height,
                th.height / th.stroke.max(1e-300),
                th.height / th.wavelength,
                th.height / dp,
                th.wavelength / dp,
                th.ursell
            );
            for (name, x, t0, t1, n) in &self.windows {
                let _ = writeln!(
                    s,
                    "  gauge {name} at x = {x} m: window {t0:.2}–{t1:.2} s, {n:.1} periods{}",
                    if *n < 3.0 {
                        "  (fewer than 3: lengthen the run or the tank)"
                    } else {
                        ""
                    }
                );
            }
        } else {
            let _ = writeln!(s, "  no wavemaker: fixed wall at x = 0");
        }
        let est = self.seconds_per_step * self.steps;
        let _ = writeln!(
            s,
            "  estimated run time {:.0} s on {} threads; log ≈ {:.1} MB before compression",
            est,
            rayon::current_num_threads(),
            self.log_bytes / 1e6
        );
        s
    }
}

/// Memory and disk a case needs, estimated from the case alone (nothing is allocated, so a
/// case too big for the machine is refused before it is built).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resources {
    /// Fluid particles (the lattice under the still-water line, above the bed).
    pub fluid_particles: f64,
    /// Wall particles (zero with the penalty boundary).
    pub wall_particles: f64,
    /// Cells of the neighbour grid.
    pub grid_cells: f64,
    /// Peak resident memory of a run, bytes.
    pub memory_bytes: f64,
    /// Of that, per fluid particle, bytes ([`Resources::bytes_per_fluid_particle`]).
    pub bytes_per_fluid: f64,
    /// The log before compression, bytes (an upper bound: zstd shrinks it).
    pub log_bytes: f64,
}

impl Resources {
    /// Solver state per fluid particle, bytes: the `Particles` arrays (six f64 and the u32 id,
    /// twice for the spare capacity of a grown `Vec`), two `Rate` arrays plus the one
    /// reordering builds, pressure, p/ρ², scratch, the packed `Neighbour` copy, the integrator's
    /// four saved arrays, the grid's item and cell indices and the reorder permutation, the
    /// density-diffusion quantity, the energy sample's id-ordered rows (five f64), the Antuono
    /// gradients (two f64) and the kernel correction, its reordered copy and the moments it comes
    /// from (three times three f64; counted whether or not the case uses them, so the estimate
    /// stays an upper bound), and the snapshot being encoded (36 bytes packed, 48 base64, ~50
    /// JSON); and where the case uses them, the consistent gradients' moments and supports
    /// (with the supports' reordered copy), the filtered form's remainder and the filtered
    /// viscosity's velocity average (likewise, and the moments these come from), the three
    /// packed for the pair loop, the filtered form's pair sums in cell order with each
    /// particle's place in it, and the shift's support sums and surface flags.
    pub fn bytes_per_fluid_particle(case: &Case) -> f64 {
        let (supports, averages) = Self::handed_on(case);
        let shifting = case.physics.shifting > 0.0;
        let filtered = case.physics.pressure_gradient == PressureGradient::PairAveragedFiltered;
        let consistent = usize::from(supports || averages > 0)
            * (std::mem::size_of::<Moments>() + std::mem::size_of::<Lagged>())
            + usize::from(supports) * 2 * std::mem::size_of::<Support>()
            + averages * 2 * 16
            + usize::from(filtered) * (std::mem::size_of::<PairSums>() + 4)
            + usize::from(shifting) * (std::mem::size_of::<SupportSums>() + 1);
        let particles = 6 * 8 + 4;
        let state = 2 * particles
            + 3 * std::mem::size_of::<Rate>()
            + 3 * 8
            + std::mem::size_of::<Neighbour>()
            + 4 * 8
            + 3 * 4
            + 8
            + 5 * 8
            + 2 * 8
            + 3 * 3 * 8
            + consistent;
        state as f64 + 36.0 + 48.0 + 50.0
    }

    /// What checkpoints add per fluid particle, bytes: the copy of the state kept before each
    /// step (the `Particles` arrays, the rates and the kernel correction: 108; the consistent
    /// gradients' supports, the remainder and the velocity average), and a checkpoint being
    /// written (its raw bytes a particle, [`Self::checkpoint_raw_bytes`], base64 in the message
    /// and again in its JSON, plus one array's raw bytes: 8).
    pub fn checkpoint_bytes_per_fluid_particle(case: &Case) -> f64 {
        let (supports, averages) = Self::handed_on(case);
        let copy = 6 * 8
            + 4
            + std::mem::size_of::<Rate>()
            + 3 * 8
            + usize::from(supports) * std::mem::size_of::<Support>()
            + averages * 16;
        copy as f64 + 2.0 * Self::base64(Self::checkpoint_raw_bytes(case)) + 8.0
    }

    /// Whether a case hands the consistent gradients' supports on between steps, and how many
    /// of the two averaged vector fields (the filtered gradient's remainder, the filtered
    /// viscosity's ⟨v⟩).
    fn handed_on(case: &Case) -> (bool, usize) {
        let gradient = case.physics.pressure_gradient;
        let filtered_viscosity = matches!(
            case.physics.viscosity,
            Viscosity::Laminar { filtered: true, .. }
        );
        (
            case.physics.shifting > 0.0 || gradient != PressureGradient::Symmetric,
            usize::from(gradient == PressureGradient::PairAveragedFiltered)
                + usize::from(filtered_viscosity),
        )
    }

    /// A checkpoint's bytes per fluid particle before base64: the particles, the rates and the
    /// kernel correction (100; the correction's 24 counted whether used or not), the supports'
    /// moment and interior flag (25), and the remainder and velocity average (16 each) where
    /// the case hands them on.
    fn checkpoint_raw_bytes(case: &Case) -> f64 {
        let (supports, averages) = Self::handed_on(case);
        100.0 + if supports { 25.0 } else { 0.0 } + 16.0 * averages as f64
    }

    /// Base64's length for `raw` bytes.
    fn base64(raw: f64) -> f64 {
        raw * 4.0 / 3.0
    }

    /// Per wall particle: eight f64 and the kind (twice, as above), the flap's body frame, the
    /// wall grid's indices, the pressure extrapolation and the snapshot.
    pub fn bytes_per_wall_particle() -> f64 {
        (2 * (8 * 8 + 1) + 24 + 8 + 8) as f64 + 36.0 + 48.0 + 50.0
    }

    pub fn estimate(case: &Case) -> Self {
        let dp = case.resolution.dp;
        let depth = case.tank.water_depth;
        // Fluid: per lattice column, the rows between the bed and the still-water line.
        let nx = (case.water_end() / dp).round().max(0.0);
        let mut fluid = 0.0;
        if nx < 1e8 {
            for i in 0..nx as u64 {
                let x = (i as f64 + 0.5) * dp;
                let wet = depth - case.bed_height(x) - 0.5 * dp;
                fluid += (wet / dp).round().max(0.0);
            }
        } else {
            fluid = nx * (depth / dp).round();
        }
        let support = 2.0 * case.physics.smoothing_length(dp);
        let layers = WallParticles::layers(support, dp) as f64;
        let (len, top) = (case.tank.length, case.tank.height);
        let walls = match case.physics.boundary {
            Boundary::Penalty { .. } => 0.0,
            _ => {
                let band = layers * dp;
                let beach = case.tank.beach.map_or(0.0, |b| {
                    let run = len - b.toe;
                    (run.min(top / b.slope.max(1e-9)) * (1.0 + b.slope * b.slope).sqrt()).max(0.0)
                });
                layers * (len + 2.0 * band + (top + band) + beach + top) / dp
            }
        };
        let lean = flap_lean(case.wavemaker.as_ref(), depth, top);
        let cells = ((len + lean + 2.0 * support) / support).ceil()
            * ((top + 2.0 * support) / support).ceil();
        let grids = if walls > 0.0 { 2.0 } else { 1.0 };
        let checkpoints = case.output.checkpoint_interval.map_or(0.0, |_| 1.0);
        let bytes_per_fluid = Self::bytes_per_fluid_particle(case);
        let memory_bytes = FIXED_MEMORY
            + fluid * bytes_per_fluid
            + checkpoints * fluid * Self::checkpoint_bytes_per_fluid_particle(case)
            + walls * Self::bytes_per_wall_particle()
            + grids * cells * 12.0;
        Resources {
            fluid_particles: fluid,
            wall_particles: walls,
            grid_cells: cells,
            memory_bytes,
            bytes_per_fluid,
            log_bytes: Self::log_bytes(case, fluid + walls)
                + Self::checkpoint_log_bytes(case, fluid),
        }
    }

    /// The log's size before compression for `particles` points per snapshot.
    pub fn log_bytes(case: &Case, particles: f64) -> f64 {
        let o = case.output;
        let d = case.duration;
        let surface_points = case.tank.length / o.surface_dx.unwrap_or(case.resolution.dp);
        let snapshots = 2.0 + d * o.snapshot_rate;
        let schemas = 64.0 * 1024.0;
        schemas
            + d * o.gauge_rate * (40.0 + MESSAGE_OVERHEAD) * case.gauges.len() as f64
            + d * o.surface_rate * (100.0 + MESSAGE_OVERHEAD + 20.0 * surface_points)
            + d * o.energy_rate * (600.0 + 3.0 * MESSAGE_OVERHEAD)
            + snapshots * (400.0 + MESSAGE_OVERHEAD + SNAPSHOT_BYTES_PER_PARTICLE * particles)
    }

    /// The checkpoints' share of the log before compression: one every interval and one at
    /// the stop, each its raw bytes a fluid particle in base64 (134 to 188).
    pub fn checkpoint_log_bytes(case: &Case, fluid: f64) -> f64 {
        let per_particle = Self::base64(Self::checkpoint_raw_bytes(case));
        case.output.checkpoint_interval.map_or(0.0, |dt| {
            (case.duration / dt + 1.0).floor() * (2000.0 + MESSAGE_OVERHEAD + per_particle * fluid)
        })
    }

    /// Why the machine cannot take this run (memory or, when `out_dir` is given, disk), or
    /// `None` when it fits or the machine does not say.
    pub fn refusal(&self, out_dir: Option<&Path>) -> Option<String> {
        let mut why = Vec::new();
        if let Some(avail) = memory_available() {
            if self.memory_bytes > avail as f64 {
                why.push(format!(
                    "needs about {} of memory ({:.0} fluid + {:.0} wall particles at {:.0} and {:.0} bytes each), more than the {} available (MemAvailable)",
                    human_bytes(self.memory_bytes),
                    self.fluid_particles,
                    self.wall_particles,
                    self.bytes_per_fluid,
                    Self::bytes_per_wall_particle(),
                    human_bytes(avail as f64)
                ));
            }
        }
        if let Some(dir) = out_dir {
            if let Some(free) = disk_free(dir) {
                if self.log_bytes > free as f64 {
                    why.push(format!(
                        "writes a log of up to {} before compression, more than the {} free in {}",
                        human_bytes(self.log_bytes),
                        human_bytes(free as f64),
                        dir.display()
                    ));
                }
            }
        }
        (!why.is_empty()).then(|| why.join("; "))
    }

    /// One line for `check` and `run`.
    pub fn render(&self) -> String {
        format!(
            "estimated memory {} ({:.0} fluid + {:.0} wall particles), log ≤ {} before compression",
            human_bytes(self.memory_bytes),
            self.fluid_particles,
            self.wall_particles,
            human_bytes(self.log_bytes)
        )
    }
}

/// `1.2 GB`, `350 MB`, `12 kB` (decimal units).
pub fn human_bytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else if b >= 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}

/// `MemAvailable` of /proc/meminfo, bytes (Linux); `None` where the system does not say.
pub fn memory_available() -> Option<u64> {
    if let Ok(v) = std::env::var("WAVETANK_MEM_AVAILABLE") {
        return v.trim().parse().ok();
    }
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_meminfo(&text)
}

fn parse_meminfo(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line
        .trim_start_matches("MemAvailable:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// Bytes free to an unprivileged user on the filesystem holding `dir` (statvfs `f_bavail ×
/// f_frsize`); `None` where that cannot be asked.
pub fn disk_free(dir: &Path) -> Option<u64> {
    if let Ok(v) = std::env::var("WAVETANK_DISK_FREE") {
        return v.trim().parse().ok();
    }
    statvfs_free(dir)
}

#[cfg(unix)]
fn statvfs_free(dir: &Path) -> Option<u64> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let c = CString::new(dir.as_os_str().as_bytes()).ok()?;
    // SAFETY: an all-zero `statvfs` is a valid value of the plain C struct.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is a NUL-terminated path and `st` a struct of the type statvfs fills.
    let rc = unsafe { libc::statvfs(c.as_ptr(), &mut st) };
    // A pseudo filesystem (/proc, /sys) has no blocks at all: it says nothing about space.
    #[allow(clippy::useless_conversion)] // the field widths differ between platforms
    let (blocks, avail, frsize) = (
        u64::from(st.f_blocks),
        u64::from(st.f_bavail),
        u64::from(st.f_frsize),
    );
    (rc == 0 && blocks > 0).then(|| avail.saturating_mul(frsize))
}

#[cfg(not(unix))]
fn statvfs_free(_dir: &Path) -> Option<u64> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meminfo_parses() {
        let t = "MemTotal:       16303764 kB\nMemFree:  1 kB\nMemAvailable:   12000000 kB\n";
        assert_eq!(parse_meminfo(t), Some(12_000_000 * 1024));
        assert_eq!(parse_meminfo("MemTotal: 3 kB\n"), None);
    }

    #[test]
    fn disk_free_of_a_real_dir() {
        let free = statvfs_free(Path::new("/")).expect("statvfs works on Linux");
        assert!(free > 0);
        assert!(statvfs_free(Path::new("/no/such/dir")).is_none());
    }

    #[test]
    fn estimate_counts_the_lattice() {
        let json = include_str!("../tests/cases/tiny.json");
        let case = Case::from_json_with_sets(json, &[]).unwrap();
        let r = Resources::estimate(&case);
        let sim = Simulation::new(&case).unwrap();
        let walls = sim.wall_particles().map_or(0, |w| w.len()) as f64;
        assert!((r.fluid_particles - sim.particles.len() as f64).abs() <= 0.02 * r.fluid_particles);
        assert!(
            (r.wall_particles - walls).abs() <= 0.1 * walls,
            "{} vs {walls}",
            r.wall_particles
        );
        assert!(r.memory_bytes > FIXED_MEMORY && r.log_bytes > 0.0);
        // A dp a thousand times finer needs a million times the particles: refused.
        let fine = Case::from_json_with_sets(json, &["resolution.dp=0.00001".into()]);
        if let Ok(fine) = fine {
            let big = Resources::estimate(&fine);
            assert!(big.memory_bytes > 1e11, "{}", big.memory_bytes);
        }
    }
}
