//! A log whose chunks are lz4, as other MCAP writers produce (the Python `mcap` writer with
//! `lz4`, `mcap convert`), reads and reports exactly what the zstd original reports. The same
//! check with the Python writer itself runs in tests/python/test_exports.py.

mod common;

use std::collections::HashMap;
use std::io::BufWriter;

use common::*;
use mcap::records::MessageHeader;
use mcap::{Compression, WriteOptions};

#[test]
fn an_lz4_rewrite_reports_the_same_numbers() {
    let dir = scratch("lz4_rewrite");
    let zstd = dir.join("zstd.mcap");
    Synthetic::default().write(&zstd, None);
    let bytes = std::fs::read(&zstd).unwrap();

    let lz4 = dir.join("lz4.mcap");
    let mut w = WriteOptions::new()
        .compression(Some(Compression::Lz4))
        .chunk_size(Some(16 * 1024))
        .create(BufWriter::new(std::fs::File::create(&lz4).unwrap()))
        .unwrap();
    let mut channels = HashMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let id = *channels.entry(m.channel.id).or_insert_with(|| {
            let schema = m.channel.schema.as_ref().unwrap();
            let sid = w
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .unwrap();
            w.add_channel(
                sid,
                &m.channel.topic,
                &m.channel.message_encoding,
                &m.channel.metadata,
            )
            .unwrap()
        });
        let header = MessageHeader {
            channel_id: id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header, &m.data).unwrap();
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    for idx in &summary.metadata_indexes {
        w.write_metadata(&mcap::read::metadata(&bytes, idx).unwrap())
            .unwrap();
    }
    w.finish().unwrap();

    // Every chunk of the re-write is lz4.
    let rewritten = std::fs::read(&lz4).unwrap();
    let chunks = mcap::Summary::read(&rewritten)
        .unwrap()
        .unwrap()
        .chunk_indexes;
    assert!(chunks.len() > 1);
    assert!(chunks.iter().all(|c| c.compression == "lz4"));

    let mut a = report_json(&zstd, &[]);
    let mut b = report_json(&lz4, &[]);
    let (fa, fb) = (a["file"].take(), b["file"].take());
    assert!(
        fa.as_str().unwrap().ends_with("zstd.mcap") && fb.as_str().unwrap().ends_with("lz4.mcap")
    );
    assert!(a["gauges"][0]["height"].is_number(), "{}", a["gauges"]);
    assert_eq!(a, b);
}
