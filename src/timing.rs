//! Wall time spent in each phase of a run, for `wavetank bench`. The timers only read the
//! clock (a few `Instant::now()` per step, tens of nanoseconds against milliseconds of work)
//! and never touch the state, so a run's results do not depend on them.

use std::time::Instant;

use serde::{Deserialize, Serialize};

/// Seconds spent in each phase of the steps taken (the evaluations the integrator asks for;
/// an evaluation made for a sample counts as sampling only).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// Binning the particles into the neighbour grid, packing them in cell order for the pair
    /// loop, and putting them back in cell order every few steps.
    pub neighbours: f64,
    /// Placing the wall particles with the flap and extrapolating their pressure from the
    /// fluid (Adami et al.); zero for the penalty walls.
    pub wall_pressure: f64,
    /// The pair loop: the per-particle terms it reads (pressure, diffusion), the kernel
    /// correction and diffusion gradient passes, and the sums over neighbours.
    pub pair_loop: f64,
    /// The rest of a step: the integrator's updates, the absorber, the time-step and
    /// stability checks.
    pub integration: f64,
    /// Taking the samples (gauges, surface, energy, flap, snapshots) and handing them to the
    /// log, which includes encoding and writing them when there is one.
    pub sampling: f64,
}

impl PhaseTimes {
    /// The seconds of the evaluation phases (everything but integration and sampling).
    pub fn evaluation(&self) -> f64 {
        self.neighbours + self.wall_pressure + self.pair_loop
    }

    /// Every phase together.
    pub fn total(&self) -> f64 {
        self.evaluation() + self.integration + self.sampling
    }
}

/// A stopwatch read in laps: each [`Lap::split`] returns the seconds since the previous one.
pub struct Lap(Instant);

impl Lap {
    pub fn start() -> Self {
        Lap(Instant::now())
    }

    /// Seconds since the start or the last split.
    pub fn split(&mut self) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        s
    }
}
