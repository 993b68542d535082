//! Helpers shared by the integration tests that run the real `wavetank` binary on a tiny case
//! and read its MCAP log back with the `mcap` crate (DESIGN.md §3).

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use serde_json::{json, Value};

/// The solver binary cargo built for these tests.
pub fn solver_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_wavetank"))
}

/// A part of a test cannot run here (a binary or an outside checker is missing): say so, or
/// fail when `WAVETANK_REQUIRE_ALL=1`, which CI sets so that it can never pass by skipping.
pub fn skip(what: &str) {
    if std::env::var("WAVETANK_REQUIRE_ALL").is_ok_and(|v| v == "1") {
        panic!("{what}, and WAVETANK_REQUIRE_ALL=1 forbids skipping it");
    }
    eprintln!("SKIPPED: {what}");
}

/// `wavetank-analyze` of the same build profile, if it has been built.
pub fn analyzer_bin() -> Option<PathBuf> {
    let dir = solver_bin().parent()?.to_path_buf();
    let p = dir.join(format!("wavetank-analyze{}", std::env::consts::EXE_SUFFIX));
    p.is_file().then_some(p)
}

/// A fresh, empty directory for one test's files.
pub fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The tests' tiny flap tank (`tests/cases/tiny.json`: 0.1 m of water, dp 0.01, a 0.8 s flap
/// of amplitude 0.01 m ramped over 0.5 s, vertical end wall), named `name`. Callers adjust
/// fields before writing it.
pub fn tiny_case(name: &str) -> Value {
    let mut case: Value = serde_json::from_str(include_str!("../cases/tiny.json")).unwrap();
    case["name"] = json!(name);
    case
}

/// Write `case` as `<dir>/<name>.json`.
pub fn write_case(dir: &Path, case: &Value) -> PathBuf {
    let name = case["name"].as_str().unwrap();
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(case).unwrap()).unwrap();
    path
}

/// Run `wavetank run CASE --out OUT --quiet [--threads N]`, assert it succeeds and prints the
/// log path; returns the wall time in seconds.
pub fn run_solver(case: &Path, out: &Path, threads: Option<u16>) -> f64 {
    let mut cmd = Command::new(solver_bin());
    cmd.arg("run")
        .arg(case)
        .arg("--out")
        .arg(out)
        .arg("--quiet");
    if let Some(n) = threads {
        cmd.arg("--threads").arg(n.to_string());
    }
    let t0 = Instant::now();
    let output = cmd.output().expect("the wavetank binary runs");
    let wall = t0.elapsed().as_secs_f64();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "wavetank run {} failed ({}):\n{stdout}\n{stderr}",
        case.display(),
        output.status
    );
    assert_eq!(
        stdout.trim_end().lines().last(),
        Some(out.to_str().unwrap()),
        "the CLI prints the log path last"
    );
    eprintln!(
        "ran {} (threads {threads:?}) in {wall:.1} s: {}",
        case.display(),
        stderr.trim()
    );
    wall
}

/// One channel as the summary section describes it.
#[derive(Debug, Clone)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
    pub schema_name: String,
    pub schema_encoding: String,
    pub schema_data: Vec<u8>,
}

/// One message, owned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Msg {
    pub topic: String,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

impl Msg {
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.data)
            .unwrap_or_else(|e| panic!("{} message is not JSON: {e}", self.topic))
    }
}

/// A finished log read back: summary channels, every message in file order, every metadata
/// record in file order, and the compression of every chunk.
#[derive(Debug)]
pub struct Log {
    pub channels: BTreeMap<String, ChannelInfo>,
    pub messages: Vec<Msg>,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    pub chunk_compressions: Vec<String>,
}

impl Log {
    pub fn read(path: &Path) -> Log {
        let bytes = std::fs::read(path).unwrap();
        let summary = mcap::read::Summary::read(&bytes)
            .unwrap_or_else(|e| panic!("{}: summary unreadable: {e}", path.display()))
            .unwrap_or_else(|| panic!("{}: no summary section", path.display()));
        let mut channels = BTreeMap::new();
        for c in summary.channels.values() {
            let s = c
                .schema
                .as_ref()
                .unwrap_or_else(|| panic!("{} has no schema", c.topic));
            channels.insert(
                c.topic.clone(),
                ChannelInfo {
                    id: c.id,
                    topic: c.topic.clone(),
                    message_encoding: c.message_encoding.clone(),
                    metadata: c.metadata.clone(),
                    schema_name: s.name.clone(),
                    schema_encoding: s.encoding.clone(),
                    schema_data: s.data.to_vec(),
                },
            );
        }
        let messages = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap_or_else(|e| panic!("{}: bad message: {e}", path.display()));
                Msg {
                    topic: m.channel.topic.clone(),
                    sequence: m.sequence,
                    log_time: m.log_time,
                    publish_time: m.publish_time,
                    data: m.data.to_vec(),
                }
            })
            .collect();
        let mut metadata = Vec::new();
        let mut chunk_compressions = Vec::new();
        for rec in mcap::read::LinearReader::new(&bytes).unwrap() {
            match rec.unwrap() {
                mcap::records::Record::Metadata(m) => metadata.push((m.name, m.metadata)),
                mcap::records::Record::Chunk { header, .. } => {
                    chunk_compressions.push(header.compression)
                }
                _ => {}
            }
        }
        Log {
            channels,
            messages,
            metadata,
            chunk_compressions,
        }
    }

    /// Messages of one topic, in file order.
    pub fn topic(&self, topic: &str) -> Vec<&Msg> {
        self.messages.iter().filter(|m| m.topic == topic).collect()
    }

    /// Messages of one topic decoded as `T`.
    pub fn decode<T: serde::de::DeserializeOwned>(&self, topic: &str) -> Vec<T> {
        self.topic(topic)
            .iter()
            .map(|m| {
                serde_json::from_slice(&m.data)
                    .unwrap_or_else(|e| panic!("{topic} message does not decode: {e}"))
            })
            .collect()
    }

    /// The last metadata record of this name (the last `run` record wins).
    pub fn last_metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }
}

/// Simulation time in seconds as nanoseconds, as DESIGN.md §3 defines log_time.
pub fn nanos(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

/// r(t) = ½(1 − cos(π t / ramp)) for t < ramp, 1 after (DESIGN.md §2).
pub fn ramp_factor(t: f64, ramp: f64) -> f64 {
    if ramp > 0.0 && t < ramp {
        0.5 * (1.0 - (std::f64::consts::PI * t / ramp).cos())
    } else {
        1.0
    }
}
