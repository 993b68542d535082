//! The plain-text `report`: one compact table of the same numbers as the JSON.

use wavetank::theory;

use crate::dam_break::DamBreakOut;

use super::output::Report;

fn fmt(v: Option<f64>, prec: usize) -> String {
    v.map(|x| format!("{x:.prec$}"))
        .unwrap_or_else(|| "-".into())
}

/// The compact human table.
pub fn table(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}  case {}  status {}",
        r.file,
        r.case.as_deref().unwrap_or("?"),
        r.status.as_deref().unwrap_or("?")
    );
    let t = &r.theory;
    match &t.reason {
        None => {
            let _ = writeln!(
                s,
                "theory: T {} s  kh {}  λ {} m (shallow-water ω = k√(gh): {} m)  H Eq.15 {} m (Eq.16, shallow k: {} m)  c_g {} m/s",
                fmt(t.period, 3),
                fmt(t.kh, 3),
                fmt(t.wavelength, 4),
                fmt(t.wavelength_shallow, 4),
                fmt(t.height, 5),
                fmt(t.height_shallow, 5),
                fmt(t.group_velocity, 3)
            );
        }
        Some(e) => {
            let _ = writeln!(s, "theory: none ({e})");
        }
    }
    let _ = writeln!(
        s,
        "{:<8} {:>6} {:>17} {:>8} {:>7} {:>9} {:>9} {:>7} {:>9} {:>6}",
        "gauge", "x/m", "window/s", "T/s", "T err%", "H/m", "H theory", "H err%", "H zc/m", "H2/H1"
    );
    for g in &r.gauges {
        let win = g
            .window
            .map(|w| format!("{:.2}-{:.2}", w[0], w[1]))
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            s,
            "{:<8} {:>6} {:>17} {:>8} {:>7} {:>9} {:>9} {:>7} {:>9} {:>6}",
            g.name,
            fmt(g.x, 3),
            win,
            fmt(g.period, 4),
            fmt(g.period_error_pct, 2),
            fmt(g.height, 5),
            fmt(g.height_theory, 5),
            fmt(g.height_error_pct, 2),
            fmt(g.height_zero_crossing, 5),
            fmt(g.second_harmonic_ratio, 3)
        );
        if let Some(e) = &g.reason {
            let _ = writeln!(s, "         {e}");
        }
    }
    let w = &r.wavelength;
    let _ = match &w.reason {
        None => writeln!(
            s,
            "wavelength (gauge phases): {} m, theory {} m, error {} % (vs shallow-water {} %)",
            fmt(w.measured, 4),
            fmt(w.theory, 4),
            fmt(w.error_pct, 2),
            fmt(w.error_shallow_pct, 2)
        ),
        Some(e) => writeln!(s, "wavelength (gauge phases): - ({e})"),
    };
    if let (Some(l3), Some(u)) = (w.theory_stokes3, w.ursell_measured) {
        let _ = writeln!(
            s,
            "  against Stokes 3rd order at the measured height: {} m, error {} % (Ursell {}{})",
            fmt(Some(l3), 4),
            fmt(w.error_stokes3_pct, 2),
            fmt(Some(u), 1),
            if u > theory::STOKES_URSELL_LIMIT {
                ", beyond Stokes theory"
            } else {
                ""
            }
        );
    }
    let _ = match &w.surface_reason {
        None => writeln!(
            s,
            "wavelength (/surface): {} m, error {} %",
            fmt(w.surface_measured, 4),
            fmt(w.surface_error_pct, 2)
        ),
        Some(e) => writeln!(s, "wavelength (/surface): - ({e})"),
    };
    let q = &r.eq17;
    let _ = match &q.reason {
        None => writeln!(
            s,
            "Eq. 17: a {} m, RMS/a {} (shallow-water k: {}; measured k: {}), {} points in {} profiles",
            fmt(q.amplitude, 5),
            fmt(q.rms_relative, 4),
            fmt(q.rms_relative_shallow, 4),
            fmt(q.rms_relative_measured_k, 4),
            q.points,
            q.profiles
        ),
        Some(e) => writeln!(s, "Eq. 17: - ({e})"),
    };
    let f = &r.reflection;
    let _ = match &f.reason {
        None => writeln!(
            s,
            "reflection: K_r {} (H_i {} m, H_r {} m) by {}",
            fmt(f.coefficient, 4),
            fmt(f.incident_height, 5),
            fmt(f.reflected_height, 5),
            f.method.as_deref().unwrap_or("?")
        ),
        Some(e) => writeln!(s, "reflection: - ({e})"),
    };
    let _ = match &r.decay.reason {
        None => writeln!(
            s,
            "height decay: {} % per wavelength (standard error {})",
            fmt(r.decay.pct_per_wavelength, 2),
            fmt(r.decay.pct_per_wavelength_stderr, 2)
        ),
        Some(e) => writeln!(s, "height decay: - ({e})"),
    };
    let e = &r.energy;
    let _ = match &e.reason {
        None => writeln!(
            s,
            "energy: flap work {} J/m, Δtotal {} J/m, dissipated {} J/m ({} %), mass drift {} %; most gained from nothing {} J/m ({})",
            fmt(e.flap_work, 5),
            fmt(e.total_change, 5),
            fmt(e.dissipated, 5),
            fmt(e.dissipated_pct_of_flap_work, 2),
            fmt(e.mass_drift_pct, 4),
            fmt(e.max_created, 5),
            e.max_created_span.map_or_else(
                || e.max_created_reason.clone().unwrap_or_default(),
                |w| format!("{:.3}-{:.3} s", w[0], w[1])
            )
        ),
        Some(x) => writeln!(s, "energy: - ({x})"),
    };
    if e.reason.is_none() {
        let _ = match (&e.after_ramp_reason, e.after_ramp_window) {
            (None, Some(w)) => writeln!(
                s,
                "energy after the ramp ({:.3}-{:.3} s, {} periods): flap work {} J/m, Δtotal {} J/m, dissipated {} J/m ({} %), most created at any moment {} J/m ({} %, t = {} s); before the ramp: dissipated {} J/m",
                w[0],
                w[1],
                e.after_ramp_periods.unwrap_or(0),
                fmt(e.after_ramp_flap_work, 5),
                fmt(e.after_ramp_total_change, 5),
                fmt(e.after_ramp_dissipated, 5),
                fmt(e.after_ramp_dissipated_pct_of_flap_work, 2),
                fmt(e.after_ramp_max_created, 5),
                fmt(e.after_ramp_max_created_pct_of_flap_work, 2),
                fmt(e.after_ramp_max_created_t, 3),
                fmt(e.before_ramp_dissipated, 5)
            ),
            (Some(x), _) => writeln!(s, "energy after the ramp: - ({x})"),
            _ => Ok(()),
        };
    }
    if let Some(d) = &r.dam_break {
        dam_break_table(&mut s, d);
    }
    s
}

fn dam_break_table(s: &mut String, d: &DamBreakOut) {
    use std::fmt::Write;
    let _ = writeln!(
        s,
        "dam break: a {} m, column {} m ({}·a), dp {} m, T = t·{} s⁻¹, {} snapshots ({} with a front, {} per unit T)",
        fmt(d.a, 4),
        fmt(d.column_height, 4),
        fmt(d.height_ratio, 3),
        fmt(d.dp, 4),
        fmt(d.time_scale, 3),
        d.snapshots,
        d.snapshots_with_front,
        fmt(d.snapshots_per_unit_t, 2)
    );
    if let Some(e) = &d.height_ratio_reason {
        let _ = writeln!(s, "  note: {e}");
    }
    if let Some(e) = &d.reason {
        let _ = writeln!(s, "  surge front: - ({e})");
        return;
    }
    let _ = writeln!(
        s,
        "  {:>5} {:>8} {:>8} {:>8} {:>9} {:>8}",
        "T", "Z M&M", "Z sim", "err%", "Z Ritter", "Ritter%"
    );
    for p in &d.points {
        let _ = writeln!(
            s,
            "  {:>5.2} {:>8.2} {:>8} {:>8} {:>9.2} {:>8.1}",
            p.big_t,
            p.z_ref,
            fmt(p.z_sim, 3),
            fmt(p.error_pct, 2),
            p.z_ritter,
            p.ritter_error_pct
        );
        if let Some(e) = &p.reason {
            let _ = writeln!(s, "        {e}");
        }
    }
    let _ = writeln!(
        s,
        "  worst |error| against Martin & Moyce: {} % for T ≤ 2.5, {} % for T ≤ 3",
        fmt(d.worst_abs_error_pct_t_le_2_5, 2),
        fmt(d.worst_abs_error_pct_t_le_3, 2)
    );
    if let Some(e) = &d.worst_reason {
        let _ = writeln!(s, "  ({e})");
    }
    let _ = match (&d.time_shift, &d.time_shift_reason) {
        (Some(f), _) => writeln!(
            s,
            "  after one fitted time shift ΔT = {:+.3}{}: worst |error| {:.2} % for T ≤ 3",
            f.dt,
            if f.at_bound { " (at its bound)" } else { "" },
            f.worst_abs_error_pct_t_le_3
        ),
        (None, Some(e)) => writeln!(s, "  time shift: - ({e})"),
        _ => Ok(()),
    };
}
