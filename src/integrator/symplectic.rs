//! Symplectic position Verlet, the DualSPHysics scheme, with two force evaluations per step.

use rayon::prelude::*;

use super::{state_blocks, Saved, System, Work, PER_TASK};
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
    let c = PER_TASK;
    (state_blocks(p), rates.par_chunks(c))
        .into_par_iter()
        .for_each(|((x, y, vx, vy, rho), r)| {
            for (i, r) in r.iter().enumerate() {
                x[i] += 0.5 * dt * vx[i];
                y[i] += 0.5 * dt * vy[i];
                vx[i] += 0.5 * dt * r.ax;
                vy[i] += 0.5 * dt * r.ay;
                rho[i] += 0.5 * dt * r.drho;
            }
        });
    let power = system.evaluate(t + 0.5 * dt, rates);
    let start = (
        saved.vx.par_chunks(c),
        saved.vy.par_chunks(c),
        saved.rho.par_chunks(c),
    );
    (state_blocks(system.particles()), start, rates.par_chunks(c))
        .into_par_iter()
        .for_each(|((x, y, vx, vy, rho), (svx, svy, srho), r)| {
            for (i, r) in r.iter().enumerate() {
                vx[i] = svx[i] + dt * r.ax;
                vy[i] = svy[i] + dt * r.ay;
                x[i] += 0.5 * dt * vx[i];
                y[i] += 0.5 * dt * vy[i];
                let eps = -r.drho / rho[i] * dt;
                rho[i] = srho[i] * (2.0 - eps) / (2.0 + eps);
            }
        });
    Work {
        power,
        work: dt * power,
    }
}
