//! Free-surface elevation as SPH measures it in practice (DESIGN.md §3): on the vertical line
//! at x, the highest y where the kernel-interpolated fluid fraction φ = Σ_j (m_j/ρ_j) W(r − r_j)
//! is ≥ ½, minus the still-water depth. Not the highest particle: φ is smooth, so spray and a
//! lone particle do not make a gauge jump. (DualSPHysics' water-level gauge samples a line
//! against a mass threshold the same way.)
//!
//! Where the flap leans into the water, a line near it crosses the flap plate below the free
//! surface: the fluid fraction there ends at the flap, not at the surface, so such a line has
//! no elevation to measure and gives `None`. That is the case when water within a kernel
//! support of the line stands higher than where the plate crosses the line.

use rayon::prelude::*;

use crate::neighbours::CellGrid;
use crate::particles::Particles;
use crate::physics::kernel::Kernel;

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
    /// The flap's angle θ, rad (positive when its top leans toward +x, into the water).
    pub flap_angle: f64,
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
        if !top.is_finite() || self.flap_covers(x, top) {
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

    /// Whether the flap covers the line at x: it leans into the water and the plate, a
    /// straight line through the hinge at (0, 0), crosses the line at x / tan θ, below `top`,
    /// the highest water near the line. The water there stands against the plate, so what
    /// the line would see is the plate.
    fn flap_covers(&self, x: f64, top: f64) -> bool {
        let tan = self.flap_angle.tan();
        tan > 0.0 && x < top * tan
    }

    /// η at each x of `xs` (with its bed height), in parallel; the order of `xs` is kept.
    pub fn elevations(&self, xs: &[(f64, f64)]) -> Vec<Option<f64>> {
        xs.par_iter()
            .map(|&(x, bed)| self.elevation(x, bed))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kernel::WendlandC2;

    /// Still water of depth 0.2 m at dp 0.01 against a flap leaning into it by θ = 0.1 rad:
    /// particles fill the lattice on the water side of the plate (dp/2 clear of it).
    fn leaning_flap_tank(theta: f64) -> (Particles, CellGrid, WendlandC2) {
        let (dp, depth, rho) = (0.01, 0.2, 1000.0);
        let mut p = Particles::default();
        for i in 0..100 {
            for j in 0..20 {
                let (x, y) = ((i as f64 + 0.5) * dp, (j as f64 + 0.5) * dp);
                if x * theta.cos() - y * theta.sin() >= 0.5 * dp {
                    p.push(x, y, rho, rho * dp * dp);
                }
            }
        }
        let kernel = WendlandC2::new(1.5 * dp);
        let support = kernel.support();
        let mut grid = CellGrid::new(-support, 1.0 + support, -support, depth + support, support);
        grid.bin(&p.x, &p.y);
        (p, grid, kernel)
    }

    /// Lines the plate crosses under the water get no elevation; lines clear of it, the still
    /// level; and a vertical flap (θ = 0) covers nothing.
    #[test]
    fn a_leaning_flap_covers_the_lines_it_crosses_under_water() {
        let theta: f64 = 0.1;
        let (p, grid, kernel) = leaning_flap_tank(theta);
        let probe = SurfaceProbe {
            kernel,
            grid: &grid,
            particles: &p,
            step: 0.01 / 3.0,
            depth: 0.2,
            flap_angle: theta,
        };
        // The plate meets the water's top row (y ≈ 0.195) at x ≈ 0.0196.
        // The symptom: a probe that ignores the flap reads the plate as a surface far below
        // the water there.
        let blind = SurfaceProbe {
            flap_angle: 0.0,
            ..probe
        };
        assert!(blind.elevation(0.015, 0.0).is_some_and(|eta| eta < -0.05));
        for x in [0.005, 0.01, 0.015] {
            assert_eq!(probe.elevation(x, 0.0), None, "x = {x}");
        }
        for x in [0.06, 0.3, 0.9] {
            let eta = probe.elevation(x, 0.0).expect("a line clear of the flap");
            assert!(eta.abs() < 0.005, "x = {x}: η = {eta}");
        }
        let (p, grid, kernel) = leaning_flap_tank(0.0);
        let vertical = SurfaceProbe {
            kernel,
            grid: &grid,
            particles: &p,
            flap_angle: 0.0,
            ..probe
        };
        assert!(vertical.elevation(0.005, 0.0).is_some());
    }
}
