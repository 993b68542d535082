//! Turns the simulation state into the log's messages: gauges, surface, flap, energy and
//! solver figures, particle snapshots and events.

use crate::energy;
use crate::log::messages::{self, Time};
use crate::log::point_cloud::Packer;
use crate::log::sink::Sink;
use crate::log::writer::LogError;
use crate::particles::KIND_FLUID;
use crate::simulation::Simulation;

use super::clock::Clocks;

/// Turns the simulation state into messages.
pub(super) struct Sampler {
    potential0: f64,
    /// (x, bed height) of every `/surface` grid point.
    surface_x: Vec<(f64, f64)>,
    surface_dx: f64,
    /// (topic, x, bed height) of every gauge.
    gauges: Vec<(String, f64, f64)>,
    /// Last time each kind of sample was written, so the end does not write it twice.
    last_energy: f64,
    last_gauges: f64,
    last_surface: f64,
    last_snapshot: f64,
}

impl Sampler {
    pub(super) fn new(sim: &mut Simulation) -> Self {
        let case = &sim.case;
        let dx = case.output.surface_dx.unwrap_or(case.resolution.dp);
        let n = (case.tank.length / dx).floor() as usize;
        let surface_x = (0..n)
            .map(|i| {
                let x = (i as f64 + 0.5) * dx;
                (x, case.bed_height(x))
            })
            .collect();
        let gauges = case
            .gauges
            .iter()
            .map(|g| (messages::gauge_topic(&g.name), g.x, case.bed_height(g.x)))
            .collect();
        let e = energy::measure(
            &sim.particles,
            &sim.eos,
            case.physics.gravity,
            &sim.walls(0.0),
            sim.penalty().as_ref(),
        );
        Sampler {
            potential0: e.potential_abs,
            surface_x,
            surface_dx: dx,
            gauges,
            last_energy: f64::NAN,
            last_gauges: f64::NAN,
            last_surface: f64::NAN,
            last_snapshot: f64::NAN,
        }
    }

    /// The energy reference and when each group was last written, for a checkpoint.
    pub(super) fn memory(&self) -> (f64, messages::CheckpointLastSampled) {
        let known = |t: f64| (!t.is_nan()).then_some(t);
        let last = messages::CheckpointLastSampled {
            gauges: known(self.last_gauges),
            surface: known(self.last_surface),
            energy: known(self.last_energy),
            snapshot: known(self.last_snapshot),
        };
        (self.potential0, last)
    }

    /// Take up a checkpoint's energy reference and sample times.
    pub(super) fn restore_memory(
        &mut self,
        potential0: f64,
        last: messages::CheckpointLastSampled,
    ) {
        let t = |v: Option<f64>| v.unwrap_or(f64::NAN);
        self.potential0 = potential0;
        self.last_gauges = t(last.gauges);
        self.last_surface = t(last.surface);
        self.last_energy = t(last.energy);
        self.last_snapshot = t(last.snapshot);
    }

    pub(super) fn sample_due<L: Sink>(
        &mut self,
        sim: &mut Simulation,
        clocks: &mut Clocks,
        log: &mut L,
        first: bool,
    ) -> Result<(), LogError> {
        let t = sim.t;
        if clocks.gauges.due(t) {
            self.gauges(sim, log)?;
            clocks.gauges.tick(t);
        }
        if clocks.surface.due(t) {
            self.surface(sim, log)?;
            clocks.surface.tick(t);
        }
        if clocks.energy.due(t) {
            self.energy(sim, log)?;
            clocks.energy.tick(t);
        }
        if clocks.snapshot.due(t) || (first && clocks.snapshot.rate == 0.0) {
            self.snapshot(sim, log)?;
            clocks.snapshot.tick(t);
        }
        Ok(())
    }

    /// The last values of every channel at the moment the run stops, unless just written.
    pub(super) fn final_samples<L: Sink>(
        &mut self,
        sim: &mut Simulation,
        log: &mut L,
    ) -> Result<(), LogError> {
        let t = sim.t;
        if self.last_gauges != t {
            self.gauges(sim, log)?;
        }
        if self.last_surface != t {
            self.surface(sim, log)?;
        }
        if self.last_energy != t {
            self.energy(sim, log)?;
        }
        if self.last_snapshot != t {
            self.snapshot(sim, log)?;
        }
        Ok(())
    }

    fn gauges<L: Sink>(&mut self, sim: &mut Simulation, log: &mut L) -> Result<(), LogError> {
        let t = sim.t;
        let points: Vec<(f64, f64)> = self.gauges.iter().map(|g| (g.1, g.2)).collect();
        let eta = sim.surface_probe().elevations(&points);
        for ((topic, _, _), eta) in self.gauges.iter().zip(eta) {
            log.write(topic, t, &messages::Gauge { t, eta })?;
        }
        self.last_gauges = t;
        Ok(())
    }

    fn surface<L: Sink>(&mut self, sim: &mut Simulation, log: &mut L) -> Result<(), LogError> {
        let t = sim.t;
        let eta = sim.surface_probe().elevations(&self.surface_x);
        let msg = messages::Surface {
            t,
            x0: self.surface_x.first().map_or(0.0, |p| p.0),
            dx: self.surface_dx,
            eta,
        };
        log.write(messages::TOPIC_SURFACE, t, &msg)?;
        self.last_surface = t;
        Ok(())
    }

    /// `/energy`, `/flap` and `/solver`, on the energy clock.
    fn energy<L: Sink>(&mut self, sim: &mut Simulation, log: &mut L) -> Result<(), LogError> {
        let t = sim.t;
        let flap = sim.flap_state(t);
        let e = energy::measure(
            &sim.particles,
            &sim.eos,
            sim.case.physics.gravity,
            &sim.walls(t),
            sim.penalty().as_ref(),
        );
        let moment = sim.sample_state();
        log.write(
            messages::TOPIC_ENERGY,
            t,
            &e.message(t, self.potential0, sim.flap_work),
        )?;
        log.write(
            messages::TOPIC_FLAP,
            t,
            &messages::Flap {
                t,
                angle: flap.angle,
                displacement: flap.displacement,
                angular_velocity: flap.angular_velocity,
                moment,
                power: -moment * flap.angular_velocity,
            },
        )?;
        log.write(
            messages::TOPIC_SOLVER,
            t,
            &messages::Solver {
                t,
                step: sim.step,
                dt: sim.dt,
                max_speed: sim.max_speed(),
                max_density_ratio: sim.max_density_ratio(),
                particles: sim.particles.len() as u64,
            },
        )?;
        self.last_energy = t;
        Ok(())
    }

    /// `/particles`: every fluid particle in id order, then the wall particles (ids after
    /// the fluid's), packed as [`particle_layout`].
    fn snapshot<L: Sink>(&mut self, sim: &mut Simulation, log: &mut L) -> Result<(), LogError> {
        // Walls placed and extrapolated at this very state, whatever else was sampled.
        sim.sample_state();
        let t = sim.t;
        let p = &sim.particles;
        let walls = sim.wall_particles();
        let n_walls = walls.map_or(0, |w| w.len());
        let mut cloud = Packer::new(p.len() + n_walls);
        for i in 0..p.len() {
            let pressure = sim.eos.pressure(p.rho[i]);
            let values = [p.x[i], p.y[i], p.vx[i], p.vy[i], pressure, p.rho[i]];
            cloud.put(p.id[i] as usize, values, KIND_FLUID);
        }
        // Wall particles follow the fluid, in their own fixed order.
        if let Some(w) = walls {
            for j in 0..w.len() {
                let values = [w.x[j], w.y[j], w.vx[j], w.vy[j], w.p[j], w.rho[j]];
                cloud.put(p.len() + j, values, w.kind[j]);
            }
        }
        let msg = cloud.finish(t);
        log.write(messages::TOPIC_PARTICLES, t, &msg)?;
        self.last_snapshot = t;
        Ok(())
    }

    pub(super) fn event<L: Sink>(
        &self,
        log: &mut L,
        t: f64,
        level: u8,
        message: &str,
    ) -> Result<(), LogError> {
        let msg = messages::Log {
            timestamp: Time::from_seconds(t),
            level,
            message: message.to_string(),
            name: "wavetank".into(),
            file: file!().into(),
            line: line!(),
        };
        log.write(messages::TOPIC_EVENTS, t, &msg)?;
        // An event says why the run stops or what went wrong: put it in the file now.
        log.flush()
    }
}
