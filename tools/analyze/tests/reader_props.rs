//! Property-based tests of the analyzer's reader and commands on mutated logs, because an archived
//! log can be damaged in ways no hand-written case foresees: truncated at any byte, 1–8 bits
//! flipped, ranges spliced from elsewhere in the file or from another log, duplicated or zeroed,
//! the empty file and noise behind the MCAP magic. Every input goes through the library entry
//! points the binary uses (`log_reader::read_bytes`, `info::describe`, `report::analyse` with its
//! JSON and table, `diff::compare` against the original), in process. Nothing may panic; a refused
//! input has a non-empty message; a cut log is truncation, never corruption; a bit flip inside a
//! chunk is reported as corruption.
//!
//! Bases: a small synthetic log (tests/common, several chunks, every channel) and the solver's
//! golden log (tests/golden/golden.mcap). `PROPTEST_CASES` overrides the case counts.

mod common;

use std::sync::OnceLock;

use common::*;
use proptest::prelude::*;
use wavetank_analyze::diff::{self, Tol};
use wavetank_analyze::error::Error;
use wavetank_analyze::log_reader::{self, Log};
use wavetank_analyze::{info, report};

struct Base {
    bytes: Vec<u8>,
    log: Log,
    /// (start, end) of every chunk record, opcode and length included.
    chunks: Vec<(usize, usize)>,
}

fn base(bytes: Vec<u8>) -> Base {
    let log = log_reader::read_bytes("base", &bytes).expect("the base log reads");
    assert!(log.truncated.is_none());
    let chunks = top_level_records(&bytes)
        .into_iter()
        .filter(|r| r.1 == mcap::records::op::CHUNK)
        .map(|(at, _, len)| (at, at + 9 + len as usize))
        .collect();
    Base { bytes, log, chunks }
}

fn bases() -> &'static [Base; 2] {
    static B: OnceLock<[Base; 2]> = OnceLock::new();
    B.get_or_init(|| {
        let dir = scratch("reader_props");
        let p = dir.join("small.mcap");
        Synthetic {
            duration: 3.0,
            ramp: 0.5,
            gauges: vec![("W1".into(), 2.0), ("W2".into(), 2.4)],
            length: 6.0,
            ..Synthetic::default()
        }
        .write(&p, None);
        let golden = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../tests/golden/golden.mcap"
        );
        let small = base(std::fs::read(&p).unwrap());
        let golden = base(std::fs::read(golden).expect("tests/golden/golden.mcap"));
        assert!(small.chunks.len() >= 3, "{} chunks", small.chunks.len());
        [small, golden]
    })
}

/// Run every command's in-process path on `bytes`. `Ok(Some(log))` when the reader accepted
/// it, `Err(e)` when it refused (the message checked non-empty).
fn exercise(orig: &Log, bytes: &[u8]) -> Result<Log, Error> {
    let log = match log_reader::read_bytes("mutated.mcap", bytes) {
        Ok(l) => l,
        Err(e) => {
            assert!(!e.to_string().trim().is_empty(), "empty error message");
            return Err(e);
        }
    };
    // info
    let text = info::describe(&log);
    assert!(text.contains("topic"));
    // report, JSON and table
    let a = report::analyse(&log, None);
    let json = serde_json::to_string(&a.report).expect("report serialises");
    assert!(json.starts_with('{'));
    let _ = report::table(&a.report);
    let _ = report::analyse(&log, Some((0.5, 2.0)));
    // diff against the original (the binary refuses a truncated log before comparing; compare
    // itself must cope with anything)
    let tol = Tol {
        rtol: 1e-9,
        atol: 1e-12,
    };
    let c = diff::compare(orig, &log, tol, &[]);
    assert!(!c.text.is_empty() && c.json.is_object());
    let _ = diff::compare(&log, &log, tol, &[]);
    let _ = diff::compare(&log, orig, tol, &["/gauges/*".to_string()]);
    Ok(log)
}

/// The records inside one chunk record (opcode and length included), decompressed by the mcap
/// crate's reader without any CRC check, or the error it stops at: a flip that leaves this
/// unchanged leaves the chunk's content intact.
fn chunk_records(chunk: &[u8]) -> String {
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_record_length_limit(64 << 20),
    );
    let mut fed = 0;
    let mut out = String::new();
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let n = n.min(chunk.len() - fed);
                reader.insert(n).copy_from_slice(&chunk[fed..fed + n]);
                reader.notify_read(n);
                fed += n;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                out.push_str(&format!("{opcode} {data:?}\n"));
            }
            Err(e) => {
                out.push_str(&format!("error {e}\n"));
                break; // the reader keeps returning its error
            }
        }
    }
    out
}

fn cases(n: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(n);
    // A fixed seed: CI runs the same thousands of inputs every time (a failure reproduces),
    // and PROPTEST_RNG_SEED explores others.
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20261213);
    ProptestConfig {
        cases: n,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(cases(3000))]

    /// A prefix of a finished log is never corrupt: it is empty, not MCAP (a cut magic), or it
    /// reads as a truncated log.
    #[test]
    fn truncated_at_any_byte(which in 0usize..2, frac in 0.0f64..1.0) {
        let b = &bases()[which];
        let n = ((b.bytes.len() as f64) * frac) as usize;
        match exercise(&b.log, &b.bytes[..n]) {
            Ok(log) => {
                prop_assert!(n >= 8);
                prop_assert!(log.truncated.is_some(), "a cut at {n} read as complete");
            }
            Err(Error::Empty { .. }) => prop_assert_eq!(n, 0),
            Err(Error::NotMcap { .. }) => prop_assert!(n < 8 && n > 0),
            Err(e) => prop_assert!(false, "cut at {} of {}: {}", n, b.bytes.len(), e),
        }
    }

    /// 1–8 bits flipped anywhere, in the whole file or in a cut one: no panic, and either a
    /// readable log or a message.
    #[test]
    fn bits_flipped_anywhere(
        which in 0usize..2,
        flips in prop::collection::vec((0.0f64..1.0, 0u8..8), 1..=8),
        cut in prop::option::of(0.5f64..1.0),
    ) {
        let b = &bases()[which];
        let mut m = b.bytes.clone();
        for (at, bit) in &flips {
            let i = ((m.len() as f64) * at) as usize;
            m[i] ^= 1 << bit;
        }
        if let Some(c) = cut {
            m.truncate(((m.len() as f64) * c) as usize);
        }
        let _ = exercise(&b.log, &m);
    }

    /// Bits flipped inside one chunk (header, compressed data, CRC) of a finished log, or of a
    /// log cut after that chunk: corruption, never a silently accepted log.
    ///
    /// One exception, in the cut file only: zstd has bits that do not change what a frame
    /// decodes to. The seed finds one in the golden log's first chunk: byte 108, 16 bytes into
    /// its zstd frame, with bit 1 flipped still decodes to the same 6038 bytes and CRC (`zstd -d`
    /// agrees). A cut file has no data-section CRC, and the chunk CRC covers the uncompressed
    /// bytes, so nothing can see such a flip; the chunk's content is intact. When the damaged
    /// chunk decodes to exactly the original records, the file must read exactly as the same
    /// cut without the flips.
    #[test]
    fn bit_flip_inside_a_chunk_is_corruption(
        which in 0usize..2,
        chunk in 0.0f64..1.0,
        flips in prop::collection::vec((0.0f64..1.0, 0u8..8), 1..=8),
        cut_after in any::<bool>(),
    ) {
        let b = &bases()[which];
        let (s, e) = b.chunks[((b.chunks.len() as f64) * chunk) as usize];
        let mut m = b.bytes.clone();
        // In a finished file the data-section CRC covers the whole chunk record. A cut file has
        // only the chunk CRC, which covers the compressed data (through the uncompressed bytes)
        // but not the framing or the header's times and sizes: flip only the data there.
        let lo = if cut_after {
            let h = s + 9;
            let clen = u32::from_le_bytes(b.bytes[h + 28..h + 32].try_into().unwrap()) as usize;
            h + 32 + clen + 8
        } else {
            s
        };
        for (at, bit) in &flips {
            let i = lo + (((e - lo) as f64) * at) as usize;
            m[i] ^= 1 << bit;
        }
        if m == b.bytes {
            return Ok(()); // the flips cancelled out
        }
        // The cut keeps a third of what follows the chunk. When that still holds the data-end
        // record, the file keeps its data-section CRC, which sees every flip.
        let cut_at = e + (m.len() - e) / 3;
        let data_crc_kept = top_level_records(&b.bytes).iter().any(|&(at, op, len)| {
            op == mcap::records::op::DATA_END && at + 9 + len as usize <= cut_at
        });
        let invisible = cut_after && !data_crc_kept && {
            let clean = chunk_records(&b.bytes[s..e]);
            prop_assert!(!clean.contains("error"), "the base chunk at {} does not read", s);
            chunk_records(&m[s..e]) == clean
        };
        if cut_after {
            m.truncate(cut_at);
        }
        if invisible {
            let clean = exercise(&b.log, &b.bytes[..m.len()]);
            let read = exercise(&b.log, &m);
            prop_assert!(
                format!("{read:?}") == format!("{clean:?}"),
                "a flip that leaves the chunk's records unchanged reads differently: {}",
                match &read {
                    Ok(log) => format!("{:?}", log.truncated.as_ref().map(|t| t.describe())),
                    Err(e) => e.to_string(),
                }
            );
            return Ok(());
        }
        match exercise(&b.log, &m) {
            Err(Error::Corrupt { detail, .. }) => {
                if !cut_after {
                    prop_assert!(detail.contains("CRC mismatch"), "{}", detail);
                }
            }
            Err(e) => prop_assert!(false, "not reported as corruption: {}", e),
            Ok(log) => prop_assert!(
                false,
                "a flipped chunk was accepted (truncated: {:?})",
                log.truncated.map(|t| t.describe())
            ),
        }
    }

    /// A range replaced with bytes from another offset of the same file or of the other log,
    /// duplicated, or zeroed.
    #[test]
    fn spliced(
        which in 0usize..2,
        kind in 0u8..4,
        start in 0.0f64..1.0,
        len in 1usize..4096,
        from in 0.0f64..1.0,
    ) {
        let b = &bases()[which];
        let other = &bases()[1 - which].bytes;
        let mut m = b.bytes.clone();
        let s = ((m.len() as f64) * start) as usize;
        let e = (s + len).min(m.len());
        match kind {
            0 => {
                let f = ((m.len() as f64) * from) as usize;
                let src: Vec<u8> = b.bytes[f..(f + e - s).min(b.bytes.len())].to_vec();
                m.splice(s..s + src.len(), src);
            }
            1 => {
                let f = ((other.len() as f64) * from) as usize;
                let src = &other[f..(f + len).min(other.len())];
                m.splice(s..e, src.iter().copied());
            }
            2 => {
                let dup = m[s..e].to_vec();
                m.splice(e..e, dup);
            }
            _ => m[s..e].fill(0),
        }
        let _ = exercise(&b.log, &m);
    }

    /// Noise behind the MCAP magic (and behind the magic and a valid header record).
    #[test]
    fn noise_after_the_magic(
        noise in prop::collection::vec(any::<u8>(), 0..2048),
        keep_header in any::<bool>(),
        end_magic in any::<bool>(),
    ) {
        let b = &bases()[0];
        let mut m = if keep_header {
            let first = top_level_records(&b.bytes)[0];
            b.bytes[..first.0 + 9 + first.2 as usize].to_vec()
        } else {
            mcap::MAGIC.to_vec()
        };
        m.extend_from_slice(&noise);
        if end_magic {
            m.extend_from_slice(mcap::MAGIC);
        }
        let _ = exercise(&b.log, &m);
    }
}

#[test]
fn the_empty_file_is_refused() {
    let b = &bases()[0];
    assert!(matches!(exercise(&b.log, &[]), Err(Error::Empty { .. })));
    // And the unmutated bases read whole and equal themselves.
    for b in bases() {
        let log = exercise(&b.log, &b.bytes).unwrap();
        assert!(log.truncated.is_none());
        assert!(
            !diff::compare(
                &b.log,
                &log,
                Tol {
                    rtol: 0.0,
                    atol: 0.0
                },
                &[]
            )
            .differs
        );
    }
}
