//! wavetank: a 2D SPH numerical wave tank with a bed-hinged flap wavemaker.
//!
//! The pipeline: a [`case::Case`] is resolved from a case file; [`geometry`] builds the tank and
//! the initial particles; [`simulation::Simulation`] advances them with the physics terms of the
//! chosen scheme; [`output`] samples gauges, surface, flap, energy and snapshots into one MCAP log
//! ([`log_writer`]) whose message types live in [`messages`].

pub mod case;
pub mod error;
pub mod messages;
pub mod theory;
