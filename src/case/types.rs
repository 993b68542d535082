//! The case file's types: what a resolved case holds, as serde reads and writes it. Every
//! struct refuses unknown keys, so a misspelt key is an error instead of a silent default.
//!
//! The written form, where `physics` may leave out any preset value, is `parse::CaseInput`.

use serde::{Deserialize, Serialize};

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

/// The scheme whose preset fills every `physics` value the case file leaves out
/// ([`Physics::preset`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SchemeName {
    /// The seed paper's scheme, reproduced as written.
    Paper,
    /// The accurate default: a case file without `scheme` runs it.
    #[default]
    Modern,
    /// `modern` with the pair-averaged consistent pressure gradient.
    Consistent,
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
    /// Simulated seconds between `/checkpoint` messages (the full solver state, for
    /// `wavetank resume`); absent: no checkpoint, not even at a stop by signal or instability.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_interval: Option<f64>,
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
    /// Morris et al. (1997) laminar viscosity with kinematic viscosity `nu`, m²/s; with
    /// `filtered` it acts only on the velocity less its kernel average, the particle-scale part
    /// (see [`crate::physics::viscosity::LaminarViscosity`]).
    Laminar {
        nu: f64,
        #[serde(default)]
        filtered: bool,
    },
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

/// The pressure gradient of the momentum equation (see `physics::momentum::PressureForm`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureGradient {
    /// Eq. (12) (with `kernel_correction`'s B_i when that is above 0).
    #[default]
    Symmetric,
    /// Eq. (12) with inv((A_i + A_j)/2) between interior particles.
    PairAveraged,
    /// The pair-averaged correction in full, in the continuity equation as well, with the
    /// high-passed remainder of Eq. (12) as its ordering term.
    PairAveragedFiltered,
    /// A_i⁻¹ Σ V_j (p_j − p_i) ∇W / ρ_i for interior particles, Eq. (12) elsewhere.
    Difference,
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
    /// Lok 1999), B = I + s (A⁻¹ − I); 0 is off. It applies to the `symmetric` pressure
    /// gradient only (the other forms carry their own correction). Absent in logs written
    /// before it existed: read as 0.
    #[serde(default)]
    pub kernel_correction: f64,
    /// Strength C ≥ 0 of the δ⁺-SPH particle shifting (1 is Sun et al. 2017's); 0 is off.
    /// Absent in logs written before it existed: read as 0.
    #[serde(default)]
    pub shifting: f64,
    /// The form of the pressure gradient. Absent in logs written before it existed: read as
    /// `symmetric`.
    #[serde(default)]
    pub pressure_gradient: PressureGradient,
    /// The consistent pressure gradients (every form but `symmetric`) correct the second row
    /// of fluid off a wall too, where fluid and walls together fill the kernel
    /// (`physics::momentum::is_interior`); false leaves both rows next to a wall with Eq. (12).
    /// Absent in logs written before it existed: read as false.
    #[serde(default)]
    pub correction_near_walls: bool,
    pub integrator: IntegratorName,
    /// Courant number of the acoustic limit dt ≤ cfl · h' / (c0 + max|v|).
    pub cfl: f64,
}

impl Physics {
    /// Smoothing length h' for spacing `dp`.
    pub fn smoothing_length(&self, dp: f64) -> f64 {
        self.h_over_dp * dp
    }
}

impl Case {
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
        crate::theory::reflection_x(
            self.tank.length,
            self.tank.beach.map(|b| b.toe),
            self.tank.absorber.map(|a| a.start),
        )
    }

    /// Bed elevation at x (0, or the beach above its toe).
    pub fn bed_height(&self, x: f64) -> f64 {
        match self.tank.beach {
            Some(b) if x > b.toe => (x - b.toe) * b.slope,
            _ => 0.0,
        }
    }
}
