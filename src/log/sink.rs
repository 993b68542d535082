//! Where the run loop sends its messages: the MCAP log ([`LogWriter`]), or nowhere
//! ([`NoLog`], for `wavetank bench`). The loop, the clocks and the samplers are the same
//! either way, so a benchmark without a log times exactly the solver work of a real run: the
//! samples are still taken, the steps still land on their times, and the messages are still
//! built (a snapshot's particle cloud packed too); only their serialisation to JSON, the
//! compression and the writing are left out.

use std::io::{Seek, Write};

use serde::Serialize;

use crate::log::messages::Schema;
use crate::log::writer::{LogError, LogWriter, RunStatus};

/// What the run loop needs of a log.
pub trait Sink {
    /// Record one message at simulation time `t`, s.
    fn write<T: Schema + Serialize>(
        &mut self,
        topic: &str,
        t: f64,
        msg: &T,
    ) -> Result<(), LogError>;
    /// Push what was recorded so far out of the process.
    fn flush(&mut self) -> Result<(), LogError>;
    /// Simulation time up to which every message is out of the process, s.
    fn flushed_t(&self) -> Option<f64>;
    /// Record how the run ended and close the log.
    fn finish(self, status: RunStatus, end_t: f64) -> Result<(), LogError>;
}

impl<W: Write + Seek> Sink for LogWriter<W> {
    fn write<T: Schema + Serialize>(
        &mut self,
        topic: &str,
        t: f64,
        msg: &T,
    ) -> Result<(), LogError> {
        LogWriter::write(self, topic, t, msg)
    }

    fn flush(&mut self) -> Result<(), LogError> {
        LogWriter::flush(self)
    }

    fn flushed_t(&self) -> Option<f64> {
        LogWriter::flushed_t(self)
    }

    fn finish(self, status: RunStatus, end_t: f64) -> Result<(), LogError> {
        LogWriter::finish(self, status, end_t).map(|_| ())
    }
}

/// A log that drops every message unencoded: `wavetank bench` without `--with-log`.
pub struct NoLog;

impl Sink for NoLog {
    fn write<T: Schema + Serialize>(&mut self, _: &str, _: f64, _: &T) -> Result<(), LogError> {
        Ok(())
    }

    fn flush(&mut self) -> Result<(), LogError> {
        Ok(())
    }

    fn flushed_t(&self) -> Option<f64> {
        None
    }

    fn finish(self, _: RunStatus, _: f64) -> Result<(), LogError> {
        Ok(())
    }
}
