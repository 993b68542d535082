//! `info RUN.mcap`: channels with schema names and message counts, the time span, the case,
//! the run status and whether the file is truncated. A truncated file's warning goes to stderr,
//! so that stdout holds only the description (or, with `--json`, only the JSON object).

use std::path::Path;

use serde_json::{json, Value};

use crate::case_info::CaseInfo;
use crate::log_reader;
use crate::Outcome;

pub fn run(path: &Path, as_json: bool) -> anyhow::Result<Outcome> {
    let log = log_reader::read(path)?;
    if let Some(t) = &log.truncated {
        eprintln!("warning: {}", t.describe());
    }
    if as_json {
        wavetank::outln!("{}", serde_json::to_string_pretty(&describe_json(&log))?);
    } else {
        wavetank::out!("{}", describe(&log));
    }
    Ok(Outcome::Ok)
}

/// The description as one JSON object: the same facts as [`describe`], the `run` record and
/// the case whole (tools/analyze/README.md lists the keys).
pub fn describe_json(log: &log_reader::Log) -> Value {
    let channels: Vec<Value> = log
        .channels
        .iter()
        .map(|c| {
            json!({
                "topic": c.topic,
                "schema": c.schema_name,
                "schema_encoding": c.schema_encoding,
                "message_encoding": c.message_encoding,
                "messages": c.messages.len(),
                "first_t": c.messages.first().map(|m| m.t()),
                "last_t": c.messages.last().map(|m| m.t()),
                "metadata": c.metadata,
            })
        })
        .collect();
    json!({
        "file": log.path,
        "bytes": log.file_len,
        "complete": log.truncated.is_none(),
        "truncated": log.truncated.as_ref().map(|t| t.describe()),
        "time_span": log.time_span().map(|(a, b)| [a as f64 * 1e-9, b as f64 * 1e-9]),
        "run": log.metadata_last(wavetank::messages::METADATA_RUN),
        "case": log.case_json().ok(),
        "channels": channels,
    })
}

/// The human description. A truncated file is said here too, as a fact of the file (`run`
/// also warns on stderr).
pub fn describe(log: &log_reader::Log) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "file      {} ({} bytes)", log.path, log.file_len);
    match &log.truncated {
        Some(t) => {
            let _ = writeln!(s, "integrity {}", t.describe());
        }
        None => {
            let _ = writeln!(s, "file is complete (read through its summary)");
        }
    }
    match log.time_span() {
        Some((a, b)) => {
            let _ = writeln!(
                s,
                "time      {:.6} s to {:.6} s",
                a as f64 * 1e-9,
                b as f64 * 1e-9
            );
        }
        None => {
            let _ = writeln!(s, "time      (no messages)");
        }
    }
    match log.metadata_last(wavetank::messages::METADATA_RUN) {
        Some(run) => {
            let g = |k: &str| run.get(k).map(String::as_str).unwrap_or("?");
            let _ = writeln!(
                s,
                "run       status {}, end_t {} s, format_version {}, version {} (revision {}), threads {}, started {}",
                g("status"),
                g("end_t"),
                g("format_version"),
                g("version"),
                g("revision"),
                g("threads"),
                g("started_utc")
            );
            if let Some(c) = run.get("command") {
                let _ = writeln!(s, "command   {c}");
            }
            // A resumed log is one run: the messages before the checkpoint are the old log's.
            if let Some(from) = run.get("resumed_from") {
                let _ = writeln!(
                    s,
                    "resumed   from {from} at t = {} s (step {}){}{}",
                    g("resumed_at_t"),
                    g("resumed_at_step"),
                    run.get("resumed_with")
                        .map_or(String::new(), |w| format!(", with {w}")),
                    run.get("mismatch").map_or(String::new(), |m| format!(
                        "; NOT an exact continuation: {m}"
                    )),
                );
            }
            if log.truncated.is_some() && g("status") == "running" {
                // A run flushes every few seconds, so a recent last write says it may be live.
                let age = std::fs::metadata(&log.path)
                    .and_then(|m| m.modified())
                    .ok()
                    .and_then(|m| m.elapsed().ok())
                    .map_or(String::new(), |a| {
                        format!("; last written {:.0} s ago", a.as_secs_f64())
                    });
                let _ = writeln!(
                    s,
                    "          (status `running` in a cut file: the run is still writing it, or was killed{age})"
                );
            }
        }
        None => {
            let _ = writeln!(s, "run       (no `run` metadata record)");
        }
    }
    match CaseInfo::from_log(log) {
        Ok(c) => {
            let f = |v: Option<f64>| v.map(|x| format!("{x}")).unwrap_or_else(|| "?".into());
            let _ = writeln!(
                s,
                "case      {} (scheme {}), depth {} m, length {} m, dp {} m, duration {} s",
                c.name.as_deref().unwrap_or("?"),
                c.scheme.as_deref().unwrap_or("?"),
                f(c.depth),
                f(c.length),
                f(c.dp),
                f(c.duration)
            );
            match c.wavemaker {
                Some(w) => {
                    let _ = writeln!(
                        s,
                        "wavemaker flap A_f {} m, period {} s, ramp {} s",
                        w.amplitude, w.period, w.ramp
                    );
                }
                None => {
                    let _ = writeln!(s, "wavemaker none");
                }
            }
            if let Err(e) = &c.typed {
                let _ = writeln!(
                    s,
                    "          (the case does not match today's Case struct: {e})"
                );
            }
        }
        Err(e) => {
            let _ = writeln!(s, "case      ({e})");
        }
    }
    let _ = writeln!(
        s,
        "{:<24} {:<22} {:>9} {:>12} {:>12}",
        "topic", "schema", "messages", "first t/s", "last t/s"
    );
    for c in &log.channels {
        let (a, b) = match (c.messages.first(), c.messages.last()) {
            (Some(a), Some(b)) => (format!("{:.4}", a.t()), format!("{:.4}", b.t())),
            _ => ("-".into(), "-".into()),
        };
        let mut extra = String::new();
        if let Some(x) = c.metadata.get("x") {
            extra = format!("  x = {x}");
        }
        if c.message_encoding != "json" || c.schema_encoding.as_deref() != Some("jsonschema") {
            extra.push_str(&format!(
                "  (encoding {} / {}: not the json / jsonschema of DESIGN.md §3)",
                c.message_encoding,
                c.schema_encoding.as_deref().unwrap_or("no schema")
            ));
        }
        let _ = writeln!(
            s,
            "{:<24} {:<22} {:>9} {:>12} {:>12}{extra}",
            c.topic,
            c.schema_name.as_deref().unwrap_or("(none)"),
            c.messages.len(),
            a,
            b
        );
    }
    s
}
