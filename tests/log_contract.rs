//! The log's tests: a tiny flap case run through the real `wavetank` binary, its MCAP log
//! read back with the `mcap` crate and checked against DESIGN.md §3 — every channel, schema and
//! encoding, the `case` and `run` metadata, every message against its JSON Schema in `schemas/`,
//! the particle cloud's layout, simulation-time stamps, exact mass — then the independent
//! referee `../shared/contract/check-log`, and the same case with 1 and 2 threads giving
//! identical logs.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use base64::Engine;
use serde_json::Value;

use common::{nanos, Log, Msg};
use wavetank::case::Case;
use wavetank::messages::{self, Energy, Flap, Gauge, PointCloud, Solver, Surface};

/// The same tiny case run with `--threads 1` and `--threads 2`, shared by every test here.
struct Runs {
    case_text: String,
    case: Value,
    one: PathBuf,
    two: PathBuf,
}

fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = common::fresh_dir("log_contract");
        let case = common::tiny_case("logtiny");
        let path = common::write_case(&dir, &case);
        let one = dir.join("threads1.mcap");
        let two = dir.join("threads2.mcap");
        std::thread::scope(|s| {
            let a = s.spawn(|| common::run_solver(&path, &one, Some(1)));
            let b = s.spawn(|| common::run_solver(&path, &two, Some(2)));
            a.join().unwrap();
            b.join().unwrap();
        });
        Runs {
            case_text: std::fs::read_to_string(&path).unwrap(),
            case,
            one,
            two,
        }
    })
}

fn contract_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/contract")
}

/// The schema file in `schemas/` and the schema name of every fixed topic.
fn expected_schema(topic: &str) -> (&'static str, &'static str) {
    match topic {
        messages::TOPIC_SURFACE => ("wavetank.Surface", "surface.schema.json"),
        messages::TOPIC_FLAP => ("wavetank.Flap", "flap.schema.json"),
        messages::TOPIC_ENERGY => ("wavetank.Energy", "energy.schema.json"),
        messages::TOPIC_SOLVER => ("wavetank.Solver", "solver.schema.json"),
        messages::TOPIC_PARTICLES => ("foxglove.PointCloud", "point_cloud.schema.json"),
        messages::TOPIC_EVENTS => ("foxglove.Log", "log.schema.json"),
        t if t.starts_with("/gauges/") => ("wavetank.Gauge", "gauge.schema.json"),
        t => panic!("unexpected topic {t}"),
    }
}

fn schema_file(file: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("schemas")
        .join(file);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

#[test]
fn log_has_every_channel_schema_encoding_and_metadata() {
    let r = runs();
    let log = Log::read(&r.two);
    let gauges: Vec<(String, f64)> = r.case["gauges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| (g["name"].as_str().unwrap().to_string(), num(g, "x")))
        .collect();
    let mut want: Vec<String> = [
        messages::TOPIC_SURFACE,
        messages::TOPIC_FLAP,
        messages::TOPIC_ENERGY,
        messages::TOPIC_SOLVER,
        messages::TOPIC_PARTICLES,
        messages::TOPIC_EVENTS,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    want.extend(gauges.iter().map(|(n, _)| format!("/gauges/{n}")));
    want.sort();
    let have: Vec<String> = log.channels.keys().cloned().collect();
    assert_eq!(have, want, "channels of the log");
    for (topic, c) in &log.channels {
        let (name, file) = expected_schema(topic);
        assert_eq!(c.schema_name, name, "{topic} schema name");
        assert_eq!(c.schema_encoding, "jsonschema", "{topic} schema encoding");
        assert_eq!(c.message_encoding, "json", "{topic} message encoding");
        assert_eq!(
            String::from_utf8(c.schema_data.clone()).unwrap(),
            schema_file(file),
            "{topic}: the embedded schema is schemas/{file}"
        );
    }
    for (name, x) in &gauges {
        let c = &log.channels[&format!("/gauges/{name}")];
        let mx: f64 = c.metadata["x"]
            .parse()
            .expect("gauge x is a decimal string");
        assert_eq!(mx, *x, "/gauges/{name} channel metadata x");
    }
    assert!(!log.chunk_compressions.is_empty(), "the log has chunks");
    assert!(
        log.chunk_compressions.iter().all(|c| c == "zstd"),
        "every chunk is zstd: {:?}",
        log.chunk_compressions
    );

    // `case`: the fully resolved case, parsing back to the case the binary was given.
    let case_meta = log.last_metadata("case").expect("a `case` metadata record");
    let json = &case_meta["json"];
    let logged: Case = serde_json::from_str(json).expect("case json is a wavetank Case");
    let given = Case::from_json_str(&r.case_text).unwrap();
    assert_eq!(logged, given, "the logged case is the resolved input case");
    assert_eq!(
        Case::from_json_str(json).expect("the logged case validates"),
        given,
        "re-parsing the resolved case gives the same case"
    );
    let raw: Value = serde_json::from_str(json).unwrap();
    for key in [
        "kernel",
        "h_over_dp",
        "rho0",
        "gamma",
        "sound_speed",
        "gravity",
        "viscosity",
        "density_diffusion",
        "boundary",
        "integrator",
        "cfl",
    ] {
        assert!(
            raw["physics"].get(key).is_some(),
            "resolved case writes physics.{key} out: {}",
            raw["physics"]
        );
    }

    // `run`: written at the start (running) and at the end (finished); the last one wins.
    let runs: Vec<_> = log.metadata.iter().filter(|(n, _)| n == "run").collect();
    assert!(runs.len() >= 2, "run written at start and end");
    assert_eq!(runs[0].1["status"], "running");
    let run = log.last_metadata("run").unwrap();
    let keys: Vec<&str> = run.keys().map(String::as_str).collect();
    for k in [
        "format_version",
        "version",
        "started_utc",
        "threads",
        "command",
        "status",
        "end_t",
        "wall_seconds",
    ] {
        assert!(keys.contains(&k), "run metadata lacks {k}: {keys:?}");
    }
    let wall: f64 = run["wall_seconds"].parse().unwrap();
    assert!(wall > 0.0, "wall_seconds at the stop: {wall}");
    assert_eq!(run["format_version"], "1");
    assert_eq!(run["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(run["status"], "finished");
    assert_eq!(run["threads"], "2");
    assert!(
        run["command"].contains(" run "),
        "command: {}",
        run["command"]
    );
    let end_t: f64 = run["end_t"].parse().unwrap();
    assert_eq!(end_t, num(&r.case, "duration"), "end_t");
    let s = &run["started_utc"];
    let b = s.as_bytes();
    assert!(
        s.len() == 20
            && b[4] == b'-'
            && b[7] == b'-'
            && b[10] == b'T'
            && b[13] == b':'
            && b[16] == b':'
            && b[19] == b'Z',
        "started_utc is ISO 8601 UTC: {s}"
    );
}

#[test]
fn every_message_validates_and_is_stamped_with_simulation_time() {
    let r = runs();
    let log = Log::read(&r.two);
    let mut validators = BTreeMap::new();
    for (topic, c) in &log.channels {
        let schema: Value = serde_json::from_slice(&c.schema_data).unwrap();
        let v = jsonschema::validator_for(&schema)
            .unwrap_or_else(|e| panic!("{topic}: schema is not valid JSON Schema: {e}"));
        validators.insert(topic.clone(), v);
    }
    // Foxglove's own schemas, when the contract folder is there.
    let official = |file: &str| {
        let p = contract_dir().join("foxglove").join(file);
        let text = std::fs::read_to_string(p).ok()?;
        jsonschema::validator_for(&serde_json::from_str(&text).unwrap()).ok()
    };
    let official_cloud = official("PointCloud.json");
    let official_log = official("Log.json");
    let mut last: BTreeMap<&str, u64> = BTreeMap::new();
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for m in &log.messages {
        let d = m.json();
        let v = &validators[&m.topic];
        let errors: Vec<String> = v.iter_errors(&d).map(|e| e.to_string()).collect();
        assert!(
            errors.is_empty(),
            "{} message {d} invalid: {errors:?}",
            m.topic
        );
        let off = match m.topic.as_str() {
            messages::TOPIC_PARTICLES => official_cloud.as_ref(),
            messages::TOPIC_EVENTS => official_log.as_ref(),
            _ => None,
        };
        if let Some(off) = off {
            assert!(
                off.is_valid(&d),
                "{}: invalid against Foxglove's schema",
                m.topic
            );
        }
        // Simulation time in ns: from `t`, or from the Foxglove `timestamp`.
        let want = if let Some(t) = d.get("t") {
            nanos(t.as_f64().unwrap())
        } else {
            let ts = &d["timestamp"];
            ts["sec"].as_u64().unwrap() * 1_000_000_000 + ts["nsec"].as_u64().unwrap()
        };
        assert_eq!(m.log_time, want, "{} log_time vs t in {d}", m.topic);
        assert_eq!(m.publish_time, want, "{} publish_time", m.topic);
        let prev = last.insert(&m.topic, m.log_time);
        assert!(
            prev.is_none_or(|p| p <= m.log_time),
            "{} log time goes back: {prev:?} then {}",
            m.topic,
            m.log_time
        );
        *counts.entry(&m.topic).or_default() += 1;
    }
    // Every channel on its own clock: sample k at k / rate, 0 ..= duration.
    let duration = num(&r.case, "duration");
    let out = &r.case["output"];
    let mut expect = vec![
        (
            messages::TOPIC_SURFACE.to_string(),
            num(out, "surface_rate"),
        ),
        (messages::TOPIC_FLAP.to_string(), num(out, "energy_rate")),
        (messages::TOPIC_ENERGY.to_string(), num(out, "energy_rate")),
        (messages::TOPIC_SOLVER.to_string(), num(out, "energy_rate")),
        (
            messages::TOPIC_PARTICLES.to_string(),
            num(out, "snapshot_rate"),
        ),
    ];
    for g in r.case["gauges"].as_array().unwrap() {
        expect.push((
            format!("/gauges/{}", g["name"].as_str().unwrap()),
            num(out, "gauge_rate"),
        ));
    }
    for (topic, rate) in &expect {
        let msgs = log.topic(topic);
        let n = (duration * rate).round() as usize + 1;
        assert_eq!(
            msgs.len(),
            n,
            "{topic}: messages at {rate} /s over {duration} s"
        );
        for (k, m) in msgs.iter().enumerate() {
            let t = k as f64 / rate;
            assert!(
                (m.log_time as f64 - t * 1e9).abs() <= 1.0,
                "{topic} sample {k} at {} ns, due at {t} s",
                m.log_time
            );
        }
    }
    assert_eq!(counts.get("/events"), None, "a clean run raises no events");
    println!("message counts: {counts:?}");

    // Values: gauges measured (never dry here) and small; /surface dry only behind the flap.
    let amp = num(&r.case["wavemaker"], "amplitude");
    let dp = num(&r.case["resolution"], "dp");
    let length = num(&r.case["tank"], "length");
    for g in r.case["gauges"].as_array().unwrap() {
        let topic = format!("/gauges/{}", g["name"].as_str().unwrap());
        let eta: Vec<Gauge> = log.decode(&topic);
        let max = eta
            .iter()
            .map(|s| {
                s.eta
                    .unwrap_or_else(|| panic!("{topic} dry at t = {}", s.t))
            })
            .fold(0.0f64, |a, e| a.max(e.abs()));
        println!("{topic}: max |eta| = {max:.5} m");
        assert!(max < 2.0 * amp, "{topic}: |eta| up to {max}");
        assert!(
            eta[0].eta.unwrap().abs() < 0.1 * dp,
            "{topic} starts at rest"
        );
    }
    for s in log.decode::<Surface>(messages::TOPIC_SURFACE) {
        assert!(s.dx > 0.0 && s.x0 >= 0.0);
        assert!(
            s.x0 + (s.eta.len() - 1) as f64 * s.dx <= length,
            "surface grid"
        );
        assert!(
            s.eta.len() as f64 * s.dx > 0.9 * length,
            "surface covers the tank"
        );
        for (i, e) in s.eta.iter().enumerate() {
            let x = s.x0 + i as f64 * s.dx;
            // Within A_f + 2 dp of the hinge the leaning flap cuts the vertical line: anything
            // goes there (dry, or the water below the flap).
            if x >= amp + 2.0 * dp {
                let e = e.unwrap_or_else(|| panic!("/surface dry at x = {x}, t = {}", s.t));
                assert!(
                    e.abs() < 2.0 * amp,
                    "/surface eta {e} at x = {x}, t = {}",
                    s.t
                );
            }
        }
    }
    let solver: Vec<Solver> = log.decode(messages::TOPIC_SOLVER);
    for w in solver.windows(2) {
        assert!(w[1].step > w[0].step, "solver steps increase");
        assert_eq!(w[1].particles, w[0].particles);
    }
    for s in &solver {
        // No step has been taken at t = 0.
        assert!(s.dt > 0.0 || s.step == 0, "dt {} at step {}", s.dt, s.step);
        assert!(
            s.max_speed < 1.0,
            "max speed {} at t = {}",
            s.max_speed,
            s.t
        );
        assert!(
            (s.max_density_ratio - 1.0).abs() < 0.05,
            "max density ratio {} at t = {}",
            s.max_density_ratio,
            s.t
        );
    }
}

#[test]
fn particles_decode_with_the_contract_layout() {
    let r = runs();
    let log = Log::read(&r.two);
    let clouds: Vec<PointCloud> = log.decode(messages::TOPIC_PARTICLES);
    let fluid = log.decode::<Solver>(messages::TOPIC_SOLVER)[0].particles as usize;
    let tank = &r.case["tank"];
    let (length, height) = (num(tank, "length"), num(tank, "height"));
    assert!(clouds.len() >= 2, "first and last snapshot at least");
    for c in &clouds {
        assert_eq!(c.frame_id, "tank");
        assert_eq!(c.pose, messages::Pose::IDENTITY);
        let fields: BTreeMap<&str, (u32, u8)> = c
            .fields
            .iter()
            .map(|f| (f.name.as_str(), (f.offset, f.numeric_type)))
            .collect();
        let size = |ty: u8| match ty {
            1 => 1,
            5 | 7 => 4,
            t => panic!("unexpected NumericType {t}"),
        };
        for (name, ty) in [
            ("x", 7u8),
            ("y", 7),
            ("z", 7),
            ("vx", 7),
            ("vy", 7),
            ("p", 7),
            ("rho", 7),
            ("id", 5),
            ("kind", 1),
        ] {
            let (off, t) = *fields
                .get(name)
                .unwrap_or_else(|| panic!("no field {name}"));
            assert_eq!(t, ty, "field {name} NumericType");
            assert!(
                off + size(ty) <= c.point_stride,
                "field {name} inside the stride"
            );
        }
        let data = base64::engine::general_purpose::STANDARD
            .decode(&c.data)
            .expect("data is base64");
        let stride = c.point_stride as usize;
        assert_eq!(data.len() % stride, 0, "data is whole points");
        let n = data.len() / stride;
        let f32_at = |i: usize, name: &str| {
            let o = i * stride + fields[name].0 as usize;
            f32::from_le_bytes(data[o..o + 4].try_into().unwrap())
        };
        let mut seen = vec![false; n];
        let mut n_fluid = 0;
        for i in 0..n {
            let o = i * stride + fields["id"].0 as usize;
            let id = u32::from_le_bytes(data[o..o + 4].try_into().unwrap()) as usize;
            assert!(id < n && !seen[id], "ids are a permutation of 0..{n}");
            seen[id] = true;
            let kind = data[i * stride + fields["kind"].0 as usize];
            assert!(kind <= 2, "kind {kind}");
            n_fluid += usize::from(kind == 0);
            for name in ["x", "y", "z", "vx", "vy", "p", "rho"] {
                assert!(
                    f32_at(i, name).is_finite(),
                    "{name} of point {i} not finite"
                );
            }
            let (x, y) = (f32_at(i, "x") as f64, f32_at(i, "y") as f64);
            assert_eq!(f32_at(i, "z"), 0.0);
            if kind == 0 {
                assert!(
                    x > -0.05 && x < length + 1e-3 && y > -1e-3 && y < height,
                    "fluid particle {id} at ({x}, {y}) outside the tank"
                );
                let rho = f32_at(i, "rho");
                assert!((900.0..1100.0).contains(&rho), "rho {rho}");
            }
        }
        assert_eq!(n_fluid, fluid, "every fluid particle in every snapshot");
    }
}

#[test]
fn energy_mass_is_constant_to_the_bit() {
    let r = runs();
    let log = Log::read(&r.two);
    let e: Vec<Energy> = log.decode(messages::TOPIC_ENERGY);
    let m0 = e[0].mass;
    for s in &e {
        assert_eq!(s.mass.to_bits(), m0.to_bits(), "mass at t = {}", s.t);
        let sum = s.kinetic + s.potential + s.internal + s.wall;
        assert!(
            (s.total - sum).abs() <= 1e-12 * sum.abs().max(1.0),
            "total = kinetic + potential + internal + wall at t = {}",
            s.t
        );
    }
    // About ρ0·h·L of water (hydrostatic compression makes it slightly more).
    let tank = &r.case["tank"];
    let nominal = 1000.0 * num(tank, "water_depth") * num(tank, "length");
    println!("mass {m0} kg/m vs rho0 h L = {nominal}");
    assert!((m0 / nominal - 1.0).abs() < 0.02, "mass {m0} vs {nominal}");
    // flap_work is ∫ power dt: compare with the trapezoid rule on the /flap samples.
    let flap: Vec<Flap> = log.decode(messages::TOPIC_FLAP);
    let trap: f64 = flap
        .windows(2)
        .map(|w| 0.5 * (w[0].power + w[1].power) * (w[1].t - w[0].t))
        .sum();
    let work = e.last().unwrap().flap_work;
    let scale = flap.iter().map(|f| f.power.abs()).fold(0.0, f64::max) * flap.last().unwrap().t;
    println!("flap_work {work:.5} J/m, trapezoid of power {trap:.5} J/m (scale {scale:.3})");
    assert_eq!(e[0].flap_work, 0.0);
    assert!(
        (work - trap).abs() < 0.01 * scale,
        "flap_work {work} vs ∫ power dt {trap}"
    );
}

#[test]
fn check_log_referee_accepts_the_log() {
    let script = contract_dir().join("check-log");
    if !script.is_file() {
        common::skip(&format!(
            "{} not found: the referee did not run",
            script.display()
        ));
        return;
    }
    let r = runs();
    let out = Command::new(&script)
        .arg(&r.two)
        .output()
        .expect("check-log runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{text}");
    if out.status.code() == Some(2) {
        common::skip("check-log could not set up its readers (exit 2)");
        return;
    }
    assert!(out.status.success(), "check-log rejects the log:\n{text}");
}

/// Messages of every topic in file order, as (log_time, publish_time, payload).
fn by_topic(log: &Log) -> BTreeMap<&str, Vec<&Msg>> {
    let mut m: BTreeMap<&str, Vec<&Msg>> = BTreeMap::new();
    for msg in &log.messages {
        m.entry(msg.topic.as_str()).or_default().push(msg);
    }
    m
}

#[test]
fn one_and_two_threads_give_identical_logs() {
    let r = runs();
    let (a, b) = (Log::read(&r.one), Log::read(&r.two));
    assert_eq!(a.last_metadata("run").unwrap()["threads"], "1");
    assert_eq!(b.last_metadata("run").unwrap()["threads"], "2");
    assert_eq!(
        a.last_metadata("case"),
        b.last_metadata("case"),
        "same resolved case"
    );
    let topics = |l: &Log| l.channels.keys().cloned().collect::<Vec<_>>();
    assert_eq!(topics(&a), topics(&b), "same topics");
    for (t, ca) in &a.channels {
        let cb = &b.channels[t];
        assert_eq!(
            (&ca.schema_name, &ca.schema_data, &ca.metadata),
            (&cb.schema_name, &cb.schema_data, &cb.metadata),
            "{t} channel"
        );
    }
    let (ma, mb) = (by_topic(&a), by_topic(&b));
    assert_eq!(
        ma.keys().collect::<Vec<_>>(),
        mb.keys().collect::<Vec<_>>(),
        "topics with messages"
    );
    let mut compared = 0;
    for (topic, xs) in &ma {
        let ys = &mb[topic];
        assert_eq!(xs.len(), ys.len(), "{topic}: message count");
        for (k, (x, y)) in xs.iter().zip(ys.iter()).enumerate() {
            assert_eq!(
                (x.log_time, x.publish_time),
                (y.log_time, y.publish_time),
                "{topic} message {k}: times"
            );
            assert!(
                x.data == y.data,
                "{topic} message {k} at {} ns differs:\n 1 thread:  {}\n 2 threads: {}",
                x.log_time,
                String::from_utf8_lossy(&x.data[..x.data.len().min(300)]),
                String::from_utf8_lossy(&y.data[..y.data.len().min(300)])
            );
            compared += 1;
        }
    }
    println!("{compared} messages identical bit for bit");
    assert!(compared > 100);
    match common::analyzer_bin() {
        None => common::skip("wavetank-analyze is not built: its diff did not run"),
        Some(bin) => {
            let out = Command::new(&bin)
                .arg("diff")
                .arg(&r.one)
                .arg(&r.two)
                .output()
                .unwrap();
            let text = format!(
                "{}{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
            println!("wavetank-analyze diff: {text}");
            assert_eq!(out.status.code(), Some(0), "wavetank-analyze diff:\n{text}");
        }
    }
}
