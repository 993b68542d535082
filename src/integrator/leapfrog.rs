//! Kick-drift-kick leapfrog (velocity Verlet) with one force evaluation per step.

use rayon::prelude::*;

use super::{state_blocks, Saved, System, Work, PER_TASK};
use crate::physics::rates::Rate;

/// One step of kick-drift-kick velocity Verlet (Monaghan 2005, Rep. Prog. Phys. 68, §10):
/// v½ = vⁿ + dt/2 aⁿ; xⁿ⁺¹ = xⁿ + dt v½; rates at xⁿ⁺¹ with the predicted v* = vⁿ + dt aⁿ,
/// ρ* = ρⁿ + dt Dⁿ; then vⁿ⁺¹ = v½ + dt/2 aⁿ⁺¹ and ρⁿ⁺¹ = ρⁿ + dt/2 (Dⁿ + Dⁿ⁺¹).
/// Second order; symplectic for position-only forces. The flap work is the trapezoidal rule
/// on the power at both ends of the step.
pub(super) fn step<S: System>(
    system: &mut S,
    saved: &mut Saved,
    rates: &mut Vec<Rate>,
    power: f64,
    t: f64,
    dt: f64,
) -> Work {
    let p = system.particles();
    saved.save(p, rates);
    let c = PER_TASK;
    let half = (saved.vx.par_chunks_mut(c), saved.vy.par_chunks_mut(c));
    (state_blocks(p), half, rates.par_chunks(c))
        .into_par_iter()
        .for_each(|((x, y, vx, vy, rho), (svx, svy), r)| {
            for (i, r) in r.iter().enumerate() {
                let vhx = vx[i] + 0.5 * dt * r.ax;
                let vhy = vy[i] + 0.5 * dt * r.ay;
                x[i] += dt * vhx;
                y[i] += dt * vhy;
                svx[i] = vhx;
                svy[i] = vhy;
                vx[i] += dt * r.ax;
                vy[i] += dt * r.ay;
                rho[i] += dt * r.drho;
            }
        });
    let end_power = system.evaluate(t + dt, rates);
    let start = (saved.vx.par_chunks(c), saved.vy.par_chunks(c));
    let start = (start, saved.rho.par_chunks(c), saved.drho.par_chunks(c));
    (state_blocks(system.particles()), start, rates.par_chunks(c))
        .into_par_iter()
        .for_each(|((_, _, vx, vy, rho), ((svx, svy), srho, sdrho), r)| {
            for (i, r) in r.iter().enumerate() {
                vx[i] = svx[i] + 0.5 * dt * r.ax;
                vy[i] = svy[i] + 0.5 * dt * r.ay;
                rho[i] = srho[i] + 0.5 * dt * (sdrho[i] + r.drho);
            }
        });
    Work {
        power: end_power,
        work: 0.5 * dt * (power + end_power),
    }
}
