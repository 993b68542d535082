//! Pressure gradient of the momentum equation, the paper's Eq. (12) (Monaghan 1994):
//! Dq_i/Dt = −Σ_j m_j (p_i/ρ_i² + p_j/ρ_j² + Π_ij) ∇_i W_ij + g.
//! The symmetric form conserves linear momentum exactly and pairs with Eq. (11) to conserve
//! energy with the EOS's elastic energy. With kernel gradient correction
//! (`physics.kernel_correction` > 0, off in every preset; [`super::kernel_correction`]) the pair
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

/// det A over the fluid neighbours alone at and above which a particle counts as interior for
/// the pair-averaged and difference forms: 1 with a full support, about 0.5 at the surface, and
/// below 1 next to a wall (whose particles are left out of that sum).
pub const FULL_SUPPORT_DET: f64 = 0.9;

/// det A over the fluid at and above which a particle next to a wall counts as interior with
/// `physics.correction_near_walls`, where fluid and walls together fill its kernel (det A over
/// both ≥ [`FULL_SUPPORT_DET`]). On a square lattice with the Wendland kernel at h'/dp = 1.5
/// the fluid alone gives det A 0.37 in the row against a wall or at the surface, 0.82 in the
/// next and 0.995 from the third on, so 0.7 admits the second row from a wall and leaves the
/// first, and the free surface's two rows (where fluid and walls do not fill the kernel either),
/// with Eq. (12).
pub const NEAR_WALL_SUPPORT_DET: f64 = 0.7;

/// Whether a particle whose kernel moment matrix has determinant `fluid` over its fluid
/// neighbours and `total` over fluid and walls takes the consistent gradients' correction.
///
/// Why the second row from a wall. Next to the bed the pressure is largest, and so is the
/// hydrostatic part that a strained arrangement turns into a spurious force with Eq. (12); with
/// the fluid criterion alone the bed's two rows keep it. Measured on the long tank at 2·dp
/// (`consistent`, 23 Dec, docs/validation-notes.md): the height decay falls from 1.63 ± 0.19 to
/// 1.10 ± 0.16 %/λ with this rule, while admitting the surface's second row as well (0.97 ±
/// 0.20) leaves the tank at rest twice as agitated as the bound allows.
#[inline]
pub fn is_interior(fluid: f64, total: f64, near_walls: bool) -> bool {
    fluid >= FULL_SUPPORT_DET
        || (near_walls && fluid >= NEAR_WALL_SUPPORT_DET && total >= FULL_SUPPORT_DET)
}

/// How far the pair-averaged form moves ∇_i W_ij towards inv((A_i + A_j)/2) ∇_i W_ij. The full
/// correction has no ordering term: on the tank at rest (h/dp = 25, 10 s) it kept the bulk
/// moving at 0.029 √(g h) from 5 to 10 s, against `modern`'s 0.0077; at 0.75, 0.0076, while
/// keeping most of its gain on the waves (docs/validation-notes.md). Bonet & Lok's correction
/// needed the same: strength 0.75 kept the tank at rest, 1 did not.
pub const PAIR_CORRECTION_STRENGTH: f64 = 0.75;

/// ∇W moved the fraction `s` of the way to the pair-corrected gradient `b` ∇W
/// ([`PAIR_CORRECTION_STRENGTH`] for the pair-averaged form, 1 for the filtered one).
#[inline(always)]
pub fn pair_corrected(b: [f64; 3], grad: (f64, f64), s: f64) -> (f64, f64) {
    let bg = apply(b, grad);
    (grad.0 + s * (bg.0 - grad.0), grad.1 + s * (bg.1 - grad.1))
}

/// Which pressure gradient the pair loop evaluates (`physics.pressure_gradient`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PressureForm {
    /// Eq. (12), with the per-particle correction B_i when `physics.kernel_correction` > 0.
    Symmetric,
    /// Eq. (12) with the pair's correction inv((A_i + A_j)/2) where both particles have a full
    /// fluid support (GPUSPH's CCSPH; Schulze, Zago, Bilotta & Dalrymple 2025, arXiv
    /// 2511.10064), taken [`PAIR_CORRECTION_STRENGTH`] of the way from ∇W to the corrected
    /// gradient: pair forces stay equal and opposite.
    PairAveraged,
    /// The pair-averaged correction at full strength, used in the continuity equation as well
    /// (Eq. 11 with the same pair gradient G_ij = inv((A_i + A_j)/2) ∇_i W_ij), with an ordering
    /// term: the high-passed remainder of Eq. (12).
    ///
    /// Why each part. At full strength the correction has no ordering term, and paired with
    /// the plain ∇W in the continuity equation it creates energy: on the tank at rest the total
    /// energy rises by 0.027 J/m over 16 s (docs/validation-notes.md, 22 Dec). With the same G_ij
    /// in both equations the pair is compatible: in the semi-discrete equations the pressure
    /// forces' work is exactly the internal energy's change, Σ_i m_i p_i/ρ_i² Dρ_i/Dt = −Σ_i m_i v_i·(pressure part of
    /// Dv_i/Dt), for any G_ij odd in i and j. It then creates none, but nothing resists the
    /// particles crowding, which the corrected divergence does not see, and gravity packs them
    /// (the potential energy falls steadily). The plain Eq. (12) resists crowding through the
    /// remainder R_i = Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) (∇_i W_ij − G_ij), the part the
    /// correction removes; but R_i also answers the smooth strain a wave puts on the
    /// arrangement, and that answer is what the correction gains on the waves' decay. The two
    /// have different scales: a wave's strain varies over a wavelength, the disorder over a
    /// particle. So the ordering term is R_i less its kernel average,
    /// R_i − Σ_j V_j W_ij R_j / Σ_j V_j W_ij (j over the fluid, i included), which keeps the
    /// particle-scale part and drops what varies smoothly (a field varying over a length L
    /// keeps a share of order (h/L)²). Pair forces of R are equal and opposite; its average
    /// is not, so total momentum is conserved to the filter's error. The average is of the R
    /// the last advancing evaluation summed, taken inside the pair loop: a separate pass
    /// after it would cost a neighbour loop of its own (1.82× `modern`'s instructions per
    /// step against 1.68×), and in one step the particles move by a small fraction of dp,
    /// while the field the average keeps varies over a wavelength. The first evaluation has
    /// no R before it and takes the correction without the ordering term.
    ///
    /// Measured (22 Dec, as the `consistent` preset, with ν = 1e-4 m²/s laminar viscosity): the
    /// suite's tank at rest comes to about the rest target (max |v| from 5 to 10 s 0.0086 and,
    /// after a change of rounding only, 0.0109 √(g h), against 0.01; no energy created) but does
    /// not settle further: from 10 to 20 s it moves at 0.011–0.017 √(g h), where `modern`'s falls
    /// to 0.0005; and
    /// flap kh 1.0 at 2·dp loses 1.37 ± 0.33 % of its height per wavelength against the
    /// pair-averaged form's 2.39 (kh 1.5 at the suite resolution: 1.82 against 2.96). Not from
    /// a paper: the filter is this project's; the remainder is Eq. (12)'s
    /// zeroth-order error term, which Bonet & Lok (1999) and every corrected form remove.
    PairAveragedFiltered,
    /// −(1/ρ_i) A_i⁻¹ Σ_j V_j (p_j − p_i) ∇_i W_ij where particle i has a full fluid support
    /// (DualSPHysics 5.x `NCPress`), Eq. (12) elsewhere: exact for a linear pressure, so the
    /// hydrostatic part is balanced exactly on any arrangement; it conserves momentum only to
    /// the discretisation error and has no ordering term, which shifting supplies.
    Difference,
}

/// inv((A_i + A_j)/2) for moments (xx, xy, yy), or None where that mean is singular. It takes
/// one division (1/det, then products) rather than three: this runs for every pair, and the pair
/// loop is bound by the divider.
#[inline(always)]
pub fn pair_correction(a_i: [f64; 3], a_j: [f64; 3]) -> Option<[f64; 3]> {
    let m = [
        0.5 * (a_i[0] + a_j[0]),
        0.5 * (a_i[1] + a_j[1]),
        0.5 * (a_i[2] + a_j[2]),
    ];
    let det = m[0] * m[2] - m[1] * m[1];
    (det > 0.0).then(|| {
        let inv = 1.0 / det;
        [m[2] * inv, -m[1] * inv, m[0] * inv]
    })
}

/// (m_j/ρ_j) (p_j − p_i)/ρ_i B_i ∇_i W_ij, the difference form's pair term; it is subtracted
/// from Dq_i/Dt.
#[inline]
pub fn difference_pressure_acceleration(
    vol_j: f64,
    p: (f64, f64),
    rho_i: f64,
    b_i: [f64; 3],
    grad: (f64, f64),
) -> (f64, f64) {
    let g = apply(b_i, grad);
    let c = vol_j * (p.1 - p.0) / rho_i;
    (c * g.0, c * g.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kernel::{Kernel, WendlandC2};
    use crate::physics::kernel_correction::Moment;

    /// Spacing of the test lattice; each neighbour's volume is DP².
    const DP: f64 = 0.01;

    /// Neighbours of the origin on a jittered lattice of spacing DP (full support), with their
    /// r_ij = r_i − r_j and kernel gradient factor.
    fn support() -> Vec<((f64, f64), f64)> {
        let dp = DP;
        let k = WendlandC2::new(1.5 * dp);
        let mut seed = 99u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut out = Vec::new();
        for i in -6i32..=6 {
            for j in -6i32..=6 {
                let (x, y) = (
                    i as f64 * dp + 0.3 * dp * next(),
                    j as f64 * dp + 0.3 * dp * next(),
                );
                let r = x.hypot(y);
                if (i, j) != (0, 0) && r < k.support() {
                    out.push(((-x, -y), k.grad_factor(r)));
                }
            }
        }
        out
    }

    #[test]
    fn difference_form_is_exact_for_a_linear_pressure() {
        let (near, vol) = (support(), DP * DP);
        let mut m = Moment::default();
        for &(rij, f) in &near {
            m.add(vol, rij, f);
        }
        let b = m.inverse(0.25).unwrap();
        let (rho, grad_p) = (1000.0, (120.0, -9810.0));
        let pressure = |r: (f64, f64)| 5000.0 + grad_p.0 * r.0 + grad_p.1 * r.1;
        let mut acc = (0.0, 0.0);
        for &(rij, f) in &near {
            let pj = pressure((-rij.0, -rij.1));
            let a =
                difference_pressure_acceleration(vol, (5000.0, pj), rho, b, (rij.0 * f, rij.1 * f));
            acc.0 -= a.0;
            acc.1 -= a.1;
        }
        let want = (-grad_p.0 / rho, -grad_p.1 / rho);
        assert!(
            (acc.0 - want.0).abs() < 1e-10 && (acc.1 - want.1).abs() < 1e-10,
            "{acc:?}"
        );
    }

    #[test]
    fn pair_correction_is_symmetric_and_inverts_the_mean() {
        let (a, b) = ([1.1, 0.05, 0.9], [0.95, -0.02, 1.05]);
        let (ab, ba) = (
            pair_correction(a, b).unwrap(),
            pair_correction(b, a).unwrap(),
        );
        assert_eq!(ab, ba);
        let m = [1.025, 0.015, 0.975];
        let prod = [
            m[0] * ab[0] + m[1] * ab[1],
            m[0] * ab[1] + m[1] * ab[2],
            m[1] * ab[1] + m[2] * ab[2],
        ];
        for (got, want) in prod.iter().zip([1.0, 0.0, 1.0]) {
            assert!((got - want).abs() < 1e-12, "{prod:?}");
        }
        assert_eq!(pair_correction([1.0, 1.0, 1.0], [1.0, 1.0, 1.0]), None);
    }

    /// det A over the fluid and over fluid and walls of a particle `row` rows (0: the first)
    /// above a bed of wall rows, or below a free surface, on a square lattice of spacing DP
    /// with the Wendland kernel at h'/dp = 1.5.
    fn lattice_dets(row: i32, surface: bool) -> (f64, f64) {
        let k = WendlandC2::new(1.5 * DP);
        let (mut fluid, mut total) = (Moment::default(), Moment::default());
        for i in -4i32..=4 {
            for j in -4i32..=4 {
                let r = (i as f64).hypot(j as f64) * DP;
                if (i, j) == (0, 0) || r >= k.support() {
                    continue;
                }
                let rij = (-(i as f64) * DP, -(j as f64) * DP);
                let f = k.grad_factor(r);
                // Rows j below the particle are fluid down to the bed; above it, up to the
                // surface. Behind the bed, wall particles fill the kernel; above the
                // surface, nothing.
                let is_fluid = if surface { j <= row } else { j >= -row };
                if is_fluid {
                    fluid.add(DP * DP, rij, f);
                }
                if is_fluid || !surface {
                    total.add(DP * DP, rij, f);
                }
            }
        }
        (fluid.det(), total.det())
    }

    /// With `correction_near_walls` the rule admits the second row off a wall and no more; the
    /// first row against a wall and the surface's two rows keep Eq. (12) either way.
    #[test]
    fn the_near_wall_rule_admits_the_second_row_off_a_wall_only() {
        let interior = |row, surface, near_walls| {
            let (fluid, total) = lattice_dets(row, surface);
            is_interior(fluid, total, near_walls)
        };
        for near_walls in [false, true] {
            assert!(!interior(0, false, near_walls), "the row against the bed");
            assert!(!interior(0, true, near_walls), "the surface row");
            assert!(!interior(1, true, near_walls), "the surface's second row");
            assert!(interior(2, false, near_walls) && interior(2, true, near_walls));
        }
        assert!(
            !interior(1, false, false) && interior(1, false, true),
            "the bed's second row"
        );
    }
}
