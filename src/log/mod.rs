//! The log format (DESIGN.md §3): the message types and topics shared by the writer and the
//! analyzer, the particle cloud's packed layout, and the MCAP writer.

pub mod messages;
pub mod point_cloud;
pub mod writer;
