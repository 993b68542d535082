//! `wavetank bench` through the real binary: one small size gives one consistent result
//! (DESIGN.md §4's keys), and bad flags are refused with exit 2 naming the flag. Speed is never
//! asserted: the machines are shared and noisy.

use std::process::{Command, Output};

use serde_json::Value;

fn wavetank(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wavetank"))
        .args(args)
        .output()
        .expect("the wavetank binary runs")
}

#[test]
fn a_small_bench_gives_one_consistent_result() {
    let out = wavetank(&["bench", "--particles", "2000", "--steps", "5", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let results = v["results"].as_array().expect("results");
    assert_eq!(results.len(), 1);
    let r = &results[0];
    let particles = r["particles"].as_f64().unwrap();
    assert!((particles / 2000.0 - 1.0).abs() <= 0.15, "{particles}");
    assert_eq!(r["steps"], 5);
    let seconds = r["seconds"].as_f64().unwrap();
    let rate = r["particle_steps_per_second"].as_f64().unwrap();
    let rate_all = r["particle_steps_per_second_all"].as_f64().unwrap();
    assert!(seconds > 0.0 && rate > 0.0 && rate_all >= rate, "{r}");
    let expected = particles * 5.0 / seconds;
    assert!((rate / expected - 1.0).abs() < 1e-9, "{rate} vs {expected}");
    let walls = r["wall_particles"].as_f64().unwrap();
    let expected_all = (particles + walls) * 5.0 / seconds;
    assert!((rate_all / expected_all - 1.0).abs() < 1e-9);
    for key in ["bytes_per_particle", "threads", "evaluations_per_step"] {
        assert!(r[key].as_f64().is_some_and(|x| x > 0.0), "{key}: {r}");
    }
    assert_eq!(r["scheme"], "modern");
    assert_eq!(r["with_log"], false);
    let phases = r["phases"].as_object().expect("phases");
    for name in [
        "neighbours",
        "wall_pressure",
        "pair_loop",
        "integration",
        "sampling",
    ] {
        assert!(phases[name].as_f64().is_some_and(|s| s >= 0.0), "{name}");
    }
    let sum: f64 = phases.values().map(|s| s.as_f64().unwrap()).sum();
    assert!(sum <= seconds, "phases {sum} s of {seconds} s");
}

/// `--set` travels to the child process that measures and is recorded in its result.
#[test]
fn a_set_reaches_the_measuring_child_and_is_recorded() {
    let set = "physics.correction_near_walls=false";
    let out = wavetank(&[
        "bench",
        "--particles",
        "2000",
        "--steps",
        "3",
        "--scheme",
        "consistent",
        "--set",
        set,
        "--json",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    let r = &v["results"][0];
    assert_eq!(r["set"], serde_json::json!([set]), "{r}");
    assert_eq!(r["scheme"], "consistent");
}

#[test]
fn bad_bench_flags_exit_2_naming_the_flag() {
    for (args, flag) in [
        (&["bench", "--particles", "0"][..], "--particles"),
        (&["bench", "--threads", "0"][..], "--threads"),
        (&["bench", "--sim-time", "-1"][..], "--sim-time"),
        (&["bench", "--steps", "0"][..], "--steps"),
        (
            &["bench", "--particles", "100", "--scheme", "ancient"][..],
            "--scheme",
        ),
        (
            &["bench", "--particles", "100", "--set", "duration=1"][..],
            "--steps",
        ),
        (
            &["bench", "--particles", "2000", "--set", "physics.cfl=2"][..],
            "--set physics.cfl=2",
        ),
    ] {
        let out = wavetank(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(flag), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}
