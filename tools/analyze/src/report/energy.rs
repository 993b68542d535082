//! The energy budget from `/energy` (flap work, change of the total, what was dissipated, mass
//! drift), over the whole record and after the flap's ramp, and the flap work from `/flap`.

use wavetank::messages::{self, Energy, Flap};

use crate::case_info;
use crate::log_reader::Log;

use super::output::EnergyOut;

/// Linear interpolation of an `/energy` term at time `t` (inside the series).
fn energy_at(v: &[Energy], t: f64, f: fn(&Energy) -> f64) -> f64 {
    let i = v.partition_point(|e| e.t <= t);
    if i == 0 {
        return f(&v[0]);
    }
    if i == v.len() {
        return f(&v[v.len() - 1]);
    }
    let (a, b) = (&v[i - 1], &v[i]);
    if b.t <= a.t {
        return f(a);
    }
    let w = (t - a.t) / (b.t - a.t);
    f(a) + w * (f(b) - f(a))
}

/// The after-ramp budget: from t = ramp over the largest whole number of flap periods the
/// record holds (terms interpolated linearly between `/energy` samples).
fn after_ramp_budget(out: &mut EnergyOut, v: &[Energy], flap: Option<case_info::Flap>) {
    let Some(flap) = flap else {
        out.after_ramp_reason = Some("the case has no wavemaker, so there is no ramp".into());
        return;
    };
    if flap.period.is_nan() || flap.period <= 0.0 {
        out.after_ramp_reason = Some("the flap period is not positive".into());
        return;
    }
    let (first, last) = (v[0].t, v[v.len() - 1].t);
    let t0 = flap.ramp.max(first);
    let n = ((last - t0) / flap.period + 1e-9).floor();
    if n < 1.0 {
        out.after_ramp_reason = Some(format!(
            "the record ends at {last:.3} s, less than one flap period ({} s) after the ramp ends at {t0:.3} s",
            flap.period
        ));
        return;
    }
    let t1 = t0 + n * flap.period;
    let work = energy_at(v, t1, |e| e.flap_work) - energy_at(v, t0, |e| e.flap_work);
    let change = energy_at(v, t1, |e| e.total) - energy_at(v, t0, |e| e.total);
    out.after_ramp_window = Some([t0, t1]);
    out.after_ramp_periods = Some(n as usize);
    out.after_ramp_flap_work = Some(work);
    out.after_ramp_total_change = Some(change);
    out.after_ramp_dissipated = Some(work - change);
    out.after_ramp_dissipated_pct_of_flap_work =
        (work.abs() > 0.0).then(|| 100.0 * (work - change) / work);
    out.before_ramp_dissipated =
        Some(energy_at(v, t0, |e| e.flap_work) - (energy_at(v, t0, |e| e.total) - v[0].total));
    let (created, at) = most_created(v, t0, t1);
    out.after_ramp_max_created = Some(created);
    out.after_ramp_max_created_t = Some(at);
    out.after_ramp_max_created_pct_of_flap_work =
        (work.abs() > 0.0).then(|| 100.0 * created / work);
}

/// The most energy the water gained beyond the flap's work since `t0`, max over the samples in
/// [t0, t1] of (total(t) − total(t0)) − (flap_work(t) − flap_work(t0)), and when: the running
/// check that a scheme creates no energy at any moment, which the window's net budget can hide
/// behind a later loss. 0 at t0 itself, so never negative.
fn most_created(v: &[Energy], t0: f64, t1: f64) -> (f64, f64) {
    let (e0, w0) = (
        energy_at(v, t0, |e| e.total),
        energy_at(v, t0, |e| e.flap_work),
    );
    v.iter()
        .filter(|e| e.t > t0 && e.t <= t1)
        .map(|e| ((e.total - e0) - (e.flap_work - w0), e.t))
        .fold((0.0, t0), |best, c| if c.0 > best.0 { c } else { best })
}

/// The largest energy the water gained that no flap work paid for, over any stretch of the
/// record: max over samples s < t of (total − flap_work)(t) − (total − flap_work)(s), with s
/// and t. A scheme that only dissipates keeps total − flap_work from rising, so this is 0 for
/// it. It is the running check for a case without a wavemaker (a tank at rest, a dam break):
/// the energy the scheme made from nothing, which a net budget hides behind the start's
/// settling (the full consistent correction creates energy at rest that way;
/// docs/validation-notes.md). With a flap, the work swings in and out by far more than the
/// wave keeps in every period, and the sampled work's error of about 1 % of that swing shows
/// as a gain over a tenth of a second; there [`most_created`] over whole periods is the check.
fn largest_unpaid_gain(v: &[Energy]) -> (f64, f64, f64) {
    let mut low = (v[0].total - v[0].flap_work, v[0].t);
    let mut best = (0.0, v[0].t, v[0].t);
    for e in &v[1..] {
        let x = e.total - e.flap_work;
        if x - low.0 > best.0 {
            best = (x - low.0, low.1, e.t);
        }
        if x < low.0 {
            low = (x, e.t);
        }
    }
    best
}

/// The `/energy` budget (whole record and after the ramp) and the flap work from `/flap`'s
/// power; also the `/energy` series for the figure.
pub(super) fn analyse(log: &Log, flap: Option<case_info::Flap>) -> (EnergyOut, Vec<Energy>) {
    let mut out = EnergyOut::default();
    let mut series = Vec::new();
    match log.channel(messages::TOPIC_ENERGY) {
        None => out.reason = Some("the log has no /energy channel".into()),
        Some(ch) => match ch.decode::<Energy>() {
            Err(e) => out.reason = Some(e),
            Ok(v) if v.is_empty() => {
                out.reason = Some("the /energy channel holds no messages".into())
            }
            Ok(v) => {
                let (a, b) = (&v[0], &v[v.len() - 1]);
                out.samples = v.len();
                out.t_end = Some(b.t);
                out.flap_work = Some(b.flap_work);
                out.total_change = Some(b.total - a.total);
                let diss = b.flap_work - (b.total - a.total);
                out.dissipated = Some(diss);
                out.dissipated_pct_of_flap_work =
                    (b.flap_work.abs() > 0.0).then(|| 100.0 * diss / b.flap_work);
                out.mass_initial = Some(a.mass);
                out.mass_final = Some(b.mass);
                out.mass_drift_pct = (a.mass != 0.0).then(|| 100.0 * (b.mass - a.mass) / a.mass);
                if flap.is_none() {
                    let (gain, from, to) = largest_unpaid_gain(&v);
                    out.max_created = Some(gain);
                    out.max_created_span = Some([from, to]);
                } else {
                    out.max_created_reason = Some(
                        "the case has a wavemaker, whose work swings through every period: see after_ramp_max_created".into(),
                    );
                }
                after_ramp_budget(&mut out, &v, flap);
                series = v;
            }
        },
    }
    match log.channel(messages::TOPIC_FLAP) {
        None => out.flap_reason = Some("the log has no /flap channel".into()),
        Some(ch) => match ch.decode::<Flap>() {
            Err(e) => out.flap_reason = Some(e),
            Ok(v) if v.len() < 2 => {
                out.flap_reason = Some("the /flap channel holds fewer than two messages".into())
            }
            Ok(v) => {
                let work: f64 = v
                    .windows(2)
                    .map(|w| 0.5 * (w[0].power + w[1].power) * (w[1].t - w[0].t))
                    .sum();
                let dur = v[v.len() - 1].t - v[0].t;
                out.flap_work_from_power = Some(work);
                out.flap_mean_power = (dur > 0.0).then(|| work / dur);
            }
        },
    }
    (out, series)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record at 20 Hz whose flap does work P t and whose water keeps 0.9 of it, plus
    /// `bump(t)` of energy from nowhere.
    fn record(bump: impl Fn(f64) -> f64) -> Vec<Energy> {
        (0..=200)
            .map(|n| {
                let t = n as f64 * 0.05;
                let flap_work = 0.5 * t;
                let total = 0.9 * flap_work + bump(t);
                Energy {
                    t,
                    kinetic: total,
                    potential: 0.0,
                    internal: 0.0,
                    wall: 0.0,
                    flap_work,
                    total,
                    mass: 1.0,
                }
            })
            .collect()
    }

    /// A tank at rest (no flap work) that settles from 1.0 to 0.8 J/m by 2 s, then gains
    /// `gain` J/m by 9 s and loses a little again.
    fn rest_record(gain: f64) -> Vec<Energy> {
        (0..=200)
            .map(|n| {
                let t = n as f64 * 0.05;
                let settle = 0.8 + 0.2 * (-(t / 0.5)).exp();
                let rise = if t > 2.0 {
                    gain * (t.min(9.0) - 2.0) / 7.0
                } else {
                    0.0
                };
                let total = settle + rise - 0.001 * (t - 9.0).max(0.0);
                Energy {
                    t,
                    kinetic: 0.0,
                    potential: 0.0,
                    internal: total,
                    wall: 0.0,
                    flap_work: 0.0,
                    total,
                    mass: 1.0,
                }
            })
            .collect()
    }

    #[test]
    fn energy_gained_at_rest_after_settling_is_found_though_the_net_change_is_a_loss() {
        let (gain, from, to) = largest_unpaid_gain(&rest_record(0.05));
        // The settling's own tail still falls after 2 s, so the low point is a little later.
        assert!((gain - 0.05).abs() < 0.005, "gain {gain}");
        assert!((2.0..=2.6).contains(&from), "from {from}");
        assert!((to - 9.0).abs() < 0.051, "to {to}");
        let (none, ..) = largest_unpaid_gain(&rest_record(0.0));
        assert_eq!(none, 0.0);
        // A flap paying for every joule the water gains is no creation.
        let (paid, ..) = largest_unpaid_gain(&record(|_| 0.0));
        assert_eq!(paid, 0.0);
    }

    #[test]
    fn a_scheme_that_only_dissipates_creates_nothing() {
        let (created, at) = most_created(&record(|_| 0.0), 2.0, 9.0);
        assert_eq!((created, at), (0.0, 2.0));
    }

    #[test]
    fn energy_created_for_a_moment_is_found_though_the_window_loses_more() {
        // 0.3 J/m appears around t = 5 s and is gone by 6 s; the window 2-9 s dissipates
        // 0.35 J/m net, so only the running check sees it. At 5 s the excess is
        // 0.3 − 0.1 × 0.5 × 3 = 0.15 J/m.
        let v = record(|t| 0.3 * (-((t - 5.0) / 0.2).powi(2)).exp());
        let (created, at) = most_created(&v, 2.0, 9.0);
        assert!((at - 5.0).abs() < 0.051, "at {at}");
        assert!((created - 0.15).abs() < 0.01, "created {created}");
    }
}
