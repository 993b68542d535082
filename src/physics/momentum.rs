//! Pressure gradient of the momentum equation, the paper's Eq. (12) (Monaghan 1994):
//! Dq_i/Dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j² + Π_ij) ∇_i W_ij + g.
//! The symmetric form conserves linear momentum exactly and pairs with Eq. (11) to conserve
//! energy with the EOS's elastic energy. With kernel gradient correction (the modern preset,
//! [`super::kernel_correction`]) the pair loop uses
//! −Σ_j m_j (p_i/ρ_i² B_i + p_j/ρ_j² B_j + Π_ij) ∇_i W_ij, whose pair forces are still equal and
//! opposite (momentum is conserved), while energy is conserved only to the discretisation error.

/// The scalar m_j (p_i/ρ_i² + p_j/ρ_j² + Π_ij) that multiplies −∇_i W_ij.
#[inline]
pub fn pressure_coefficient(m_j: f64, p_over_rho2_i: f64, p_over_rho2_j: f64, pi_ij: f64) -> f64 {
    m_j * (p_over_rho2_i + p_over_rho2_j + pi_ij)
}
