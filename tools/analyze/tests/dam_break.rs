//! `report` on dam-break logs: the surge front from `/particles` against Martin & Moyce (1952).
//! A synthetic log whose fluid front follows a known Z(T) must come back within 0.5 %; a real
//! solver run of cases/dam_break.json (when the `wavetank` binary is built) must give numbers.

mod common;

use std::path::Path;

use common::*;
use serde_json::{json, Value};
use wavetank::messages::{self, particle_layout};

use wavetank::theory::MARTIN_MOYCE as MM;
const G: f64 = 9.81;

/// The known front of the synthetic log: smooth and curved, so interpolation is exercised.
fn z_known(big_t: f64) -> f64 {
    1.0 + 0.8 * big_t + 0.12 * big_t * big_t
}

fn dam_case(a: f64, depth: f64, dp: f64, duration: f64, snapshot_rate: f64) -> Value {
    json!({
        "name": "synthetic_dam_break",
        "description": "synthetic dam-break log written by the analyzer's tests",
        "tank": {"length": 0.6, "height": 0.3, "water_depth": depth, "water_length": a},
        "resolution": {"dp": dp},
        "scheme": "modern",
        "physics": {
            "kernel": "wendland", "h_over_dp": 1.5, "rho0": 1000.0, "gamma": 7.0,
            "sound_speed": 14.0, "gravity": G,
            "viscosity": {"kind": "artificial", "alpha": 0.01, "beta": 0.0, "tau": 0.0},
            "density_diffusion": {"kind": "fourtakas", "delta": 0.1},
            "boundary": {"kind": "wall_particles"},
            "integrator": "leapfrog", "cfl": 0.2
        },
        "duration": duration,
        "gauges": [],
        "output": {"gauge_rate": 100.0, "surface_rate": 20.0, "snapshot_rate": snapshot_rate, "energy_rate": 100.0, "flush_interval": 2.0}
    })
}

/// Write a dam-break log whose front (largest x of fluid within 2 dp of the bed) is a·z_known(T).
/// Decoys that must not count: fluid above the bed band reaching further, and wall particles.
fn write_dam_log(path: &Path, depth: f64, snapshot_rate: f64) {
    write_dam_log_with(path, depth, snapshot_rate, z_known)
}

/// Martin & Moyce's Z(T), linear between their points and beyond them.
fn z_martin_moyce(big_t: f64) -> f64 {
    let i = MM.partition_point(|p| p.0 <= big_t).clamp(1, MM.len() - 1);
    let ((t0, z0), (t1, z1)) = (MM[i - 1], MM[i]);
    z0 + (big_t - t0) * (z1 - z0) / (t1 - t0)
}

fn write_dam_log_with(path: &Path, depth: f64, snapshot_rate: f64, z_of: fn(f64) -> f64) {
    let (a, dp, duration) = (0.1, 0.004, 0.25);
    let scale = (2.0 * G / a).sqrt();
    let mut w = LogWriter::create(path);
    w.run("running", 0.0);
    w.case(&dam_case(a, depth, dp, duration, snapshot_rate));
    w.channel::<messages::PointCloud>(messages::TOPIC_PARTICLES, &[]);
    let n = (duration * snapshot_rate).round() as usize;
    for i in 0..=n {
        let t = i as f64 / snapshot_rate;
        let front = a * z_of(t * scale);
        let mut pts = Vec::new();
        // A thin layer on the bed up to the front, and a thicker body behind it.
        let nx = 60;
        for j in 0..=nx {
            let x = front * j as f64 / nx as f64;
            pts.push((x, 0.5 * dp, particle_layout::KIND_FLUID));
            pts.push((x, 1.5 * dp, particle_layout::KIND_FLUID));
            if x < 0.5 * front {
                pts.push((x, 10.0 * dp, particle_layout::KIND_FLUID));
            }
        }
        // Decoys: a fluid splash above the band ahead of the front, wall particles on the bed.
        pts.push((front + 0.05, 2.2 * dp, particle_layout::KIND_FLUID));
        for j in 0..150 {
            pts.push((j as f64 * dp, -0.5 * dp, particle_layout::KIND_BOUNDARY));
            pts.push((j as f64 * dp, 0.5 * dp, particle_layout::KIND_BOUNDARY));
        }
        w.write(messages::TOPIC_PARTICLES, t, &cloud_of(t, &pts));
    }
    w.run("finished", duration);
    w.finish();
}

#[test]
fn the_fitted_time_shift_finds_a_front_that_leads_and_stops_at_its_bound() {
    // A front that is Martin & Moyce's 0.2 earlier in T: one shift of ΔT = 0.2 fits it. The
    // snapshots come at 1 kHz (ΔT = 0.014 apart), so interpolating across the kinks of the
    // piecewise-linear reference leaves well under 0.1 %.
    fn leads_by_0_2(t: f64) -> f64 {
        z_martin_moyce(t + 0.2)
    }
    fn leads_by_0_5(t: f64) -> f64 {
        z_martin_moyce(t + 0.5)
    }
    let dir = scratch("dam_break_shift");
    let log = dir.join("dam.mcap");
    write_dam_log_with(&log, 0.2, 1000.0, leads_by_0_2);
    let r = report_json(&log, &[]);
    let d = &r["dam_break"];
    assert!(
        d["time_shift_reason"].is_null(),
        "{}",
        d["time_shift_reason"]
    );
    let f = &d["time_shift"];
    let dt = f["dT"].as_f64().unwrap();
    let w = f["worst_abs_error_pct_t_le_3"].as_f64().unwrap();
    eprintln!(
        "leads by 0.2: ΔT {dt}, worst {w} %, unshifted {}",
        d["worst_abs_error_pct_t_le_3"]
    );
    assert!((dt - 0.2).abs() < 0.002, "ΔT {dt}");
    assert!(w < 0.1, "worst after the shift {w} %");
    assert!(d["worst_abs_error_pct_t_le_3"].as_f64().unwrap() > 5.0);
    assert_eq!(f["at_bound"], false);
    assert_eq!(f["errors_pct"].as_array().unwrap().len(), MM.len());

    // 0.5 ahead: the shift stops at +0.3 and says so; what is left is the rest of the lead.
    write_dam_log_with(&log, 0.2, 1000.0, leads_by_0_5);
    let r = report_json(&log, &[]);
    let f = &r["dam_break"]["time_shift"];
    assert_eq!(f["dT"].as_f64().unwrap(), 0.3);
    assert_eq!(f["at_bound"], true);
    assert!(f["worst_abs_error_pct_t_le_3"].as_f64().unwrap() > 3.0);
    let out = stdout(&analyze(&["report", log.to_str().unwrap()]));
    assert!(out.contains("ΔT = +0.300 (at its bound)"), "{out}");
}

#[test]
fn synthetic_front_comes_back_within_half_a_percent() {
    let dir = scratch("dam_break_synthetic");
    let log = dir.join("dam.mcap");
    write_dam_log(&log, 0.2, 100.0);
    let r = report_json(&log, &[]);
    let d = &r["dam_break"];
    assert!(d.is_object(), "no dam_break: {r}");
    assert!(d["reason"].is_null(), "{}", d["reason"]);
    assert!(
        d["height_ratio_reason"].is_null(),
        "{}",
        d["height_ratio_reason"]
    );
    assert!((d["height_ratio"].as_f64().unwrap() - 2.0).abs() < 1e-12);
    assert!((d["time_scale"].as_f64().unwrap() - (2.0 * G / 0.1f64).sqrt()).abs() < 1e-12);
    assert_eq!(d["snapshots"], 26);
    let pts = d["points"].as_array().unwrap();
    assert_eq!(pts.len(), MM.len());
    let mut worst: f64 = 0.0;
    for (p, &(t, z_ref)) in pts.iter().zip(&MM) {
        assert!(p["reason"].is_null(), "T = {t}: {}", p["reason"]);
        assert_eq!(p["T"].as_f64().unwrap(), t);
        assert_eq!(p["z_ref"].as_f64().unwrap(), z_ref);
        let zs = p["z_sim"].as_f64().unwrap();
        let rel = (zs - z_known(t)).abs() / z_known(t);
        eprintln!(
            "T = {t}: Z_sim {zs:.5}, known {:.5} ({:.3} %), error vs M&M {:.2} %",
            z_known(t),
            100.0 * rel,
            p["error_pct"].as_f64().unwrap()
        );
        worst = worst.max(rel);
        assert!(rel < 0.005, "T = {t}: Z_sim {zs} vs known {}", z_known(t));
        let e = p["error_pct"].as_f64().unwrap();
        assert!((e - 100.0 * (zs - z_ref) / z_ref).abs() < 1e-9);
        assert!((p["z_ritter"].as_f64().unwrap() - (1.0 + 2.0 * t)).abs() < 1e-12);
    }
    eprintln!(
        "worst deviation from the known front: {:.4} %",
        100.0 * worst
    );
    // The worst |error| against Martin & Moyce, recomputed from the known front.
    let worst_known = |lim: f64| {
        MM.iter()
            .filter(|p| p.0 <= lim)
            .map(|&(t, z)| (100.0 * (z_known(t) - z) / z).abs())
            .fold(0.0, f64::max)
    };
    let w25 = d["worst_abs_error_pct_t_le_2_5"].as_f64().unwrap();
    let w3 = d["worst_abs_error_pct_t_le_3"].as_f64().unwrap();
    assert!(
        (w25 - worst_known(2.5)).abs() < 0.5,
        "{w25} vs {}",
        worst_known(2.5)
    );
    assert!(
        (w3 - worst_known(3.0)).abs() < 0.5,
        "{w3} vs {}",
        worst_known(3.0)
    );
    assert!(w3 >= w25);

    // The human table and the figure.
    let plots = dir.join("plots");
    let o = analyze(&[
        "report",
        log.to_str().unwrap(),
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("dam break: a 0.1000 m"), "{out}");
    assert!(
        out.contains("worst |error| against Martin & Moyce"),
        "{out}"
    );
    let svg = std::fs::read_to_string(plots.join("dam_break.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Martin &amp; Moyce"));
}

#[test]
fn sparse_snapshots_and_a_short_column_give_reasons() {
    let dir = scratch("dam_break_sparse");
    let log = dir.join("sparse.mcap");
    // 8 Hz: ΔT = 1.75 between snapshots, a column 1.5a high.
    write_dam_log(&log, 0.15, 8.0);
    let r = report_json(&log, &[]);
    let d = &r["dam_break"];
    assert!(d["reason"].is_null(), "{}", d["reason"]);
    let why = d["height_ratio_reason"]
        .as_str()
        .expect("height ratio reason");
    assert!(why.contains("not 2a"), "{why}");
    for p in d["points"].as_array().unwrap() {
        assert!(p["z_sim"].is_null(), "{p}");
        let why = p["reason"].as_str().unwrap();
        assert!(why.contains("per unit of T"), "{why}");
    }
    assert!(d["worst_abs_error_pct_t_le_3"].is_null());
    assert!(d["worst_reason"].is_string());

    // A wave log is no dam break.
    let wave = dir.join("wave.mcap");
    Synthetic {
        duration: 12.0,
        ..Default::default()
    }
    .write(&wave, None);
    let r = report_json(&wave, &[]);
    assert!(r["dam_break"].is_null(), "{}", r["dam_break"]);
}

#[test]
fn real_dam_break_log_gives_the_front() {
    let dir = scratch("dam_break_solver");
    let log = dir.join("dam_break.mcap");
    let case = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cases/dam_break.json");
    if run_solver(&[
        "run",
        case,
        "--set",
        "output.snapshot_rate=100",
        "--duration",
        "0.25",
        "--dp",
        "0.008",
        "--out",
        log.to_str().unwrap(),
        "--force",
        "--quiet",
    ])
    .is_none()
    {
        return;
    }
    let r = report_json(&log, &[]);
    let d = &r["dam_break"];
    assert!(d.is_object(), "no dam_break: {r}");
    assert!(d["reason"].is_null(), "{}", d["reason"]);
    assert_eq!(d["a"], 0.1);
    assert!(d["height_ratio_reason"].is_null());
    assert!(d["snapshots"].as_u64().unwrap() >= 20);
    for p in d["points"].as_array().unwrap() {
        let zs = p["z_sim"].as_f64().unwrap_or_else(|| panic!("{p}"));
        let e = p["error_pct"].as_f64().unwrap();
        assert!(zs.is_finite() && e.is_finite(), "{p}");
        // The front has moved out but not past Ritter's ideal front.
        assert!(
            zs > 1.0 && zs < p["z_ritter"].as_f64().unwrap() * 1.05,
            "{p}"
        );
        eprintln!(
            "T = {}: Z_sim {zs:.3}, Martin & Moyce {}, error {e:+.2} %",
            p["T"], p["z_ref"]
        );
    }
    for k in ["worst_abs_error_pct_t_le_2_5", "worst_abs_error_pct_t_le_3"] {
        let v = d[k].as_f64().unwrap_or_else(|| panic!("{k}: {d}"));
        assert!(v.is_finite(), "{k} = {v}");
        eprintln!("{k} = {v:.2} %");
    }
    assert!(r["energy"]["after_ramp_reason"].is_string());
}
