//! δ-SPH density diffusion, added to Eq. (11) to damp the high-frequency pressure noise of
//! weakly compressible SPH:
//! D_i = 2 δ h' c0 Σ_j (ψ_i − ψ_j) (r_ij·∇_i W_ij) / (r_ij² + η²) · m_j/ρ_j,
//! with the diffused quantity ψ = ρ (Molteni & Colagrossi 2009), or ψ = ρ − ρ^H(y), the
//! density less its hydrostatic value (Fourtakas et al. 2019), so that a tank at rest is not
//! diffused away from hydrostatic equilibrium. ρ^H is the EOS inverse of ρ0 g (h − y), the same
//! profile the tank starts from; the linearised ρ0 g Δy / c0² of the paper would differ from it
//! by (ρ/ρ0)^(γ−1) ≈ 6 % at the bed of a c0 = 10 √(g h) tank and lift the water measurably.
//!
//! Both forms diffuse smooth fields too, and where the kernel is cut by the free surface the sum
//! no longer vanishes for a linear ψ: it acts on the wave's own dynamic pressure there and takes
//! energy from it at a rate that does not fall with dp. Antuono et al. (2010) subtract the
//! linear part with renormalised gradients,
//! D_i = 2 δ h' c0 Σ_j (ψ_i − ψ_j − ½ (∇ψ_i^L + ∇ψ_j^L)·r_ij) (r_ij·∇_i W_ij) / (r_ij² + η²) · m_j/ρ_j,
//! ∇ψ_i^L = L_i Σ_j (ψ_j − ψ_i) ∇_i W_ij V_j, L_i = (Σ_j r_ji ⊗ ∇_i W_ij V_j)⁻¹,
//! so only the particle-scale noise is diffused. We apply it to the hydrostatically corrected
//! ψ = ρ − ρ^H(y), so the slight curvature of the Tait hydrostatic profile is left alone too.

use super::kernel_correction::{apply, Moment};
use crate::case::DensityDiffusionKind;
use crate::physics::eos::Tait;

#[derive(Debug, Clone, Copy)]
pub struct DensityDiffusion {
    pub kind: DensityDiffusionKind,
    /// 2 δ h' c0, m²/s.
    pub coefficient: f64,
    /// η² = 0.01 h'², m².
    pub eta2: f64,
    /// ρ0 g, for the hydrostatic pressure ρ0 g (h − y).
    rho0_g: f64,
    /// Still-water depth h, m.
    depth: f64,
}

impl DensityDiffusion {
    pub fn new(
        kind: DensityDiffusionKind,
        delta: f64,
        h: f64,
        c0: f64,
        rho0: f64,
        g: f64,
        depth: f64,
    ) -> Self {
        Self {
            kind,
            coefficient: 2.0 * delta * h * c0,
            eta2: 0.01 * h * h,
            rho0_g: rho0 * g,
            depth,
        }
    }

    pub fn is_active(&self) -> bool {
        self.kind != DensityDiffusionKind::None && self.coefficient > 0.0
    }

    /// The diffused quantity ψ of a particle with density ρ at height y.
    #[inline]
    pub fn diffused(&self, eos: &Tait, rho: f64, y: f64) -> f64 {
        match self.kind {
            DensityDiffusionKind::None | DensityDiffusionKind::Molteni => rho,
            DensityDiffusionKind::Fourtakas | DensityDiffusionKind::Antuono => {
                // Far above the still water the hydrostatic "tension" would pass −B, where the
                // EOS has no inverse; no real particle gets there, so clamp rather than NaN.
                rho - eos.density((self.rho0_g * (self.depth - y)).max(-0.999 * eos.b))
            }
        }
    }

    /// Whether the form needs the renormalised gradients ∇ψ^L (Antuono et al. 2010).
    pub fn needs_gradient(&self) -> bool {
        self.is_active() && self.kind == DensityDiffusionKind::Antuono
    }

    /// One neighbour's contribution to Dρ_i/Dt; `grad_sum` is ∇ψ_i^L + ∇ψ_j^L, used by the
    /// Antuono form only.
    #[inline]
    pub fn term(
        &self,
        psi: (f64, f64),
        grad_sum: (f64, f64),
        rij: (f64, f64),
        r_dot_grad: f64,
        r2: f64,
        vol_j: f64,
    ) -> f64 {
        self.scaled(self.difference(psi, grad_sum, rij), r_dot_grad, r2, vol_j)
    }

    /// The difference the term diffuses: ψ_i − ψ_j, less ½ (∇ψ_i^L + ∇ψ_j^L)·r_ij in the
    /// Antuono form.
    #[inline]
    pub fn difference(&self, psi: (f64, f64), grad_sum: (f64, f64), rij: (f64, f64)) -> f64 {
        if self.kind == DensityDiffusionKind::Antuono {
            psi.0 - psi.1 - 0.5 * (grad_sum.0 * rij.0 + grad_sum.1 * rij.1)
        } else {
            psi.0 - psi.1
        }
    }

    /// [`term`](Self::term) for a given [`difference`](Self::difference): the pair loop works
    /// the difference out itself where it knows the form has no ∇ψ^L.
    #[inline]
    pub fn scaled(&self, difference: f64, r_dot_grad: f64, r2: f64, vol_j: f64) -> f64 {
        self.coefficient * difference * r_dot_grad / (r2 + self.eta2) * vol_j
    }
}

/// Sums for the renormalised gradient of ψ at one particle.
#[derive(Debug, Clone, Copy, Default)]
pub struct GradientSums {
    /// Σ_j (ψ_j − ψ_i) ∇_i W_ij V_j.
    gx: f64,
    gy: f64,
    /// L⁻¹ = Σ_j r_ji ⊗ ∇_i W_ij V_j.
    moment: Moment,
}

impl GradientSums {
    /// Add neighbour j of volume V_j at r_ij with ∇_i W_ij = r_ij f and ψ_j − ψ_i = `dpsi`.
    #[inline]
    pub fn add(&mut self, vol_j: f64, rij: (f64, f64), f: f64, dpsi: f64) {
        let vf = vol_j * f;
        self.gx += vf * dpsi * rij.0;
        self.gy += vf * dpsi * rij.1;
        self.moment.add(vol_j, rij, f);
    }

    /// ∇ψ^L = L Σ (ψ_j − ψ_i) ∇W V, or the plain sum where the matrix cannot be inverted (a
    /// particle with too few neighbours, where L would amplify noise; det L⁻¹ is 1 inside the
    /// fluid and about ¼ at a free surface).
    pub fn gradient(&self) -> (f64, f64) {
        match self.moment.inverse(0.05) {
            Some(l) => apply(l, (self.gx, self.gy)),
            None => (self.gx, self.gy),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kernel::{Kernel, WendlandC2};

    /// ψ = a + b·r sampled on a square lattice of spacing dp filling y ≤ 0 (a free surface at
    /// y = 0): the gradient at a surface particle is b, and the Antuono term is zero there.
    #[test]
    fn linear_field_is_not_diffused_at_a_free_surface() {
        let dp = 0.01;
        let k = WendlandC2::new(1.5 * dp);
        let b = (0.3, -2.0);
        let psi = |x: f64, y: f64| 1.0 + b.0 * x + b.1 * y;
        let sites: Vec<(f64, f64)> = (-6..=6)
            .flat_map(|i| (-6..=0).map(move |j| (i as f64 * dp, j as f64 * dp)))
            .collect();
        let (xi, yi) = (0.0, 0.0);
        let near = || {
            sites.iter().filter_map(move |&(x, y)| {
                let rij = (xi - x, yi - y);
                let r2 = rij.0 * rij.0 + rij.1 * rij.1;
                (r2 > 0.0 && r2 < k.support().powi(2)).then_some((x, y, rij, r2))
            })
        };
        let mut sums = GradientSums::default();
        for (x, y, rij, r2) in near() {
            sums.add(
                dp * dp,
                rij,
                k.grad_factor(r2.sqrt()),
                psi(x, y) - psi(xi, yi),
            );
        }
        let g = sums.gradient();
        assert!(
            (g.0 - b.0).abs() < 1e-9 && (g.1 - b.1).abs() < 1e-9,
            "∇ψ^L = {g:?}"
        );
        let dd = |kind| DensityDiffusion::new(kind, 0.1, 1.5 * dp, 14.0, 1000.0, 9.81, 0.2);
        let (antuono, molteni) = (
            dd(DensityDiffusionKind::Antuono),
            dd(DensityDiffusionKind::Molteni),
        );
        let (mut d_a, mut d_m) = (0.0, 0.0);
        for (x, y, rij, r2) in near() {
            let f = k.grad_factor(r2.sqrt());
            let p = (psi(xi, yi), psi(x, y));
            d_a += antuono.term(p, (2.0 * g.0, 2.0 * g.1), rij, r2 * f, r2, dp * dp);
            d_m += molteni.term(p, (0.0, 0.0), rij, r2 * f, r2, dp * dp);
        }
        assert!(d_a.abs() < 1e-9 * d_m.abs(), "Antuono {d_a}, Molteni {d_m}");
        assert!(d_m.abs() > 1.0, "the plain form does diffuse it: {d_m}");
    }
}
