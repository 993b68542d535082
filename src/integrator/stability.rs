//! The time step a state allows and the checks that stop a run that has gone unstable.

use rayon::prelude::*;

use crate::geometry::TankWalls;
use crate::particles::Particles;

/// Densities outside this band of ρ0 mean the weakly compressible model has broken down: the
/// Tait equation is fitted for |ρ/ρ0 − 1| of a few per cent, and 30 % is far past any wave.
pub const DENSITY_BAND: (f64, f64) = (0.7, 1.3);
/// A time step below this fraction of the first one has collapsed: the state would need 10⁴
/// times as many steps as it started with, which only a blow-up produces.
pub const DT_COLLAPSE: f64 = 1e-4;

/// Particles per block of the parallel health test: large enough that a block costs more
/// than handing it to a thread.
const BLOCK: usize = 4096;

/// Why a run cannot go on.
#[derive(Debug, Clone, PartialEq)]
pub struct Instability {
    pub step: u64,
    pub t: f64,
    /// The particle's stable id.
    pub particle: u32,
    pub cause: String,
}

impl std::fmt::Display for Instability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "unstable at step {}, t = {:.6} s, particle {}: {}",
            self.step, self.t, self.particle, self.cause
        )
    }
}

/// The time-step limits of a scheme and the bounds a healthy state stays within.
#[derive(Debug, Clone, Copy)]
pub struct StabilityLimits {
    /// Smoothing length h', m.
    pub h: f64,
    /// Sound speed c0, m/s.
    pub c0: f64,
    /// Courant number of the acoustic and force limits.
    pub cfl: f64,
    /// Limits that do not depend on the state (penalty spring, viscosity), s.
    pub dt_fixed: f64,
    /// Reference density ρ0, kg/m³.
    pub rho0: f64,
    /// Height of the tank walls: a particle above them has left the tank, m.
    pub tank_height: f64,
}

impl StabilityLimits {
    /// The time step a state with largest speed `vmax` and largest acceleration `amax` allows:
    /// the acoustic (CFL) and force limits (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30,
    /// §10), and the fixed limits.
    pub fn time_step(&self, vmax: f64, amax: f64) -> f64 {
        let acoustic = self.h / (self.c0 + vmax);
        let force = (self.h / amax.max(1e-12)).sqrt();
        (self.cfl * acoustic.min(force)).min(self.dt_fixed)
    }

    /// Non-finite values, particles out of the tank, densities out of band, a collapsed time
    /// step (`dt` the step the state allows, `first_dt` the first one). A particle counts as
    /// out when it is further than h' behind a wall: closer than that the wall still pushes it
    /// back.
    pub fn check(
        &self,
        p: &Particles,
        walls: &TankWalls,
        (step, t): (u64, f64),
        dt: f64,
        first_dt: f64,
    ) -> Result<(), Instability> {
        let fail = |i: usize, cause: String| Instability {
            step,
            t,
            particle: p.id.get(i).copied().unwrap_or(0),
            cause,
        };
        if dt < DT_COLLAPSE * first_dt {
            return Err(fail(0, format!("time step collapsed to {dt:.3e} s")));
        }
        if self.all_healthy(p, walls) {
            return Ok(());
        }
        let margin = self.h;
        let (lo, hi) = DENSITY_BAND;
        for i in 0..p.len() {
            let (x, y) = (p.x[i], p.y[i]);
            let finite = x.is_finite()
                && y.is_finite()
                && p.vx[i].is_finite()
                && p.vy[i].is_finite()
                && p.rho[i].is_finite();
            if !finite {
                return Err(fail(i, "non-finite position, velocity or density".into()));
            }
            if y > self.tank_height || walls.walls.iter().any(|w| w.penetration(x, y) > margin) {
                return Err(fail(
                    i,
                    format!("particle left the tank at ({x:.4}, {y:.4}) m"),
                ));
            }
            let ratio = p.rho[i] / self.rho0;
            if !(lo..=hi).contains(&ratio) {
                return Err(fail(
                    i,
                    format!("density ratio {ratio:.4} outside [{lo}, {hi}]"),
                ));
            }
        }
        Ok(())
    }

    /// Whether every particle passes the tests of [`check`](Self::check), which then only
    /// has to look for the first that fails when one does. The same tests, one array at a
    /// time and without early exits, so the compiler can vectorise them, over blocks of
    /// particles in parallel (a logical AND: the answer does not depend on the split): each
    /// step checks every particle against every wall.
    fn all_healthy(&self, p: &Particles, walls: &TankWalls) -> bool {
        fn all(v: &[f64], ok: impl Fn(f64) -> bool + Sync) -> bool {
            v.par_chunks(BLOCK)
                .all(|b| b.iter().fold(true, |a, &x| a & ok(x)))
        }
        let finite = [&p.x, &p.y, &p.vx, &p.vy, &p.rho]
            .iter()
            .all(|v| all(v, f64::is_finite));
        let (lo, hi) = DENSITY_BAND;
        let in_band = all(&p.rho, |rho| (lo..=hi).contains(&(rho / self.rho0)));
        let below_top = all(&p.y, |y| y <= self.tank_height);
        let inside = walls.walls.iter().all(|w| {
            p.x.par_chunks(BLOCK)
                .zip(p.y.par_chunks(BLOCK))
                .all(|(xs, ys)| {
                    xs.iter()
                        .zip(ys)
                        .fold(true, |a, (&x, &y)| a & (w.penetration(x, y) <= self.h))
                })
        });
        finite && in_band && below_top && inside
    }
}
