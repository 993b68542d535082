//! Reading a log back in file order, finished or cut short by a kill, for `wavetank resume`
//! (which copies the old messages as they are, in their order, into the new log). The
//! analyzer has its own reader, which groups messages by topic and says how far a cut log
//! reaches; this one keeps the raw records in the order they were written.
//!
//! The writer puts whole chunks into the file (`disable_seeking`), so a killed run's file
//! ends at a record boundary or inside the chunk being written; a chunk is only used once its
//! CRC checks, so a cut chunk contributes nothing and a damaged one is an error.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{McapError, MAGIC};

/// One message as stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoredMessage {
    pub topic: String,
    pub log_time: u64,
    pub publish_time: u64,
    pub sequence: u32,
    pub data: Vec<u8>,
}

/// Every complete message and metadata record of a log, in file order.
#[derive(Debug, Clone, Default)]
pub struct StoredLog {
    pub messages: Vec<StoredMessage>,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Whether the file ends with its footer (a finished log), not cut short.
    pub finished: bool,
}

impl StoredLog {
    /// The last metadata record of this name (the last `run` record wins).
    pub fn last_metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }
}

/// Read the log at `path`; the error says what is wrong with the file.
pub fn read_stored(path: &Path) -> Result<StoredLog, String> {
    let buf = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    if !buf.starts_with(MAGIC) {
        return Err(format!("{} is not an MCAP file", path.display()));
    }
    let finished = buf.len() >= 2 * MAGIC.len() && buf.ends_with(MAGIC);
    let limit = buf.len().saturating_mul(64).clamp(64 << 20, 4 << 30);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_end_magic(!finished)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(limit),
    );
    let mut topics: HashMap<u16, String> = HashMap::new();
    let mut log = StoredLog {
        finished,
        ..StoredLog::default()
    };
    let mut fed = 0usize;
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(ev) => ev,
            // A cut file ends inside a record: everything complete before it is kept.
            Err(McapError::UnexpectedEof) if fed >= buf.len() && !finished => break,
            Err(e) => return Err(format!("{}: damaged log: {e}", path.display())),
        };
        match event {
            LinearReadEvent::ReadRequest(n) => {
                let n = n.min(buf.len() - fed);
                reader.insert(n).copy_from_slice(&buf[fed..fed + n]);
                reader.notify_read(n);
                fed += n;
            }
            LinearReadEvent::Record { opcode, data } => {
                let rec = mcap::parse_record(opcode, data)
                    .map_err(|e| format!("{}: damaged log: {e}", path.display()))?;
                match rec {
                    Record::Channel(c) => {
                        topics.insert(c.id, c.topic);
                    }
                    Record::Message { header, data } => {
                        let topic = topics.get(&header.channel_id).ok_or_else(|| {
                            format!(
                                "{}: a message on channel {} that was never declared",
                                path.display(),
                                header.channel_id
                            )
                        })?;
                        log.messages.push(StoredMessage {
                            topic: topic.clone(),
                            log_time: header.log_time,
                            publish_time: header.publish_time,
                            sequence: header.sequence,
                            data: data.into_owned(),
                        });
                    }
                    Record::Metadata(m) => log.metadata.push((m.name, m.metadata)),
                    Record::DataEnd(_) => break,
                    _ => {}
                }
            }
        }
    }
    Ok(log)
}
