//! Whether a run's log exists and how it ended, from its last `run` metadata record
//! (DESIGN.md §3: written as `running` at the start and again when the run stops; the last wins).

use std::path::Path;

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
    /// Read the state of the log at `path`. The whole file is read: sweep logs are small next to
    /// the run that wrote them, and the summary's metadata index needs the file's end.
    pub fn of(path: &Path) -> LogState {
        let Ok(buf) = std::fs::read(path) else {
            return if path.exists() {
                LogState::CutShort
            } else {
                LogState::Missing
            };
        };
        let Ok(Some(summary)) = mcap::read::Summary::read(&buf) else {
            return LogState::CutShort;
        };
        let last = summary
            .metadata_indexes
            .iter()
            .filter(|m| m.name == METADATA_RUN)
            .max_by_key(|m| m.offset);
        let status = last
            .and_then(|idx| mcap::read::metadata(&buf, idx).ok())
            .and_then(|m| m.metadata.get("status").cloned());
        match status {
            Some(s) if s != "running" => LogState::Closed(s),
            _ => LogState::CutShort,
        }
    }

    /// A finished run: the sweep skips it.
    pub fn is_finished(&self) -> bool {
        matches!(self, LogState::Closed(s) if s == "finished")
    }
}
