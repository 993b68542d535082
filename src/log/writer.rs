//! The MCAP log of DESIGN.md §3: json messages with jsonschema schemas, zstd chunks, channels
//! registered up front, the `case` and `run` metadata, and chunks flushed every few seconds of
//! wall time so a killed run keeps all but its last moments.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use serde::Serialize;

use crate::case::Case;
use crate::log::messages::{self, Schema};

/// How a run ended, as the `run` metadata's `status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    Running,
    Finished,
    Interrupted,
    Failed,
}

impl RunStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Running => "running",
            RunStatus::Finished => "finished",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Failed => "failed",
        }
    }
}

/// Facts about the run for the `run` metadata record.
#[derive(Debug, Clone)]
pub struct RunInfo {
    pub started_utc: String,
    pub threads: usize,
    pub command: String,
}

#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("cannot write log {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write log {path}: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("log {path}: no channel {topic} was registered")]
    UnknownTopic { path: PathBuf, topic: String },
}

impl LogError {
    /// An MCAP error, with an I/O failure reported as the operating system's error (e.g. "No
    /// space left on device"), which the MCAP error's own message hides.
    pub fn from_mcap(path: &Path, source: mcap::McapError) -> Self {
        match source {
            mcap::McapError::Io(source) => LogError::Io {
                path: path.to_path_buf(),
                source,
            },
            source => LogError::Mcap {
                path: path.to_path_buf(),
                source,
            },
        }
    }
}

/// A run's MCAP log being written.
pub struct LogWriter<W: Write + Seek = BufWriter<File>> {
    writer: Writer<W>,
    path: PathBuf,
    channels: HashMap<String, u16>,
    sequence: u32,
    info: RunInfo,
    /// When the log was opened: `wall_seconds` in the `run` record counts from here.
    opened: Instant,
    last_flush: Instant,
    flush_interval: Duration,
    /// Simulation time of the last message written, s.
    last_t: Option<f64>,
    /// Simulation time of the last message known to be in the file (pushed by a flush), s.
    flushed_t: Option<f64>,
    /// Keys added to every `run` record (a resumed run's origin).
    run_extra: BTreeMap<String, String>,
}

impl LogWriter {
    /// Create the log at `path` (refusing to overwrite unless `force`) and register every channel.
    pub fn create(path: &Path, force: bool, case: &Case, info: RunInfo) -> Result<Self, LogError> {
        Self::create_with(path, force, case, info, BTreeMap::new())
    }

    /// [`LogWriter::create`] with `run_extra` added to every `run` record.
    pub fn create_with(
        path: &Path,
        force: bool,
        case: &Case,
        info: RunInfo,
        run_extra: BTreeMap<String, String>,
    ) -> Result<Self, LogError> {
        let io = |source| LogError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = if force {
            File::create(path)
        } else {
            File::options().write(true).create_new(true).open(path)
        }
        .map_err(io)?;
        Self::new_with(BufWriter::new(file), path, case, info, run_extra).inspect_err(|_| {
            // Nothing usable was written (the header or first flush failed, e.g. a full disk):
            // leave no half-made regular file behind (never remove a device such as /dev/full).
            if std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
                let _ = std::fs::remove_file(path);
            }
        })
    }
}

impl<W: Write + Seek> LogWriter<W> {
    pub fn new(w: W, path: &Path, case: &Case, info: RunInfo) -> Result<Self, LogError> {
        Self::new_with(w, path, case, info, BTreeMap::new())
    }

    /// [`LogWriter::new`] with `run_extra` added to every `run` record.
    pub fn new_with(
        w: W,
        path: &Path,
        case: &Case,
        info: RunInfo,
        run_extra: BTreeMap<String, String>,
    ) -> Result<Self, LogError> {
        let mc = |source| LogError::from_mcap(path, source);
        let writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .profile("")
            .library(format!("wavetank {}", env!("CARGO_PKG_VERSION")))
            .chunk_size(Some(1 << 20))
            // Build each chunk in memory and write it whole: a chunk streamed into the file
            // would leave a placeholder header there until it is closed, and a killed run
            // would end in a chunk no reader can skip. Written whole, the file always ends at
            // a record boundary between flushes.
            .disable_seeking(true)
            .create(w)
            .map_err(mc)?;
        let mut log = LogWriter {
            writer,
            path: path.to_path_buf(),
            channels: HashMap::new(),
            sequence: 0,
            info,
            opened: Instant::now(),
            last_flush: Instant::now(),
            flush_interval: Duration::from_secs_f64(case.output.flush_interval),
            last_t: None,
            flushed_t: None,
            run_extra,
        };
        for g in &case.gauges {
            let mut meta = BTreeMap::new();
            meta.insert("x".to_string(), format!("{}", g.x));
            log.channel::<messages::Gauge>(&messages::gauge_topic(&g.name), meta)?;
        }
        log.channel::<messages::Surface>(messages::TOPIC_SURFACE, BTreeMap::new())?;
        log.channel::<messages::Flap>(messages::TOPIC_FLAP, BTreeMap::new())?;
        log.channel::<messages::Energy>(messages::TOPIC_ENERGY, BTreeMap::new())?;
        log.channel::<messages::Solver>(messages::TOPIC_SOLVER, BTreeMap::new())?;
        log.channel::<messages::PointCloud>(messages::TOPIC_PARTICLES, BTreeMap::new())?;
        log.channel::<messages::Log>(messages::TOPIC_EVENTS, BTreeMap::new())?;
        // Only when asked for: a log without checkpoints is what it was before they existed.
        if case.output.checkpoint_interval.is_some() {
            let topic = messages::TOPIC_CHECKPOINT;
            log.channel::<messages::Checkpoint>(topic, BTreeMap::new())?;
        }
        let mut case_meta = BTreeMap::new();
        case_meta.insert("json".to_string(), case.to_json_pretty());
        log.metadata(messages::METADATA_CASE, case_meta)?;
        log.write_run(RunStatus::Running, 0.0)?;
        log.flush()?;
        Ok(log)
    }

    fn mcap_err(&self, source: mcap::McapError) -> LogError {
        LogError::from_mcap(&self.path, source)
    }

    fn channel<T: Schema>(
        &mut self,
        topic: &str,
        meta: BTreeMap<String, String>,
    ) -> Result<(), LogError> {
        let schema = self
            .writer
            .add_schema(T::NAME, "jsonschema", T::JSON_SCHEMA.as_bytes())
            .map_err(|e| self.mcap_err(e))?;
        let id = self
            .writer
            .add_channel(schema, topic, "json", &meta)
            .map_err(|e| self.mcap_err(e))?;
        self.channels.insert(topic.to_string(), id);
        Ok(())
    }

    fn metadata(&mut self, name: &str, metadata: BTreeMap<String, String>) -> Result<(), LogError> {
        self.writer
            .write_metadata(&Metadata {
                name: name.to_string(),
                metadata,
            })
            .map_err(|e| self.mcap_err(e))
    }

    /// The `run` record; the last one written wins.
    fn write_run(&mut self, status: RunStatus, end_t: f64) -> Result<(), LogError> {
        let mut m = BTreeMap::new();
        m.insert("format_version".into(), messages::FORMAT_VERSION.into());
        m.insert("version".into(), env!("CARGO_PKG_VERSION").into());
        // The git revision the binary was built from, set by build.rs.
        m.insert("revision".into(), env!("WAVETANK_REVISION").into());
        m.insert("started_utc".into(), self.info.started_utc.clone());
        m.insert("threads".into(), self.info.threads.to_string());
        m.insert("command".into(), self.info.command.clone());
        m.insert("status".into(), status.as_str().into());
        m.insert("end_t".into(), format!("{end_t}"));
        // Wall-clock seconds since the log was opened (DESIGN.md §3: `wall_seconds` at the stop).
        m.insert(
            "wall_seconds".into(),
            format!("{:.3}", self.opened.elapsed().as_secs_f64()),
        );
        m.extend(self.run_extra.clone());
        self.metadata(messages::METADATA_RUN, m)
    }

    /// Write one message at simulation time `t` (log and publish time, ns).
    pub fn write<T: Schema + Serialize>(
        &mut self,
        topic: &str,
        t: f64,
        msg: &T,
    ) -> Result<(), LogError> {
        let channel_id = *self
            .channels
            .get(topic)
            .ok_or_else(|| LogError::UnknownTopic {
                path: self.path.clone(),
                topic: topic.to_string(),
            })?;
        let data = serde_json::to_vec(msg).expect("messages always serialise");
        let ns = messages::seconds_to_nanos(t);
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id,
                    sequence: self.sequence,
                    log_time: ns,
                    publish_time: ns,
                },
                &data,
            )
            .map_err(|e| self.mcap_err(e))?;
        self.last_t = Some(t);
        if self.last_flush.elapsed() >= self.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// Copy a message of another log as it is (payload, times and sequence number): a
    /// resumed log's messages from before its checkpoint. The sequence numbering goes on from
    /// the copied message's.
    pub fn copy(
        &mut self,
        topic: &str,
        log_time: u64,
        publish_time: u64,
        sequence: u32,
        data: &[u8],
    ) -> Result<(), LogError> {
        let channel_id = *self
            .channels
            .get(topic)
            .ok_or_else(|| LogError::UnknownTopic {
                path: self.path.clone(),
                topic: topic.to_string(),
            })?;
        self.sequence = sequence;
        self.writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id,
                    sequence,
                    log_time,
                    publish_time,
                },
                data,
            )
            .map_err(|e| self.mcap_err(e))?;
        self.last_t = Some(log_time as f64 * 1e-9);
        if self.last_flush.elapsed() >= self.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// End the current chunk and push it to the file (the operating system has it: a killed
    /// process loses nothing written before the last flush).
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.last_flush = Instant::now();
        self.writer.flush().map_err(|e| self.mcap_err(e))?;
        self.flushed_t = self.last_t;
        Ok(())
    }

    /// Simulation time up to which every message is in the file (as of the last successful
    /// flush); `None` before the first message was flushed.
    pub fn flushed_t(&self) -> Option<f64> {
        self.flushed_t
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Record how the run ended and write the summary and footer.
    pub fn finish(mut self, status: RunStatus, end_t: f64) -> Result<PathBuf, LogError> {
        self.write_run(status, end_t)?;
        self.writer.finish().map_err(|e| self.mcap_err(e))?;
        Ok(self.path)
    }
}
