//! Fickian particle shifting (Lind et al. 2012): each step, move particle i down its gradient
//! of particle concentration, δr_i = −D ∇C_i, so the particles stay evenly spread and the
//! pressure noise that disorder makes never grows; without it the noise has to be damped by
//! density diffusion and viscosity, which also damp the waves.
//!
//! - ∇C_i = Σ_j V_j ∇_i W_ij over fluid and wall particles (V_j = m_j/ρ_j), so a wall counts as
//!   full of particles and nothing is pushed into it.
//! - D = A h' |v_i| dt (Skillen et al. 2013): the shift scales with how far the particle moves
//!   in the step, so a tank at rest is not stirred.
//! - At a free surface ∇C points into the water and a full shift would pull particles out of
//!   it. The divergence of position ∇·r_i = −Σ_j V_j r_ij·∇_i W_ij is 2 in the 2-D bulk and
//!   about 1 at a surface (Lind et al. 2012); below `surface_threshold` the shift normal to the
//!   surface (n ∥ ∇C) is removed, and between the threshold and 2 it is let back in linearly,
//!   as in the free-surface correction of Mokos et al. (2017).
//!
//! Positions move; velocities and densities are not Taylor-corrected (as in DualSPHysics): the
//! shift is a small fraction of a step's own displacement.

/// ∇·r inside 2-D fluid with a full kernel support.
const BULK_DIVERGENCE: f64 = 2.0;

/// Fickian shifting with its coefficient A and free-surface threshold.
#[derive(Debug, Clone, Copy)]
pub struct FickianShifting {
    /// A, dimensionless.
    pub coefficient: f64,
    /// Smoothing length h', m.
    pub h: f64,
    /// ∇·r below which a particle is at the free surface.
    pub surface_threshold: f64,
}

/// What the pair loop sums for shifting: ∇C_i and the moment matrix
/// M_i = Σ_j V_j r_ij ⊗ ∇_i W_ij (symmetric, since ∇_i W_ij = r_ij f), which is −I inside the
/// fluid and gives both ∇·r_i = −tr M_i and the free-surface normal.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Concentration {
    pub grad_x: f64,
    pub grad_y: f64,
    pub mxx: f64,
    pub mxy: f64,
    pub myy: f64,
}

impl Concentration {
    /// Add one neighbour of volume V_j at r_ij with ∇_i W_ij = r_ij f.
    #[inline]
    pub fn add(&mut self, vol_j: f64, rij: (f64, f64), f: f64) {
        let vf = vol_j * f;
        self.grad_x += vf * rij.0;
        self.grad_y += vf * rij.1;
        self.mxx += vf * rij.0 * rij.0;
        self.mxy += vf * rij.0 * rij.1;
        self.myy += vf * rij.1 * rij.1;
    }

    /// ∇·r_i = −Σ_j V_j r_ij·∇_i W_ij.
    pub fn div_r(&self) -> f64 {
        -(self.mxx + self.myy)
    }

    /// The outward unit normal of Marrone et al. (2010), n ∥ −B ∇C with B = (−M)⁻¹ the
    /// renormalisation matrix; None where M is singular (a particle with too few neighbours).
    pub fn surface_normal(&self) -> Option<(f64, f64)> {
        let (a, b, c) = (-self.mxx, -self.mxy, -self.myy);
        let det = a * c - b * b;
        if det.abs() < 1e-9 {
            return None;
        }
        let nx = -(c * self.grad_x - b * self.grad_y) / det;
        let ny = -(-b * self.grad_x + a * self.grad_y) / det;
        let len = nx.hypot(ny);
        (len > 0.0).then(|| (nx / len, ny / len))
    }
}

impl FickianShifting {
    /// The shift δr_i = −D (∇C − (1 − w)(∇C·n) n) of a particle moving at `speed` over a step
    /// dt, with w the bulk weight: 0 at the surface (tangential shift only), 1 inside.
    pub fn displacement(&self, c: Concentration, speed: f64, dt: f64) -> (f64, f64) {
        let d = self.coefficient * self.h * speed * dt;
        let (gx, gy) = (c.grad_x, c.grad_y);
        let w = ((c.div_r() - self.surface_threshold) / (BULK_DIVERGENCE - self.surface_threshold))
            .clamp(0.0, 1.0);
        if w >= 1.0 {
            return (-d * gx, -d * gy);
        }
        let Some((nx, ny)) = c.surface_normal() else {
            return (0.0, 0.0);
        };
        let g_n = (1.0 - w) * (gx * nx + gy * ny);
        (-d * (gx - g_n * nx), -d * (gy - g_n * ny))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, WendlandC2};

    /// The concentration of a particle at (x0, y0), near the site (0, 0) of a square lattice of
    /// spacing dp filling y ≤ top.
    fn lattice(x0: f64, y0: f64, top: f64) -> Concentration {
        let dp = 0.01;
        let k = WendlandC2::new(1.5 * dp);
        let mut c = Concentration::default();
        for i in -10..=10 {
            for j in -10..=10 {
                let (x, y) = (i as f64 * dp, j as f64 * dp);
                let r = ((x0 - x).powi(2) + (y0 - y).powi(2)).sqrt();
                if y > top + 1e-12 || (i, j) == (0, 0) || r >= k.support() {
                    continue;
                }
                c.add(dp * dp, (x0 - x, y0 - y), k.grad_factor(r));
            }
        }
        c
    }

    #[test]
    fn bulk_has_divergence_two_and_no_gradient() {
        let c = lattice(0.0, 0.0, 1.0);
        assert!((c.div_r() - 2.0).abs() < 0.02, "∇·r = {}", c.div_r());
        assert!(c.grad_x.abs() < 1e-9 && c.grad_y.abs() < 1e-9);
    }

    #[test]
    fn surface_particle_is_shifted_along_the_surface_only() {
        // A surface particle displaced to the right of its lattice site.
        let c = lattice(0.002, 0.0, 0.0);
        assert!(c.div_r() < 1.5, "∇·r = {}", c.div_r());
        let n = c.surface_normal().unwrap();
        assert!(n.1 > 0.99, "normal {n:?} should point up, out of the water");
        let s = FickianShifting {
            coefficient: 2.0,
            h: 0.015,
            surface_threshold: 1.5,
        };
        let (dx, dy) = s.displacement(c, 0.1, 1e-4);
        // Back toward its site, and not out of the water (a full shift would lift it by more
        // than it moves it sideways).
        assert!(dx < 0.0, "dx = {dx}");
        assert!(
            dy <= 0.0 && dy.abs() < 0.2 * dx.abs(),
            "dy = {dy}, dx = {dx}"
        );
        let full = FickianShifting {
            surface_threshold: 0.0,
            ..s
        };
        assert!(
            full.displacement(c, 0.1, 1e-4).1 > dx.abs(),
            "a full shift lifts it"
        );
    }

    #[test]
    fn interior_particle_moves_back_toward_its_site() {
        let c = lattice(0.003, -0.002, 1.0);
        let s = FickianShifting {
            coefficient: 2.0,
            h: 0.015,
            surface_threshold: 1.5,
        };
        let (dx, dy) = s.displacement(c, 0.1, 1e-4);
        assert!(dx < 0.0 && dy > 0.0, "({dx}, {dy})");
        // At rest nothing moves.
        assert_eq!(s.displacement(c, 0.0, 1e-4), (0.0, 0.0));
    }
}
