//! Pressure gradient of the momentum equation, the paper's Eq. (12) (Monaghan 1994):
//! Dq_i/Dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j² + Π_ij) ∇_i W_ij + g.
//! The symmetric form conserves linear momentum exactly and pairs with Eq. (11) to conserve
//! energy with the EOS's elastic energy. With kernel gradient correction
//! (`physics.kernel_correction` > 0, off in both presets; [`super::kernel_correction`]) the pair
//! loop uses −Σ_j m_j (p_i/ρ_i² B_i + p_j/ρ_j² B_j + Π_ij) ∇_i W_ij, whose pair forces are still
//! equal and opposite (momentum is conserved), while energy is conserved only to the
//! discretisation error.

use super::kernel_correction::apply;

/// The scalar m_j (p_i/ρ_i² + p_j/ρ_j² + Π_ij) that multiplies −∇_i W_ij.
#[inline]
pub fn pressure_coefficient(m_j: f64, p_over_rho2_i: f64, p_over_rho2_j: f64, pi_ij: f64) -> f64 {
    m_j * (p_over_rho2_i + p_over_rho2_j + pi_ij)
}

/// m_j (p_i/ρ_i² B_i + p_j/ρ_j² B_j + Π_ij) ∇_i W_ij, the corrected form above, for
/// `p_over_rho2` = (p_i/ρ_i², p_j/ρ_j²) and `b` = (B_i, B_j) (xx, xy, yy); it is subtracted from
/// Dq_i/Dt.
#[inline]
pub fn corrected_pressure_acceleration(
    m_j: f64,
    p_over_rho2: (f64, f64),
    pi_ij: f64,
    b: ([f64; 3], [f64; 3]),
    grad: (f64, f64),
) -> (f64, f64) {
    let (a_i, a_j) = (apply(b.0, grad), apply(b.1, grad));
    let (c_i, c_j, c_v) = (m_j * p_over_rho2.0, m_j * p_over_rho2.1, m_j * pi_ij);
    (
        c_i * a_i.0 + c_j * a_j.0 + c_v * grad.0,
        c_i * a_i.1 + c_j * a_j.1 + c_v * grad.1,
    )
}
