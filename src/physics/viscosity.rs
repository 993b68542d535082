//! Viscous terms.

/// Monaghan (1992) artificial viscosity, the paper's Eq. (13):
/// Π_ij = (−α c μ_ij + β μ_ij²) / ρ̄_ij when q_ij·r_ij < 0, else 0, with
/// μ_ij = h' r_ij·q_ij / (r_ij² + τ²). τ is a length that keeps μ finite as r → 0.
#[derive(Debug, Clone, Copy)]
pub struct ArtificialViscosity {
    pub alpha: f64,
    pub beta: f64,
    /// τ², m².
    pub tau2: f64,
    /// h', m.
    pub h: f64,
    /// c, m/s (the reference sound speed c0).
    pub c: f64,
}

impl ArtificialViscosity {
    /// Π_ij for separation r_ij, relative velocity q_ij and the two densities.
    #[inline]
    pub fn pi(&self, rij: (f64, f64), vij: (f64, f64), r2: f64, rho_i: f64, rho_j: f64) -> f64 {
        let rv = rij.0 * vij.0 + rij.1 * vij.1;
        if rv >= 0.0 {
            return 0.0;
        }
        let mu = self.h * rv / (r2 + self.tau2);
        (-self.alpha * self.c * mu + self.beta * mu * mu) / (0.5 * (rho_i + rho_j))
    }
}

/// Laminar viscosity of Morris et al. (1997) in the form of Lo & Shao (2002):
/// Dq_i/Dt += Σ_j m_j 4ν (r_ij·∇_i W_ij) / ((ρ_i + ρ_j)(r_ij² + η²)) q_ij.
#[derive(Debug, Clone, Copy)]
pub struct LaminarViscosity {
    /// Kinematic viscosity ν, m²/s.
    pub nu: f64,
    /// η² = 0.01 h'², m².
    pub eta2: f64,
}

impl LaminarViscosity {
    /// The scalar multiplying q_ij.
    #[inline]
    pub fn coefficient(&self, m_j: f64, r_dot_grad: f64, r2: f64, rho_i: f64, rho_j: f64) -> f64 {
        m_j * 4.0 * self.nu * r_dot_grad / ((rho_i + rho_j) * (r2 + self.eta2))
    }
}

/// The viscous term of a scheme.
#[derive(Debug, Clone, Copy)]
pub enum ViscousTerm {
    Artificial(ArtificialViscosity),
    Laminar(LaminarViscosity),
}
