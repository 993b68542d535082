//! Time integration (DESIGN.md §2 `integrator`): the schemes that advance positions, velocities
//! and densities from their rates, and the checks that tell when a run can no longer go on.
//!
//! An integrator only advances state from rates; what the rates are is the [`System`]'s
//! business (the SPH pair loop in [`crate::simulation`], a closed-form force in the tests). That
//! keeps each scheme a few lines that can be checked against an exact solution.

pub mod leapfrog;
pub mod stability;
pub mod symplectic;

pub use stability::{Instability, StabilityLimits};

use rayon::prelude::*;

use crate::case::IntegratorName;
use crate::particles::Particles;
use crate::physics::rates::Rate;

/// Particles per parallel task in the update loops (blocks of every array, updated by a plain
/// loop each): a particle's update is a few operations, so a task must hold many to be worth
/// handing out. Every particle is updated on its own, so the split cannot change a result.
const PER_TASK: usize = 4096;

/// One block of the particle state: x, y, vx, vy and ρ of up to [`PER_TASK`] particles.
type StateBlock<'a> = (
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
    &'a mut [f64],
);

/// The particle state in blocks of [`PER_TASK`] particles, one item a block, for an update
/// that runs a plain loop over each block and the blocks in parallel.
fn state_blocks(p: &mut Particles) -> impl IndexedParallelIterator<Item = StateBlock<'_>> {
    let c = PER_TASK;
    let x = (p.x.par_chunks_mut(c), p.y.par_chunks_mut(c));
    let v = (p.vx.par_chunks_mut(c), p.vy.par_chunks_mut(c));
    (x.0, x.1, v.0, v.1, p.rho.par_chunks_mut(c)).into_par_iter()
}

/// What an integrator advances: particles whose rates it can evaluate at any time.
pub trait System {
    /// The particle state the integrator updates in place.
    fn particles(&mut self) -> &mut Particles;
    /// Evaluate every particle's rates at the current state and time t into `out` (one per
    /// particle, in particle order); returns the power the wavemaker puts into the water, W/m.
    fn evaluate(&mut self, t: f64, out: &mut Vec<Rate>) -> f64;
}

/// Copies of the state at the start of a step, for the second half of a step.
#[derive(Debug, Default)]
struct Saved {
    vx: Vec<f64>,
    vy: Vec<f64>,
    rho: Vec<f64>,
    drho: Vec<f64>,
}

impl Saved {
    fn save(&mut self, p: &Particles, rates: &[Rate]) {
        self.vx.clone_from(&p.vx);
        self.vy.clone_from(&p.vy);
        self.rho.clone_from(&p.rho);
        self.drho.clear();
        self.drho.extend(rates.iter().map(|r| r.drho));
    }
}

/// A time integrator with its scratch memory.
#[derive(Debug)]
pub struct Integrator {
    scheme: IntegratorName,
    saved: Saved,
}

impl Integrator {
    pub fn new(scheme: IntegratorName) -> Self {
        Self {
            scheme,
            saved: Saved::default(),
        }
    }

    /// Advance `system` from t by dt. `rates` holds the rates at the current state on entry and
    /// the rates at the new state on exit; `power` is the wavemaker power at the current state.
    /// Returns the wavemaker power at the new state and the work it did over the step, J/m.
    pub fn step<S: System>(
        &mut self,
        system: &mut S,
        rates: &mut Vec<Rate>,
        power: f64,
        t: f64,
        dt: f64,
    ) -> Work {
        match self.scheme {
            IntegratorName::Leapfrog => {
                leapfrog::step(system, &mut self.saved, rates, power, t, dt)
            }
            IntegratorName::Symplectic => symplectic::step(system, &mut self.saved, rates, t, dt),
        }
    }
}

/// What a step did at the wavemaker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Work {
    /// Wavemaker power at the end of the step, W/m.
    pub power: f64,
    /// Work done on the water over the step, J/m.
    pub work: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One particle with a = g − ω² r and Dρ/Dt = −c ρ, whose wavemaker power is P(t) = t:
    /// every quantity an integrator advances has a closed form.
    struct Analytic {
        particles: Particles,
        omega2: f64,
        gravity: (f64, f64),
        decay: f64,
    }

    impl System for Analytic {
        fn particles(&mut self) -> &mut Particles {
            &mut self.particles
        }
        fn evaluate(&mut self, t: f64, out: &mut Vec<Rate>) -> f64 {
            let p = &self.particles;
            out.clear();
            out.extend((0..p.len()).map(|i| Rate {
                ax: self.gravity.0 - self.omega2 * p.x[i],
                ay: self.gravity.1 - self.omega2 * p.y[i],
                drho: -self.decay * p.rho[i],
                flap_moment: 0.0,
            }));
            t
        }
    }

    /// Start at (1, 0) m with velocity (0, 2) m/s and ρ = 1000, run to `t_end` in `n` steps;
    /// returns the final state and the summed work.
    fn integrate(scheme: IntegratorName, sys: &mut Analytic, t_end: f64, n: usize) -> f64 {
        let mut particles = Particles::default();
        particles.push(1.0, 0.0, 1000.0, 1.0);
        particles.vy[0] = 2.0;
        sys.particles = particles;
        let mut rates = Vec::new();
        let mut power = sys.evaluate(0.0, &mut rates);
        let mut integrator = Integrator::new(scheme);
        let dt = t_end / n as f64;
        let mut work = 0.0;
        for step in 0..n {
            let w = integrator.step(sys, &mut rates, power, step as f64 * dt, dt);
            power = w.power;
            work += w.work;
        }
        work
    }

    const SCHEMES: [IntegratorName; 2] = [IntegratorName::Leapfrog, IntegratorName::Symplectic];

    /// Under constant acceleration both schemes are exact: x = x0 + v0 t + a t²/2 to rounding,
    /// whatever the step; and a power linear in t is integrated exactly (trapezoid, midpoint).
    #[test]
    fn constant_acceleration_is_exact() {
        for scheme in SCHEMES {
            let mut sys = Analytic {
                particles: Particles::default(),
                omega2: 0.0,
                gravity: (0.5, -9.81),
                decay: 0.0,
            };
            let t = 1.3;
            let work = integrate(scheme, &mut sys, t, 7);
            let p = &sys.particles;
            let x = 1.0 + 0.5 * 0.5 * t * t;
            let y = 2.0 * t - 0.5 * 9.81 * t * t;
            assert!(
                (p.x[0] - x).abs() < 1e-13,
                "{scheme:?}: x {} vs {x}",
                p.x[0]
            );
            assert!(
                (p.y[0] - y).abs() < 1e-13,
                "{scheme:?}: y {} vs {y}",
                p.y[0]
            );
            assert!((p.vx[0] - 0.5 * t).abs() < 1e-13, "{scheme:?}");
            assert!((p.vy[0] - (2.0 - 9.81 * t)).abs() < 1e-13, "{scheme:?}");
            assert!((p.rho[0] - 1000.0).abs() < 1e-10, "{scheme:?}");
            assert!(
                (work - 0.5 * t * t).abs() < 1e-13,
                "{scheme:?}: work {work}"
            );
        }
    }

    /// A harmonic spring (ω = 2π, one period) and an exponentially relaxing density against
    /// their exact solutions: halving dt divides the error by 4 (second order), measured as the
    /// observed order log2(e(dt)/e(dt/2)).
    #[test]
    fn spring_and_density_converge_at_second_order() {
        let omega = 2.0 * std::f64::consts::PI;
        let t = 1.0;
        for scheme in SCHEMES {
            let errors = |n: usize| {
                let mut sys = Analytic {
                    particles: Particles::default(),
                    omega2: omega * omega,
                    gravity: (0.0, 0.0),
                    decay: 3.0,
                };
                integrate(scheme, &mut sys, t, n);
                let p = &sys.particles;
                // x = cos ωt, y = (2/ω) sin ωt, ρ = 1000 e^(−3t).
                let ex = (p.x[0] - (omega * t).cos()).abs();
                let ey = (p.y[0] - 2.0 / omega * (omega * t).sin()).abs();
                let er = (p.rho[0] - 1000.0 * (-3.0 * t).exp()).abs() / 1000.0;
                (ex.max(ey), er)
            };
            let (coarse, fine) = (errors(200), errors(400));
            let order_x = (coarse.0 / fine.0).log2();
            let order_rho = (coarse.1 / fine.1).log2();
            assert!(coarse.0 < 1e-2, "{scheme:?}: position error {:e}", coarse.0);
            assert!(
                (order_x - 2.0).abs() < 0.1,
                "{scheme:?}: position order {order_x:.3} (errors {:e}, {:e})",
                coarse.0,
                fine.0
            );
            assert!(
                (order_rho - 2.0).abs() < 0.1,
                "{scheme:?}: density order {order_rho:.3} (errors {:e}, {:e})",
                coarse.1,
                fine.1
            );
        }
    }
}
