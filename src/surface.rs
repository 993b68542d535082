//! Free-surface elevation as SPH measures it in practice (DESIGN.md §3): on the vertical line
//! at x, the highest y where the kernel-interpolated fluid fraction φ = Σ_j (m_j/ρ_j) W(r − r_j)
//! is ≥ ½, minus the still-water depth. Not the highest particle: φ is smooth, so spray and a
//! lone particle do not make a gauge jump. (DualSPHysics' water-level gauge samples a line
//! against a mass threshold the same way.)

use rayon::prelude::*;

use crate::physics::kernel::Kernel;
use crate::neighbours::CellGrid;
use crate::particles::Particles;

/// The fluid fraction at which the free surface is drawn.
const THRESHOLD: f64 = 0.5;
/// Bisection steps after the scan brackets the surface: resolves it to dp/3 / 2¹⁶.
const BISECTIONS: usize = 16;

/// A particle near the vertical line: position and volume m/ρ.
#[derive(Clone, Copy)]
struct Near {
    dx: f64,
    y: f64,
    vol: f64,
}

/// Measures η on vertical lines through the current particles.
pub struct SurfaceProbe<'a, K: Kernel> {
    pub kernel: K,
    pub grid: &'a CellGrid,
    pub particles: &'a Particles,
    /// Scan step, m (a third of dp).
    pub step: f64,
    pub depth: f64,
}

impl<K: Kernel> SurfaceProbe<'_, K> {
    /// η at x, or `None` where the line is dry down to `bed`.
    pub fn elevation(&self, x: f64, bed: f64) -> Option<f64> {
        let support = self.kernel.support();
        let mut near: Vec<Near> = Vec::new();
        let p = self.particles;
        self.grid.for_each_in_columns(x, |j| {
            let dx = x - p.x[j];
            if dx.abs() < support {
                near.push(Near {
                    dx,
                    y: p.y[j],
                    vol: p.mass[j] / p.rho[j],
                });
            }
        });
        let top = near.iter().map(|n| n.y).fold(f64::NEG_INFINITY, f64::max);
        if !top.is_finite() {
            return None;
        }
        let phi = |y: f64| -> f64 {
            near.iter()
                .filter(|n| (n.y - y).abs() < support)
                .map(|n| n.vol * self.kernel.w((n.dx * n.dx + (n.y - y) * (n.y - y)).sqrt()))
                .sum()
        };
        // Scan down from above the highest particle until φ ≥ ½, then bisect.
        let mut above = top + support;
        let mut y = above - self.step;
        while y >= bed {
            if phi(y) >= THRESHOLD {
                let mut below = y;
                for _ in 0..BISECTIONS {
                    let mid = 0.5 * (above + below);
                    if phi(mid) >= THRESHOLD {
                        below = mid;
                    } else {
                        above = mid;
                    }
                }
                return Some(0.5 * (above + below) - self.depth);
            }
            above = y;
            y -= self.step;
        }
        None
    }

    /// η at each x of `xs` (with its bed height), in parallel; the order of `xs` is kept.
    pub fn elevations(&self, xs: &[(f64, f64)]) -> Vec<Option<f64>> {
        xs.par_iter()
            .map(|&(x, bed)| self.elevation(x, bed))
            .collect()
    }
}
