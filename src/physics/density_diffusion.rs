//! δ-SPH density diffusion, added to Eq. (11) to damp the high-frequency pressure noise of
//! weakly compressible SPH:
//! D_i = 2 δ h' c0 Σ_j (ψ_i − ψ_j) (r_ij·∇_i W_ij) / (r_ij² + η²) · m_j/ρ_j,
//! with the diffused quantity ψ = ρ (Molteni & Colagrossi 2009), or ψ = ρ − ρ^H(y), the
//! density less its hydrostatic value (Fourtakas et al. 2019), so that a tank at rest is not
//! diffused away from hydrostatic equilibrium. ρ^H is the EOS inverse of ρ0 g (h − y), the same
//! profile the tank starts from; the linearised ρ0 g Δy / c0² of the paper would differ from it
//! by (ρ/ρ0)^(γ−1) ≈ 6 % at the bed of a c0 = 10 √(g h) tank and lift the water measurably.

use crate::case::DensityDiffusionKind;
use crate::eos::Tait;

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
            // Antuono et al. (2010) is rejected at validation.
            DensityDiffusionKind::Fourtakas | DensityDiffusionKind::Antuono => {
                // Far above the still water the hydrostatic "tension" would pass −B, where the
                // EOS has no inverse; no real particle gets there, so clamp rather than NaN.
                rho - eos.density((self.rho0_g * (self.depth - y)).max(-0.999 * eos.b))
            }
        }
    }

    /// One neighbour's contribution to Dρ_i/Dt.
    #[inline]
    pub fn term(&self, psi_i: f64, psi_j: f64, r_dot_grad: f64, r2: f64, vol_j: f64) -> f64 {
        self.coefficient * (psi_i - psi_j) * r_dot_grad / (r2 + self.eta2) * vol_j
    }
}
