//! Bad input to every command, end to end through the built binary, so that the exit code (2) and
//! the message naming the file are what a user sees: empty and non-MCAP files, a log cut by the old
//! seeking writer (a chunk left with its placeholder header), and gauge messages that are not JSON
//! or do not match their schema. Truncated and bit-flipped logs are in tests/diff.rs and, mutated
//! thousands of ways, in tests/reader_props.rs.

mod common;

use common::*;
use serde_json::json;
use wavetank::messages;

fn small() -> Synthetic {
    Synthetic {
        duration: 12.0,
        ..Synthetic::default()
    }
}

/// Every command on `bad` (diff against `good`, both ways): exit 2, `want` on stderr, no panic.
fn all_commands_refuse(good: &std::path::Path, bad: &std::path::Path, want: &str) {
    let (g, b) = (good.to_str().unwrap(), bad.to_str().unwrap());
    let runs: [&[&str]; 6] = [
        &["info", b],
        &["report", b],
        &["report", b, "--json"],
        &["diff", g, b],
        &["diff", b, g],
        &["diff", b, b],
    ];
    for args in runs {
        let o = analyze(args);
        let err = stderr(&o);
        assert_eq!(code(&o), 2, "{args:?}: {}{err}", stdout(&o));
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn empty_and_non_mcap_files_exit_2_with_a_message() {
    let dir = scratch("corrupt_foreign");
    let good = dir.join("good.mcap");
    small().write(&good, None);
    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    all_commands_refuse(&good, &empty, "is empty (0 bytes)");
    let text = dir.join("notes.mcap");
    std::fs::write(&text, "this is not a log\n").unwrap();
    all_commands_refuse(&good, &text, "not an MCAP file");
    // Just the magic, and the magic followed by noise.
    let magic = dir.join("magic.mcap");
    std::fs::write(&magic, mcap::MAGIC).unwrap();
    let o = analyze(&["diff", good.to_str().unwrap(), magic.to_str().unwrap()]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    let mut noise = mcap::MAGIC.to_vec();
    let mut rng = Rng::new(7);
    noise.extend((0..4096).map(|_| rng.next_u64() as u8));
    let noisy = dir.join("noise.mcap");
    std::fs::write(&noisy, &noise).unwrap();
    all_commands_refuse(&good, &noisy, "corrupt");
    // A directory is not a file.
    let o = analyze(&["info", dir.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("cannot read"), "{}", stderr(&o));
}

/// What a killed run of the old writer (mcap's seeking mode, before the solver built chunks in
/// memory) left behind: the chunk being written still has the placeholder header (record length,
/// sizes and CRC all ones), and the file ends somewhere inside its data.
fn old_writer_cut(bytes: &[u8]) -> (Vec<u8>, usize) {
    let recs = top_level_records(bytes);
    let chunks: Vec<_> = recs
        .iter()
        .filter(|r| r.1 == mcap::records::op::CHUNK)
        .collect();
    assert!(chunks.len() >= 3, "the test log needs several chunks");
    let (at, _, len) = *chunks[chunks.len() / 2];
    let mut out = bytes[..at + 9 + (len as usize) / 2].to_vec();
    out[at + 1..at + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let h = at + 9;
    out[h..h + 16].fill(0); // message start / end time
    out[h + 16..h + 24].copy_from_slice(&u64::MAX.to_le_bytes()); // uncompressed size
    out[h + 24..h + 28].copy_from_slice(&u32::MAX.to_le_bytes()); // uncompressed CRC
    let clen = u32::from_le_bytes(out[h + 28..h + 32].try_into().unwrap()) as usize;
    let cs = h + 32 + clen;
    out[cs..cs + 8].copy_from_slice(&u64::MAX.to_le_bytes()); // compressed size
    (out, at)
}

#[test]
fn old_writer_cut_mid_chunk_is_recovered_up_to_the_last_complete_chunk() {
    let dir = scratch("corrupt_old_writer");
    let good = dir.join("good.mcap");
    Synthetic::default().write(&good, None);
    let bytes = std::fs::read(&good).unwrap();
    let (cut, at) = old_writer_cut(&bytes);
    let p = dir.join("old_cut.mcap");
    std::fs::write(&p, &cut).unwrap();

    let o = analyze(&["info", p.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("is truncated") && out.contains("never finished"),
        "{out}"
    );
    assert!(
        out.contains(&format!("{at} of {} bytes readable", cut.len())),
        "{out}"
    );

    let r = report_json(&p, &[]);
    let t = r["truncated"].as_str().unwrap();
    assert!(t.contains("data reaches t ="), "{t}");
    assert!(r["gauges"]
        .as_array()
        .unwrap()
        .iter()
        .all(|g| g["samples"].as_u64().unwrap() > 0));

    let o = analyze(&["diff", good.to_str().unwrap(), p.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("truncated"), "{}", stderr(&o));

    // A bit flip in a whole chunk before the cut is still corruption, not truncation.
    let recs = top_level_records(&bytes);
    let first = recs
        .iter()
        .find(|r| r.1 == mcap::records::op::CHUNK)
        .unwrap();
    let mut flipped = cut.clone();
    flipped[first.0 + 9 + first.2 as usize - 10] ^= 0x10;
    let f = dir.join("old_cut_flipped.mcap");
    std::fs::write(&f, &flipped).unwrap();
    for cmd in ["info", "report"] {
        let o = analyze(&[cmd, f.to_str().unwrap()]);
        assert_eq!(code(&o), 2, "{cmd}: {}", stdout(&o));
        assert!(stderr(&o).contains("corrupt"), "{cmd}: {}", stderr(&o));
    }
}

/// A payload maker for a bad gauge: time → message bytes.
type Payload<'a> = &'a dyn Fn(f64) -> Vec<u8>;

/// A small log with a case, a `run` record and the given gauges: (name, x, payload of sample i
/// at time t, or None for a good sample).
fn gauge_log(path: &std::path::Path, gauges: &[(&str, f64, Option<Payload>)]) {
    let s = small();
    let field = s.field();
    let mut w = LogWriter::create(path);
    w.run("finished", s.duration);
    w.case(&case_json(&s));
    for (n, x, _) in gauges {
        w.channel::<messages::Gauge>(&messages::gauge_topic(n), &[("x", format!("{x}"))]);
    }
    let n = (s.duration * 50.0).round() as usize;
    for i in 0..=n {
        let t = i as f64 / 50.0;
        for (name, x, bad) in gauges {
            let topic = messages::gauge_topic(name);
            match bad {
                None => w.write(
                    &topic,
                    t,
                    &messages::Gauge {
                        t,
                        eta: Some(field.eta(*x, t)),
                    },
                ),
                Some(f) => w.write_raw(&topic, t, &f(t)),
            }
        }
    }
    w.finish();
}

#[test]
fn gauge_messages_that_do_not_match_their_schema_are_skipped_with_a_reason() {
    let dir = scratch("corrupt_schema");
    let p = dir.join("mixed.mcap");
    let eta_string = |t: f64| json!({"t": t, "eta": "high"}).to_string().into_bytes();
    let not_json = |_t: f64| b"\x00\x01 not json".to_vec();
    let no_t = |_t: f64| json!({"eta": 0.01}).to_string().into_bytes();
    gauge_log(
        &p,
        &[
            ("W1", 6.0, None),
            ("W2", 7.0, Some(&eta_string)),
            ("W3", 8.0, Some(&not_json)),
            ("W4", 9.0, Some(&no_t)),
        ],
    );
    let o = analyze(&["report", p.to_str().unwrap(), "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let err = stderr(&o);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let g = r["gauges"].as_array().unwrap();
    assert!(g[0]["height"].is_number(), "{}", g[0]);
    for (i, why) in [
        (1, "invalid type: string"),
        (2, "expected value"),
        (3, "missing field `t`"),
    ] {
        let reason = g[i]["reason"].as_str().unwrap();
        assert!(
            reason.contains("do not decode as Gauge")
                && reason.contains("first at t = 0 s")
                && reason.contains(why)
                && reason.contains("skipped"),
            "{reason}"
        );
        assert!(g[i]["height"].is_null());
        let name = g[i]["name"].as_str().unwrap();
        let topic = format!("/gauges/{name}");
        assert!(
            r["warnings"]
                .as_array()
                .unwrap()
                .iter()
                .any(|w| w.as_str().unwrap().contains(&topic)),
            "{}",
            r["warnings"]
        );
        assert!(err.contains(&topic), "{err}");
    }
    // The table says it too, and info lists the channels without decoding them.
    let o = analyze(&["report", p.to_str().unwrap()]);
    assert_eq!(code(&o), 0);
    assert!(
        stdout(&o).contains("do not decode as Gauge"),
        "{}",
        stdout(&o)
    );
    let o = analyze(&["info", p.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // diff compares payloads as JSON: a non-JSON payload against itself is not a crash.
    let o = analyze(&["diff", p.to_str().unwrap(), p.to_str().unwrap()]);
    assert!(matches!(code(&o), 0 | 1), "{}{}", stdout(&o), stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn a_log_with_only_undecodable_gauges_is_an_error() {
    let dir = scratch("corrupt_schema_only");
    let p = dir.join("bad.mcap");
    let eta_string = |t: f64| json!({"t": t, "eta": "high"}).to_string().into_bytes();
    gauge_log(&p, &[("W1", 6.0, Some(&eta_string))]);
    for json in [true, false] {
        let mut args = vec!["report", p.to_str().unwrap()];
        if json {
            args.push("--json");
        }
        let o = analyze(&args);
        assert_eq!(code(&o), 2, "{}", stdout(&o));
        let err = stderr(&o);
        assert!(
            err.contains("nothing could be measured")
                && err.contains("/gauges/W1")
                && err.contains("do not decode as Gauge"),
            "{err}"
        );
    }
}
