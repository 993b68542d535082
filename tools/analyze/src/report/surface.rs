//! The `/surface` profiles against Eq. (17), η = a cos(kx − σt), on the stretch of each profile
//! where the wave is developed and unreflected, and the wavelength whose k fits them best.

use std::f64::consts::PI;

use wavetank::messages::{self, Surface};
use wavetank::theory::WaveTheory;

use crate::fit;
use crate::log_reader::Log;

use super::gauges::EVANESCENT_DEPTHS;
use super::output::{pct, Eq17Fit, Eq17Out, SurfaceSnapshot};

/// What the surface analysis gives the report and the figures.
pub(super) struct SurfaceAnalysis {
    pub eq17: Eq17Out,
    pub wavelength: SurfaceWavelength,
    pub fit: Option<Eq17Fit>,
    /// The profile with the longest fitted stretch, for the figure.
    pub snapshot: Option<SurfaceSnapshot>,
}

/// The wavelength whose k minimises the Eq. (17) residual, its error against linear theory,
/// or why there is none; reported under `wavelength.surface_*`.
#[derive(Default)]
pub(super) struct SurfaceWavelength {
    pub measured: Option<f64>,
    pub error_pct: Option<f64>,
    pub reason: Option<String>,
}

/// Fit Eq. (17) at the theory's k to every `/surface` point where the wave is developed and
/// unreflected (or inside `--window`), then find the k that fits best.
pub(super) fn analyse(
    log: &Log,
    theory: &Result<WaveTheory, String>,
    x_reflect: Option<f64>,
    depth: Option<f64>,
    window: Option<(f64, f64)>,
) -> SurfaceAnalysis {
    let mut eq = Eq17Out::default();
    let fail = |mut eq: Eq17Out, why: String| {
        eq.reason = Some(why.clone());
        SurfaceAnalysis {
            eq17: eq,
            wavelength: SurfaceWavelength {
                reason: Some(why),
                ..Default::default()
            },
            fit: None,
            snapshot: None,
        }
    };
    let Some(ch) = log.channel(messages::TOPIC_SURFACE) else {
        return fail(eq, "the log has no /surface channel".into());
    };
    let profiles = match ch.decode::<Surface>() {
        Ok(p) => p,
        Err(e) => return fail(eq, e),
    };
    let th = match theory {
        Ok(th) => th,
        Err(e) => return fail(eq, e.clone()),
    };
    let (Some(xr), Some(h)) = (x_reflect, depth) else {
        return fail(eq, "the case gives no tank length or depth".into());
    };
    // Points (x, t, η) where the wave is developed and unreflected (the gauge window of §5
    // read as a range of x at each time, `developed_reach`), away from the flap's evanescent
    // modes; with `--window`, every x up to the reflection point inside that window.
    let x_lo = EVANESCENT_DEPTHS * h;
    let mut pts: Vec<(f64, f64, f64)> = Vec::new();
    let mut used = 0;
    // The profile with the longest stretch: (its length, its index, where it ends).
    let mut best: Option<(f64, usize, f64)> = None;
    for (i, p) in profiles.iter().enumerate() {
        let (lo, hi) = match window {
            Some((a, b)) if p.t >= a && p.t <= b => (x_lo, xr),
            Some(_) => continue,
            None => (x_lo, th.developed_reach(p.t, xr)),
        };
        if hi <= lo {
            continue;
        }
        let before = pts.len();
        for (j, e) in p.eta.iter().enumerate() {
            let x = p.x0 + j as f64 * p.dx;
            if x >= lo && x <= hi {
                if let Some(v) = e.filter(|v| v.is_finite()) {
                    pts.push((x, p.t, v));
                }
            }
        }
        if pts.len() > before {
            used += 1;
            if best.is_none_or(|b| hi - lo > b.0) {
                best = Some((hi - lo, i, hi));
            }
        }
    }
    eq.points = pts.len();
    eq.profiles = used;
    let span = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    if pts.len() < 50 || span.1 - span.0 < 0.25 * th.wavelength {
        return fail(
            eq,
            format!(
                "no /surface profile holds a developed, unreflected stretch of at least λ/4 beyond 2h from \
                 the flap ({} points): the run or the tank is too short",
                pts.len()
            ),
        );
    }
    let fit_k = |k: f64| -> Option<(f64, f64, f64, f64)> {
        // The basis depends on the phase argument only; least_squares passes it as x.
        let coef = fit::least_squares(
            3,
            pts.iter().map(|p| (k * p.0 - th.sigma * p.1, p.2)),
            |arg, r| {
                r[0] = 1.0;
                r[1] = arg.cos();
                r[2] = arg.sin();
            },
        )?;
        let ss: f64 = pts
            .iter()
            .map(|p| {
                let arg = k * p.0 - th.sigma * p.1;
                (p.2 - coef[0] - coef[1] * arg.cos() - coef[2] * arg.sin()).powi(2)
            })
            .sum();
        let a = coef[1].hypot(coef[2]);
        Some((
            a,
            coef[2].atan2(coef[1]),
            coef[0],
            (ss / pts.len() as f64).sqrt(),
        ))
    };
    let Some((a, phase, mean, rms)) = fit_k(th.k) else {
        return fail(eq, "the Eq. (17) least-squares fit is singular".into());
    };
    eq.amplitude = Some(a);
    eq.rms_relative = (a > 0.0).then(|| rms / a);
    let ks = 2.0 * PI / th.wavelength_shallow;
    eq.rms_relative_shallow = fit_k(ks).and_then(|(a2, _, _, r2)| (a2 > 0.0).then(|| r2 / a2));
    // Wavelength from the surface: the k that minimises the Eq. (17) residual.
    let resid = |k: f64| fit_k(k).map(|r| r.3).unwrap_or(f64::INFINITY);
    let (k_lo, k_hi) = (0.6 * th.k, 1.4 * th.k);
    let n = 160;
    let mut bi = 0;
    let mut bv = f64::INFINITY;
    for i in 0..=n {
        let v = resid(k_lo + (k_hi - k_lo) * i as f64 / n as f64);
        if v < bv {
            bv = v;
            bi = i;
        }
    }
    let wavelength = if bi == 0 || bi == n {
        SurfaceWavelength {
            reason: Some(
                "the surface residual has no minimum within ±40 % of the theory k".to_string(),
            ),
            ..Default::default()
        }
    } else {
        let step = (k_hi - k_lo) / n as f64;
        let k_best = fit::golden_section_min(
            resid,
            k_lo + (bi - 1) as f64 * step,
            k_lo + (bi + 1) as f64 * step,
            50,
        );
        eq.rms_relative_measured_k =
            fit_k(k_best).and_then(|(a3, _, _, r3)| (a3 > 0.0).then(|| r3 / a3));
        let l = 2.0 * PI / k_best;
        SurfaceWavelength {
            measured: Some(l),
            error_pct: pct(l, th.wavelength),
            reason: None,
        }
    };
    let snapshot = best.map(|(_, i, hi)| {
        let p = &profiles[i];
        SurfaceSnapshot {
            t: p.t,
            x: (0..p.eta.len()).map(|j| p.x0 + j as f64 * p.dx).collect(),
            eta: p.eta.clone(),
            valid: (x_lo, hi),
        }
    });
    SurfaceAnalysis {
        eq17: eq,
        wavelength,
        fit: Some(Eq17Fit {
            k: th.k,
            sigma: th.sigma,
            amplitude: a,
            phase,
            mean,
        }),
        snapshot,
    }
}
