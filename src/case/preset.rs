//! The scheme presets: the physics each [`SchemeName`] stands for. [`Physics::preset`] is the
//! one place that maps a scheme to its physics; resolving a case and filling a block for
//! `--set` both call it.

use super::types::{
    Boundary, DensityDiffusion, DensityDiffusionKind, IntegratorName, KernelName, Physics,
    PressureGradient, SchemeName, Viscosity,
};
use crate::theory::STANDARD_GRAVITY;

impl Physics {
    /// Every physics value of `scheme` for a tank of still-water depth `water_depth` (m), before
    /// the case file's `physics` overrides. The modern and consistent presets depend on the
    /// depth, through their sound speed (and the consistent one's viscosity).
    pub fn preset(scheme: SchemeName, water_depth: f64) -> Physics {
        match scheme {
            SchemeName::Paper => paper(),
            SchemeName::Modern => modern(water_depth),
            SchemeName::Consistent => consistent(water_depth),
        }
    }

    /// The modern and consistent presets' c0 = 10 √(g h), to three digits: ten times the shallow-water wave
    /// speed keeps density variations near 1 % for waves.
    pub fn modern_sound_speed(gravity: f64, water_depth: f64) -> f64 {
        round_sig(10.0 * (gravity * water_depth.max(0.0)).sqrt(), 3)
    }

    /// The consistent preset's kinematic viscosity, m²/s: ν = √(g h³) / 280, to three digits
    /// (1e-3 at h = 0.2 m, where it was chosen), for the filtered laminar viscosity, which acts
    /// on the velocity's particle-scale part only. A fixed Reynolds number √(g h³)/ν keeps the
    /// damping the same in every tank of the same kh and h/dp (Froude similarity), as
    /// `modern`'s artificial viscosity, α h' c0 / 8 with c0 ∝ √(g h), does. On the whole
    /// velocity, 1e-4 was the least that kept the tank at rest calm, and it cost the waves
    /// Lamb's 2 ν k² / c_g (2.25 %/λ at kh 2.0); filtered, ten times that keeps the tank at rest
    /// calmer and costs the waves less (docs/validation-notes.md, 22 Dec 2026, fifth session).
    pub fn consistent_viscosity(gravity: f64, water_depth: f64) -> f64 {
        round_sig(
            (gravity * water_depth.max(0.0).powi(3)).sqrt() / CONSISTENT_REYNOLDS,
            3,
        )
    }
}

/// The seed paper's scheme. The paper leaves h'/dp and the integrator unstated; we take
/// h'/dp = 1.3 (a common choice for the cubic spline) and kick-drift-kick leapfrog.
fn paper() -> Physics {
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
        shifting: 0.0,
        pressure_gradient: PressureGradient::Symmetric,
        correction_near_walls: false,
        integrator: IntegratorName::Leapfrog,
        cfl: 0.2,
    }
}

/// The accurate default. `sound_speed` follows the depth: 10 √(g h).
fn modern(water_depth: f64) -> Physics {
    let gravity = STANDARD_GRAVITY;
    Physics {
        kernel: KernelName::WendlandC2,
        h_over_dp: 1.5,
        rho0: 1000.0,
        gamma: 7.0,
        sound_speed: Physics::modern_sound_speed(gravity, water_depth),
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
        shifting: 0.0,
        pressure_gradient: PressureGradient::Symmetric,
        correction_near_walls: false,
        integrator: IntegratorName::Leapfrog,
        cfl: 0.2,
    }
}

/// `modern` with the filtered pair-averaged pressure gradient (the full correction, in the
/// continuity equation as well, with the particle-scale part of Eq. (12)'s remainder as its
/// ordering term; see [`crate::physics::momentum::PressureForm::PairAveragedFiltered`]) and the
/// filtered laminar viscosity in place of the artificial one (see
/// [`crate::physics::viscosity::LaminarViscosity`]). Issue 13, measured 22 Dec
/// (docs/validation-notes.md): at the suite resolution it loses 1.19, 1.05 and 1.20 % of the
/// height per wavelength at kh 1.0, 1.5 and 2.0 against `modern`'s 3.37, 4.32 and 5.97 and the
/// plain viscosity's 1.35, 1.82 and 2.87, and the tank at rest and the dam break meet their
/// targets. Without particle shifting: beside the full correction every shifting variant
/// screened diverged. With the correction next to the walls (24 Dec, the second row of fluid off
/// a wall corrected too): the long tank at kh 1.0 loses 0.92 % a wavelength against 1.16 %
/// without it, 4.6 % over its first five wavelengths against 5.8.
fn consistent(water_depth: f64) -> Physics {
    Physics {
        pressure_gradient: PressureGradient::PairAveragedFiltered,
        viscosity: Viscosity::Laminar {
            nu: Physics::consistent_viscosity(STANDARD_GRAVITY, water_depth),
            filtered: true,
        },
        correction_near_walls: true,
        ..modern(water_depth)
    }
}

/// The depth Reynolds number √(g h³)/ν of the consistent preset's viscosity.
const CONSISTENT_REYNOLDS: f64 = 280.0;

/// Round to `digits` significant digits, so a derived preset value reads well in the log.
fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}
