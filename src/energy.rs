//! The energy budget per metre of tank width (DESIGN.md §3 `/energy`).
//!
//! kinetic + potential + internal + wall changes only by the flap's work and by dissipation
//! (viscosity, the penalty damper, the absorbing zone, which is the largest sink where there is
//! one) and by density diffusion (not strictly dissipative), so flap_work − Δtotal is the
//! energy dissipated, and a clearly negative value flags a scheme that creates energy.

use crate::geometry::TankWalls;
use crate::log::messages::Energy;
use crate::particles::Particles;
use crate::physics::eos::Tait;
use crate::physics::penalty::Penalty;

/// Energy terms of the current state, each summed in particle-id order so the sums are
/// the same bits whatever the thread count or memory order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyTerms {
    pub kinetic: f64,
    /// Σ m g y (absolute; the log reports it relative to t = 0).
    pub potential_abs: f64,
    pub internal: f64,
    pub wall: f64,
    pub mass: f64,
}

/// Sum the energy terms of the particles; `penalty` (with the walls) where the boundary
/// stores spring energy.
pub fn measure(
    p: &Particles,
    eos: &Tait,
    gravity: f64,
    walls: &TankWalls,
    penalty: Option<&Penalty>,
) -> EnergyTerms {
    // Summed sequentially in id order, through the index of each id: 4 bytes a particle
    // instead of a copy of every term (this runs beside the step's buffers, at a sample).
    let mut index_of = vec![0u32; p.len()];
    for (i, &id) in p.id.iter().enumerate() {
        index_of[id as usize] = i as u32;
    }
    let mut s = [0.0f64; 5];
    for &i in &index_of {
        let i = i as usize;
        let m = p.mass[i];
        let spring = penalty.map_or(0.0, |pen| {
            pen.contact(walls, p.x[i], p.y[i], p.vx[i], p.vy[i])
                .energy_per_mass
        });
        let row = [
            0.5 * m * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]),
            m * gravity * p.y[i],
            m * eos.internal_energy(p.rho[i]),
            m * spring,
            m,
        ];
        s.iter_mut().zip(row).for_each(|(a, v)| *a += v);
    }
    EnergyTerms {
        kinetic: s[0],
        potential_abs: s[1],
        internal: s[2],
        wall: s[3],
        mass: s[4],
    }
}

impl EnergyTerms {
    /// The `/energy` message, with potential energy relative to `potential0` (its value at t = 0).
    pub fn message(&self, t: f64, potential0: f64, flap_work: f64) -> Energy {
        let potential = self.potential_abs - potential0;
        Energy {
            t,
            kinetic: self.kinetic,
            potential,
            internal: self.internal,
            wall: self.wall,
            flap_work,
            total: self.kinetic + potential + self.internal + self.wall,
            mass: self.mass,
        }
    }
}
