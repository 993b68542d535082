//! wavetank: a 2D SPH numerical wave tank with a bed-hinged flap wavemaker.
//!
//! The pipeline: a [`case::Case`] is resolved from a case file; [`geometry`] builds the tank and
//! the initial particles; [`simulation::Simulation`] advances them with the physics terms of the
//! chosen scheme; [`run`] samples gauges, surface, flap, energy and snapshots into one MCAP log
//! ([`log_writer`]) whose message types live in [`messages`].

pub mod case;
pub mod check;
pub mod cli;
pub mod commands;
pub mod energy;
pub mod error;
pub mod geometry;
pub mod integrator;
pub mod log;
pub mod neighbours;
pub mod particles;
pub mod physics;
pub mod run;
pub mod simulation;
pub mod surface;
pub mod theory;
pub mod utc;
pub mod wavemaker;

// Paths from before the log format and the pair loop's parts had folders of their own, which
// the analyzer, the tests and users' programs import.
pub use log::messages;
pub use log::writer as log_writer;
pub use physics::{absorber, eos, kernel};
