//! `report` on synthetic logs of known waves: every estimator must return what was put in
//! (heights, periods and wavelengths within 0.5 %, the reflected height within 5 %, the energy
//! budget exactly), through noise, a reflected wave and a wavelength deliberately 2 % off the
//! theory's, so that an estimator cannot pass by echoing linear theory; and where a log lacks
//! what a number needs, the number is null with a reason.

mod common;

use common::*;
use serde_json::Value;
use wavetank::theory::WaveTheory;

fn num(v: &Value, p: &str) -> f64 {
    v.pointer(p).and_then(Value::as_f64).unwrap_or_else(|| {
        panic!(
            "{p} is not a number in {}",
            serde_json::to_string_pretty(v).unwrap()
        )
    })
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn incident_and_reflected_waves_with_noise_come_back() {
    let dir = scratch("report_reflected");
    let log = dir.join("wave.mcap");
    let s = Synthetic::default();
    s.write(&log, None);
    let f = s.field();
    let r = report_json(&log, &[]);
    let gauges = r["gauges"].as_array().unwrap();
    assert_eq!(gauges.len(), 3);
    for g in gauges {
        let name = g["name"].as_str().unwrap();
        assert!(g["reason"].is_null(), "{name}: {}", g["reason"]);
        let h = g["height"].as_f64().unwrap();
        let t = g["period"].as_f64().unwrap();
        eprintln!(
            "{name}: H {h} (true {}), T {t} (true {})",
            2.0 * f.a,
            s.period
        );
        assert!(
            rel(h, 2.0 * f.a) < 0.005,
            "{name}: height {h} vs {}",
            2.0 * f.a
        );
        assert!(
            rel(t, s.period) < 0.005,
            "{name}: period {t} vs {}",
            s.period
        );
        let tp = g["period_spectral"].as_f64().unwrap();
        assert!(rel(tp, s.period) < 0.01, "{name}: spectral period {tp}");
        // The height error is against Eq. (15), which the synthetic wave misses by 10 % on purpose.
        let e = g["height_error_pct"].as_f64().unwrap();
        assert!(
            (e - 100.0 * (s.a_factor - 1.0)).abs() < 0.5,
            "{name}: height error {e} %"
        );
    }
    let lm = num(&r, "/wavelength/measured");
    eprintln!("wavelength {lm} (true {})", f.wavelength);
    assert!(
        rel(lm, f.wavelength) < 0.005,
        "wavelength {lm} vs {}",
        f.wavelength
    );
    assert!((num(&r, "/wavelength/theory") - s.theory().wavelength).abs() < 1e-12);
    assert!((num(&r, "/wavelength/error_pct") - 2.0).abs() < 0.5);
    // The Stokes wavelength is taken at the measured height (here the true one within 0.5 %).
    let th = s.theory();
    let k3 = wavetank::theory::wavenumber_stokes3(th.sigma, th.depth, th.gravity, f.a);
    let l3 = num(&r, "/wavelength/theory_stokes3");
    assert!(
        rel(l3, 2.0 * std::f64::consts::PI / k3) < 1e-4,
        "Stokes λ {l3}"
    );
    assert!(l3 > th.wavelength, "a finite wave is longer: {l3}");
    let e3 = num(&r, "/wavelength/error_stokes3_pct");
    assert!(
        (e3 - 100.0 * (lm / l3 - 1.0)).abs() < 1e-9,
        "Stokes error {e3}"
    );
    let u = num(&r, "/wavelength/ursell_measured");
    let want = 2.0 * f.a * th.wavelength.powi(2) / th.depth.powi(3);
    assert!(rel(u, want) < 0.01, "Ursell {u} vs {want}");
    let kr = num(&r, "/reflection/coefficient");
    let hi = num(&r, "/reflection/incident_height");
    eprintln!("reflection {kr} (true {}), incident H {hi}", s.r);
    assert!(
        (kr - s.r).abs() < 0.02,
        "reflection coefficient {kr} vs {}",
        s.r
    );
    assert!(rel(hi, 2.0 * f.a) < 0.005, "incident height {hi}");
    assert!(rel(num(&r, "/reflection/reflected_height"), 2.0 * s.r * f.a) < 0.05);
    assert!(r["reflection"]["method"]
        .as_str()
        .unwrap()
        .contains("Mansard"));
    // /surface: the same wave measured in x.
    let ls = num(&r, "/wavelength/surface_measured");
    eprintln!(
        "surface wavelength {ls}, Eq.17 RMS/a {}",
        r["eq17"]["rms_relative"]
    );
    assert!(rel(ls, f.wavelength) < 0.005, "surface wavelength {ls}");
    // Eq. (17) at the theory's k: the 2 % longer wave drifts out of phase across the stretch,
    // so the residual is well above the noise; the measured-k residual would be the noise.
    assert!(num(&r, "/eq17/rms_relative") > 0.05);
    // At the measured k only the reflected wave (absent in the fitted stretch) and the noise
    // remain: the residual is the 2 % noise.
    let qm = num(&r, "/eq17/rms_relative_measured_k");
    assert!(
        (qm - 0.02).abs() < 0.002,
        "Eq. 17 RMS/a at the measured k: {qm}"
    );
    // Energy budget: flap work P t, total 0.9 P t → 10 % dissipated; mass drifts 1e-6/s.
    assert!((num(&r, "/energy/dissipated_pct_of_flap_work") - 10.0).abs() < 1e-6);
    assert!((num(&r, "/energy/mass_drift_pct") - 100.0 * 1e-6 * s.duration).abs() < 1e-6);
    // After the ramp, over whole periods: the synthetic budget dissipates 10 % at every instant.
    let n = ((s.duration - s.ramp) / s.period).floor();
    assert_eq!(num(&r, "/energy/after_ramp_periods"), n);
    assert!((num(&r, "/energy/after_ramp_window/1") - (s.ramp + n * s.period)).abs() < 1e-9);
    assert!((num(&r, "/energy/after_ramp_flap_work") - 0.05 * n * s.period).abs() < 1e-9);
    assert!((num(&r, "/energy/after_ramp_dissipated_pct_of_flap_work") - 10.0).abs() < 1e-6);
    assert!((num(&r, "/energy/before_ramp_dissipated") - 0.1 * 0.05 * s.ramp).abs() < 1e-9);
    assert!(r["energy"]["after_ramp_reason"].is_null());
    // It dissipates at every instant, so at no moment did the water gain more than the flap gave.
    assert_eq!(num(&r, "/energy/after_ramp_max_created"), 0.0);
    assert!(r["dam_break"].is_null());
    assert!(r["decay"]["reason"].is_null());
    assert!(num(&r, "/decay/pct_per_wavelength").abs() < 1.0);
    assert_eq!(r["format_version"], "1");
    assert_eq!(r["status"], "finished");
}

#[test]
fn progressive_wave_alone_height_within_half_a_percent() {
    let dir = scratch("report_progressive");
    let log = dir.join("wave.mcap");
    let s = Synthetic {
        r: 0.0,
        seed: 777,
        ..Synthetic::default()
    };
    s.write(&log, None);
    let f = s.field();
    let r = report_json(&log, &[]);
    for g in r["gauges"].as_array().unwrap() {
        let h = g["height"].as_f64().unwrap();
        assert!(
            rel(h, 2.0 * f.a) < 0.005,
            "{}: height {h} vs {}",
            g["name"],
            2.0 * f.a
        );
    }
    let kr = num(&r, "/reflection/coefficient");
    assert!(kr < 0.02, "no reflected wave, yet K_r = {kr}");
    // Without reflection Eq. (17) with the measured k would fit to the noise; at the theory k it
    // cannot, as above. The surface wavelength still comes back.
    assert!(rel(num(&r, "/wavelength/surface_measured"), f.wavelength) < 0.005);
}

#[test]
fn exact_theory_wave_fits_eq17_to_the_noise() {
    let dir = scratch("report_eq17");
    let log = dir.join("wave.mcap");
    let s = Synthetic {
        r: 0.0,
        wavelength_factor: 1.0,
        a_factor: 1.0,
        seed: 99,
        ..Synthetic::default()
    };
    s.write(&log, None);
    let r = report_json(&log, &[]);
    let q = num(&r, "/eq17/rms_relative");
    // Residual = noise: 0.02 a RMS relative to a.
    assert!((q - 0.02).abs() < 0.002, "Eq. 17 RMS/a {q}");
    for g in r["gauges"].as_array().unwrap() {
        assert!(g["height_error_pct"].as_f64().unwrap().abs() < 0.5);
        assert!(g["period_error_pct"].as_f64().unwrap().abs() < 0.5);
    }
    assert!(num(&r, "/wavelength/error_pct").abs() < 0.5);
}

#[test]
fn gauges_only_log_gives_gauge_results_and_reasons_for_the_rest() {
    let dir = scratch("report_gauges_only");
    let log = dir.join("gauges.mcap");
    let s = Synthetic {
        all_channels: false,
        r: 0.0,
        ..Synthetic::default()
    };
    s.write(&log, None);
    let r = report_json(&log, &[]);
    for g in r["gauges"].as_array().unwrap() {
        assert!(g["height"].is_number() && g["period"].is_number(), "{g}");
    }
    assert!(r["wavelength"]["measured"].is_number());
    for (value, reason) in [
        ("/wavelength/surface_measured", "/wavelength/surface_reason"),
        ("/eq17/rms_relative", "/eq17/reason"),
        ("/energy/flap_work", "/energy/reason"),
        ("/energy/flap_mean_power", "/energy/flap_reason"),
    ] {
        assert!(
            r.pointer(value).unwrap().is_null(),
            "{value} should be null"
        );
        let why = r
            .pointer(reason)
            .and_then(Value::as_str)
            .unwrap_or_else(|| panic!("{reason} missing"));
        assert!(why.contains("no /"), "{reason}: {why}");
    }
    // No `run` record: read as format 1, with a warning.
    assert!(r["status"].is_null());
    assert!(r["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("format_version")));
}

#[test]
fn short_run_says_why_instead_of_printing_numbers() {
    let dir = scratch("report_short");
    let log = dir.join("short.mcap");
    // 8 s: the front reaches x = 6 m after about 6.4 s, so no gauge window holds two periods.
    let s = Synthetic {
        duration: 8.0,
        ..Synthetic::default()
    };
    s.write(&log, None);
    let o = analyze(&["report", log.to_str().unwrap(), "--json"]);
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    for g in r["gauges"].as_array().unwrap() {
        assert!(g["height"].is_null());
        assert!(
            g["reason"].as_str().unwrap().contains("window"),
            "{}",
            g["reason"]
        );
    }
    assert!(r["reflection"]["coefficient"].is_null());
    assert!(r["reflection"]["reason"]
        .as_str()
        .unwrap()
        .contains("too short"));
    assert!(r["wavelength"]["measured"].is_null() && r["wavelength"]["reason"].is_string());
    // Energy is still measured, so the analysis as a whole did not fail.
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

#[test]
fn window_override_replaces_the_case_window() {
    let dir = scratch("report_window");
    let log = dir.join("wave.mcap");
    Synthetic::default().write(&log, None);
    let r = report_json(&log, &["--window", "10:15"]);
    for g in r["gauges"].as_array().unwrap() {
        assert_eq!(g["window"], serde_json::json!([10.0, 15.0]));
        assert_eq!(g["window_source"], "override");
    }
    let o = analyze(&["report", log.to_str().unwrap(), "--window", "5:3"]);
    assert_eq!(code(&o), 2);
}

#[test]
fn table_and_plots() {
    let dir = scratch("report_plots");
    let log = dir.join("wave.mcap");
    Synthetic::default().write(&log, None);
    let plots = dir.join("plots");
    let o = analyze(&[
        "report",
        log.to_str().unwrap(),
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("W1") && out.contains("reflection: K_r"),
        "{out}"
    );
    let mut names: Vec<String> = std::fs::read_dir(&plots)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "energy.svg",
            "gauge_W1.svg",
            "gauge_W2.svg",
            "gauge_W3.svg",
            "surface.svg",
            "transfer.svg"
        ]
    );
    for n in names {
        let text = std::fs::read_to_string(plots.join(&n)).unwrap();
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{n} is not an SVG document"
        );
        assert!(
            text.contains("<polyline") || text.contains("<path"),
            "{n} draws no line"
        );
        assert!(text.contains("<text"), "{n} has no text");
    }
}

#[test]
fn two_gauges_use_goda_and_suzuki() {
    let dir = scratch("report_goda");
    let log = dir.join("wave.mcap");
    // 0.35 m apart = 0.19 λ: inside Goda & Suzuki's 0.05–0.45 λ.
    let s = Synthetic {
        gauges: vec![("A".into(), 6.0), ("B".into(), 6.35)],
        r: 0.15,
        seed: 4242,
        ..Synthetic::default()
    };
    s.write(&log, None);
    let r = report_json(&log, &[]);
    assert!(r["reflection"]["method"].as_str().unwrap().contains("Goda"));
    let kr = num(&r, "/reflection/coefficient");
    assert!((kr - 0.15).abs() < 0.02, "K_r {kr}");
    assert!(rel(num(&r, "/reflection/incident_height"), 2.0 * s.field().a) < 0.005);
    // Half a wavelength apart the two-gauge method is singular: a reason, not a number.
    let log2 = dir.join("half.mcap");
    let lam = s.field().wavelength;
    Synthetic {
        gauges: vec![("A".into(), 6.0), ("B".into(), 6.0 + lam / 2.0)],
        ..s.clone()
    }
    .write(&log2, None);
    let r = report_json(&log2, &[]);
    assert!(r["reflection"]["coefficient"].is_null());
    assert!(
        r["reflection"]["reason"].as_str().unwrap().contains("Goda"),
        "{}",
        r["reflection"]
    );
}

#[test]
fn a_dry_gauge_gets_a_reason_and_the_others_carry_on() {
    let dir = scratch("report_dry");
    let log = dir.join("wave.mcap");
    let s = Synthetic {
        dry: Some((2, 12.0)),
        seed: 5,
        ..Synthetic::default()
    };
    s.write(&log, None);
    let r = report_json(&log, &[]);
    let g = &r["gauges"].as_array().unwrap()[2];
    assert!(g["height"].is_null());
    assert!(g["reason"].as_str().unwrap().contains("dry"), "{g}");
    assert!(g["dry_samples"].as_u64().unwrap() > 100);
    assert_eq!(r["wavelength"]["gauges"], serde_json::json!(["W1", "W2"]));
    assert!(rel(num(&r, "/wavelength/measured"), s.field().wavelength) < 0.005);
    // The reflection window (after 12 s) sees W3 dry: two gauges remain, 0.35 m apart.
    assert_eq!(r["reflection"]["gauges"], serde_json::json!(["W1", "W2"]));
    assert!((num(&r, "/reflection/coefficient") - s.r).abs() < 0.02);
}

/// Without a wavemaker there is no theory k to unwrap the gauges' phases against, so the
/// analyzer takes the dispersion k of the fitted frequency, which depends on gravity: it must be
/// the case's `physics.gravity`, not the standard 9.81. Two gauges two wavelengths apart record
/// the same wave, so only that guide tells how many wavelengths lie between them. Here (g = 4,
/// h = 0.3 m, T = 1.5 s) the guide at g = 9.81 is 0.55 of the true k and would count one
/// wavelength, reporting twice the true one.
#[test]
fn without_a_wavemaker_the_phases_unwrap_with_the_case_gravity() {
    use std::f64::consts::PI;
    use wavetank::messages::{self, Gauge};
    let dir = scratch("report_gravity");
    let log = dir.join("gravity.mcap");
    let (gravity, depth, period, a) = (4.0, 0.3, 1.5, 0.01);
    let sigma = 2.0 * PI / period;
    let k = wavetank::theory::wavenumber(sigma, depth, gravity);
    let lambda = 2.0 * PI / k;
    let x1 = 1.0;
    let s = Synthetic {
        depth,
        gauges: vec![("W1".into(), x1), ("W2".into(), x1 + 2.0 * lambda)],
        ..Synthetic::default()
    };
    let mut case = case_json(&s);
    case["physics"]["gravity"] = serde_json::json!(gravity);
    case["wavemaker"] = Value::Null;
    let mut w = LogWriter::create(&log);
    w.case(&case);
    for (name, x) in &s.gauges {
        w.channel::<Gauge>(&messages::gauge_topic(name), &[("x", format!("{x}"))]);
    }
    let rate = 50.0;
    for i in 0..=(20.0 * rate) as usize {
        let t = i as f64 / rate;
        // η = a cos(kx − σt) at x1, and so also at x1 + 2λ.
        let eta = a * (k * x1 - sigma * t).cos();
        for (name, _) in &s.gauges {
            w.write(
                &messages::gauge_topic(name),
                t,
                &Gauge { t, eta: Some(eta) },
            );
        }
    }
    w.finish();
    let r = report_json(&log, &[]);
    assert!(r["theory"]["reason"].is_string(), "no wavemaker, no theory");
    assert!(
        r["wavelength"]["reason"].is_null(),
        "{}",
        r["wavelength"]["reason"]
    );
    let measured = num(&r, "/wavelength/measured");
    assert!(
        rel(measured, lambda) < 1e-9,
        "measured {measured} m, the g = {gravity} wavelength is {lambda} m"
    );
}

/// A gauge at the reflector (up a beach, inside an absorber, here at the end wall) has no
/// unreflected window: it is measured from the settled front on with both waves in its record,
/// says so, and stays out of the fits that assume a progressive wave over the flat bed
/// (reflection, wavelength, decay), which pick the gauges they pick without it.
#[test]
fn a_gauge_at_the_reflector_sees_both_waves_and_stays_out_of_the_flat_bed_fits() {
    let dir = scratch("report_beyond_reflector");
    let plain = Synthetic::default();
    let mut gauges = plain.gauges.clone();
    gauges.push(("E".into(), plain.length));
    let s = Synthetic {
        gauges,
        ..plain.clone()
    };
    let (log, log_plain) = (dir.join("wave.mcap"), dir.join("plain.mcap"));
    s.write(&log, None);
    plain.write(&log_plain, None);
    let r = report_json(&log, &[]);
    let e = r["gauges"]
        .as_array()
        .unwrap()
        .iter()
        .find(|g| g["name"] == "E")
        .expect("gauge E in the report");
    assert!(e["reason"].is_null(), "{e}");
    assert!(
        e["window_source"]
            .as_str()
            .unwrap()
            .contains("beyond the reflector"),
        "{e}"
    );
    // Incident a cos(kx − σt) and reflected r a cos(kx − σt + ψ) in phase at x_reflect: the
    // fitted height is 2a |1 + r e^{iψ}|.
    let f = s.field();
    let both = 2.0 * f.a * ((1.0 + s.r * s.psi.cos()).powi(2) + (s.r * s.psi.sin()).powi(2)).sqrt();
    let h = num(e, "/height");
    assert!(
        rel(h, both) < 0.005,
        "height at the reflector {h} vs {both}"
    );
    let th = s.theory();
    let t0 = th.ramp + s.length / th.group_velocity + 2.0 * th.period;
    assert!((num(e, "/window/0") - t0).abs() < 1e-9);
    // Nor does it enter the fits along the flat bed: phase → wavelength, ln H → decay.
    let rp = report_json(&log_plain, &[]);
    for fit in ["reflection", "wavelength", "decay"] {
        assert_eq!(r[fit]["gauges"], rp[fit]["gauges"], "{fit}");
    }
    assert!(rel(num(&r, "/wavelength/measured"), f.wavelength) < 0.005);
    // The noise differs (one more gauge draws from the generator), so the coefficient is held
    // to the true one as in the other reflection tests.
    assert!((num(&r, "/reflection/coefficient") - s.r).abs() < 0.02);
}

/// A case whose depth is 20.4 dp: the solver fills 20 layers, and the report says so, with
/// Eq. (15) at the filled depth (the flap's stroke taken at that level) beside the case's.
#[test]
fn a_depth_off_the_lattice_is_reported_with_the_theory_at_the_filled_depth() {
    let dir = scratch("report_filled_depth");
    let s = Synthetic {
        layers: 20.4,
        ..Synthetic::default()
    };
    let path = dir.join("a.mcap");
    s.write(&path, None);
    let r = report_json(&path, &[]);
    let dp = s.depth / s.layers;
    let filled = num(&r, "/theory/filled_depth");
    assert!((filled - 20.0 * dp).abs() < 1e-12, "{filled}");
    let th = s.theory();
    let expected = WaveTheory::from_parts(
        s.period,
        s.amplitude * filled / s.depth,
        s.ramp,
        filled,
        9.81,
    );
    assert_eq!(num(&r, "/theory/height_filled"), expected.height);
    // Shallower water and a smaller stroke there: a lower wave than at the case's depth.
    assert!(expected.height < th.height);
    assert_eq!(
        num(&r, "/theory/height"),
        th.height,
        "the errors stay against the case"
    );
    let warned = r["warnings"].as_array().unwrap().iter().any(|w| {
        let w = w.as_str().unwrap();
        w.contains("tank.water_depth") && w.contains("resolution.dp")
    });
    assert!(warned, "{}", r["warnings"]);

    // On the lattice: neither the fields nor the warning.
    let on = dir.join("b.mcap");
    Synthetic::default().write(&on, None);
    let r = report_json(&on, &[]);
    assert!(r["theory"]["filled_depth"].is_null() && r["theory"]["height_filled"].is_null());
    assert!(!r["warnings"]
        .to_string()
        .contains("whole number of resolution.dp"));
}
