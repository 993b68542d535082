//! `report`, `--plots` and `diff` on a real log from the solver, since synthetic logs
//! (tests/common) only show that the analyzer reads what the tests write, not what the solver
//! writes. The `wavetank` binary is a different package's target: it sits beside this one when
//! it has been built (as `cargo test --workspace` does). When it is missing, the test says so on
//! stderr and passes without checking anything.

mod common;

use common::*;
use serde_json::Value;

#[test]
fn report_and_diff_on_a_real_solver_log() {
    let dir = scratch("solver_log");
    let case = dir.join("tiny.json");
    std::fs::write(
        &case,
        r#"{
  "name": "tiny",
  "tank": {"length": 2.0, "height": 0.3, "water_depth": 0.15},
  "wavemaker": {"kind": "flap", "amplitude": 0.008, "period": 0.8, "ramp": 0.3},
  "resolution": {"dp": 0.025},
  "scheme": "modern",
  "duration": 4.5,
  "gauges": [{"name": "W1", "x": 0.4}, {"name": "W2", "x": 0.55}],
  "output": {"gauge_rate": 50.0, "surface_rate": 10.0, "snapshot_rate": 1.0, "energy_rate": 20.0}
}"#,
    )
    .unwrap();
    let log = dir.join("tiny.mcap");
    if run_solver(&[
        "run",
        case.to_str().unwrap(),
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
    let gauges = r["gauges"].as_array().unwrap();
    assert_eq!(gauges.len(), 2);
    for g in gauges {
        assert!(
            g["height"].is_number() || g["reason"].is_string(),
            "gauge {} has neither a result nor a reason",
            g["name"]
        );
    }
    for part in ["wavelength", "eq17", "reflection", "decay"] {
        let p = &r[part];
        assert!(p.is_object(), "{part} missing");
        assert!(
            p.as_object().unwrap().values().any(Value::is_number) || p["reason"].is_string(),
            "{part} has neither a number nor a reason: {p}"
        );
    }
    // The tank and the run are long enough for W1's window to hold two periods, so W1 must
    // be measured, and forced waves have the flap's period.
    let w1 = &gauges[0];
    let (t, h) = (w1["period"].as_f64(), w1["height"].as_f64());
    assert!(t.is_some() && h.is_some(), "W1 not measured: {w1}");
    assert!(
        (t.unwrap() / 0.8 - 1.0).abs() < 0.1,
        "W1 period {t:?} far from the flap's 0.8 s"
    );
    assert!(h.unwrap() > 0.0);
    assert!(r["energy"]["flap_work"].is_number(), "{}", r["energy"]);
    // 4.5 s, ramp 0.3 s, T 0.8 s: five whole periods after the ramp.
    assert_eq!(r["energy"]["after_ramp_periods"], 5, "{}", r["energy"]);
    assert!(r["energy"]["after_ramp_dissipated"].is_number());
    assert!(r["dam_break"].is_null());
    assert_eq!(r["status"], "finished");

    let plots = dir.join("plots");
    let o = analyze(&[
        "report",
        log.to_str().unwrap(),
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert!(code(&o) == 0 || code(&o) == 1, "{}", stderr(&o));
    let files: Vec<_> = std::fs::read_dir(&plots)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(files.iter().any(|f| f.ends_with("energy.svg")), "{files:?}");
    assert!(
        files.iter().any(|f| f.ends_with("gauge_W1.svg")),
        "{files:?}"
    );
    for f in files {
        let t = std::fs::read_to_string(&f).unwrap();
        assert!(
            t.starts_with("<svg") && t.trim_end().ends_with("</svg>"),
            "{} is not SVG",
            f.display()
        );
    }

    let o = analyze(&["diff", log.to_str().unwrap(), log.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
    assert!(stdout(&o).contains("identical: yes"));

    // `info` says which code wrote the log: the solver's revision (a git hash, with -dirty
    // for a changed tree, or `unknown` outside git), never the placeholder of a missing key.
    let o = analyze(&["info", log.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = stdout(&o);
    let revision = text
        .split("(revision ")
        .nth(1)
        .and_then(|rest| rest.split(')').next())
        .unwrap_or_else(|| panic!("no revision in info: {text}"));
    let hash = revision.strip_suffix("-dirty").unwrap_or(revision);
    assert!(
        revision == "unknown" || (hash.len() >= 7 && hash.chars().all(|c| c.is_ascii_hexdigit())),
        "revision {revision:?}"
    );
}
