//! The MCAP contract of DESIGN.md §3 in one place: topic names, schema names, and the message
//! structs that both the solver's writer and `wavetank-analyze` use, so that a schema, the
//! writer and the reader cannot drift apart. Every struct has its JSON Schema in `schemas/`,
//! embedded here with `include_str!`; a test validates every emitted message against it.
//! The `wavetank.*` schemas are generated from these structs (schemars: the doc comments, with
//! their units, become the descriptions) by `tests/schemas.rs`, which fails when a struct and
//! its file differ (`WAVETANK_BLESS=1 cargo test --test schemas` rewrites them); the
//! `foxglove.*` schemas are Foxglove's official copies, which that test checks the structs
//! against field by field.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Value of the `format_version` key of the `run` metadata record.
pub const FORMAT_VERSION: &str = "1";

pub const TOPIC_SURFACE: &str = "/surface";
pub const TOPIC_FLAP: &str = "/flap";
pub const TOPIC_ENERGY: &str = "/energy";
pub const TOPIC_SOLVER: &str = "/solver";
pub const TOPIC_PARTICLES: &str = "/particles";
pub const TOPIC_EVENTS: &str = "/events";
pub const TOPIC_CHECKPOINT: &str = "/checkpoint";
/// Prefix of the per-gauge topics `/gauges/<name>`.
pub const TOPIC_GAUGE_PREFIX: &str = "/gauges/";

/// Name of the metadata record holding the fully resolved case (key `json`).
pub const METADATA_CASE: &str = "case";
/// Name of the metadata record describing the run (status, version, ...).
pub const METADATA_RUN: &str = "run";

/// The topic of the gauge called `name`.
pub fn gauge_topic(name: &str) -> String {
    format!("{TOPIC_GAUGE_PREFIX}{name}")
}

/// A message type of the log: its schema name and JSON Schema text.
pub trait Schema {
    const NAME: &'static str;
    /// The schema's file in `schemas/`.
    const FILE: &'static str;
    const JSON_SCHEMA: &'static str;
}

macro_rules! schema {
    ($ty:ty, $name:literal, $file:literal) => {
        impl Schema for $ty {
            const NAME: &'static str = $name;
            const FILE: &'static str = $file;
            const JSON_SCHEMA: &'static str = include_str!(concat!("../../schemas/", $file));
        }
    };
}

/// The message schemas' rule: every field is required and no other is allowed. schemars leaves
/// `Option` fields out of `required` (serde would take them missing), but the writer always
/// writes every field, `null` where a value cannot be measured, so a missing one is an error.
fn strict(schema: &mut schemars::Schema) {
    let names: Vec<serde_json::Value> = schema
        .get("properties")
        .and_then(serde_json::Value::as_object)
        .map(|p| p.keys().map(|k| k.as_str().into()).collect())
        .unwrap_or_default();
    schema.insert("required".into(), names.into());
    schema.insert("additionalProperties".into(), false.into());
}

/// Free-surface elevation at one wave gauge (`/gauges/<name>`; the channel metadata `x` is the
/// gauge position).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "wavetank.Gauge", transform = strict)]
pub struct Gauge {
    /// Simulation time, s.
    pub t: f64,
    /// Elevation of the free surface above still water, m; null where the gauge is dry.
    pub eta: Option<f64>,
}
schema!(Gauge, "wavetank.Gauge", "gauge.schema.json");

/// Free-surface profile on a uniform x grid (`/surface`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "wavetank.Surface", transform = strict)]
pub struct Surface {
    /// Simulation time, s.
    pub t: f64,
    /// x of the first grid point, m.
    pub x0: f64,
    /// Grid spacing, m (positive).
    #[schemars(extend("exclusiveMinimum" = 0))]
    pub dx: f64,
    /// Elevation above still water at x0 + i·dx, m; null where dry or under the flap.
    pub eta: Vec<Option<f64>>,
}
schema!(Surface, "wavetank.Surface", "surface.schema.json");

/// Flap wavemaker state (Eq. 7) and the load the water puts on it (`/flap`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "wavetank.Flap", transform = strict)]
pub struct Flap {
    /// Simulation time, s.
    pub t: f64,
    /// Rotation about the hinge, rad, positive when the top leans toward +x.
    pub angle: f64,
    /// Horizontal displacement at the still-water level, m (Eq. 7).
    pub displacement: f64,
    /// dθ/dt, rad/s.
    pub angular_velocity: f64,
    /// Moment of the water on the flap about the hinge, N·m per m width, + in the +angle sense.
    pub moment: f64,
    /// Power the flap puts into the water, W per m width: −moment·angular_velocity.
    pub power: f64,
}
schema!(Flap, "wavetank.Flap", "flap.schema.json");

/// Energy budget per m width (`/energy`); `flap_work − (total − total(0))` is the energy
/// dissipated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "wavetank.Energy", transform = strict)]
pub struct Energy {
    /// Simulation time, s.
    pub t: f64,
    /// Kinetic energy of the fluid, J per m width.
    pub kinetic: f64,
    /// Gravitational potential energy relative to t = 0, J per m width.
    pub potential: f64,
    /// Elastic energy stored by the equation of state, J per m width.
    pub internal: f64,
    /// Energy stored in the boundary (penalty springs), J per m width; 0 if the boundary
    /// stores none.
    pub wall: f64,
    /// ∫ power dt since t = 0: work the flap has done on the water, J per m width.
    pub flap_work: f64,
    /// kinetic + potential + internal + wall, J per m width.
    pub total: f64,
    /// Fluid mass, kg per m width.
    pub mass: f64,
}
schema!(Energy, "wavetank.Energy", "energy.schema.json");

/// Time-step and stability state of the SPH solver (`/solver`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "wavetank.Solver", transform = strict)]
pub struct Solver {
    /// Simulation time, s.
    pub t: f64,
    /// Number of time steps taken so far.
    pub step: u64,
    /// The current time step, s.
    pub dt: f64,
    /// Largest fluid particle speed, m/s.
    pub max_speed: f64,
    /// Largest density over the reference density ρ0 (dimensionless).
    pub max_density_ratio: f64,
    /// Number of fluid particles.
    pub particles: u64,
}
schema!(Solver, "wavetank.Solver", "solver.schema.json");

/// Foxglove time stamp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    pub sec: u32,
    pub nsec: u32,
}

impl Time {
    /// The time stamp of `t` seconds, rounded to the nanosecond.
    pub fn from_seconds(t: f64) -> Self {
        Self::from_nanos(seconds_to_nanos(t))
    }

    pub fn from_nanos(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000) as u32,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// Simulation time in seconds as MCAP `log_time` nanoseconds.
pub fn seconds_to_nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub position: Vector3,
    pub orientation: Quaternion,
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        position: Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        },
    };
}

/// foxglove.NumericType values used by the particle cloud.
pub mod numeric_type {
    pub const UINT8: u8 = 1;
    pub const UINT32: u8 = 5;
    pub const FLOAT32: u8 = 7;
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PackedElementField {
    pub name: String,
    pub offset: u32,
    /// A foxglove.NumericType.
    #[serde(rename = "type")]
    pub numeric_type: u8,
}

/// `foxglove.PointCloud` with every field its schema requires (`/particles`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointCloud {
    pub timestamp: Time,
    pub frame_id: String,
    pub pose: Pose,
    pub point_stride: u32,
    pub fields: Vec<PackedElementField>,
    /// Packed little-endian points, base64.
    pub data: String,
}
schema!(PointCloud, "foxglove.PointCloud", "point_cloud.schema.json");

/// foxglove.LogLevel values.
pub mod log_level {
    pub const WARNING: u8 = 3;
    pub const ERROR: u8 = 4;
}

/// `foxglove.Log` (`/events`): warnings and errors raised during a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Log {
    pub timestamp: Time,
    pub level: u8,
    pub message: String,
    pub name: String,
    pub file: String,
    pub line: u32,
}
schema!(Log, "foxglove.Log", "log.schema.json");

/// The sampling clocks at a checkpoint: the index k of the next sample each one takes (due at
/// k / rate; the checkpoint clock's rate is 1 / `output.checkpoint_interval`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[schemars(inline, transform = strict)]
pub struct CheckpointClocks {
    pub gauges: u64,
    pub surface: u64,
    pub energy: u64,
    pub snapshot: u64,
    pub checkpoint: u64,
}

/// The simulation time, s, each sampled group was last written at (null: not yet), so the
/// samples a stop writes are not written twice.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(inline, transform = strict)]
pub struct CheckpointLastSampled {
    pub gauges: Option<f64>,
    pub surface: Option<f64>,
    pub energy: Option<f64>,
    pub snapshot: Option<f64>,
}

/// The full solver state at a simulated time (`/checkpoint`), from which `wavetank resume`
/// continues exactly. Numbers are JSON numbers written in their shortest exact form (they read
/// back to the same bits); the per-particle arrays are base64 of little-endian arrays in the
/// particles' current memory order (`id` maps it to the ids of `/particles`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[schemars(title = "wavetank.Checkpoint", transform = strict)]
pub struct Checkpoint {
    /// Simulation time, s.
    pub t: f64,
    /// Steps taken.
    pub step: u64,
    /// The last time step taken, s.
    pub dt: f64,
    /// Rate evaluations so far.
    pub evaluations: u64,
    /// ∫ power dt so far, J per m (`/energy.flap_work`).
    pub flap_work: f64,
    /// Flap power at the last evaluation, W per m.
    pub last_power: f64,
    /// The first stable time step, s (the instability check's reference; null before the
    /// first step).
    pub first_dt: Option<f64>,
    /// Σ m g y at t = 0, J per m: the reference of `/energy.potential`.
    pub potential0: f64,
    /// The index of the next sample of each sampling clock.
    pub clocks: CheckpointClocks,
    /// When each sampled group was last written, s.
    pub last_sampled: CheckpointLastSampled,
    /// Fluid particles n.
    pub particles: u64,
    /// float64[n] little-endian, base64: x position, m, in the particles' memory order.
    #[schemars(extend("contentEncoding" = "base64"))]
    pub x: String,
    /// float64[n] little-endian, base64: y position, m.
    #[schemars(extend("contentEncoding" = "base64"))]
    pub y: String,
    /// float64[n] little-endian, base64: x velocity, m/s.
    #[schemars(extend("contentEncoding" = "base64"))]
    pub vx: String,
    /// float64[n] little-endian, base64: y velocity, m/s.
    #[schemars(extend("contentEncoding" = "base64"))]
    pub vy: String,
    /// float64[n] little-endian, base64: density, kg/m³.
    #[schemars(extend("contentEncoding" = "base64"))]
    pub rho: String,
    /// float64[n] little-endian, base64: mass, kg per m.
    #[schemars(extend("contentEncoding" = "base64"))]
    pub mass: String,
    /// uint32[n] little-endian, base64: each particle's id, as in `/particles`.
    #[schemars(extend("contentEncoding" = "base64"))]
    pub id: String,
    /// float64[n] little-endian, base64: x acceleration at this state, m/s².
    #[schemars(extend("contentEncoding" = "base64"))]
    pub ax: String,
    /// float64[n] little-endian, base64: y acceleration at this state, m/s².
    #[schemars(extend("contentEncoding" = "base64"))]
    pub ay: String,
    /// float64[n] little-endian, base64: density rate at this state, kg/(m³ s).
    #[schemars(extend("contentEncoding" = "base64"))]
    pub drho: String,
    /// float64[3n] little-endian, base64 (B_xx, B_xy, B_yy per particle): the kernel gradient
    /// correction handed on to the next evaluation; empty without `physics.kernel_correction`.
    #[schemars(extend("contentEncoding" = "base64"))]
    pub correction: String,
    /// float64[3n] little-endian, base64 (A_xx, A_xy, A_yy per particle): the kernel moment
    /// matrix over fluid and walls that the consistent pressure gradients read in the next
    /// evaluation; empty with `physics.pressure_gradient = symmetric` and no shifting. (Absent
    /// from checkpoints written before 22 Dec 2026, which such runs cannot continue exactly.)
    #[serde(default)]
    #[schemars(extend("contentEncoding" = "base64"))]
    pub support: String,
    /// uint8[n], base64: 1 where the particle's fluid neighbours alone fill its kernel (the
    /// consistent gradients' interior test), 0 elsewhere; empty where `support` is.
    #[serde(default)]
    #[schemars(extend("contentEncoding" = "base64"))]
    pub support_interior: String,
    /// float64[2n] little-endian, base64 (x, y per particle): the remainder R_i of the last
    /// evaluation, whose kernel average the `pair_averaged_filtered` gradient subtracts; empty
    /// for the other gradients.
    #[serde(default)]
    #[schemars(extend("contentEncoding" = "base64"))]
    pub remainder: String,
    /// float64[2n] little-endian, base64 (x, y per particle): the kernel average ⟨v⟩_i of the
    /// velocity at the last evaluation, whose particle-scale remainder v − ⟨v⟩ the filtered
    /// laminar viscosity acts on; empty without it. (Absent from checkpoints written before the
    /// filtered viscosity, 22 Dec 2026.)
    #[serde(default)]
    #[schemars(extend("contentEncoding" = "base64"))]
    pub velocity_average: String,
}
schema!(Checkpoint, "wavetank.Checkpoint", "checkpoint.schema.json");

/// The particle cloud's packed layout, kept under its historical path.
pub use super::point_cloud as particle_layout;
