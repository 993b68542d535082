//! Kernel gradient correction (Bonet & Lok 1999): the SPH gradient Σ_j V_j (φ_j − φ_i) ∇_i W_ij
//! is exact for a linear φ only where the neighbours fill the kernel evenly. Multiplying the
//! kernel gradient by B_i = A_i⁻¹, with the moment matrix A_i = Σ_j V_j r_ji ⊗ ∇_i W_ij, makes it
//! exact for any arrangement. In the pressure term (see [`super::momentum`]) this removes the
//! first-order error that the particles' own deformation under the wave puts into the
//! (mostly hydrostatic) pressure gradient. That error grows with the wave's steepness and not
//! with dp, and it is what makes the uncorrected scheme lose wave height along the tank
//! (docs/validation.md): on flap kh = 1 at 2·dp the full correction takes the height loss from
//! 2.85 to 1.96 % per wavelength and the wavelength error from +1.7 % to +0.2 %.
//!
//! A is I inside the fluid and loses about half of its normal part at a free surface, where the
//! full inverse would double the force on the few particles left; B is blended back to I there
//! (det A from 3/4 down to 1/4).
//!
//! The uncorrected symmetric pressure term also holds the particles in order: its zeroth-order
//! error p_i Σ_j V_j ∇_i W_ij pushes a particle away from crowded neighbours. The full
//! correction removes that too, and a tank at rest then keeps a residual speed of
//! 0.024 √(g h) after 5 s (against 0.0035 uncorrected, and a target of 0.01). The
//! `physics.kernel_correction` strength s mixes B = I + s (A⁻¹ − I): s = 0.75 keeps the tank at
//! rest at 0.0076 √(g h) and loses 2.48 % of the height per wavelength (s = 0.5: 0.0032 √(g h)
//! and 2.62 %). It is off in every preset: at kh = 0.5 (Ursell number 25) s = 0.75 raises the
//! first gauge's height from +3.5 % to +6.9 % of Eq. (15) (docs/validation.md).
//!
//! The pair loop sums A_i as it goes, and the next evaluation uses it: B is one step old, when
//! the particles have moved by a small fraction of dp, which saves a second pass over the
//! neighbours (the cost is +19 % instead of +53 % of instructions; on flap kh = 1 at 2·dp the
//! decay is 2.56 against 2.48 %/λ with a pass of its own). The first evaluation has its own pass.

/// The identity (xx, xy, yy).
pub const IDENTITY: [f64; 3] = [1.0, 0.0, 1.0];

/// det A at and above which B is the full inverse, and at and below which it is I.
const FULL: f64 = 0.75;
const NONE: f64 = 0.25;

/// The moment matrix A_i = Σ_j V_j r_ji ⊗ ∇_i W_ij, symmetric because ∇_i W_ij = r_ij f.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moment {
    pub xx: f64,
    pub xy: f64,
    pub yy: f64,
}

impl Moment {
    /// Add neighbour j of volume V_j at r_ij, with ∇_i W_ij = r_ij f.
    #[inline]
    pub fn add(&mut self, vol_j: f64, rij: (f64, f64), f: f64) {
        let vf = vol_j * f;
        self.xx -= vf * rij.0 * rij.0;
        self.xy -= vf * rij.0 * rij.1;
        self.yy -= vf * rij.1 * rij.1;
    }

    pub fn det(&self) -> f64 {
        self.xx * self.yy - self.xy * self.xy
    }

    /// A⁻¹, where det A is at least `min_det`.
    pub fn inverse(&self, min_det: f64) -> Option<[f64; 3]> {
        let det = self.det();
        (det >= min_det).then(|| [self.yy / det, -self.xy / det, self.xx / det])
    }

    /// B = I + s (B̃ − I) for correction strength s, where B̃ is A⁻¹ inside the fluid,
    /// blended to I where the kernel is cut (det A ≤ 1/4).
    pub fn correction(&self, strength: f64) -> [f64; 3] {
        let w = strength * ((self.det() - NONE) / (FULL - NONE)).clamp(0.0, 1.0);
        match self.inverse(NONE) {
            Some(inv) if w > 0.0 => [w * inv[0] + (1.0 - w), w * inv[1], w * inv[2] + (1.0 - w)],
            _ => IDENTITY,
        }
    }
}

/// B v for a symmetric matrix B = (xx, xy, yy).
#[inline]
pub fn apply(b: [f64; 3], v: (f64, f64)) -> (f64, f64) {
    (b[0] * v.0 + b[1] * v.1, b[1] * v.0 + b[2] * v.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kernel::{Kernel, WendlandC2};

    /// A square lattice of spacing dp filling y ≤ top, each site moved by a fixed
    /// pseudo-random offset of up to `jitter`·dp; the particle of interest sits at (0, 0).
    fn cloud(top: f64, jitter: f64) -> Vec<(f64, f64)> {
        let dp = 0.01;
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut out = Vec::new();
        for i in -8i32..=8 {
            for j in -8i32..=8 {
                let (x, y) = (i as f64 * dp, j as f64 * dp);
                let (dx, dy) = (next() * jitter * dp, next() * jitter * dp);
                if y <= top + 1e-12 && (i, j) != (0, 0) {
                    out.push((x + dx, y + dy));
                }
            }
        }
        out
    }

    /// Σ V_j (φ_j − φ_i) B ∇_i W_ij for φ = a·r at the origin, and B itself.
    fn gradient_of_linear(points: &[(f64, f64)], a: (f64, f64), correct: bool) -> (f64, f64) {
        let dp = 0.01;
        let k = WendlandC2::new(1.5 * dp);
        let near: Vec<((f64, f64), f64)> = points
            .iter()
            .map(|&(x, y)| (-x, -y))
            .filter_map(|rij| {
                let r = rij.0.hypot(rij.1);
                (r < k.support()).then(|| (rij, k.grad_factor(r)))
            })
            .collect();
        let mut m = Moment::default();
        for &(rij, f) in &near {
            m.add(dp * dp, rij, f);
        }
        let b = if correct { m.correction(1.0) } else { IDENTITY };
        let mut g = (0.0, 0.0);
        for &(rij, f) in &near {
            let dphi = -(a.0 * rij.0 + a.1 * rij.1);
            let bg = apply(b, (rij.0 * f, rij.1 * f));
            g.0 += dp * dp * dphi * bg.0;
            g.1 += dp * dp * dphi * bg.1;
        }
        g
    }

    #[test]
    fn corrected_gradient_is_exact_on_a_disordered_cloud() {
        let points = cloud(1.0, 0.4);
        let a = (0.7, -9.81);
        let exact = gradient_of_linear(&points, a, true);
        assert!(
            (exact.0 - a.0).abs() < 1e-9 && (exact.1 - a.1).abs() < 1e-9,
            "{exact:?}"
        );
        let plain = gradient_of_linear(&points, a, false);
        assert!(
            (plain.1 - a.1).abs() > 1e-3,
            "the plain gradient errs: {plain:?}"
        );
    }

    #[test]
    fn identity_inside_an_even_lattice_and_at_a_free_surface() {
        let dp = 0.01;
        let k = WendlandC2::new(1.5 * dp);
        let moment = |top: f64| {
            let mut m = Moment::default();
            for (x, y) in cloud(top, 0.0) {
                let r = x.hypot(y);
                if r < k.support() {
                    m.add(dp * dp, (-x, -y), k.grad_factor(r));
                }
            }
            m
        };
        let inside = moment(1.0).correction(1.0);
        for (got, want) in inside.iter().zip(IDENTITY) {
            assert!((got - want).abs() < 0.02, "B inside = {inside:?}");
        }
        // The top row of the water: about half the support is empty, so the full inverse
        // would nearly double the vertical force; the blend keeps B near I.
        let surface = moment(0.0);
        let full = surface.inverse(NONE).unwrap();
        assert!(surface.det() < 0.5 && full[2] > 1.8, "A = {surface:?}");
        let b = surface.correction(1.0);
        assert!(b[2] > 1.0 && b[2] < 1.3, "B at the surface = {b:?}");
        // The strength mixes B between I and the correction.
        let m = moment(0.01);
        assert_eq!(m.correction(0.0), IDENTITY);
        let (half, full) = (m.correction(0.5), m.correction(1.0));
        for k in 0..3 {
            let mid = 0.5 * (IDENTITY[k] + full[k]);
            assert!((half[k] - mid).abs() < 1e-12, "{half:?} vs {full:?}");
        }
        // One row lower the kernel is nearly full and B is nearly the inverse.
        let below = moment(0.01);
        assert!(below.det() > 0.6, "A one row down = {below:?}");
    }
}
