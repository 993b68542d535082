//! Bad input, through the real binary as a user meets it: every rule of the case file
//! (DESIGN.md §2) and every bad flag (§4) must give exit code 2, an error on stderr that names
//! the offending field so the user knows what to fix, no panic, and nothing written to the
//! output directory, so a refused run never leaves a partial log behind. Validation fails
//! before any simulation, so each test takes milliseconds.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::{json, Value};

const BIN: &str = env!("CARGO_BIN_EXE_wavetank");

/// A fresh, empty directory of this test process; removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "wavetank-bad-input-{}-{}-{tag}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn quickstart() -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/cases/quickstart.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

fn wavetank(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the wavetank binary runs")
}

fn entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

/// Runs `run CASE --out DIR/out/x.mcap` (and `check CASE`) with `extra` arguments on a case file
/// holding `text`, and asserts exit 2, every string of `expect` in stderr, no panic, and an empty
/// output directory. Returns run's stderr.
fn refuse_text(tag: &str, text: &str, extra: &[&str], expect: &[&str]) -> String {
    let tmp = TempDir::new(tag);
    let case = tmp.0.join("case.json");
    std::fs::write(&case, text).unwrap();
    let out_dir = tmp.0.join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let out = out_dir.join("x.mcap");
    let (case_s, out_s) = (case.to_str().unwrap(), out.to_str().unwrap());

    let mut args = vec!["run", case_s, "--out", out_s, "--quiet"];
    args.extend_from_slice(extra);
    let r = wavetank(&args, &tmp.0);
    let stderr = String::from_utf8_lossy(&r.stderr).into_owned();
    assert_eq!(
        r.status.code(),
        Some(2),
        "{tag}: run should exit 2 on bad input; stderr:\n{stderr}"
    );
    for e in expect {
        assert!(
            stderr.contains(e),
            "{tag}: stderr should contain {e:?}; got:\n{stderr}"
        );
    }
    assert!(!stderr.contains("panicked"), "{tag}: panic:\n{stderr}");
    assert!(
        entries(&out_dir).is_empty(),
        "{tag}: files written to the output directory: {:?}",
        entries(&out_dir)
    );
    assert_eq!(
        entries(&tmp.0).len(),
        2,
        "{tag}: files written beside the case: {:?}",
        entries(&tmp.0)
    );

    let mut args = vec!["check", case_s];
    args.extend_from_slice(extra);
    let c = wavetank(&args, &tmp.0);
    let cerr = String::from_utf8_lossy(&c.stderr);
    assert_eq!(
        c.status.code(),
        Some(2),
        "{tag}: check should exit 2 on bad input; stderr:\n{cerr}"
    );
    for e in expect {
        assert!(cerr.contains(e), "{tag}: check stderr lacks {e:?}:\n{cerr}");
    }
    assert!(!cerr.contains("panicked"), "{tag}: check panicked:\n{cerr}");
    stderr
}

/// The quickstart case changed by `edit`, refused with an error naming `field` as
/// `field: ...`.
fn refuse(tag: &str, field: &str, edit: impl FnOnce(&mut Value)) -> String {
    let mut case = quickstart();
    edit(&mut case);
    let text = serde_json::to_string_pretty(&case).unwrap();
    refuse_text(tag, &text, &[], &[&format!("{field}: ")])
}

/// Refused with a message that also states the allowed range or form (`hint`).
fn refuse_with(tag: &str, field: &str, hint: &str, edit: impl FnOnce(&mut Value)) {
    let err = refuse(tag, field, edit);
    assert!(err.contains(hint), "{tag}: stderr lacks {hint:?}:\n{err}");
}

fn remove(v: &mut Value, key: &str) {
    v.as_object_mut().unwrap().remove(key);
}

/// The quickstart itself is accepted, so every refusal below is due to its one edit.
#[test]
fn quickstart_is_valid() {
    let tmp = TempDir::new("valid");
    let r = wavetank(
        &[
            "check",
            concat!(env!("CARGO_MANIFEST_DIR"), "/cases/quickstart.json"),
        ],
        &tmp.0,
    );
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
}

// ---- malformed JSON, wrong types, unknown and missing keys ----

#[test]
fn malformed_json_gives_line_and_column() {
    let text = "{\n  \"name\": \"x\",\n  \"tank\": {,}\n}\n";
    refuse_text("malformed", text, &[], &["line 3, column 12"]);
}

#[test]
fn truncated_json_is_refused() {
    let text = serde_json::to_string_pretty(&quickstart()).unwrap();
    refuse_text(
        "truncated",
        &text[..text.len() / 2],
        &[],
        &["malformed JSON"],
    );
}

#[test]
fn empty_file_is_refused() {
    refuse_text("empty", "", &[], &["malformed JSON", "line 1"]);
}

#[test]
fn top_level_must_be_an_object() {
    refuse_text("toplist", "[1, 2]", &[], &["case: must be a JSON object"]);
}

#[test]
fn unknown_keys_anywhere() {
    refuse("unk-top", "colour", |c| c["colour"] = json!(1));
    refuse("unk-tank", "tank.width", |c| c["tank"]["width"] = json!(1));
    refuse("unk-beach", "tank.beach.angle", |c| {
        c["tank"]["beach"]["angle"] = json!(1)
    });
    refuse("unk-absorber", "tank.absorber.damping", |c| {
        c["tank"]["absorber"] = json!({"start": 4.5, "length": 0.5, "damping": 1})
    });
    refuse("unk-wavemaker", "wavemaker.phase", |c| {
        c["wavemaker"]["phase"] = json!(0)
    });
    refuse("unk-resolution", "resolution.dx", |c| {
        c["resolution"]["dx"] = json!(0.01)
    });
    refuse("unk-gauge", "gauges[1].y", |c| {
        c["gauges"][1]["y"] = json!(0.1)
    });
    refuse("unk-output", "output.rate", |c| {
        c["output"]["rate"] = json!(1)
    });
}

#[test]
fn unknown_physics_keys() {
    refuse_with("unk-physics", "physics.viscosty", "h_over_dp", |c| {
        c["physics"]["viscosty"] = json!(1)
    });
    refuse("unk-visc", "physics.viscosity.gamma", |c| {
        c["physics"]["viscosity"] =
            json!({"kind": "artificial", "alpha": 0.01, "beta": 0, "tau": 0.001, "gamma": 1})
    });
    refuse("unk-laminar", "physics.viscosity.alpha", |c| {
        c["physics"]["viscosity"] = json!({"kind": "laminar", "nu": 1e-6, "alpha": 0.1})
    });
    // A kind without settings takes no other key (serde alone would ignore it).
    refuse("unk-adami", "physics.boundary.kp", |c| {
        c["physics"]["boundary"] = json!({"kind": "adami", "kp": 2e6})
    });
    refuse("unk-diffusion", "physics.density_diffusion.strength", |c| {
        c["physics"]["density_diffusion"] = json!({"kind": "molteni", "strength": 0.1})
    });
}

#[test]
fn unknown_names() {
    refuse_with("scheme", "scheme", "`paper`", |c| {
        c["scheme"] = json!("fast")
    });
    refuse_with("kernel", "physics.kernel", "wendland_c2", |c| {
        c["physics"]["kernel"] = json!("gauss")
    });
    refuse("integrator", "physics.integrator", |c| {
        c["physics"]["integrator"] = json!("euler")
    });
    refuse("visc-kind", "physics.viscosity.kind", |c| {
        c["physics"]["viscosity"] = json!({"kind": "sph"})
    });
    refuse("bnd-kind", "physics.boundary.kind", |c| {
        c["physics"]["boundary"] = json!({"kind": "ghost"})
    });
    refuse("wm-kind", "wavemaker.kind", |c| {
        c["wavemaker"]["kind"] = json!("piston")
    });
}

#[test]
fn wrong_types() {
    refuse_with("type-slope", "tank.beach.slope", "expected a number", |c| {
        c["tank"]["beach"]["slope"] = json!("1:3")
    });
    refuse("type-gauge-x", "gauges[1].x", |c| {
        c["gauges"][1]["x"] = json!("1.0")
    });
    refuse("type-duration", "duration", |c| c["duration"] = json!(true));
    refuse("type-name", "name", |c| c["name"] = json!(7));
    refuse("type-tank-list", "tank", |c| {
        c["tank"] = json!([5.0, 0.4, 0.2])
    });
    refuse("type-gauge-list", "gauges[0]", |c| {
        c["gauges"][0] = json!(["W1", 0.5])
    });
    refuse("type-gauges", "gauges", |c| {
        c["gauges"] = json!({"W1": 0.5})
    });
    refuse("type-physics", "physics", |c| c["physics"] = json!("paper"));
    refuse("type-alpha", "physics.viscosity.alpha", |c| {
        c["physics"]["viscosity"] =
            json!({"kind": "artificial", "alpha": "0.1", "beta": 0, "tau": 0.001})
    });
    refuse_with(
        "type-filtered",
        "physics.viscosity.filtered",
        "expected a boolean",
        |c| c["physics"]["viscosity"] = json!({"kind": "laminar", "nu": 1e-3, "filtered": 1}),
    );
    refuse("type-kp", "physics.boundary.kp", |c| {
        c["physics"]["boundary"] = json!({"kind": "penalty", "kp": null, "kd": 100})
    });
    refuse("type-cfl", "physics.cfl", |c| {
        c["physics"]["cfl"] = json!([0.2])
    });
    refuse("type-dp-null", "resolution.dp", |c| {
        c["resolution"]["dp"] = json!(null)
    });
}

#[test]
fn missing_required_keys() {
    refuse("miss-period", "wavemaker.period", |c| {
        remove(&mut c["wavemaker"], "period")
    });
    refuse("miss-name", "name", |c| remove(c, "name"));
    refuse("miss-tank", "tank", |c| remove(c, "tank"));
    refuse("miss-depth", "tank.water_depth", |c| {
        remove(&mut c["tank"], "water_depth")
    });
    refuse("miss-duration", "duration", |c| remove(c, "duration"));
    refuse("miss-tau", "physics.viscosity.tau", |c| {
        c["physics"]["viscosity"] = json!({"kind": "artificial", "alpha": 0.01, "beta": 0})
    });
    refuse("miss-kind", "physics.boundary.kind", |c| {
        c["physics"]["boundary"] = json!({"kp": 1})
    });
}

// ---- names ----

#[test]
fn names() {
    refuse("name-empty", "name", |c| c["name"] = json!(""));
    refuse("name-slash", "name", |c| c["name"] = json!("../escape"));
    refuse("name-dot", "name", |c| c["name"] = json!(".hidden"));
    refuse("name-long", "name", |c| c["name"] = json!("a".repeat(300)));
    refuse("gauge-name", "gauges[1].name", |c| {
        c["gauges"][1]["name"] = json!("W 2")
    });
    refuse_with("gauge-dup", "gauges[2].name", "unique", |c| {
        c["gauges"][2]["name"] = json!("W1")
    });
}

// ---- tank ----

#[test]
fn tank_dimensions() {
    refuse("length-zero", "tank.length", |c| {
        c["tank"]["length"] = json!(0)
    });
    refuse("height-neg", "tank.height", |c| {
        c["tank"]["height"] = json!(-0.4)
    });
    refuse("depth-zero", "tank.water_depth", |c| {
        c["tank"]["water_depth"] = json!(0.0)
    });
    refuse_with("depth-over", "tank.water_depth", "tank.height", |c| {
        c["tank"]["water_depth"] = json!(0.5)
    });
}

#[test]
fn water_length_out_of_range() {
    refuse_with("wl-long", "tank.water_length", "(0, tank.length", |c| {
        c["tank"]["water_length"] = json!(6.0)
    });
    refuse("wl-zero", "tank.water_length", |c| {
        c["tank"]["water_length"] = json!(0)
    });
    refuse("wl-neg", "tank.water_length", |c| {
        c["tank"]["water_length"] = json!(-1)
    });
    refuse_with("wl-thin", "tank.water_length", "4 dp", |c| {
        c["tank"]["water_length"] = json!(0.03)
    });
}

#[test]
fn beach_toe_outside_the_tank() {
    refuse_with("toe-past", "tank.beach.toe", "must lie in", |c| {
        c["tank"]["beach"]["toe"] = json!(5.5)
    });
    refuse("toe-neg", "tank.beach.toe", |c| {
        c["tank"]["beach"]["toe"] = json!(-0.5)
    });
    refuse("slope-zero", "tank.beach.slope", |c| {
        c["tank"]["beach"]["slope"] = json!(0)
    });
    refuse("slope-neg", "tank.beach.slope", |c| {
        c["tank"]["beach"]["slope"] = json!(-0.3)
    });
}

#[test]
fn absorber_must_end_at_the_end_wall() {
    refuse_with("abs-short", "tank.absorber.length", "end wall", |c| {
        c["tank"]["absorber"] = json!({"start": 4.0, "length": 0.5})
    });
    refuse("abs-start", "tank.absorber.start", |c| {
        c["tank"]["absorber"] = json!({"start": 6.0, "length": -1.0})
    });
    refuse("abs-len", "tank.absorber.length", |c| {
        c["tank"]["absorber"] = json!({"start": 4.0, "length": 0.0})
    });
}

// ---- resolution ----

#[test]
fn dp_must_be_below_a_quarter_depth() {
    refuse_with("dp-coarse", "resolution.dp", "water_depth / 4", |c| {
        c["resolution"]["dp"] = json!(0.05)
    });
    refuse("dp-zero", "resolution.dp", |c| {
        c["resolution"]["dp"] = json!(0)
    });
    refuse("dp-neg", "resolution.dp", |c| {
        c["resolution"]["dp"] = json!(-0.01)
    });
    refuse("dp-tiny", "resolution.dp", |c| {
        c["resolution"]["dp"] = json!(1e-7)
    });
}

// ---- wavemaker ----

#[test]
fn wavemaker_amplitude_below_depth() {
    refuse_with("amp-depth", "wavemaker.amplitude", "water_depth", |c| {
        c["wavemaker"]["amplitude"] = json!(0.2)
    });
    refuse("amp-over", "wavemaker.amplitude", |c| {
        c["wavemaker"]["amplitude"] = json!(1.0)
    });
    refuse("amp-neg", "wavemaker.amplitude", |c| {
        c["wavemaker"]["amplitude"] = json!(-0.01)
    });
}

#[test]
fn wavemaker_period_and_ramp() {
    refuse_with("period-zero", "wavemaker.period", "positive", |c| {
        c["wavemaker"]["period"] = json!(0)
    });
    refuse("period-neg", "wavemaker.period", |c| {
        c["wavemaker"]["period"] = json!(-1.0)
    });
    refuse("ramp-neg", "wavemaker.ramp", |c| {
        c["wavemaker"]["ramp"] = json!(-1.0)
    });
}

// ---- duration ----

#[test]
fn duration_positive() {
    refuse_with("dur-neg", "duration", "positive", |c| {
        c["duration"] = json!(-8.0)
    });
    refuse("dur-zero", "duration", |c| c["duration"] = json!(0));
    refuse("dur-huge", "duration", |c| c["duration"] = json!(1e9));
}

// ---- gauges ----

#[test]
fn gauge_outside_the_water() {
    refuse_with("gauge-neg", "gauges[0].x", "inside the water", |c| {
        c["gauges"][0]["x"] = json!(-0.5)
    });
    refuse("gauge-zero", "gauges[0].x", |c| {
        c["gauges"][0]["x"] = json!(0)
    });
    refuse("gauge-past", "gauges[2].x", |c| {
        c["gauges"][2]["x"] = json!(7.0)
    });
    refuse("gauge-dambreak", "gauges[1].x", |c| {
        c["tank"]["water_length"] = json!(2.0);
        c["gauges"][1]["x"] = json!(3.0);
    });
}

#[test]
fn gauge_on_the_dry_beach() {
    // Quickstart: toe 4.0, slope 0.333, depth 0.2: the shoreline is at x ≈ 4.60.
    refuse_with("gauge-dry", "gauges[1].x", "dry beach", |c| {
        c["gauges"][1]["x"] = json!(4.8)
    });
}

#[test]
fn gauge_inside_the_flap_stroke() {
    refuse_with("gauge-flap", "gauges[0].x", "wavemaker.amplitude", |c| {
        c["gauges"][0]["x"] = json!(0.01)
    });
}

// ---- output rates ----

#[test]
fn negative_or_zero_rates() {
    refuse_with("gauge-rate", "output.gauge_rate", "positive", |c| {
        c["output"]["gauge_rate"] = json!(-100.0)
    });
    refuse("surface-rate", "output.surface_rate", |c| {
        c["output"]["surface_rate"] = json!(0)
    });
    refuse("energy-rate", "output.energy_rate", |c| {
        c["output"]["energy_rate"] = json!(-1)
    });
    refuse("snapshot-rate", "output.snapshot_rate", |c| {
        c["output"]["snapshot_rate"] = json!(-2.0)
    });
    refuse_with("rate-huge", "output.gauge_rate", "10000", |c| {
        c["output"]["gauge_rate"] = json!(1e6)
    });
    refuse("surface-dx", "output.surface_dx", |c| {
        c["output"]["surface_dx"] = json!(0)
    });
    refuse("flush", "output.flush_interval", |c| {
        c["output"]["flush_interval"] = json!(-1)
    });
    refuse_with(
        "checkpoint",
        "output.checkpoint_interval",
        "positive",
        |c| c["output"]["checkpoint_interval"] = json!(0),
    );
    refuse("checkpoint-type", "output.checkpoint_interval", |c| {
        c["output"]["checkpoint_interval"] = json!("often")
    });
}

// ---- physics ranges ----

#[test]
fn h_over_dp_out_of_range() {
    refuse_with("hdp-low", "physics.h_over_dp", "[1, 3]", |c| {
        c["physics"]["h_over_dp"] = json!(0.5)
    });
    refuse("hdp-high", "physics.h_over_dp", |c| {
        c["physics"]["h_over_dp"] = json!(5)
    });
}

#[test]
fn cfl_out_of_range() {
    refuse_with("cfl-zero", "physics.cfl", "(0, 1)", |c| {
        c["physics"]["cfl"] = json!(0)
    });
    refuse("cfl-high", "physics.cfl", |c| {
        c["physics"]["cfl"] = json!(1.5)
    });
    refuse("cfl-neg", "physics.cfl", |c| {
        c["physics"]["cfl"] = json!(-0.2)
    });
}

#[test]
fn other_physics_ranges() {
    refuse("rho0", "physics.rho0", |c| {
        c["physics"]["rho0"] = json!(-1000)
    });
    refuse("gamma", "physics.gamma", |c| {
        c["physics"]["gamma"] = json!(0.5)
    });
    refuse("c0", "physics.sound_speed", |c| {
        c["physics"]["sound_speed"] = json!(0)
    });
    refuse("gravity", "physics.gravity", |c| {
        c["physics"]["gravity"] = json!(-9.81)
    });
    refuse("alpha", "physics.viscosity.alpha", |c| {
        c["physics"]["viscosity"] =
            json!({"kind": "artificial", "alpha": -0.1, "beta": 0, "tau": 0.001})
    });
    refuse("tau", "physics.viscosity.tau", |c| {
        c["physics"]["viscosity"] = json!({"kind": "artificial", "alpha": 0.1, "beta": 0, "tau": 0})
    });
    refuse("nu", "physics.viscosity.nu", |c| {
        c["physics"]["viscosity"] = json!({"kind": "laminar", "nu": -1e-6})
    });
    refuse("delta", "physics.density_diffusion.delta", |c| {
        c["physics"]["density_diffusion"] = json!({"kind": "molteni", "delta": 2})
    });
    refuse("kp", "physics.boundary.kp", |c| {
        c["physics"]["boundary"] = json!({"kind": "penalty", "kp": 0, "kd": 100})
    });
    refuse("kd", "physics.boundary.kd", |c| {
        c["physics"]["boundary"] = json!({"kind": "penalty", "kp": 2e6, "kd": -1})
    });
}

// ---- --set, --duration, --dp ----

fn refuse_args(tag: &str, extra: &[&str], expect: &[&str]) {
    let text = serde_json::to_string_pretty(&quickstart()).unwrap();
    refuse_text(tag, &text, extra, expect);
}

#[test]
fn bad_set_expressions() {
    refuse_args(
        "set-no-eq",
        &["--set", "wavemaker.period"],
        &["--set wavemaker.period", "no '='"],
    );
    refuse_args("set-empty", &["--set", "=1"], &["--set =1", "empty"]);
    refuse_args(
        "set-empty-part",
        &["--set", "tank..length=1"],
        &["tank..length", "empty part"],
    );
    refuse_args(
        "set-index-scalar",
        &["--set", "duration[0]=1"],
        &["--set duration[0]=1", "'duration' is number"],
    );
    refuse_args(
        "set-index-scalar-dot",
        &["--set", "tank.length.x=1"],
        &["'tank.length'", "cannot index"],
    );
    refuse_args(
        "set-list-key",
        &["--set", "gauges.x=1"],
        &["'gauges' is a list", "index"],
    );
    refuse_args(
        "set-past-end",
        &["--set", "gauges[7].x=1"],
        &["index 7", "3 items"],
    );
    refuse_args(
        "set-bracket",
        &["--set", "gauges[1=1"],
        &["malformed index"],
    );
    // A well-formed --set whose value breaks a rule names the field it set.
    refuse_args(
        "set-value",
        &["--set", "wavemaker.period=-1"],
        &["wavemaker.period: must be a positive number"],
    );
    refuse_args(
        "set-type",
        &["--set", "gauges[1].x=abc"],
        &["gauges[1].x: invalid type"],
    );
    refuse_args(
        "set-unknown",
        &["--set", "physics.foo=1"],
        &["physics.foo: unknown field"],
    );
}

#[test]
fn negative_duration_and_dp_flags() {
    refuse_args(
        "dur-flag",
        &["--duration=-1"],
        &["duration: must be a positive"],
    );
    refuse_args(
        "dur-flag0",
        &["--duration=0"],
        &["duration: must be a positive"],
    );
    refuse_args(
        "dp-flag",
        &["--dp=-0.01"],
        &["resolution.dp: must be a positive"],
    );
    refuse_args(
        "dp-flag-coarse",
        &["--dp=0.1"],
        &["resolution.dp: must be below"],
    );
    refuse_args("dur-flag-text", &["--duration", "long"], &["--duration"]);
    // `--duration -1` (space) reads -1 as the value, and validation names the field.
    refuse_args(
        "dur-flag-space",
        &["--duration", "-1"],
        &["duration: must be a positive"],
    );
    refuse_args(
        "dp-flag-space",
        &["--dp", "-0.01"],
        &["resolution.dp: must be a positive"],
    );
}

#[test]
fn bad_threads_flag() {
    refuse_args("threads-0", &["--threads", "0"], &["--threads"]);
    refuse_args("threads-x", &["--threads", "many"], &["--threads"]);
}

// ---- files ----

#[test]
fn missing_case_file() {
    let tmp = TempDir::new("nocase");
    let out = tmp.0.join("x.mcap");
    let r = wavetank(
        &[
            "run",
            tmp.0.join("nope.json").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &tmp.0,
    );
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("nope.json"), "{stderr}");
    assert!(entries(&tmp.0).is_empty());
}

#[test]
fn existing_output_without_force_is_refused() {
    let tmp = TempDir::new("exists");
    let out = tmp.0.join("x.mcap");
    std::fs::write(&out, b"precious data").unwrap();
    let case = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/quickstart.json");
    let r = wavetank(
        &["run", case, "--out", out.to_str().unwrap(), "--quiet"],
        &tmp.0,
    );
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--force") && stderr.contains("x.mcap"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), b"precious data");
    assert_eq!(entries(&tmp.0), vec!["x.mcap".to_string()]);
}

#[test]
fn output_in_a_missing_directory_is_refused() {
    let tmp = TempDir::new("nodir");
    let out = tmp.0.join("no").join("such").join("x.mcap");
    let case = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/quickstart.json");
    let r = wavetank(
        &["run", case, "--out", out.to_str().unwrap(), "--quiet"],
        &tmp.0,
    );
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--out") && stderr.contains("does not exist"),
        "{stderr}"
    );
    assert!(entries(&tmp.0).is_empty(), "{:?}", entries(&tmp.0));
}
