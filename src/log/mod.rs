//! The log format (DESIGN.md §3): the message types and topics shared by the writer and the
//! analyzer, the particle cloud's packed layout, the MCAP writer, and the [`sink::Sink`] the run
//! loop writes through (the MCAP writer, or no log at all for `bench`).

pub mod messages;
pub mod point_cloud;
pub mod reader;
pub mod sink;
pub mod writer;
