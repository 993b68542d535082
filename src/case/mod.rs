//! The case file of DESIGN.md §2: what the user writes, how it is checked, and how a scheme
//! preset and the `physics` overrides resolve into one [`Case`] whose every value is written out.
//!
//! The resolved case is what the solver runs and what the log stores under the `case` metadata
//! record, so a log alone is enough to re-run or re-analyse a run. Parsing a resolved case again
//! gives the same case (the physics block then overrides every preset value with itself).
//!
//! - `types`: the serde types of a resolved case ([`Case`], [`Tank`], [`Physics`], …);
//! - `preset`: [`Physics::preset`], the physics of each [`SchemeName`];
//! - `parse`: text or JSON → [`Case`]: shape checks, field paths of errors, resolution;
//! - `validate`: [`Case::validate`] and the limits it checks against;
//! - `set`: [`apply_set`], the `--set key.path=value` overrides.

mod parse;
mod preset;
mod set;
mod types;
mod validate;

#[cfg(test)]
mod tests;

pub use set::{apply_set, set_field};
pub use types::{
    Absorber, Beach, Boundary, Case, DensityDiffusion, DensityDiffusionKind, GaugeSpec,
    IntegratorName, KernelName, Output, Physics, PressureGradient, Resolution, SchemeName, Tank,
    Viscosity, Wavemaker, WavemakerKind,
};
