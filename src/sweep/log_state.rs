//! Whether a run's log exists and how it ended, from its last `run` metadata record
//! (DESIGN.md §3: written as `running` at the start and again when the run stops; the last wins).

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};

use crate::log::messages::METADATA_RUN;

/// What a run's log says about the run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogState {
    /// No log at that path.
    Missing,
    /// A finished file whose last `run` record has this status (`finished`, `interrupted`,
    /// `failed`).
    Closed(String),
    /// The file has no summary section (the process was killed, or the disk filled) or its last
    /// `run` record still says `running`: the run was cut short.
    CutShort,
}

impl LogState {
    /// Read the state of the log at `path` from its summary section and its last `run`
    /// metadata record only (seeks, not the whole file: the index reads every log of a sweep
    /// each time it is updated).
    pub fn of(path: &Path) -> LogState {
        let Ok(mut file) = File::open(path) else {
            return if path.exists() {
                LogState::CutShort
            } else {
                LogState::Missing
            };
        };
        match last_run_status(&mut file) {
            Some(s) if s != "running" => LogState::Closed(s),
            _ => LogState::CutShort,
        }
    }

    /// A finished run: the sweep skips it.
    pub fn is_finished(&self) -> bool {
        matches!(self, LogState::Closed(s) if s == "finished")
    }
}

/// The `status` of the last `run` metadata record, through the summary's metadata index; `None`
/// when the file has no summary (cut short) or no such record.
fn last_run_status(file: &mut File) -> Option<String> {
    let size = file.metadata().ok()?.len();
    let mut reader =
        SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(size));
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n)).ok()?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to).ok()?;
                reader.notify_seeked(pos);
            }
        }
    }
    let summary = reader.finish()?;
    let last = summary
        .metadata_indexes
        .iter()
        .filter(|m| m.name == METADATA_RUN)
        .max_by_key(|m| m.offset)?;
    // The index points at the whole record: opcode, u64 length, body.
    let mut buf = vec![0u8; usize::try_from(last.length).ok()?];
    file.seek(SeekFrom::Start(last.offset)).ok()?;
    file.read_exact(&mut buf).ok()?;
    let body = buf.get(9..)?;
    match mcap::parse_record(*buf.first()?, body).ok()? {
        Record::Metadata(m) => m.metadata.get("status").cloned(),
        _ => None,
    }
}
