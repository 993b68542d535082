//! Wall particles with the pressure boundary condition of Adami, Hu & Adams (2012), "A
//! generalized wall boundary condition for smoothed particle hydrodynamics", J. Comput. Phys.
//! 231, 7057–7075.
//!
//! Layers of particles fill a band of the kernel support behind bed, end wall, beach and
//! flap, so a fluid particle near a wall sees a complete kernel. Each wall particle takes the
//! pressure extrapolated from the fluid, Eq. (27) of Adami et al.:
//! p_w = [Σ_f p_f W_wf + (g − a_w)·Σ_f ρ_f r_wf W_wf] / Σ_f W_wf,
//! and the density that gives that pressure through the EOS. The flap's particles rotate with
//! it about the hinge. Fluid–wall pairs feel pressure and continuity but no viscosity
//! (free slip), so the walls do not damp the waves' orbital motion.

use rayon::prelude::*;

use crate::case::Case;
use crate::neighbours::CellGrid;
use crate::particles::Particles;
use crate::particles::{KIND_BOUNDARY, KIND_FLAP};
use crate::physics::eos::Tait;
use crate::physics::kernel::Kernel;
use crate::wavemaker::FlapState;

/// The wall particles and their extrapolated state.
#[derive(Debug, Clone, Default)]
pub struct WallParticles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    /// Acceleration of the wall at the particle (nonzero on the moving flap), m/s².
    pub ax: Vec<f64>,
    pub ay: Vec<f64>,
    pub p: Vec<f64>,
    pub rho: Vec<f64>,
    /// p/ρ², worked out once per evaluation for the pressure terms of every fluid neighbour.
    pub p_over_rho2: Vec<f64>,
    /// `KIND_BOUNDARY` or `KIND_FLAP`.
    pub kind: Vec<u8>,
    /// Flap particles in the flap's own frame: (distance along the flap, distance behind it).
    body: Vec<(usize, f64, f64)>,
    /// Mass of every wall particle, ρ0 dp².
    pub mass: f64,
}

impl WallParticles {
    /// Rows of wall particles that fill a kernel support of radius `support` behind every
    /// wall at spacing `dp` (a fluid particle touching the wall sees a full support).
    pub fn layers(support: f64, dp: f64) -> usize {
        (support / dp - 1e-9).ceil() as usize
    }

    /// Fill `layers` rows of particles behind every wall of the case's tank.
    pub fn new(case: &Case, layers: usize, eos: &Tait) -> Self {
        let dp = case.resolution.dp;
        let len = case.tank.length;
        let top = case.tank.height;
        let band = layers as f64 * dp;
        let mut w = WallParticles {
            mass: eos.rho0 * dp * dp,
            ..Default::default()
        };
        let beach = case.tank.beach;
        // Bed: rows below y = 0, from behind the flap to beyond the end wall; with a beach, to
        // one band past the toe, so the concave corner at the toe has no gap to leak through.
        // The bed rows run on under the end wall (the corner block); the end-wall columns start
        // above them, so no place holds two particles and no gap opens when L/dp is not whole.
        let bed_end = beach.map_or(len + band, |b| (b.toe + band).min(len + band));
        for k in 0..layers {
            let y = -(k as f64 + 0.5) * dp;
            let mut x = -band + 0.5 * dp;
            while x < bed_end {
                w.push(x, y, KIND_BOUNDARY);
                x += dp;
            }
        }
        // End wall: columns beyond x = L, from above the bed rows up to the top.
        for k in 0..layers {
            let x = len + (k as f64 + 0.5) * dp;
            let mut y = 0.5 * dp;
            while y < top {
                w.push(x, y, KIND_BOUNDARY);
                y += dp;
            }
        }
        // Beach: rows parallel to the slope, below it, from the toe to the end wall.
        if let Some(b) = beach {
            let n = (1.0 + b.slope * b.slope).sqrt();
            let (tx, ty) = (1.0 / n, b.slope / n);
            let (nx, ny) = (-b.slope / n, 1.0 / n);
            for k in 0..layers {
                let depth = (k as f64 + 0.5) * dp;
                let mut s = 0.5 * dp;
                loop {
                    let x = b.toe + s * tx - depth * nx;
                    let y = s * ty - depth * ny;
                    if x >= len || y >= top {
                        break;
                    }
                    // Below y = 0 and within the bed rows' reach (a band past the toe) the bed
                    // rows already fill the corner; beyond it these points close the wall.
                    if y >= 0.0 || x >= bed_end {
                        w.push(x, y, KIND_BOUNDARY);
                    }
                    s += dp;
                }
            }
        }
        // Flap: columns behind the plate, in its own frame, from the hinge to the top.
        for k in 0..layers {
            let behind = (k as f64 + 0.5) * dp;
            let mut s = 0.5 * dp;
            while s < top {
                w.body.push((w.x.len(), s, behind));
                w.push(-behind, s, KIND_FLAP);
                s += dp;
            }
        }
        w
    }

    fn push(&mut self, x: f64, y: f64, kind: u8) {
        self.x.push(x);
        self.y.push(y);
        self.vx.push(0.0);
        self.vy.push(0.0);
        self.ax.push(0.0);
        self.ay.push(0.0);
        self.p.push(0.0);
        self.rho.push(0.0);
        self.p_over_rho2.push(0.0);
        self.kind.push(kind);
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Place the flap's particles for flap state `f`.
    /// A point at (s along, b behind) the plate sits at s·u − b·n with u = (sin θ, cos θ),
    /// n = (cos θ, −sin θ); it moves at ω (y, −x) and accelerates at α (y, −x) − ω² (x, y).
    pub fn place_flap(&mut self, f: FlapState) {
        let (sin, cos) = f.angle.sin_cos();
        let (w, alpha) = (f.angular_velocity, f.angular_acceleration);
        for &(i, s, b) in &self.body {
            let x = s * sin - b * cos;
            let y = s * cos + b * sin;
            self.x[i] = x;
            self.y[i] = y;
            self.vx[i] = w * y;
            self.vy[i] = -w * x;
            self.ax[i] = alpha * y - w * w * x;
            self.ay[i] = -alpha * x - w * w * y;
        }
    }

    /// Adami et al. (2012) Eq. (27): extrapolate every wall particle's pressure from its fluid
    /// neighbours, and its density from the EOS. A wall particle with no fluid neighbour
    /// keeps p = 0, ρ = ρ0 (it is out of every fluid particle's reach).
    pub fn extrapolate<K: Kernel>(
        &mut self,
        kernel: &K,
        grid: &CellGrid,
        fluid: &Particles,
        fluid_p: &[f64],
        gravity: f64,
        eos: &Tait,
    ) {
        let support2 = kernel.support().powi(2);
        let (x, y, ax, ay) = (&self.x, &self.y, &self.ax, &self.ay);
        self.p.par_iter_mut().enumerate().for_each(|(w, out)| {
            let (mut sw, mut sp, mut sr) = (0.0, 0.0, 0.0);
            // (g − a_w), with g = (0, −gravity).
            let (gx, gy) = (-ax[w], -gravity - ay[w]);
            grid.for_each_near(x[w], y[w], |f| {
                let rx = x[w] - fluid.x[f];
                let ry = y[w] - fluid.y[f];
                let r2 = rx * rx + ry * ry;
                if r2 >= support2 {
                    return;
                }
                let wk = kernel.w(r2.sqrt());
                sw += wk;
                sp += fluid_p[f] * wk;
                sr += fluid.rho[f] * (gx * rx + gy * ry) * wk;
            });
            // Negative wall pressure would glue the fluid to the wall: clamped at 0 (our choice,
            // as DualSPHysics does; Adami et al. do not clamp).
            *out = if sw > 0.0 {
                ((sp + sr) / sw).max(0.0)
            } else {
                0.0
            };
        });
        (&self.p, &mut self.rho, &mut self.p_over_rho2)
            .into_par_iter()
            .for_each(|(&p, rho, p_over_rho2)| {
                *rho = eos.density(p);
                *p_over_rho2 = p / (*rho * *rho);
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(extra: &str, dp: f64) -> Case {
        Case::from_json_str(&format!(
            r#"{{"name":"t","tank":{{"length":1.0,"height":0.3,"water_depth":0.2{extra}}},
            "resolution":{{"dp":{dp}}},"duration":1,
            "output":{{"gauge_rate":10,"surface_rate":10,"snapshot_rate":1,"energy_rate":10}}}}"#
        ))
        .unwrap()
    }

    /// No two wall particles closer than dp/2, and every point on the middle row/column of the
    /// band behind the bed and the end wall within 0.6 dp of one (a whole lattice gives 0.5): no
    /// doubled corner, no gap (L/dp need not be whole).
    fn check_layout(case: &Case) {
        let dp = case.resolution.dp;
        let eos = Tait::new(1000.0, 14.0, 7.0);
        let layers = 3;
        let w = WallParticles::new(case, layers, &eos);
        for i in 0..w.len() {
            for j in 0..i {
                let d = (w.x[i] - w.x[j]).hypot(w.y[i] - w.y[j]);
                assert!(
                    d > 0.5 * dp,
                    "particles {i} and {j} at ({}, {}) coincide",
                    w.x[i],
                    w.y[i]
                );
            }
        }
        let band = layers as f64 * dp;
        let len = case.tank.length;
        let mut probes = Vec::new();
        // Probes inside the band (half a spacing in from its outer edges).
        let inner = band - 0.5 * dp;
        for i in 0..200 {
            let x = -inner + (len + 2.0 * inner) * i as f64 / 199.0;
            probes.push((x, -0.5 * band));
        }
        // Above the bed band the end-wall columns; the corner block below is the bed rows'.
        for i in 0..100 {
            probes.push((len + 0.5 * band, (case.tank.height - 0.1) * i as f64 / 99.0));
        }
        // The beach toe's rows are checked by running water over them (tests/beach_toe_leak.rs).
        for (px, py) in probes {
            if case.bed_height(px.min(len)) > 0.0 {
                continue; // under the beach: covered by its own rows
            }
            let near = (0..w.len()).any(|k| (w.x[k] - px).hypot(w.y[k] - py) < 0.6 * dp);
            assert!(near, "gap in the wall particles at ({px}, {py})");
        }
    }

    #[test]
    fn walls_have_no_doubled_corner_and_no_gap() {
        check_layout(&case("", 0.016));
        check_layout(&case("", 0.01));
        check_layout(&case(r#","beach":{"toe":0.6,"slope":0.5}"#, 0.0125));
    }
}
