//! The dam-break surge front from `/particles` against Martin & Moyce (1952), Phil. Trans. R.
//! Soc. A 244, 312–324, and Ritter's shallow-water front.
//!
//! A case with no wavemaker and `tank.water_length` set is a dam break: a column a =
//! water_length wide and water_depth high (Martin & Moyce's case is 2a) collapses along a dry
//! bed from the wall at x = 0. At every `/particles` snapshot the front is the largest x of the
//! fluid particles within 2·dp of the bed (the same definition as the solver's own test,
//! tests/dam_break.rs), made dimensionless as Z = x/a against T = t·√(2g/a). The simulated Z(T)
//! is interpolated linearly between snapshots at each of Martin & Moyce's measured times.

use serde::Serialize;
use wavetank::messages::{self, particle_layout};

use crate::case_info::CaseInfo;
use crate::log_reader::Log;

pub use wavetank::theory::MARTIN_MOYCE;

/// Interpolation needs at least this many snapshots per unit of T around a reference time:
/// the bracketing snapshots may be at most 1/MIN_SNAPSHOTS_PER_T apart in T.
pub const MIN_SNAPSHOTS_PER_T: f64 = 2.0;

pub use wavetank::theory::ritter_front as ritter;

#[derive(Debug, Clone, Default, Serialize)]
pub struct FrontSample {
    /// Simulation time, s.
    pub t: f64,
    /// T = t·√(2g/a).
    #[serde(rename = "T")]
    pub big_t: f64,
    /// Front position, m.
    pub x: f64,
    /// Z = x/a.
    #[serde(rename = "Z")]
    pub z: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct FrontPoint {
    #[serde(rename = "T")]
    pub big_t: f64,
    pub z_ref: f64,
    pub z_sim: Option<f64>,
    pub error_pct: Option<f64>,
    pub z_ritter: f64,
    pub ritter_error_pct: f64,
    pub reason: Option<String>,
}

/// The largest |ΔT| the fitted time shift may take. Martin & Moyce's column was released by
/// lifting a gate, which held the front back at the start; a few tenths of T is the delay the
/// literature fits (issue 13), and a larger one would fit away a real error of the scheme.
pub const MAX_TIME_SHIFT: f64 = 0.3;

/// The step of the search for ΔT: 1201 candidates over ±0.3, far finer than the points'
/// spacing, so the minimax is found to within 0.0005 in T.
const TIME_SHIFT_STEP: f64 = 0.0005;

/// The front compared after one time shift ΔT, fitted so that the worst error against Martin &
/// Moyce for T ≤ 3 is least: the simulated front at T − ΔT stands for the experiment's at T (ΔT
/// > 0: the experiment lags the simulation).
#[derive(Debug, Clone, Default, Serialize)]
pub struct TimeShift {
    #[serde(rename = "dT")]
    pub dt: f64,
    /// ΔT sits on ±[`MAX_TIME_SHIFT`]: a larger shift would fit better, and is not allowed.
    pub at_bound: bool,
    /// (T, error %) at each of Martin & Moyce's points with T ≤ 3, after the shift.
    pub errors_pct: Vec<[f64; 2]>,
    pub worst_abs_error_pct_t_le_3: f64,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct DamBreakOut {
    /// Column width a = tank.water_length, m.
    pub a: Option<f64>,
    /// Column height = tank.water_depth, m.
    pub column_height: Option<f64>,
    /// column_height / a (Martin & Moyce's points are for 2).
    pub height_ratio: Option<f64>,
    pub height_ratio_reason: Option<String>,
    pub dp: Option<f64>,
    pub gravity: f64,
    /// √(2g/a), 1/s: T = time_scale · t.
    pub time_scale: Option<f64>,
    /// `/particles` messages, and how many of them gave a front.
    pub snapshots: usize,
    pub snapshots_with_front: usize,
    /// [T_first, T_last] of the snapshots with a front.
    pub t_range: Option<[f64; 2]>,
    pub snapshots_per_unit_t: Option<f64>,
    pub front: Vec<FrontSample>,
    pub points: Vec<FrontPoint>,
    pub worst_abs_error_pct_t_le_2_5: Option<f64>,
    pub worst_abs_error_pct_t_le_3: Option<f64>,
    pub worst_reason: Option<String>,
    /// The same comparison after one fitted time shift; null with `time_shift_reason` where
    /// the snapshots cannot give every point T ≤ 3 at every shift in range.
    pub time_shift: Option<TimeShift>,
    pub time_shift_reason: Option<String>,
    pub reason: Option<String>,
}

impl DamBreakOut {
    pub fn measured(&self) -> bool {
        self.points.iter().any(|p| p.z_sim.is_some())
    }
}

/// `Some` when the case is a dam break (no wavemaker, `water_length` set), else `None`.
pub fn analyse(log: &Log, case: Option<&CaseInfo>) -> Option<DamBreakOut> {
    let case = case?;
    if case.wavemaker.is_some() {
        return None;
    }
    let a = case.water_length?;
    let g = case.gravity;
    let mut out = DamBreakOut {
        a: Some(a),
        column_height: case.depth,
        dp: case.dp,
        gravity: g,
        ..Default::default()
    };
    if !(a > 0.0 && g > 0.0) {
        out.reason = Some(format!(
            "the column width a = {a} m or gravity g = {g} m/s² is not positive"
        ));
        return Some(out);
    }
    let scale = (2.0 * g / a).sqrt();
    out.time_scale = Some(scale);
    match case.depth {
        Some(h) => {
            let ratio = h / a;
            out.height_ratio = Some(ratio);
            if (ratio / 2.0 - 1.0).abs() > 1e-3 {
                out.height_ratio_reason = Some(format!(
                    "the column is {ratio:.4}·a high, not 2a: Martin & Moyce's points are for the \
                     2a column, so the comparison is only indicative"
                ));
            }
        }
        None => {
            out.height_ratio_reason =
                Some("the case gives no tank.water_depth (column height)".into())
        }
    }
    let Some(dp) = case.dp.filter(|d| *d > 0.0) else {
        out.reason = Some(
            "the case gives no positive resolution.dp, so the bed band (2·dp) is unknown".into(),
        );
        return Some(out);
    };
    let Some(ch) = log.channel(messages::TOPIC_PARTICLES) else {
        out.reason = Some("the log has no /particles channel".into());
        return Some(out);
    };
    out.snapshots = ch.messages.len();
    let mut bad = Vec::new();
    for m in &ch.messages {
        let t = m.t();
        match front_of(m, dp) {
            Ok(Some(x)) => out.front.push(FrontSample {
                t,
                big_t: t * scale,
                x,
                z: x / a,
            }),
            Ok(None) => bad.push(format!(
                "t = {t:.4} s: no fluid particle within 2·dp of the bed"
            )),
            Err(e) => bad.push(format!("t = {t:.4} s: {e}")),
        }
    }
    out.front.sort_by(|p, q| p.big_t.total_cmp(&q.big_t));
    out.snapshots_with_front = out.front.len();
    if out.front.is_empty() {
        out.reason = Some(if bad.is_empty() {
            "the /particles channel holds no messages".into()
        } else {
            format!("no snapshot gives a front ({})", bad[0])
        });
        return Some(out);
    }
    let (t0, t1) = (out.front[0].big_t, out.front[out.front.len() - 1].big_t);
    out.t_range = Some([t0, t1]);
    if out.front.len() >= 2 && t1 > t0 {
        out.snapshots_per_unit_t = Some((out.front.len() - 1) as f64 / (t1 - t0));
    }
    out.points = MARTIN_MOYCE
        .iter()
        .map(|&(tr, zr)| {
            let zr_ritter = ritter(tr);
            let mut p = FrontPoint {
                big_t: tr,
                z_ref: zr,
                z_ritter: zr_ritter,
                ritter_error_pct: 100.0 * (zr_ritter - zr) / zr,
                ..Default::default()
            };
            match interpolate(&out.front, tr) {
                Ok(z) => {
                    p.z_sim = Some(z);
                    p.error_pct = Some(100.0 * (z - zr) / zr);
                }
                Err(e) => p.reason = Some(e),
            }
            p
        })
        .collect();
    let worst = |limit: f64| -> Result<f64, String> {
        let pts: Vec<&FrontPoint> = out.points.iter().filter(|p| p.big_t <= limit).collect();
        let missing: Vec<String> = pts
            .iter()
            .filter(|p| p.z_sim.is_none())
            .map(|p| format!("{:.2}", p.big_t))
            .collect();
        if !missing.is_empty() {
            return Err(format!(
                "no simulated front at T = {} (up to T = {limit})",
                missing.join(", ")
            ));
        }
        Ok(pts
            .iter()
            .filter_map(|p| p.error_pct)
            .map(f64::abs)
            .fold(0.0, f64::max))
    };
    let mut why = Vec::new();
    match worst(2.5) {
        Ok(w) => out.worst_abs_error_pct_t_le_2_5 = Some(w),
        Err(e) => why.push(e),
    }
    match worst(3.0) {
        Ok(w) => out.worst_abs_error_pct_t_le_3 = Some(w),
        Err(e) => why.push(e),
    }
    match fit_time_shift(&out.front) {
        Ok(fit) => out.time_shift = Some(fit),
        Err(e) => out.time_shift_reason = Some(e),
    }
    if !why.is_empty() {
        why.dedup();
        out.worst_reason = Some(why.join("; "));
    }
    if !bad.is_empty() {
        let note = format!(
            "{} of {} snapshots give no front (first: {})",
            bad.len(),
            out.snapshots,
            bad[0]
        );
        out.worst_reason = Some(match out.worst_reason.take() {
            Some(w) => format!("{w}; {note}"),
            None => note,
        });
    }
    Some(out)
}

/// The ΔT in ±[`MAX_TIME_SHIFT`] that makes the worst |error| of Z_sim(T − ΔT) against Martin &
/// Moyce's Z(T) least over their points with T ≤ 3 (a minimax, as the target is a worst error;
/// of equal fits the smaller |ΔT|).
fn fit_time_shift(front: &[FrontSample]) -> Result<TimeShift, String> {
    let points: Vec<(f64, f64)> = MARTIN_MOYCE
        .iter()
        .copied()
        .filter(|&(t, _)| t <= 3.0)
        .collect();
    let errors = |dt: f64| -> Result<Vec<[f64; 2]>, String> {
        points
            .iter()
            .map(|&(tr, zr)| interpolate(front, tr - dt).map(|z| [tr, 100.0 * (z - zr) / zr]))
            .collect()
    };
    let worst = |e: &[[f64; 2]]| e.iter().map(|p| p[1].abs()).fold(0.0, f64::max);
    let at = |dt: f64| {
        let e = errors(dt).map_err(|e| format!("at ΔT = {dt:+.3}: {e}"))?;
        Ok::<_, String>((dt, worst(&e), e))
    };
    let n = (MAX_TIME_SHIFT / TIME_SHIFT_STEP).round() as i64;
    let mut best = at(0.0)?;
    // From ΔT = 0 outwards, alternating sides, so that of equal fits the smaller |ΔT| wins.
    for k in (1..=n).flat_map(|k| [k, -k]) {
        let fit = at(k as f64 * TIME_SHIFT_STEP)?;
        if fit.1 < best.1 {
            best = fit;
        }
    }
    let (dt, w, errors_pct) = best;
    Ok(TimeShift {
        dt,
        at_bound: (dt.abs() - MAX_TIME_SHIFT).abs() < 0.5 * TIME_SHIFT_STEP,
        errors_pct,
        worst_abs_error_pct_t_le_3: w,
    })
}

/// The simulated Z at `tr` by linear interpolation between the snapshots that bracket it.
fn interpolate(front: &[FrontSample], tr: f64) -> Result<f64, String> {
    let (t0, t1) = (front[0].big_t, front[front.len() - 1].big_t);
    if tr < t0 || tr > t1 {
        return Err(format!(
            "the snapshots span T = {t0:.3} to {t1:.3} and do not bracket T = {tr}"
        ));
    }
    let i = front.partition_point(|s| s.big_t <= tr);
    // front[i - 1].big_t <= tr; front[i].big_t > tr unless tr is the last snapshot's T.
    let lo = &front[i - 1];
    if i == front.len() || lo.big_t == tr {
        return Ok(lo.z);
    }
    let hi = &front[i];
    let gap = hi.big_t - lo.big_t;
    if gap > 1.0 / MIN_SNAPSHOTS_PER_T {
        return Err(format!(
            "the snapshots bracketing T = {tr} are ΔT = {gap:.3} apart: fewer than \
             {MIN_SNAPSHOTS_PER_T} snapshots per unit of T (raise output.snapshot_rate)"
        ));
    }
    let w = (tr - lo.big_t) / gap;
    Ok(lo.z + w * (hi.z - lo.z))
}

/// The largest x of the fluid particles with y < 2·dp in one cloud, or `None` if there is none.
fn front_of(m: &crate::log_reader::Message, dp: f64) -> Result<Option<f64>, String> {
    let v = m.json().ok_or("the message is not JSON")?;
    let fields = crate::diff::decode_cloud(&v)?;
    let get = |n: &str| fields.iter().find(|f| f.0 == n).map(|f| &f.1);
    let (Some(x), Some(y)) = (get("x"), get("y")) else {
        return Err("the cloud has no x or y field".into());
    };
    let kind = get("kind");
    let fluid = particle_layout::KIND_FLUID as f64;
    let band = 2.0 * dp;
    Ok((0..x.len())
        .filter(|&i| kind.is_none_or(|k| k[i] == fluid))
        .filter(|&i| y[i] < band && x[i].is_finite())
        .map(|i| x[i])
        .reduce(f64::max))
}
