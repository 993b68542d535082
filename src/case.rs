//! The case file of DESIGN.md §2: what the user writes, how it is checked, and how a scheme
//! preset and the `physics` overrides resolve into one [`Case`] whose every value is written out.
//!
//! The resolved case is what the solver runs and what the log stores under the `case` metadata
//! record, so a log alone is enough to re-run or re-analyse a run. Parsing a resolved case again
//! gives the same case (the physics block then overrides every preset value with itself).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::{CaseError, FieldError};
use crate::theory::STANDARD_GRAVITY;

/// A fully resolved case: every preset value filled in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub tank: Tank,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wavemaker: Option<Wavemaker>,
    pub resolution: Resolution,
    pub scheme: SchemeName,
    pub physics: Physics,
    pub duration: f64,
    #[serde(default)]
    pub gauges: Vec<GaugeSpec>,
    pub output: Output,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tank {
    /// Tank length from the flap hinge to the end wall, m.
    pub length: f64,
    /// Height of the tank walls, m; a particle above it has left the tank.
    pub height: f64,
    /// Still-water depth h, m.
    pub water_depth: f64,
    /// The initial water fills 0 ≤ x ≤ water_length (default: the whole tank up to the beach).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub water_length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beach: Option<Beach>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub absorber: Option<Absorber>,
}

/// A plane beach rising from the bed at `toe` with `slope` = rise over run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Beach {
    pub toe: f64,
    pub slope: f64,
}

/// A wave-absorbing zone from `start` over `length` metres, ending at the end wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Absorber {
    pub start: f64,
    pub length: f64,
    /// Velocity relaxation rate at the end wall, 1/s (default: twice the flap's σ).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WavemakerKind {
    Flap,
}

/// The bed-hinged flap of Eq. (7): x_d(y, t) = (y/h) A_f sin(σ t) r(t).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wavemaker {
    pub kind: WavemakerKind,
    /// A_f: horizontal displacement amplitude at the still-water level, m (stroke S = 2 A_f).
    pub amplitude: f64,
    /// Flap period, s.
    pub period: f64,
    /// Length of the smooth start r(t) = ½(1 − cos(π t / ramp)), s; 0 is an abrupt start.
    #[serde(default)]
    pub ramp: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Initial particle spacing, m.
    pub dp: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SchemeName {
    /// The seed paper's scheme, reproduced as written.
    Paper,
    /// The accurate default.
    Modern,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaugeSpec {
    pub name: String,
    /// Position along the tank, m.
    pub x: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Gauge samples per second.
    pub gauge_rate: f64,
    /// `/surface` profiles per second.
    pub surface_rate: f64,
    /// `/particles` snapshots per second (0: only the first and last).
    pub snapshot_rate: f64,
    /// `/energy` and `/flap` samples per second.
    pub energy_rate: f64,
    /// Grid spacing of `/surface`, m (default dp).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_dx: Option<f64>,
    /// Wall-clock seconds between chunk flushes, so a killed run loses at most this much.
    #[serde(default = "default_flush_interval")]
    pub flush_interval: f64,
}

fn default_flush_interval() -> f64 {
    2.0
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelName {
    /// Monaghan & Lattanzio (1985) cubic spline, Eq. (10).
    CubicSpline,
    /// Wendland (1995) C2, Dehnen & Aly (2012) normalisation.
    WendlandC2,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Viscosity {
    /// Monaghan (1992) artificial viscosity, Eq. (13); `tau` is a length (μ's r² + τ²).
    Artificial { alpha: f64, beta: f64, tau: f64 },
    /// Morris et al. (1997) laminar viscosity with kinematic viscosity `nu`, m²/s.
    Laminar { nu: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DensityDiffusionKind {
    None,
    Molteni,
    Fourtakas,
    Antuono,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityDiffusion {
    pub kind: DensityDiffusionKind,
    #[serde(default)]
    pub delta: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Boundary {
    /// The paper's Algorithm 1: a spring-damper acceleration (kp d − kd n·(q_i − q_w)) n.
    Penalty { kp: f64, kd: f64 },
    /// Adami, Hu & Adams (2012) wall particles with pressure extrapolated from the fluid.
    Adami,
    /// English et al. (2022) modified dynamic boundary conditions.
    Mdbc,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorName {
    /// Kick-drift-kick velocity Verlet (Monaghan 2005 leapfrog).
    Leapfrog,
    /// Symplectic position Verlet (Leimkuhler et al.; the scheme of DualSPHysics).
    Symplectic,
}

/// Every physics setting, resolved. Field names are the `physics` keys of DESIGN.md §2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Physics {
    pub kernel: KernelName,
    /// h' / dp, with h' the smoothing length (kernel support 2h').
    pub h_over_dp: f64,
    /// ρ0, kg/m³.
    pub rho0: f64,
    /// Tait exponent γ.
    pub gamma: f64,
    /// c0, m/s.
    pub sound_speed: f64,
    /// g, m/s².
    pub gravity: f64,
    pub viscosity: Viscosity,
    pub density_diffusion: DensityDiffusion,
    pub boundary: Boundary,
    /// Strength s ∈ [0, 1] of the kernel gradient correction of the pressure term (Bonet &
    /// Lok 1999), B = I + s (A⁻¹ − I); 0 is off. Absent in logs written before it existed:
    /// read as 0.
    #[serde(default)]
    pub kernel_correction: f64,
    pub integrator: IntegratorName,
    /// Courant number of the acoustic limit dt ≤ cfl · h' / (c0 + max|v|).
    pub cfl: f64,
}

impl Physics {
    /// The seed paper's scheme. The paper leaves h'/dp and the integrator unstated; we take
    /// h'/dp = 1.3 (a common choice for the cubic spline) and kick-drift-kick leapfrog.
    pub fn paper() -> Self {
        Physics {
            kernel: KernelName::CubicSpline,
            h_over_dp: 1.3,
            rho0: 1000.0,
            gamma: 7.0,
            sound_speed: 14.0,
            gravity: STANDARD_GRAVITY,
            viscosity: Viscosity::Artificial {
                alpha: 0.03,
                beta: 0.0,
                tau: 0.001,
            },
            density_diffusion: DensityDiffusion {
                kind: DensityDiffusionKind::None,
                delta: 0.0,
            },
            boundary: Boundary::Penalty { kp: 2e6, kd: 100.0 },
            kernel_correction: 0.0,
            integrator: IntegratorName::Leapfrog,
            cfl: 0.2,
        }
    }

    /// The accurate default. `sound_speed` follows the depth: 10 √(g h).
    pub fn modern(water_depth: f64) -> Self {
        let gravity = STANDARD_GRAVITY;
        Physics {
            kernel: KernelName::WendlandC2,
            h_over_dp: 1.5,
            rho0: 1000.0,
            gamma: 7.0,
            sound_speed: Self::modern_sound_speed(gravity, water_depth),
            gravity,
            viscosity: Viscosity::Artificial {
                alpha: 0.01,
                beta: 0.0,
                tau: 0.001,
            },
            density_diffusion: DensityDiffusion {
                kind: DensityDiffusionKind::Fourtakas,
                delta: 0.1,
            },
            boundary: Boundary::Adami,
            kernel_correction: 0.0,
            integrator: IntegratorName::Leapfrog,
            cfl: 0.2,
        }
    }

    /// The modern preset's c0 = 10 √(g h), to three digits: ten times the shallow-water wave
    /// speed keeps density variations near 1 % for waves.
    pub fn modern_sound_speed(gravity: f64, water_depth: f64) -> f64 {
        round_sig(10.0 * (gravity * water_depth.max(0.0)).sqrt(), 3)
    }

    /// Smoothing length h' for spacing `dp`.
    pub fn smoothing_length(&self, dp: f64) -> f64 {
        self.h_over_dp * dp
    }
}

/// Round to `digits` significant digits, so a derived preset value reads well in the log.
fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

impl Case {
    /// Parse, resolve and validate a case file's text.
    pub fn from_json_str(text: &str) -> Result<Case, CaseError> {
        Self::from_json_with_sets(text, &[])
    }

    /// Parse a case file, apply `--set key.path=value` overrides, resolve and validate it.
    pub fn from_json_with_sets(text: &str, sets: &[String]) -> Result<Case, CaseError> {
        let mut value: Value = serde_json::from_str(text).map_err(|e| {
            // serde_json's Display ends in " at line L column C"; the error states those itself.
            let full = e.to_string();
            let suffix = format!(" at line {} column {}", e.line(), e.column());
            CaseError::Json {
                line: e.line(),
                column: e.column(),
                message: full.strip_suffix(&suffix).unwrap_or(&full).to_string(),
            }
        })?;
        for set in sets {
            fill_preset_block(&mut value, set);
            apply_set(&mut value, set)?;
        }
        Self::from_value(value)
    }

    /// Resolve and validate a case given as a JSON value.
    pub fn from_value(value: Value) -> Result<Case, CaseError> {
        check_shape(&value)?;
        let input = deserialize_case(value)?;
        let case = input.resolve()?;
        case.validate()?;
        Ok(case)
    }

    /// The case as pretty JSON, every value written out.
    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).expect("a case always serialises")
    }

    /// Where the initial water ends: `water_length`, or the tank up to the end wall.
    pub fn water_end(&self) -> f64 {
        self.tank.water_length.unwrap_or(self.tank.length)
    }

    /// x where waves are first reflected: beach toe, absorber start or end wall, whichever is first.
    pub fn reflect_x(&self) -> f64 {
        let mut x = self.tank.length;
        if let Some(b) = self.tank.beach {
            x = x.min(b.toe);
        }
        if let Some(a) = self.tank.absorber {
            x = x.min(a.start);
        }
        x
    }

    /// Bed elevation at x (0, or the beach above its toe).
    pub fn bed_height(&self, x: f64) -> f64 {
        match self.tank.beach {
            Some(b) if x > b.toe => (x - b.toe) * b.slope,
            _ => 0.0,
        }
    }

    /// Check the physical sense of every value; the first failure names its field.
    pub fn validate(&self) -> Result<(), CaseError> {
        let t = &self.tank;
        let h = t.water_depth;
        let dp = self.resolution.dp;
        if self.name.trim().is_empty() {
            return field("name", "must not be empty (got \"\")");
        }
        if self.name.len() > 100
            || self.name.starts_with('.')
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return field(
                "name",
                format!(
                    "must be 1 to 100 letters, digits, '-', '_' or '.', not starting with '.' \
                     (it names the log file) (got {:?})",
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
            if wl < 4.0 * dp {
                return field(
                    "tank.water_length",
                    format!(
                        "must be at least 4 dp = {} m to hold any water (got {wl})",
                        4.0 * dp
                    ),
                );
            }
        }
        if let Some(b) = t.beach {
            in_range("tank.beach.toe", b.toe, 0.0, t.length, false)?;
            in_range("tank.beach.slope", b.slope, 0.0, 10.0, false)?;
        }
        if let Some(a) = t.absorber {
            in_range("tank.absorber.start", a.start, 0.0, t.length, false)?;
            positive("tank.absorber.length", a.length)?;
            if let Some(rate) = a.rate {
                in_range("tank.absorber.rate", rate, 0.0, 1e4, true)?;
            }
            if (a.start + a.length - t.length).abs() > 1e-9 * t.length.max(1.0) {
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
        if dp >= h / 4.0 {
            return field(
                "resolution.dp",
                format!("must be below water_depth / 4 = {} m (got {dp})", h / 4.0),
            );
        }
        if t.length / dp > 20_000.0 || t.height / dp > 20_000.0 {
            return field(
                "resolution.dp",
                format!(
                    "must be at least max(tank.length, tank.height) / 20000 = {} m (got {dp})",
                    t.length.max(t.height) / 20_000.0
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
        if self.duration > 1e6 {
            return field(
                "duration",
                format!("must be at most 1e6 s (got {})", self.duration),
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
            if rate > 10_000.0 {
                return field(
                    name,
                    format!("must be at most 10000 per second (got {rate})"),
                );
            }
        }
        if let Some(dx) = o.surface_dx {
            positive("output.surface_dx", dx)?;
            if t.length / dx > 100_000.0 {
                return field(
                    "output.surface_dx",
                    format!(
                        "must be at least tank.length / 100000 = {} m (got {dx})",
                        t.length / 100_000.0
                    ),
                );
            }
        }
        positive("output.flush_interval", o.flush_interval)?;
        if o.flush_interval > 3600.0 {
            return field(
                "output.flush_interval",
                format!("must be at most 3600 s (got {})", o.flush_interval),
            );
        }
        self.validate_physics()
    }

    fn validate_physics(&self) -> Result<(), CaseError> {
        let p = &self.physics;
        in_range("physics.h_over_dp", p.h_over_dp, 1.0, 3.0, true)?;
        positive("physics.rho0", p.rho0)?;
        // γ = 1 would make the EOS elastic energy 0/0.
        in_range("physics.gamma", p.gamma, 1.0, 10.0, false)?;
        // Waves, hydrostatics and the preset sound speed all need g > 0.
        in_range("physics.gravity", p.gravity, 0.0, 100.0, false)?;
        positive("physics.sound_speed", p.sound_speed)?;
        in_range("physics.cfl", p.cfl, 0.0, 1.0, false)?;
        in_range(
            "physics.kernel_correction",
            p.kernel_correction,
            0.0,
            1.0,
            true,
        )?;
        match p.viscosity {
            Viscosity::Artificial { alpha, beta, tau } => {
                in_range("physics.viscosity.alpha", alpha, 0.0, 10.0, true)?;
                in_range("physics.viscosity.beta", beta, 0.0, 10.0, true)?;
                positive("physics.viscosity.tau", tau)?;
            }
            Viscosity::Laminar { nu } => in_range("physics.viscosity.nu", nu, 0.0, 1.0, true)?,
        }
        in_range(
            "physics.density_diffusion.delta",
            p.density_diffusion.delta,
            0.0,
            1.0,
            true,
        )?;
        match p.boundary {
            Boundary::Penalty { kp, kd } => {
                positive("physics.boundary.kp", kp)?;
                in_range("physics.boundary.kd", kd, 0.0, 1e9, true)?;
            }
            Boundary::Adami => {}
            Boundary::Mdbc => {
                return field(
                    "physics.boundary.kind",
                    "\"mdbc\" is not implemented yet; use \"adami\" or \"penalty\"",
                )
            }
        }
        Ok(())
    }
}

fn field<T>(name: &str, message: impl Into<String>) -> Result<T, CaseError> {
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

/// The case as written: the physics block holds optional overrides of the scheme's preset.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseInput {
    name: String,
    #[serde(default)]
    description: String,
    tank: Tank,
    #[serde(default)]
    wavemaker: Option<Wavemaker>,
    resolution: Resolution,
    #[serde(default = "default_scheme")]
    scheme: SchemeName,
    #[serde(default)]
    physics: PhysicsOverrides,
    duration: f64,
    #[serde(default)]
    gauges: Vec<GaugeSpec>,
    output: Output,
}

fn default_scheme() -> SchemeName {
    SchemeName::Modern
}

/// `physics` as written: any subset of the keys; unknown keys are an error.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PhysicsOverrides {
    kernel: Option<KernelName>,
    h_over_dp: Option<f64>,
    rho0: Option<f64>,
    gamma: Option<f64>,
    sound_speed: Option<f64>,
    gravity: Option<f64>,
    viscosity: Option<Viscosity>,
    density_diffusion: Option<DensityDiffusion>,
    boundary: Option<Boundary>,
    kernel_correction: Option<f64>,
    integrator: Option<IntegratorName>,
    cfl: Option<f64>,
}

impl CaseInput {
    fn resolve(self) -> Result<Case, CaseError> {
        let mut p = match self.scheme {
            SchemeName::Paper => Physics::paper(),
            SchemeName::Modern => Physics::modern(self.tank.water_depth),
        };
        let o = self.physics;
        macro_rules! take {
            ($($f:ident),*) => { $( if let Some(v) = o.$f { p.$f = v; } )* };
        }
        take!(
            kernel,
            h_over_dp,
            rho0,
            gamma,
            sound_speed,
            gravity,
            viscosity,
            density_diffusion,
            boundary,
            kernel_correction,
            integrator,
            cfl
        );
        // The preset's c0 follows the gravity actually used, unless c0 itself was given.
        if self.scheme == SchemeName::Modern && o.sound_speed.is_none() {
            p.sound_speed = Physics::modern_sound_speed(p.gravity, self.tank.water_depth);
        }
        let mut case = Case {
            name: self.name,
            description: self.description,
            tank: self.tank,
            wavemaker: self.wavemaker,
            resolution: self.resolution,
            scheme: self.scheme,
            physics: p,
            duration: self.duration,
            gauges: self.gauges,
            output: self.output,
        };
        // Write the absorber's default rate out, like every preset value.
        let rate = crate::absorber::default_rate(&case);
        if let Some(a) = case.tank.absorber.as_mut() {
            a.rate.get_or_insert(rate);
        }
        Ok(case)
    }
}

/// What a JSON value is, for messages ("a list", "a string \"x\"").
fn describe(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => format!("boolean `{b}`"),
        Value::Number(n) => format!("number {n}"),
        Value::String(s) if s.chars().count() > 40 => "a string".into(),
        Value::String(s) => format!("string {s:?}"),
        Value::Array(_) => "a list".into(),
        Value::Object(_) => "an object".into(),
    }
}

/// Each kind of a tagged block with the keys it takes.
type TaggedKinds = &'static [(&'static str, &'static [&'static str])];

/// Keys each `kind` of the internally tagged `physics` blocks takes. Serde ignores extra keys
/// on a unit variant (`{"kind": "adami", "kp": 1}`) and loses the field path inside a tagged
/// block, so these blocks are checked here first, with exact paths.
const TAGGED: [(&str, TaggedKinds); 2] = [
    (
        "viscosity",
        &[
            ("artificial", &["alpha", "beta", "tau"]),
            ("laminar", &["nu"]),
        ],
    ),
    (
        "boundary",
        &[("penalty", &["kp", "kd"]), ("adami", &[]), ("mdbc", &[])],
    ),
];

/// The JSON shape serde's derive does not enforce: every block is an object (derive also takes a
/// struct as a list of its values), `gauges` is the only list, and the tagged physics blocks
/// have exactly their kind's keys, all numbers.
fn check_shape(value: &Value) -> Result<(), CaseError> {
    let Value::Object(root) = value else {
        return field(
            "case",
            format!("must be a JSON object (got {})", describe(value)),
        );
    };
    fn no_lists(v: &Value, path: &str) -> Result<(), CaseError> {
        match v {
            Value::Array(_) => field(
                path,
                format!(
                    "invalid type: a list, expected {} (only `gauges` is a list)",
                    "a number, string or object"
                ),
            ),
            Value::Object(m) => {
                for (k, x) in m {
                    no_lists(x, &format!("{path}.{k}"))?;
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
    for (k, v) in root {
        if k == "gauges" {
            if let Value::Array(items) = v {
                for (i, g) in items.iter().enumerate() {
                    let path = format!("gauges[{i}]");
                    if !g.is_object() {
                        return field(
                            &path,
                            format!(
                                "must be an object {{\"name\": ..., \"x\": ...}} (got {})",
                                describe(g)
                            ),
                        );
                    }
                    no_lists(g, &path)?;
                }
            }
        } else {
            no_lists(v, k)?;
        }
    }
    if let Some(Value::Object(physics)) = root.get("physics") {
        for (block, kinds) in TAGGED {
            let Some(Value::Object(m)) = physics.get(block) else {
                continue;
            };
            let Some(Value::String(kind)) = m.get("kind") else {
                continue; // serde names the missing or mistyped `kind`
            };
            let Some((_, keys)) = kinds.iter().find(|(k, _)| k == kind) else {
                continue; // serde lists the known kinds
            };
            let path = format!("physics.{block}");
            for (k, v) in m {
                if k == "kind" {
                    continue;
                }
                if !keys.contains(&k.as_str()) {
                    let expected = if keys.is_empty() {
                        "no other keys".to_string()
                    } else {
                        keys.iter()
                            .map(|k| format!("`{k}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    };
                    return field(
                        &format!("{path}.{k}"),
                        format!("unknown field `{k}` for kind \"{kind}\", expected {expected}"),
                    );
                }
                if !v.is_number() {
                    return field(
                        &format!("{path}.{k}"),
                        format!("invalid type: {}, expected a number", describe(v)),
                    );
                }
            }
            if let Some(k) = keys.iter().find(|k| !m.contains_key(**k)) {
                return field(
                    &format!("{path}.{k}"),
                    format!("is missing (required for kind \"{kind}\")"),
                );
            }
        }
    }
    Ok(())
}

/// Deserialise with the path of the offending field in the error (e.g. `wavemaker.period`).
fn deserialize_case(value: Value) -> Result<CaseInput, CaseError> {
    serde_path_to_error::deserialize::<_, CaseInput>(value).map_err(|e| {
        let mut path = e.path().to_string();
        let mut message = e.inner().to_string();
        // "missing field `period`" at `wavemaker` reads better as `wavemaker.period: is missing`.
        if let Some(name) = message
            .strip_prefix("missing field `")
            .and_then(|m| m.strip_suffix('`'))
        {
            path = if path == "." {
                name.to_string()
            } else {
                format!("{path}.{name}")
            };
            message = "is missing (required)".to_string();
        }
        for (from, to) in [
            ("expected f64", "expected a number"),
            ("expected a string", "expected a string"),
            ("expected struct CaseInput", "expected a case object"),
            ("expected struct ", "expected an object "),
        ] {
            message = message.replace(from, to);
        }
        CaseError::Field(FieldError {
            field: if path == "." { "case".into() } else { path },
            message,
        })
    })
}

/// Split a `--set` key path into its parts: `gauges[1].x` and `gauges.1.x` are the same path.
fn set_path(path: &str) -> Result<Vec<String>, String> {
    let mut keys = Vec::new();
    for part in path.split('.') {
        let (head, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if head.is_empty() && (rest.is_empty() || keys.is_empty()) {
            return Err(format!("the key path '{path}' has an empty part"));
        }
        if !head.is_empty() {
            if head.contains(']') {
                return Err(format!("unmatched ']' in the key path '{path}'"));
            }
            keys.push(head.to_string());
        }
        while !rest.is_empty() {
            let Some(end) = rest.find(']').filter(|_| rest.starts_with('[')) else {
                return Err(format!(
                    "malformed index in the key path '{path}' (expected key[N])"
                ));
            };
            let idx = rest[1..end].trim();
            if idx.is_empty() {
                return Err(format!("empty index [] in the key path '{path}'"));
            }
            keys.push(idx.to_string());
            rest = &rest[end + 1..];
        }
    }
    Ok(keys)
}

/// Before `--set physics.viscosity.alpha=…` (a key inside one of the tagged physics blocks)
/// on a case whose file does not write that block, copy the block from the scheme's preset,
/// so the override changes one setting instead of replacing the block by a partial one.
fn fill_preset_block(case: &mut Value, set: &str) {
    let Some((path, _)) = set.split_once('=') else {
        return;
    };
    let keys: Vec<&str> = path.trim().split('.').collect();
    let ["physics", block, _, ..] = keys.as_slice() else {
        return;
    };
    if !["viscosity", "density_diffusion", "boundary"].contains(block) {
        return;
    }
    let Some(root) = case.as_object_mut() else {
        return;
    };
    let scheme = root
        .get("scheme")
        .and_then(Value::as_str)
        .unwrap_or("modern");
    let depth = root
        .get("tank")
        .and_then(|t| t.get("water_depth"))
        .and_then(Value::as_f64)
        .unwrap_or(0.0);
    let preset = match scheme {
        "paper" => Physics::paper(),
        _ => Physics::modern(depth),
    };
    let Ok(Value::Object(preset)) = serde_json::to_value(preset) else {
        return;
    };
    let physics = root
        .entry("physics")
        .or_insert_with(|| Value::Object(Default::default()));
    if let Some(obj) = physics.as_object_mut() {
        if !obj.contains_key(*block) {
            if let Some(v) = preset.get(*block) {
                obj.insert((*block).to_string(), v.clone());
            }
        }
    }
}

/// Apply one `key.path=value` override to a case's JSON. The value is JSON where it parses as
/// JSON (numbers, true/false, null, objects, quoted strings) and a bare string otherwise.
/// A list element is addressed as `gauges[1].x` or `gauges.1.x`; a missing object on the path
/// is created (`tank.beach.toe=3` on a tank without a beach).
pub fn apply_set(case: &mut Value, set: &str) -> Result<(), CaseError> {
    let bad = |m: String| {
        Err(CaseError::Set {
            expression: set.to_string(),
            message: m,
        })
    };
    let Some((path, raw)) = set.split_once('=') else {
        return bad("expected key.path=value (no '=' found)".into());
    };
    let path = path.trim();
    if path.is_empty() {
        return bad("the key path before '=' is empty".into());
    }
    let keys = match set_path(path) {
        Ok(k) => k,
        Err(m) => return bad(m),
    };
    let raw = raw.trim();
    let parsed: Value =
        serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()));
    let mut node = case;
    for (i, key) in keys.iter().enumerate() {
        let last = i + 1 == keys.len();
        let here = if i == 0 {
            "the case".to_string()
        } else {
            format!("'{}'", keys[..i].join("."))
        };
        if node.is_null() && i > 0 {
            *node = Value::Object(Default::default());
        }
        node = match node {
            Value::Object(map) => {
                if last {
                    map.insert(key.clone(), parsed);
                    return Ok(());
                }
                map.entry(key.clone())
                    .or_insert_with(|| Value::Object(Default::default()))
            }
            Value::Array(items) => {
                let Ok(idx) = key.parse::<usize>() else {
                    return bad(format!(
                        "{here} is a list: '{key}' must be an index 0..{}",
                        items.len()
                    ));
                };
                let len = items.len();
                let Some(item) = items.get_mut(idx) else {
                    return bad(format!(
                        "index {idx} is past the end of {here} ({len} items)"
                    ));
                };
                if last {
                    *item = parsed;
                    return Ok(());
                }
                item
            }
            other => {
                return bad(format!(
                    "{here} is {}, not an object or list, so '{key}' cannot index it",
                    describe(other)
                ))
            }
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn quickstart() -> Value {
        serde_json::from_str(include_str!("../cases/quickstart.json")).unwrap()
    }

    /// The field the edited quickstart is refused for, and the whole message.
    fn refused(edit: impl FnOnce(&mut Value)) -> (String, String) {
        let mut v = quickstart();
        edit(&mut v);
        let e = Case::from_value(v).expect_err("the edit must be refused");
        (e.field().unwrap_or("").to_string(), e.to_string())
    }

    #[test]
    fn quickstart_resolves() {
        let case = Case::from_value(quickstart()).unwrap();
        assert_eq!(case.scheme, SchemeName::Modern);
        assert_eq!(case.physics.boundary, Boundary::Adami);
    }

    #[test]
    fn serde_paths_name_nested_fields() {
        let (f, m) = refused(|c| c["tank"]["beach"]["slope"] = json!("steep"));
        assert_eq!(f, "tank.beach.slope");
        assert!(m.starts_with("tank.beach.slope: invalid type"), "{m}");
        assert!(m.contains("expected a number"), "{m}");
        let (f, _) = refused(|c| c["gauges"][1]["x"] = json!(null));
        assert_eq!(f, "gauges[1].x");
        let (f, m) = refused(|c| c["tank"]["beach"]["foot"] = json!(1));
        assert_eq!(f, "tank.beach.foot");
        assert!(m.contains("unknown field `foot`"), "{m}");
        let (f, _) = refused(|c| c["physics"]["kernel"] = json!("gauss"));
        assert_eq!(f, "physics.kernel");
        let (f, m) = refused(|c| c["physics"]["kernel_correction"] = json!(1.5));
        assert_eq!(f, "physics.kernel_correction");
        assert!(m.contains("[0, 1]"), "{m}");
        let (f, _) = refused(|c| c["scheme"] = json!(1));
        assert_eq!(f, "scheme");
    }

    #[test]
    fn missing_fields_are_named_with_their_parent() {
        let (f, m) = refused(|c| {
            c["wavemaker"].as_object_mut().unwrap().remove("period");
        });
        assert_eq!(f, "wavemaker.period");
        assert_eq!(m, "wavemaker.period: is missing (required)");
        let (f, _) = refused(|c| {
            c.as_object_mut().unwrap().remove("output");
        });
        assert_eq!(f, "output");
    }

    #[test]
    fn tagged_physics_blocks_have_exact_paths() {
        let (f, _) = refused(|c| {
            c["physics"]["viscosity"] =
                json!({"kind": "artificial", "alpha": "x", "beta": 0, "tau": 0.001})
        });
        assert_eq!(f, "physics.viscosity.alpha");
        let (f, _) = refused(|c| c["physics"]["boundary"] = json!({"kind": "adami", "kp": 1}));
        assert_eq!(f, "physics.boundary.kp");
        let (f, _) = refused(|c| c["physics"]["boundary"] = json!({"kind": "penalty", "kp": 1}));
        assert_eq!(f, "physics.boundary.kd");
        let (f, _) = refused(|c| c["physics"]["viscosity"] = json!({"kind": "magic"}));
        assert_eq!(f, "physics.viscosity.kind");
        // A complete tagged block is accepted.
        let mut v = quickstart();
        v["physics"]["boundary"] = json!({"kind": "penalty", "kp": 2e6, "kd": 100});
        let case = Case::from_value(v).unwrap();
        assert_eq!(
            case.physics.boundary,
            Boundary::Penalty { kp: 2e6, kd: 100.0 }
        );
    }

    #[test]
    fn lists_only_where_the_case_has_one() {
        let (f, _) = refused(|c| c["tank"] = json!([5.0, 0.4, 0.2]));
        assert_eq!(f, "tank");
        let (f, _) = refused(|c| c["gauges"][2] = json!(["W3", 1.0]));
        assert_eq!(f, "gauges[2]");
        let (f, _) = refused(|c| c["tank"]["beach"] = json!([4.0, 0.3]));
        assert_eq!(f, "tank.beach");
        let e = Case::from_value(json!([])).unwrap_err();
        assert_eq!(e.field(), Some("case"));
    }

    #[test]
    fn validation_names_field_and_range() {
        for (edit, field, hint) in [
            (
                json!({"gauges": [{"name": "W1", "x": 4.8}]}),
                "gauges[0].x",
                "dry beach",
            ),
            (
                json!({"gauges": [{"name": "W1", "x": 9.0}]}),
                "gauges[0].x",
                "0 < x < 5",
            ),
            (
                json!({"wavemaker": {"kind": "flap", "amplitude": 0.2, "period": 1.0}}),
                "wavemaker.amplitude",
                "below water_depth",
            ),
            (
                json!({"resolution": {"dp": 0.05}}),
                "resolution.dp",
                "water_depth / 4",
            ),
            (json!({"duration": -1.0}), "duration", "positive"),
            (
                json!({"tank": {"length": 5.0, "height": 0.4, "water_depth": 0.2,
                                "absorber": {"start": 4.0, "length": 0.5}}}),
                "tank.absorber.length",
                "end wall",
            ),
            (
                json!({"tank": {"length": 5.0, "height": 0.4, "water_depth": 0.2,
                                "beach": {"toe": 6.0, "slope": 0.3}}}),
                "tank.beach.toe",
                "(0, 5)",
            ),
            (
                json!({"tank": {"length": 5.0, "height": 0.4, "water_depth": 0.2,
                                "water_length": 5.5}}),
                "tank.water_length",
                "(0, tank.length = 5]",
            ),
            (
                json!({"physics": {"h_over_dp": 4.0}}),
                "physics.h_over_dp",
                "[1, 3]",
            ),
            (json!({"physics": {"cfl": 1.0}}), "physics.cfl", "(0, 1)"),
            (
                json!({"output": {"gauge_rate": -1.0, "surface_rate": 1.0,
                                  "snapshot_rate": 1.0, "energy_rate": 1.0}}),
                "output.gauge_rate",
                "positive",
            ),
        ] {
            let (f, m) = refused(|c| {
                for (k, v) in edit.as_object().unwrap() {
                    c[k] = v.clone();
                }
            });
            assert_eq!(f, field, "{m}");
            assert!(m.starts_with(&format!("{field}: must")), "{m}");
            assert!(m.contains(hint), "{m} lacks {hint}");
            assert!(m.contains("(got "), "{m} lacks the value it got");
        }
    }

    #[test]
    fn water_length_may_fill_the_tank() {
        let mut v = quickstart();
        v["tank"]["water_length"] = json!(5.0);
        Case::from_value(v).unwrap();
    }

    #[test]
    fn malformed_json_has_line_and_column() {
        let e = Case::from_json_str("{\n  \"name\": \"x\",\n  oops\n}").unwrap_err();
        match &e {
            CaseError::Json { line, column, .. } => assert_eq!((*line, *column), (3, 3)),
            other => panic!("{other:?}"),
        }
        let m = e.to_string();
        assert!(m.starts_with("malformed JSON at line 3, column 3: "), "{m}");
        assert!(
            !m.contains("at line 3 column 3"),
            "the position is stated once: {m}"
        );
    }

    #[test]
    fn set_paths() {
        let mut v = quickstart();
        apply_set(&mut v, "gauges[1].x=0.8").unwrap();
        apply_set(&mut v, "gauges.2.x=0.9").unwrap();
        apply_set(&mut v, "tank.absorber.start=4.5").unwrap();
        apply_set(&mut v, "tank.absorber.length=0.5").unwrap();
        apply_set(&mut v, "scheme=paper").unwrap();
        apply_set(&mut v, "description=\"a b\"").unwrap();
        let case = Case::from_value(v).unwrap();
        assert_eq!(case.gauges[1].x, 0.8);
        assert_eq!(case.gauges[2].x, 0.9);
        // The resolved case writes the absorber's default rate out.
        assert_eq!(
            case.tank.absorber,
            Some(Absorber {
                start: 4.5,
                length: 0.5,
                rate: Some(crate::absorber::default_rate(&case)),
            })
        );
        assert_eq!(case.scheme, SchemeName::Paper);
        assert_eq!(case.description, "a b");
    }

    #[test]
    fn set_inside_a_preset_block_keeps_the_rest_of_it() {
        let case = Case::from_json_with_sets(
            &quickstart().to_string(),
            &["physics.viscosity.alpha=0.05".into()],
        )
        .unwrap();
        assert_eq!(
            case.physics.viscosity,
            Viscosity::Artificial {
                alpha: 0.05,
                beta: 0.0,
                tau: 0.001
            }
        );
    }

    #[test]
    fn bad_set_expressions() {
        for (set, hint) in [
            ("duration", "no '='"),
            ("=3", "empty"),
            (" =3", "empty"),
            ("tank..length=1", "empty part"),
            ("tank.=1", "empty part"),
            ("[0]=1", "empty part"),
            ("gauges[]=1", "empty index"),
            ("gauges[1=1", "malformed index"),
            ("gauges[1]x=1", "malformed index"),
            ("gauges.x=1", "'gauges' is a list"),
            (
                "gauges[3].x=1",
                "index 3 is past the end of 'gauges' (3 items)",
            ),
            ("duration[0]=1", "'duration' is number"),
            ("tank.length.x=1", "'tank.length' is number"),
            ("name.first=1", "'name' is string"),
        ] {
            let mut v = quickstart();
            let before = v.clone();
            let e = apply_set(&mut v, set).unwrap_err();
            let m = e.to_string();
            assert!(m.starts_with(&format!("--set {set}: ")), "{m}");
            assert!(m.contains(hint), "{set}: {m} lacks {hint}");
            assert_eq!(v, before, "a refused --set leaves the case alone");
            let path = set.split_once('=').map(|(p, _)| p.trim()).unwrap_or("");
            assert_eq!(e.field(), Some(path).filter(|p| !p.is_empty()), "{set}");
        }
    }

    #[test]
    fn resolved_case_round_trips() {
        for scheme in ["paper", "modern"] {
            let case = Case::from_json_with_sets(
                include_str!("../cases/quickstart.json"),
                &[format!("scheme={scheme}")],
            )
            .unwrap();
            let again = Case::from_json_str(&case.to_json_pretty()).unwrap();
            assert_eq!(case, again);
        }
    }
}
