//! Symplectic position Verlet, the DualSPHysics scheme, with two force evaluations per step.

use super::{Saved, System, Work};
use crate::physics::rates::Rate;

/// One step of position Verlet as in DualSPHysics (Leimkuhler & Matthews 2015; Domínguez et
/// al. 2022, Comp. Part. Mech. 9): rates at n, a half drift and kick to n+½, rates there, then
/// vⁿ⁺¹ = vⁿ + dt aⁿ⁺½, xⁿ⁺¹ = xⁿ⁺½ + dt/2 vⁿ⁺¹, ρⁿ⁺¹ = ρⁿ (2 − ε)/(2 + ε) with
/// ε = −Dⁿ⁺½/ρⁿ⁺½ dt. The rates handed in are the previous step's midpoint rates, so the step
/// starts by evaluating them at n. The flap work is the midpoint rule on the power.
pub(super) fn step<S: System>(
    system: &mut S,
    saved: &mut Saved,
    rates: &mut Vec<Rate>,
    t: f64,
    dt: f64,
) -> Work {
    system.evaluate(t, rates);
    let p = system.particles();
    saved.save(p, rates);
    for (i, r) in rates.iter().enumerate() {
        p.x[i] += 0.5 * dt * p.vx[i];
        p.y[i] += 0.5 * dt * p.vy[i];
        p.vx[i] += 0.5 * dt * r.ax;
        p.vy[i] += 0.5 * dt * r.ay;
        p.rho[i] += 0.5 * dt * r.drho;
    }
    let power = system.evaluate(t + 0.5 * dt, rates);
    let p = system.particles();
    for (i, r) in rates.iter().enumerate() {
        p.vx[i] = saved.vx[i] + dt * r.ax;
        p.vy[i] = saved.vy[i] + dt * r.ay;
        p.x[i] += 0.5 * dt * p.vx[i];
        p.y[i] += 0.5 * dt * p.vy[i];
        let eps = -r.drho / p.rho[i] * dt;
        p.rho[i] = saved.rho[i] * (2.0 - eps) / (2.0 + eps);
    }
    Work {
        power,
        work: dt * power,
    }
}
