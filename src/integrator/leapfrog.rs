//! Kick-drift-kick leapfrog (velocity Verlet) with one force evaluation per step.

use super::{Saved, System, Work};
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
    for (i, r) in rates.iter().enumerate() {
        let vhx = p.vx[i] + 0.5 * dt * r.ax;
        let vhy = p.vy[i] + 0.5 * dt * r.ay;
        p.x[i] += dt * vhx;
        p.y[i] += dt * vhy;
        saved.vx[i] = vhx;
        saved.vy[i] = vhy;
        p.vx[i] += dt * r.ax;
        p.vy[i] += dt * r.ay;
        p.rho[i] += dt * r.drho;
    }
    let end_power = system.evaluate(t + dt, rates);
    let p = system.particles();
    for (i, r) in rates.iter().enumerate() {
        p.vx[i] = saved.vx[i] + 0.5 * dt * r.ax;
        p.vy[i] = saved.vy[i] + 0.5 * dt * r.ay;
        p.rho[i] = saved.rho[i] + 0.5 * dt * (saved.drho[i] + r.drho);
    }
    Work {
        power: end_power,
        work: 0.5 * dt * (power + end_power),
    }
}
