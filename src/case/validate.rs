//! Validation: the physical sense of every value of a resolved case, checked in the order the
//! case file lists them so that the first failure names its field and the range it must lie in.
//!
//! The bounds that are not fixed by the physics (a length must be positive) are named below.
//! Most are sanity bounds: far beyond any case this solver is meant for, so that a typo or a
//! slip of units is refused with the field's name before a run allocates or writes anything.

use super::types::{Boundary, Case, PressureGradient, Viscosity};
use crate::error::{CaseError, FieldError};

/// Longest case name. The name is the stem of the log file (`runs/<name>-<UTC start>.mcap`),
/// so it must leave room for the time stamp and extension under the 255-byte file-name limit
/// of common file systems.
const MAX_NAME_LEN: usize = 100;

/// Shortest initial water column, in particle spacings: fewer than a handful of particles
/// along x is no body of water, only a few columns of particles against a wall.
const MIN_WATER_LENGTH_DP: f64 = 4.0;

/// Steepest beach (rise over run; 10 is 84°). Anything steeper is a wall, which the end wall
/// already is.
const MAX_BEACH_SLOPE: f64 = 10.0;

/// Largest absorber relaxation rate at the end wall, 1/s. The default is twice the flap's σ
/// (a few 1/s); 10⁴/s stops the water within a fraction of a millisecond, so more is a typo.
const MAX_ABSORBER_RATE: f64 = 1e4;

/// How closely `start + length` must meet the end wall, relative to max(tank.length, 1 m):
/// loose enough for the rounding of decimal values a person writes, tight enough that the
/// absorber cannot stop short of the wall or reach past it.
const ABSORBER_END_RTOL: f64 = 1e-9;

/// Fewest particle spacings over the still-water depth (dp < water_depth / 4): with fewer
/// layers the water has no interior, every particle lies within a kernel support of the bed
/// or the surface.
const MIN_DEPTH_DP: f64 = 4.0;

/// Most particle spacings along the tank's length or height. 20 000 spacings on both sides
/// would be 4·10⁸ particles; a finer dp is a unit slip (mm written as m), refused here
/// with the field's name before the memory estimate runs.
const MAX_SPACINGS_PER_SIDE: f64 = 20_000.0;

/// Longest simulated duration, s: 10⁶ s is 11.6 days of tank time, 10¹⁰ steps at a typical
/// dt of 10⁻⁴ s, so a longer one is a typo.
const MAX_DURATION: f64 = 1e6;

/// Highest sample rate of any output channel, per second. 10 kHz is at or above the step rate
/// of a wave case (dt ≈ 10⁻⁴ s), so a higher rate adds nothing but log volume.
const MAX_OUTPUT_RATE: f64 = 10_000.0;

/// Most `/surface` grid points over the tank length: every point is a value in every profile
/// message, and 10⁵ points is already far finer than the particles resolve (default dx = dp).
const MAX_SURFACE_POINTS: f64 = 100_000.0;

/// Longest wall-clock time between log flushes, s. A killed run loses at most this much; an
/// interval beyond an hour defeats the purpose of flushing.
const MAX_FLUSH_INTERVAL: f64 = 3600.0;

/// Range of h'/dp. Below 1 the kernel support 2h' holds too few neighbours for the SPH sums to
/// approximate their integrals; the neighbour count grows as (h'/dp)², and beyond 3 a step
/// costs several times more without a gain in accuracy (the presets take 1.3 and 1.5).
const H_OVER_DP_RANGE: (f64, f64) = (1.0, 3.0);

/// Open range of the Tait exponent γ. γ = 1 would make the EOS elastic energy 0/0; water's
/// exponent is 7, so beyond 10 is a typo.
const GAMMA_RANGE: (f64, f64) = (1.0, 10.0);

/// Open range of g, m/s². Waves, hydrostatics and the preset sound speed all need g > 0;
/// 100 m/s² is ten Earth gravities, so more is a typo.
const GRAVITY_RANGE: (f64, f64) = (0.0, 100.0);

/// Open range of the Courant number: the explicit time step is stable only below 1, and 0
/// would never advance.
const CFL_RANGE: (f64, f64) = (0.0, 1.0);

/// Closed range of a blending strength (kernel correction s, density diffusion δ): 0 is off,
/// 1 is the full term, and a value outside would extrapolate past the term it blends in.
const STRENGTH_RANGE: (f64, f64) = (0.0, 1.0);
/// Particle shifting strength C: 0 (off) up to four times Sun et al.'s value.
const SHIFTING_RANGE: (f64, f64) = (0.0, 4.0);

/// Closed range of the artificial viscosity's α and β. The presets take α of 0.01 and 0.03;
/// at 10 the viscosity damps a wave within a period, so more is a typo.
const ARTIFICIAL_VISCOSITY_RANGE: (f64, f64) = (0.0, 10.0);

/// Closed range of the laminar kinematic viscosity ν, m²/s. Water's is 10⁻⁶ m²/s; 1 m²/s
/// is hundreds of times that of honey, so more is a typo.
const LAMINAR_NU_RANGE: (f64, f64) = (0.0, 1.0);

/// Closed range of the penalty boundary's damping kd. The paper preset takes 100; 10⁹ is
/// seven orders beyond it, so more is a typo.
const PENALTY_KD_RANGE: (f64, f64) = (0.0, 1e9);

impl Case {
    /// Check the physical sense of every value; the first failure names its field.
    pub fn validate(&self) -> Result<(), CaseError> {
        let t = &self.tank;
        let h = t.water_depth;
        let dp = self.resolution.dp;
        if self.name.trim().is_empty() {
            return field("name", "must not be empty (got \"\")");
        }
        if self.name.len() > MAX_NAME_LEN
            || self.name.starts_with('.')
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return field(
                "name",
                format!(
                    "must be 1 to {MAX_NAME_LEN} letters, digits, '-', '_' or '.', not starting \
                     with '.' (it names the log file) (got {:?})",
                    self.name
                ),
            );
        }
        positive("tank.length", t.length)?;
        positive("tank.height", t.height)?;
        positive("tank.water_depth", h)?;
        if h >= t.height {
            return field(
                "tank.water_depth",
                format!("must be below tank.height = {} m (got {h})", t.height),
            );
        }
        if let Some(wl) = t.water_length {
            if !(wl > 0.0 && wl <= t.length) {
                return field(
                    "tank.water_length",
                    format!("must lie in (0, tank.length = {}] (got {wl})", t.length),
                );
            }
            if wl < MIN_WATER_LENGTH_DP * dp {
                return field(
                    "tank.water_length",
                    format!(
                        "must be at least {MIN_WATER_LENGTH_DP} dp = {} m to hold any water (got {wl})",
                        MIN_WATER_LENGTH_DP * dp
                    ),
                );
            }
        }
        if let Some(b) = t.beach {
            in_range("tank.beach.toe", b.toe, 0.0, t.length, false)?;
            in_range("tank.beach.slope", b.slope, 0.0, MAX_BEACH_SLOPE, false)?;
        }
        if let Some(a) = t.absorber {
            in_range("tank.absorber.start", a.start, 0.0, t.length, false)?;
            positive("tank.absorber.length", a.length)?;
            if let Some(rate) = a.rate {
                in_range("tank.absorber.rate", rate, 0.0, MAX_ABSORBER_RATE, true)?;
            }
            if (a.start + a.length - t.length).abs() > ABSORBER_END_RTOL * t.length.max(1.0) {
                return field(
                    "tank.absorber.length",
                    format!(
                        "must end the absorber at the end wall: start + length = tank.length = {} (got {})",
                        t.length,
                        a.start + a.length
                    ),
                );
            }
        }
        positive("resolution.dp", dp)?;
        if dp >= h / MIN_DEPTH_DP {
            return field(
                "resolution.dp",
                format!(
                    "must be below water_depth / {MIN_DEPTH_DP} = {} m (got {dp})",
                    h / MIN_DEPTH_DP
                ),
            );
        }
        if t.length / dp > MAX_SPACINGS_PER_SIDE || t.height / dp > MAX_SPACINGS_PER_SIDE {
            return field(
                "resolution.dp",
                format!(
                    "must be at least max(tank.length, tank.height) / {MAX_SPACINGS_PER_SIDE} = {} m (got {dp})",
                    t.length.max(t.height) / MAX_SPACINGS_PER_SIDE
                ),
            );
        }
        if let Some(w) = self.wavemaker {
            if !(w.amplitude >= 0.0 && w.amplitude.is_finite()) {
                return field(
                    "wavemaker.amplitude",
                    format!("must be ≥ 0 (got {})", w.amplitude),
                );
            }
            if w.amplitude >= h {
                return field(
                    "wavemaker.amplitude",
                    format!("must be below water_depth = {h} m (got {})", w.amplitude),
                );
            }
            positive("wavemaker.period", w.period)?;
            if !(w.ramp >= 0.0 && w.ramp.is_finite()) {
                return field("wavemaker.ramp", format!("must be ≥ 0 (got {})", w.ramp));
            }
        }
        positive("duration", self.duration)?;
        if self.duration > MAX_DURATION {
            return field(
                "duration",
                format!("must be at most {MAX_DURATION:e} s (got {})", self.duration),
            );
        }
        for (i, g) in self.gauges.iter().enumerate() {
            let name = format!("gauges[{i}].name");
            if g.name.is_empty()
                || !g
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_".contains(c))
            {
                return field(
                    &name,
                    format!(
                        "must be a non-empty name of letters, digits, '-' and '_' (got {:?})",
                        g.name
                    ),
                );
            }
            if let Some(j) = self.gauges[..i].iter().position(|o| o.name == g.name) {
                return field(
                    &name,
                    format!("must be unique (got {:?}, also gauges[{j}].name)", g.name),
                );
            }
            let xf = format!("gauges[{i}].x");
            if !(g.x > 0.0 && g.x < self.water_end() && g.x.is_finite()) {
                return field(
                    &xf,
                    format!(
                        "must lie inside the water, 0 < x < {} (got {})",
                        self.water_end(),
                        g.x
                    ),
                );
            }
            if self.bed_height(g.x) >= h {
                let shore = t.beach.map_or(t.length, |b| b.toe + h / b.slope);
                return field(
                    &xf,
                    format!(
                        "must lie in the water, not on the dry beach: x < shoreline {shore} (got {})",
                        g.x
                    ),
                );
            }
            if let Some(w) = self.wavemaker {
                if g.x <= w.amplitude {
                    return field(
                        &xf,
                        format!(
                            "must lie beyond the flap's stroke, x > wavemaker.amplitude = {} (got {})",
                            w.amplitude, g.x
                        ),
                    );
                }
            }
        }
        let o = &self.output;
        positive("output.gauge_rate", o.gauge_rate)?;
        positive("output.surface_rate", o.surface_rate)?;
        positive("output.energy_rate", o.energy_rate)?;
        if !(o.snapshot_rate >= 0.0 && o.snapshot_rate.is_finite()) {
            return field(
                "output.snapshot_rate",
                format!("must be ≥ 0 (got {})", o.snapshot_rate),
            );
        }
        for (name, rate) in [
            ("output.gauge_rate", o.gauge_rate),
            ("output.surface_rate", o.surface_rate),
            ("output.energy_rate", o.energy_rate),
            ("output.snapshot_rate", o.snapshot_rate),
        ] {
            if rate > MAX_OUTPUT_RATE {
                return field(
                    name,
                    format!("must be at most {MAX_OUTPUT_RATE} per second (got {rate})"),
                );
            }
        }
        if let Some(dx) = o.surface_dx {
            positive("output.surface_dx", dx)?;
            if t.length / dx > MAX_SURFACE_POINTS {
                return field(
                    "output.surface_dx",
                    format!(
                        "must be at least tank.length / {MAX_SURFACE_POINTS} = {} m (got {dx})",
                        t.length / MAX_SURFACE_POINTS
                    ),
                );
            }
        }
        positive("output.flush_interval", o.flush_interval)?;
        if o.flush_interval > MAX_FLUSH_INTERVAL {
            return field(
                "output.flush_interval",
                format!(
                    "must be at most {MAX_FLUSH_INTERVAL} s (got {})",
                    o.flush_interval
                ),
            );
        }
        if let Some(dt) = o.checkpoint_interval {
            positive("output.checkpoint_interval", dt)?;
        }
        self.validate_physics()
    }

    fn validate_physics(&self) -> Result<(), CaseError> {
        let p = &self.physics;
        let (lo, hi) = H_OVER_DP_RANGE;
        in_range("physics.h_over_dp", p.h_over_dp, lo, hi, true)?;
        positive("physics.rho0", p.rho0)?;
        let (lo, hi) = GAMMA_RANGE;
        in_range("physics.gamma", p.gamma, lo, hi, false)?;
        let (lo, hi) = GRAVITY_RANGE;
        in_range("physics.gravity", p.gravity, lo, hi, false)?;
        positive("physics.sound_speed", p.sound_speed)?;
        let (lo, hi) = CFL_RANGE;
        in_range("physics.cfl", p.cfl, lo, hi, false)?;
        let (lo, hi) = STRENGTH_RANGE;
        in_range(
            "physics.kernel_correction",
            p.kernel_correction,
            lo,
            hi,
            true,
        )?;
        let (lo, hi) = SHIFTING_RANGE;
        in_range("physics.shifting", p.shifting, lo, hi, true)?;
        match p.viscosity {
            Viscosity::Artificial { alpha, beta, tau } => {
                let (lo, hi) = ARTIFICIAL_VISCOSITY_RANGE;
                in_range("physics.viscosity.alpha", alpha, lo, hi, true)?;
                in_range("physics.viscosity.beta", beta, lo, hi, true)?;
                positive("physics.viscosity.tau", tau)?;
            }
            Viscosity::Laminar { nu, .. } => {
                let (lo, hi) = LAMINAR_NU_RANGE;
                in_range("physics.viscosity.nu", nu, lo, hi, true)?
            }
        }
        let (lo, hi) = STRENGTH_RANGE;
        in_range(
            "physics.density_diffusion.delta",
            p.density_diffusion.delta,
            lo,
            hi,
            true,
        )?;
        match p.boundary {
            Boundary::Penalty { kp, kd } => {
                positive("physics.boundary.kp", kp)?;
                let (lo, hi) = PENALTY_KD_RANGE;
                in_range("physics.boundary.kd", kd, lo, hi, true)?;
            }
            Boundary::Adami | Boundary::Mdbc => {}
        }
        if p.correction_near_walls && p.pressure_gradient == PressureGradient::Symmetric {
            return field(
                "physics.correction_near_walls",
                "applies to the consistent pressure gradients only, and physics.pressure_gradient \
                 is \"symmetric\" (use the consistent scheme, or another pressure_gradient)",
            );
        }
        p.boundary.built()
    }
}

impl Boundary {
    /// Refuses a boundary kind the case file may name (DESIGN.md §2) but the solver does not
    /// build yet. `Simulation::new` asks too, for cases made in code without validation.
    pub fn built(&self) -> Result<(), CaseError> {
        match self {
            Boundary::Mdbc => field(
                "physics.boundary.kind",
                "\"mdbc\" is not implemented yet; use \"adami\" or \"penalty\"",
            ),
            Boundary::Penalty { .. } | Boundary::Adami => Ok(()),
        }
    }
}

pub(super) fn field<T>(name: &str, message: impl Into<String>) -> Result<T, CaseError> {
    Err(CaseError::Field(FieldError {
        field: name.to_string(),
        message: message.into(),
    }))
}

fn positive(name: &str, v: f64) -> Result<(), CaseError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        field(name, format!("must be a positive number (got {v})"))
    }
}

/// `lo < v < hi`, or `lo ≤ v ≤ hi` when `closed`.
fn in_range(name: &str, v: f64, lo: f64, hi: f64, closed: bool) -> Result<(), CaseError> {
    let ok = v.is_finite()
        && if closed {
            v >= lo && v <= hi
        } else {
            v > lo && v < hi
        };
    if ok {
        Ok(())
    } else if closed {
        field(name, format!("must lie in [{lo}, {hi}] (got {v})"))
    } else {
        field(name, format!("must lie in ({lo}, {hi}) (got {v})"))
    }
}
