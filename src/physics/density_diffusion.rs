//! δ-SPH density diffusion, added to Eq. (11) to damp the high-frequency pressure noise of
//! weakly compressible SPH:
//! D_i = δ h' c0 Σ_j 2 ψ_ij (r_ij·∇_i W_ij) / (r_ij² + η²) · m_j/ρ_j,
//! with ψ_ij = ρ_i − ρ_j (Molteni & Colagrossi 2009), or ψ_ij = (ρ_i − ρ_j) − (ρ_i^H − ρ_j^H)
//! with the hydrostatic part removed (Fourtakas et al. 2019), so that a tank at rest is not
//! diffused away from hydrostatic equilibrium.

use crate::case::DensityDiffusionKind;

#[derive(Debug, Clone, Copy)]
pub struct DensityDiffusion {
    pub kind: DensityDiffusionKind,
    /// δ h' c0 · 2, m²/s.
    pub coefficient: f64,
    /// η² = 0.01 h'², m².
    pub eta2: f64,
    /// ρ0 g / c0² for the linearised hydrostatic density difference, 1/m · kg/m³.
    pub hydrostatic_gradient: f64,
}

impl DensityDiffusion {
    pub fn new(kind: DensityDiffusionKind, delta: f64, h: f64, c0: f64, rho0: f64, g: f64) -> Self {
        Self {
            kind,
            coefficient: 2.0 * delta * h * c0,
            eta2: 0.01 * h * h,
            hydrostatic_gradient: rho0 * g / (c0 * c0),
        }
    }

    pub fn is_active(&self) -> bool {
        self.kind != DensityDiffusionKind::None && self.coefficient > 0.0
    }

    /// One neighbour's contribution to Dρ_i/Dt. `dy = y_i − y_j`.
    /// The hydrostatic difference ρ_i^H − ρ_j^H = −ρ0 g (y_i − y_j)/c0² is the EOS linearised
    /// about ρ0, accurate to (ρ/ρ0 − 1) ≈ 1 % over a kernel support.
    #[inline]
    pub fn term(
        &self,
        rho_i: f64,
        rho_j: f64,
        dy: f64,
        r_dot_grad: f64,
        r2: f64,
        vol_j: f64,
    ) -> f64 {
        let psi = match self.kind {
            DensityDiffusionKind::None => return 0.0,
            DensityDiffusionKind::Molteni => rho_i - rho_j,
            // Antuono et al. (2010) is rejected at validation; Fourtakas needs no gradients.
            DensityDiffusionKind::Fourtakas | DensityDiffusionKind::Antuono => {
                (rho_i - rho_j) + self.hydrostatic_gradient * dy
            }
        };
        self.coefficient * psi * r_dot_grad / (r2 + self.eta2) * vol_j
    }
}
