//! Continuity, the paper's Eq. (11) (Monaghan 1994): Dρ_i/Dt = Σ_j m_j (q_i − q_j)·∇_i W_ij.

/// One neighbour's contribution to Dρ_i/Dt, given v_ij = q_i − q_j and ∇_i W_ij.
#[inline]
pub fn continuity(m_j: f64, vij: (f64, f64), grad: (f64, f64)) -> f64 {
    m_j * (vij.0 * grad.0 + vij.1 * grad.1)
}
