//! Reading a wavetank MCAP log (DESIGN.md §3) into memory.
//!
//! A finished log is read through its summary (the indexed read every MCAP reader does first):
//! chunk indexes, channels, metadata indexes, with the summary, data-section and chunk CRCs
//! checked. A log without a usable footer (a killed run) is read by a streaming pass instead,
//! which keeps every chunk that is complete and whose CRC checks, and says how far the data
//! reaches. A CRC mismatch anywhere is corruption, never "truncation": the two are told apart
//! so that a damaged archive is not analysed as if it were a short run.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use mcap::records::{self, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{McapError, MAGIC};
use serde_json::Value;

use crate::error::{Error, Result};

/// One message as stored: times in ns, the raw JSON payload.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub log_time: u64,
    pub publish_time: u64,
    pub sequence: u32,
    pub data: Vec<u8>,
}

impl Message {
    /// The payload decoded as JSON.
    pub fn json(&self) -> Option<Value> {
        serde_json::from_slice(&self.data).ok()
    }

    pub fn t(&self) -> f64 {
        self.log_time as f64 * 1e-9
    }
}

/// All messages of one topic, sorted by log time (stable, so equal times keep file order).
#[derive(Debug, Clone)]
pub struct ChannelLog {
    pub topic: String,
    pub schema_name: Option<String>,
    pub schema_encoding: Option<String>,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
    pub messages: Vec<Message>,
}

impl ChannelLog {
    /// Every message decoded as `T`; when some do not decode, the error counts them and names
    /// the first (its time and serde's reason). It always contains [`UNDECODABLE`].
    pub fn decode<T: serde::de::DeserializeOwned>(&self) -> std::result::Result<Vec<T>, String> {
        let mut out = Vec::with_capacity(self.messages.len());
        let mut bad = 0usize;
        let mut first: Option<String> = None;
        for m in &self.messages {
            match serde_json::from_slice::<T>(&m.data) {
                Ok(v) => out.push(v),
                Err(e) => {
                    bad += 1;
                    first.get_or_insert_with(|| format!("first at t = {} s: {e}", m.t()));
                }
            }
        }
        if bad > 0 {
            Err(format!(
                "{bad} of {} messages on {} {UNDECODABLE} {} ({}); the channel is skipped",
                self.messages.len(),
                self.topic,
                std::any::type_name::<T>()
                    .rsplit("::")
                    .next()
                    .unwrap_or("?"),
                first.unwrap_or_default()
            ))
        } else {
            Ok(out)
        }
    }
}

/// The phrase every [`ChannelLog::decode`] error carries, so a report can tell a channel whose
/// messages do not match their schema from one that is merely missing or too short.
pub const UNDECODABLE: &str = "do not decode as";

/// How far a log that was cut short reaches.
#[derive(Debug, Clone, PartialEq)]
pub struct Truncation {
    /// Bytes of the file that hold complete records.
    pub bytes_readable: u64,
    pub file_len: u64,
    /// Last log time recovered, ns (None: no message recovered).
    pub reaches_ns: Option<u64>,
    /// What the streaming reader saw at the cut.
    pub detail: String,
}

impl Truncation {
    pub fn describe(&self) -> String {
        let reach = match self.reaches_ns {
            Some(ns) => format!("data reaches t = {:.3} s", ns as f64 * 1e-9),
            None => "no message could be recovered".to_string(),
        };
        format!(
            "the log is truncated ({}); {reach}, {} of {} bytes readable",
            self.detail, self.bytes_readable, self.file_len
        )
    }
}

/// A log read into memory.
#[derive(Debug, Clone)]
pub struct Log {
    pub path: String,
    /// Channels sorted by topic.
    pub channels: Vec<ChannelLog>,
    /// Metadata records in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// `Some` when the file has no usable footer and was read by the streaming pass.
    pub truncated: Option<Truncation>,
    pub file_len: u64,
}

impl Log {
    pub fn channel(&self, topic: &str) -> Option<&ChannelLog> {
        self.channels.iter().find(|c| c.topic == topic)
    }

    /// The last metadata record called `name` (the last `run` record wins, DESIGN.md §3).
    pub fn metadata_last(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }

    /// The resolved case as JSON, from the `case` record's `json` key.
    pub fn case_json(&self) -> std::result::Result<Value, String> {
        let rec = self
            .metadata_last(wavetank::messages::METADATA_CASE)
            .ok_or_else(|| "the log has no `case` metadata record".to_string())?;
        let text = rec
            .get("json")
            .ok_or_else(|| "the `case` metadata record has no `json` key".to_string())?;
        serde_json::from_str(text).map_err(|e| format!("the `case` metadata is not JSON: {e}"))
    }

    /// Time span of all messages, ns.
    pub fn time_span(&self) -> Option<(u64, u64)> {
        let mut span: Option<(u64, u64)> = None;
        for c in &self.channels {
            for m in &c.messages {
                span = Some(match span {
                    None => (m.log_time, m.log_time),
                    Some((a, b)) => (a.min(m.log_time), b.max(m.log_time)),
                });
            }
        }
        span
    }

    pub fn gauge_channels(&self) -> impl Iterator<Item = &ChannelLog> {
        self.channels
            .iter()
            .filter(|c| c.topic.starts_with(wavetank::messages::TOPIC_GAUGE_PREFIX))
    }
}

/// Read the log at `path`.
pub fn read(path: &Path) -> Result<Log> {
    let p = path.display().to_string();
    let buf = std::fs::read(path).map_err(|source| Error::Io {
        path: p.clone(),
        source,
    })?;
    read_bytes(&p, &buf)
}

/// Read a log held in memory; `path` only names it in messages.
pub fn read_bytes(path: &str, buf: &[u8]) -> Result<Log> {
    if buf.is_empty() {
        return Err(Error::Empty { path: path.into() });
    }
    if !buf.starts_with(MAGIC) {
        return Err(Error::NotMcap { path: path.into() });
    }
    let corrupt = |detail: String| Error::Corrupt {
        path: path.into(),
        detail,
    };
    let finished = buf.len() >= 2 * MAGIC.len() + 29 && buf.ends_with(MAGIC);
    let mut raw = if finished {
        match read_indexed(buf) {
            Ok(Some(r)) => r,
            Ok(None) => read_linear(buf, true).map_err(|e| corrupt(describe(&e)))?,
            Err(e) => return Err(corrupt(e)),
        }
    } else {
        read_linear(buf, false).map_err(|e| corrupt(describe(&e)))?
    };
    if let Some(t) = raw.truncated.as_mut() {
        t.file_len = buf.len() as u64;
    }
    Ok(raw.into_log(path, buf.len() as u64))
}

fn describe(e: &McapError) -> String {
    match e {
        McapError::BadChunkCrc { .. } | McapError::BadDataCrc { .. } => {
            format!("CRC mismatch: {e}")
        }
        _ => e.to_string(),
    }
}

/// Records gathered by either pass, before they are grouped by topic.
#[derive(Default)]
struct Raw {
    schemas: HashMap<u16, (String, String)>,
    channels: HashMap<u16, records::Channel>,
    messages: Vec<(u16, Message)>,
    metadata: Vec<(String, BTreeMap<String, String>)>,
    truncated: Option<Truncation>,
}

impl Raw {
    fn into_log(self, path: &str, file_len: u64) -> Log {
        let mut by_topic: BTreeMap<String, ChannelLog> = BTreeMap::new();
        let mut id_topic: HashMap<u16, String> = HashMap::new();
        let mut ids: Vec<_> = self.channels.keys().copied().collect();
        ids.sort_unstable();
        for id in ids {
            let c = &self.channels[&id];
            let schema = self.schemas.get(&c.schema_id);
            id_topic.insert(id, c.topic.clone());
            by_topic
                .entry(c.topic.clone())
                .or_insert_with(|| ChannelLog {
                    topic: c.topic.clone(),
                    schema_name: schema.map(|s| s.0.clone()),
                    schema_encoding: schema.map(|s| s.1.clone()),
                    message_encoding: c.message_encoding.clone(),
                    metadata: c.metadata.clone(),
                    messages: Vec::new(),
                });
        }
        for (id, m) in self.messages {
            if let Some(c) = id_topic.get(&id).and_then(|t| by_topic.get_mut(t)) {
                c.messages.push(m);
            }
        }
        for c in by_topic.values_mut() {
            c.messages.sort_by_key(|m| m.log_time);
        }
        Log {
            path: path.into(),
            channels: by_topic.into_values().collect(),
            metadata: self.metadata,
            truncated: self.truncated,
            file_len,
        }
    }

    fn take_record(&mut self, rec: Record<'_>) {
        match rec {
            Record::Schema { header, .. } => {
                self.schemas
                    .insert(header.id, (header.name.clone(), header.encoding.clone()));
            }
            Record::Channel(c) => {
                self.channels.insert(c.id, c);
            }
            Record::Message { header, data } => self.messages.push((
                header.channel_id,
                Message {
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    sequence: header.sequence,
                    data: data.into_owned(),
                },
            )),
            Record::Metadata(m) => self.metadata.push((m.name, m.metadata)),
            _ => {}
        }
    }
}

/// Indexed read through the summary. `Ok(None)`: the file has no summary (or no chunk index
/// although it has messages), so the caller does a linear pass.
fn read_indexed(buf: &[u8]) -> std::result::Result<Option<Raw>, String> {
    let footer = mcap::read::footer(buf).map_err(|e| format!("bad footer: {e}"))?;
    // Summary CRC: from the summary start through the footer's summary_offset_start field.
    if footer.summary_start != 0 && footer.summary_crc != 0 {
        let end = buf.len() - MAGIC.len() - 4;
        let start = footer.summary_start as usize;
        if start > end {
            return Err("the footer points past the end of the file".into());
        }
        let calc = crc32fast::hash(&buf[start..end]);
        if calc != footer.summary_crc {
            return Err(format!(
                "CRC mismatch: summary section CRC failed (expected {:08X}, got {calc:08X})",
                footer.summary_crc
            ));
        }
    }
    let summary = match mcap::Summary::read(buf).map_err(|e| format!("bad summary: {e}"))? {
        Some(s) => s,
        None => return Ok(None),
    };
    // Data-section CRC: the Data End record sits right before the summary section.
    if footer.summary_start as usize >= 13 + MAGIC.len() {
        let de = footer.summary_start as usize - 13;
        if buf[de] == records::op::DATA_END {
            let saved = u32::from_le_bytes([buf[de + 9], buf[de + 10], buf[de + 11], buf[de + 12]]);
            if saved != 0 {
                let calc = crc32fast::hash(&buf[..de]);
                if calc != saved {
                    return Err(format!(
                        "CRC mismatch: data section CRC failed (expected {saved:08X}, got {calc:08X})"
                    ));
                }
            }
        }
    }
    let message_count = summary.stats.as_ref().map(|s| s.message_count).unwrap_or(0);
    if summary.chunk_indexes.is_empty() && message_count > 0 {
        return Ok(None);
    }
    let mut raw = Raw::default();
    for (id, s) in &summary.schemas {
        raw.schemas
            .insert(*id, (s.name.clone(), s.encoding.clone()));
    }
    for (id, c) in &summary.channels {
        raw.channels.insert(
            *id,
            records::Channel {
                id: *id,
                schema_id: c.schema.as_ref().map(|s| s.id).unwrap_or(0),
                topic: c.topic.clone(),
                message_encoding: c.message_encoding.clone(),
                metadata: c.metadata.clone(),
            },
        );
    }
    let mut chunks = summary.chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    for idx in &chunks {
        let stream = summary
            .stream_chunk(buf, idx)
            .map_err(|e| format!("chunk at byte {}: {}", idx.chunk_start_offset, describe(&e)))?;
        for m in stream {
            let m = m.map_err(|e| {
                format!("chunk at byte {}: {}", idx.chunk_start_offset, describe(&e))
            })?;
            raw.messages.push((
                m.channel.id,
                Message {
                    log_time: m.log_time,
                    publish_time: m.publish_time,
                    sequence: m.sequence,
                    data: m.data.into_owned(),
                },
            ));
        }
    }
    let mut metas = summary.metadata_indexes.clone();
    metas.sort_by_key(|m| m.offset);
    for idx in &metas {
        let m = mcap::read::metadata(buf, idx)
            .map_err(|e| format!("metadata record `{}`: {e}", idx.name))?;
        raw.metadata.push((m.name, m.metadata));
    }
    if let Some(stats) = &summary.stats {
        if stats.message_count != raw.messages.len() as u64 {
            return Err(format!(
                "the summary counts {} messages but the chunks hold {}",
                stats.message_count,
                raw.messages.len()
            ));
        }
    }
    Ok(Some(raw))
}

/// Streaming pass over the whole file: chunks are CRC-checked before any of their messages is
/// kept, so a chunk cut by the end of the file contributes nothing. A file that ends early
/// (`finished` false, or an EOF inside a record) comes back with `truncated` set.
fn read_linear(buf: &[u8], finished: bool) -> std::result::Result<Raw, McapError> {
    let limit = (buf.len().saturating_mul(64)).clamp(64 << 20, 4 << 30);
    // A file without its end is fed to the reader only up to the first top-level record that
    // runs past the end of the file: a chunk cut by a kill, or one the old seeking writer left
    // with its placeholder header (length !0), which the reader would otherwise misread as a
    // chunk ending in the middle of a record. Records that are whole are still checked (CRC,
    // decompression), so damage inside them stays corruption.
    let (buf, mut cut) = if finished {
        (buf, None)
    } else {
        match first_incomplete_record(buf, limit as u64)? {
            Some((at, why)) => (&buf[..at], Some(why)),
            None => (buf, None),
        }
    };
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(!finished)
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(limit),
    );
    let mut raw = Raw::default();
    let mut fed = 0usize;
    // Bytes fed when the last record outside a half-read chunk completed.
    let mut complete = if finished || buf.starts_with(MAGIC) {
        MAGIC.len()
    } else {
        0
    };
    let mut saw_data_end = false;
    loop {
        let event = match reader.next_event() {
            None => break,
            Some(Ok(ev)) => ev,
            // Running out of bytes is a cut only at the end of what the file holds; before it,
            // a record (e.g. a damaged chunk decompressing short) ended where it should not.
            Some(Err(McapError::UnexpectedEof)) if fed >= buf.len() => {
                cut.get_or_insert_with(|| "the file ends inside a record".into());
                break;
            }
            Some(Err(e)) => return Err(e),
        };
        match event {
            LinearReadEvent::ReadRequest(n) => {
                let n = n.min(buf.len() - fed);
                reader.insert(n).copy_from_slice(&buf[fed..fed + n]);
                reader.notify_read(n);
                fed += n;
            }
            LinearReadEvent::Record { opcode, data } => {
                let rec = mcap::parse_record(opcode, data)?;
                if matches!(rec, Record::DataEnd(_)) {
                    saw_data_end = true;
                }
                raw.take_record(rec);
                complete = fed;
            }
        }
    }
    if cut.is_none() {
        if !saw_data_end {
            cut = Some("the data section has no end record".into());
        } else if !finished {
            cut = Some(
                "the file ends after its data section, without the summary's end and the footer"
                    .into(),
            );
        }
    }
    if let Some(detail) = cut {
        let reaches_ns = raw.messages.iter().map(|(_, m)| m.log_time).max();
        raw.truncated = Some(Truncation {
            bytes_readable: complete as u64,
            file_len: buf.len() as u64,
            reaches_ns,
            detail,
        });
    }
    Ok(raw)
}

/// Whether a chunk record's body (possibly cut) is consistent with the record length `len`:
/// start and end time, uncompressed size and CRC (28 bytes), the compression name (u32 length
/// and bytes), then the u64 length of the records, which together must make up `len` exactly.
/// A body too short to tell is taken as consistent.
fn chunk_length_consistent(body: &[u8], len: u64) -> bool {
    let Some(name_len) = body.get(28..32) else {
        return true;
    };
    let name_len = u32::from_le_bytes(name_len.try_into().expect("4 bytes")) as usize;
    let at = 32 + name_len;
    let Some(records_len) = body.get(at..at + 8) else {
        return name_len as u64 + 40 <= len;
    };
    let records_len = u64::from_le_bytes(records_len.try_into().expect("8 bytes"));
    (at as u64 + 8).checked_add(records_len) == Some(len)
}

/// Walk the top-level records (opcode, u64 length, body) of a file that has no end, and find
/// the first one that the file does not hold whole: its offset and a description. A length
/// beyond any plausible record (other than the old writer's `!0` placeholder) is corruption.
fn first_incomplete_record(
    buf: &[u8],
    limit: u64,
) -> std::result::Result<Option<(usize, String)>, McapError> {
    let mut pos = MAGIC.len();
    while pos < buf.len() {
        let Some(head) = buf.get(pos..pos + 9) else {
            return Ok(Some((
                pos,
                format!("the file ends inside the header of the record at byte {pos}"),
            )));
        };
        let opcode = head[0];
        let len = u64::from_le_bytes(head[1..9].try_into().expect("8 bytes"));
        let what = if opcode == records::op::CHUNK {
            "chunk"
        } else {
            "record"
        };
        if len == u64::MAX {
            return Ok(Some((
                pos,
                format!(
                    "the {what} at byte {pos} was never finished (its header is still the writer's placeholder)"
                ),
            )));
        }
        let room = (buf.len() - pos - 9) as u64;
        if len > room {
            if len > limit {
                return Err(McapError::RecordTooLarge { opcode, len });
            }
            // A chunk states its own size inside (compression name, records length): a cut
            // chunk agrees with its record length, one whose length field was damaged does not.
            if opcode == records::op::CHUNK && !chunk_length_consistent(&buf[pos + 9..], len) {
                return Err(McapError::BadChunkLength {
                    header: len,
                    available: room,
                });
            }
            return Ok(Some((
                pos,
                format!(
                    "the file ends inside the {what} at byte {pos} ({room} of its {len} bytes present)"
                ),
            )));
        }
        pos += 9 + len as usize;
    }
    Ok(None)
}
