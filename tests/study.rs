//! `wavetank-analyze study` on a small real sweep (coarse, short): one row per run with the
//! measured amplitude, wavelength and period against theory, and the figures; then on the same
//! directory with one log deleted and another cut in half: both runs are reported as such and
//! the study goes on.

mod common;

use std::path::Path;
use std::process::Command;

use serde_json::{json, Value};

use common::{analyzer_bin, fresh_dir, skip, solver_bin};

/// A 3 m flume at h/dp = 5 (the coarsest `check` accepts), 4.5 s: about 2.5 flap periods in
/// W1's window, enough for the harmonic fit.
fn sweep_file(dir: &Path) -> std::path::PathBuf {
    let sweep = json!({"name": "smoke", "base": {
        "name": "smoke", "tank": {"length": 3.0, "height": 0.2, "water_depth": 0.1},
        "wavemaker": {"kind": "flap", "amplitude": 0.01, "period": 0.8, "ramp": 0.5},
        "resolution": {"dp": 0.02}, "scheme": "modern", "physics": {}, "duration": 4.5,
        "gauges": [{"name": "W1", "x": 0.3}, {"name": "W2", "x": 0.5}, {"name": "W3", "x": 0.7}],
        "output": {"gauge_rate": 50.0, "surface_rate": 10.0, "snapshot_rate": 0.5,
                   "energy_rate": 20.0}},
        "grid": {"wavemaker.amplitude": [0.006, 0.01]}});
    let p = dir.join("smoke.json");
    std::fs::write(&p, sweep.to_string()).unwrap();
    p
}

fn study(bin: &Path, dir: &Path, plots: Option<&Path>) -> (Option<i32>, Value, String) {
    let mut cmd = Command::new(bin);
    cmd.arg("study").arg(dir).arg("--json");
    if let Some(p) = plots {
        cmd.arg("--plots").arg(p);
    }
    let o = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    let v: Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("study --json: {e}\n{stderr}"));
    (o.status.code(), v, stderr)
}

#[test]
fn study_of_a_small_real_sweep_and_of_one_with_missing_and_cut_logs() {
    let Some(bin) = analyzer_bin() else {
        skip("wavetank-analyze is not built: the study test did not run");
        return;
    };
    let dir = fresh_dir("study-smoke");
    let out = dir.join("out");
    let o = Command::new(solver_bin())
        .arg("sweep")
        .arg(sweep_file(&dir))
        .arg("--out-dir")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let plots = dir.join("plots");
    let (code, v, stderr) = study(&bin, &out, Some(&plots));
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(v["study"], "smoke");
    let rows = v["runs"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "one row per run");
    for (r, amp) in rows.iter().zip([0.006, 0.01]) {
        assert_eq!(r["overrides"]["wavemaker.amplitude"], amp);
        assert_eq!(r["status"], "finished");
        assert_eq!(r["gauge"], "W1");
        assert!(r["problem"].is_null());
        // Measured against theory: within 25 % at this coarse resolution (the solver's accuracy
        // is validated elsewhere; here the numbers must be there and sensible).
        for (k, tol) in [
            ("a_error_pct", 25.0),
            ("lambda_error_pct", 25.0),
            ("period_error_pct", 5.0),
        ] {
            let e = r[k]
                .as_f64()
                .unwrap_or_else(|| panic!("{k} missing in {r}"));
            assert!(e.abs() < tol, "{k} = {e} in {r}");
        }
        assert!(r["a_theory_shallow"].is_number() && r["lambda_shallow"].is_number());
    }
    // a grows with A_f, λ does not depend on it.
    let a: Vec<f64> = rows
        .iter()
        .map(|r| r["a_numerical"].as_f64().unwrap())
        .collect();
    assert!(a[1] > a[0] * 1.4, "{a:?}");
    for (f, label) in [
        ("w1_time_histories.svg", "W1"),
        ("amplitude_a.svg", "Eq. (15)"),
        ("amplitude_lambda.svg", "full dispersion"),
    ] {
        let svg = std::fs::read_to_string(plots.join(f)).unwrap();
        assert!(svg.contains("<svg") && svg.contains(label), "{f}");
        assert!(
            svg.contains("<circle") || f.starts_with("w1"),
            "{f} has no points"
        );
    }

    // Delete run 0's log and cut run 1's in half: both reported, the study goes on.
    let log = |i: usize| out.join(rows[i]["log"].as_str().unwrap());
    std::fs::remove_file(log(0)).unwrap();
    let bytes = std::fs::read(log(1)).unwrap();
    std::fs::write(log(1), &bytes[..bytes.len() / 2]).unwrap();
    let (code, v, stderr) = study(&bin, &out, None);
    let rows = v["runs"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let p0 = rows[0]["problem"].as_str().unwrap();
    assert!(p0.contains("missing"), "{p0}");
    assert!(rows[0]["a_numerical"].is_null());
    let p1 = rows[1]["problem"].as_str().unwrap();
    assert!(p1.contains("truncated") || p1.contains("cut"), "{p1}");
    assert!(
        stderr.contains("run 0") && stderr.contains("run 1"),
        "{stderr}"
    );
    assert!(matches!(code, Some(0) | Some(1)), "{stderr}");
}
