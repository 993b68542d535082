//! `wavetank check`: the derived numbers a user needs before a long run.

use std::fmt::Write as _;
use std::time::Instant;

use crate::case::Case;
use crate::simulation::Simulation;
use crate::theory::WaveTheory;

/// Bytes per particle of a `/particles` snapshot before compression (base64 of 36 bytes).
const SNAPSHOT_BYTES_PER_PARTICLE: f64 = 48.0;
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
    pub fn of(case: &Case) -> Self {
        let mut sim = Simulation::new(case);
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
        let o = case.output;
        let d = case.duration;
        let n = sim.particles.len() as f64;
        let surface_points = case.tank.length / o.surface_dx.unwrap_or(case.resolution.dp);
        let snapshots = 2.0 + d * o.snapshot_rate;
        let log_bytes = d * o.gauge_rate * 40.0 * case.gauges.len() as f64
            + d * o.surface_rate * 20.0 * surface_points
            + d * o.energy_rate * 600.0
            + snapshots * SNAPSHOT_BYTES_PER_PARTICLE * n;
        CaseSummary {
            particles: sim.particles.len(),
            smoothing_length: sim.h,
            sound_speed: sim.eos.c0,
            dt,
            steps: (d / dt).ceil(),
            theory,
            windows,
            seconds_per_step,
            log_bytes,
        }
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
