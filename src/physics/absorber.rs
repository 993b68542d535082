//! A wave-absorbing zone before the end wall (DESIGN.md §2 `tank.absorber`): particle
//! velocities relax toward rest at a rate that rises smoothly from 0 at the zone's start to
//! `rate` at the wall, γ(x) = rate · ξ² with ξ = (x − start)/length, applied exactly as
//! v ← v·exp(−γ(x) dt) each step. A quadratic ramp over about a wavelength reflects little
//! of the incoming wave (the absorbing layers of Israeli & Orszag 1981; the damping zones of
//! DualSPHysics are the same idea). Positions are untouched, so the still water stays at rest.

use crate::case::Case;
use crate::particles::Particles;

#[derive(Debug, Clone, Copy)]
pub struct Absorber {
    start: f64,
    length: f64,
    /// Relaxation rate at the end wall, 1/s.
    rate: f64,
}

impl Absorber {
    /// The case's absorber, if it has one.
    pub fn for_case(case: &Case) -> Option<Self> {
        let a = case.tank.absorber?;
        Some(Self {
            start: a.start,
            length: a.length,
            // Resolved cases always carry the rate; a hand-built Case may not.
            rate: a.rate.unwrap_or_else(|| default_rate(case)),
        })
    }

    /// Relax the velocities of the particles inside the zone over a step dt.
    pub fn damp(&self, p: &mut Particles, dt: f64) {
        for i in 0..p.len() {
            let xi = (p.x[i] - self.start) / self.length;
            if xi > 0.0 {
                let f = (-self.rate * xi.min(1.0).powi(2) * dt).exp();
                p.vx[i] *= f;
                p.vy[i] *= f;
            }
        }
    }
}

/// Twice the flap's angular frequency (or 2 √(g/h) without a wavemaker): strong enough to
/// take a wave's energy within the zone, gentle enough at its start not to reflect it.
pub fn default_rate(case: &Case) -> f64 {
    let sigma = case.wavemaker.map_or_else(
        || (case.physics.gravity / case.tank.water_depth).sqrt(),
        |w| 2.0 * std::f64::consts::PI / w.period,
    );
    2.0 * sigma
}
