//! What `report` produces: the JSON report (every key is documented in README.md; a value that
//! cannot be measured is `null` with a `reason` beside it) and, for the figures, the series and
//! fits the report's numbers came from.

use serde::Serialize;
use wavetank::messages::Energy;
use wavetank::theory::{self, WaveTheory};

use crate::dam_break::DamBreakOut;
use crate::fit::HarmonicFit;

#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub file: String,
    pub format_version: Option<String>,
    pub case: Option<String>,
    pub status: Option<String>,
    /// Description of the cut when the log is truncated, else null.
    pub truncated: Option<String>,
    pub warnings: Vec<String>,
    pub theory: TheoryOut,
    pub gauges: Vec<GaugeOut>,
    pub wavelength: WavelengthOut,
    pub eq17: Eq17Out,
    pub reflection: ReflectionOut,
    pub decay: DecayOut,
    pub energy: EnergyOut,
    /// The surge front against Martin & Moyce; null unless the case is a dam break.
    pub dam_break: Option<DamBreakOut>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct TheoryOut {
    pub period: Option<f64>,
    pub sigma: Option<f64>,
    pub depth: Option<f64>,
    pub k: Option<f64>,
    pub kh: Option<f64>,
    pub wavelength: Option<f64>,
    pub wavelength_shallow: Option<f64>,
    pub celerity: Option<f64>,
    pub group_velocity: Option<f64>,
    pub stroke: Option<f64>,
    pub height: Option<f64>,
    pub height_over_stroke: Option<f64>,
    pub height_shallow: Option<f64>,
    pub ursell: Option<f64>,
    pub x_reflect: Option<f64>,
    /// Where the particles filled another depth than the case's (a depth that is not a whole
    /// number of dp): that depth, and Eq. (15) there with the flap's stroke at that level.
    /// The errors are against the case's depth, as everywhere; these say how much of an error
    /// is the lattice's.
    pub filled_depth: Option<f64>,
    pub height_filled: Option<f64>,
    pub reason: Option<String>,
}

impl TheoryOut {
    /// The theory's numbers, or the depth and reflection point alone with why there is no
    /// theory.
    pub(crate) fn new(
        theory: &Result<WaveTheory, String>,
        depth: Option<f64>,
        filled_depth: Option<f64>,
        x_reflect: Option<f64>,
    ) -> Self {
        match theory {
            Ok(th) => TheoryOut {
                period: Some(th.period),
                sigma: Some(th.sigma),
                depth: Some(th.depth),
                k: Some(th.k),
                kh: Some(th.kh),
                wavelength: Some(th.wavelength),
                wavelength_shallow: Some(th.wavelength_shallow),
                celerity: Some(th.celerity),
                group_velocity: Some(th.group_velocity),
                stroke: Some(th.stroke),
                height: Some(th.height),
                height_over_stroke: Some(theory::flap_height_over_stroke(th.kh)),
                height_shallow: Some(th.height_shallow),
                ursell: Some(th.ursell),
                x_reflect,
                filled_depth,
                height_filled: filled_depth.map(|d| th.at_depth(d).height),
                reason: None,
            },
            Err(e) => TheoryOut {
                depth,
                filled_depth,
                x_reflect,
                reason: Some(e.clone()),
                ..Default::default()
            },
        }
    }
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct GaugeOut {
    pub name: String,
    pub x: Option<f64>,
    pub window: Option<[f64; 2]>,
    pub window_source: Option<String>,
    pub samples: usize,
    pub dry_samples: usize,
    pub period: Option<f64>,
    pub period_spread: Option<f64>,
    pub period_spectral: Option<f64>,
    pub waves: Option<usize>,
    pub height: Option<f64>,
    pub height_zero_crossing: Option<f64>,
    pub second_harmonic_ratio: Option<f64>,
    pub mean_level: Option<f64>,
    pub phase: Option<f64>,
    pub residual_rms: Option<f64>,
    pub height_over_stroke: Option<f64>,
    pub height_theory: Option<f64>,
    pub height_theory_shallow: Option<f64>,
    pub period_theory: Option<f64>,
    pub height_error_pct: Option<f64>,
    pub height_error_shallow_pct: Option<f64>,
    pub period_error_pct: Option<f64>,
    pub reason: Option<String>,
    pub theory_reason: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct WavelengthOut {
    pub measured: Option<f64>,
    pub theory: Option<f64>,
    pub theory_shallow: Option<f64>,
    pub error_pct: Option<f64>,
    pub error_shallow_pct: Option<f64>,
    /// The Stokes third-order wavelength at the measured mean height of the fitted gauges
    /// (amplitude dispersion; see `theory::wavenumber_stokes3`), and the error against it: how
    /// much of the error against linear theory a wave of this height has by physics.
    pub theory_stokes3: Option<f64>,
    pub error_stokes3_pct: Option<f64>,
    /// The Ursell number H λ² / h³ of that height and the linear λ; Stokes theory holds below
    /// `theory::STOKES_URSELL_LIMIT`.
    pub ursell_measured: Option<f64>,
    pub gauges: Vec<String>,
    pub phase_residual_rms: Option<f64>,
    pub reason: Option<String>,
    pub surface_measured: Option<f64>,
    pub surface_error_pct: Option<f64>,
    pub surface_reason: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct Eq17Out {
    pub amplitude: Option<f64>,
    pub rms_relative: Option<f64>,
    pub rms_relative_shallow: Option<f64>,
    pub rms_relative_measured_k: Option<f64>,
    pub points: usize,
    pub profiles: usize,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct ReflectionOut {
    pub coefficient: Option<f64>,
    pub incident_height: Option<f64>,
    pub reflected_height: Option<f64>,
    pub method: Option<String>,
    pub window: Option<[f64; 2]>,
    pub gauges: Vec<String>,
    pub k_used: Option<f64>,
    pub k_source: Option<String>,
    pub misfit: Option<f64>,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct DecayOut {
    pub pct_per_wavelength: Option<f64>,
    /// Its standard error from the gauges' scatter about the fitted line (three gauges or more).
    pub pct_per_wavelength_stderr: Option<f64>,
    pub gauges: Vec<String>,
    pub reason: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct EnergyOut {
    pub samples: usize,
    pub t_end: Option<f64>,
    pub flap_work: Option<f64>,
    pub total_change: Option<f64>,
    pub dissipated: Option<f64>,
    pub dissipated_pct_of_flap_work: Option<f64>,
    pub mass_initial: Option<f64>,
    pub mass_final: Option<f64>,
    pub mass_drift_pct: Option<f64>,
    /// For a case without a wavemaker: the largest gain of the water's energy between any two
    /// `/energy` samples of the record (J/m; 0 for a scheme that only dissipates), and those
    /// samples' times; null with `max_created_reason` for a flap case.
    pub max_created: Option<f64>,
    pub max_created_span: Option<[f64; 2]>,
    pub max_created_reason: Option<String>,
    pub reason: Option<String>,
    pub flap_mean_power: Option<f64>,
    pub flap_work_from_power: Option<f64>,
    pub flap_reason: Option<String>,
    /// The budget from the end of the flap's ramp over a whole number of flap periods (the
    /// start-up settling of the initial lattice and the flap's reactive, in-phase work cancel
    /// out of it); null with `after_ramp_reason` when it cannot be formed.
    pub after_ramp_window: Option<[f64; 2]>,
    pub after_ramp_periods: Option<usize>,
    pub after_ramp_flap_work: Option<f64>,
    pub after_ramp_total_change: Option<f64>,
    pub after_ramp_dissipated: Option<f64>,
    pub after_ramp_dissipated_pct_of_flap_work: Option<f64>,
    /// flap_work − Δtotal from the first sample to the end of the ramp: the start-up transient.
    pub before_ramp_dissipated: Option<f64>,
    /// The running check of the after-ramp window: the largest excess of the water's energy
    /// gain since the ramp over the flap's work since the ramp at any `/energy` sample (J/m; 0
    /// when the water never gained more than the flap gave), when it occurred, and as % of the
    /// window's flap work.
    pub after_ramp_max_created: Option<f64>,
    pub after_ramp_max_created_t: Option<f64>,
    pub after_ramp_max_created_pct_of_flap_work: Option<f64>,
    pub after_ramp_reason: Option<String>,
}

/// What the figures need besides the report.
pub struct GaugeSeries {
    pub name: String,
    pub x: Option<f64>,
    pub t: Vec<f64>,
    pub eta: Vec<Option<f64>>,
    pub window: Option<(f64, f64)>,
    pub fit: Option<HarmonicFit>,
}

pub struct SurfaceSnapshot {
    pub t: f64,
    pub x: Vec<f64>,
    pub eta: Vec<Option<f64>>,
    /// The stretch of x used for the Eq. (17) fit at this time.
    pub valid: (f64, f64),
}

/// The Eq. (17) fit of the `/surface` profiles at the theory's k and σ:
/// η ≈ mean + amplitude · cos(k x − σ t − phase).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eq17Fit {
    pub k: f64,
    pub sigma: f64,
    pub amplitude: f64,
    pub phase: f64,
    pub mean: f64,
}

pub struct Analysis {
    pub report: Report,
    pub theory: Option<WaveTheory>,
    pub gauges: Vec<GaugeSeries>,
    pub eq17_fit: Option<Eq17Fit>,
    pub surface_snapshot: Option<SurfaceSnapshot>,
    pub energy: Vec<Energy>,
}

/// The error of `measured` against `theory` in percent, `None` when the theory is 0.
pub(crate) fn pct(measured: f64, theory: f64) -> Option<f64> {
    (theory != 0.0).then(|| 100.0 * (measured - theory) / theory)
}
