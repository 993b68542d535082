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
///
/// `filtered` puts the velocity's particle-scale part ṽ = v − ⟨v⟩ in place of q_ij, so
/// q_ij = ṽ_i − ṽ_j, with ⟨v⟩_i the kernel (Shepard) average of the fluid's velocity over i's
/// support, i included (a [`KernelAverage`](super::kernel::KernelAverage)). The viscosity then
/// acts on the scales the kernel does not resolve and hardly on the flow it does, as the
/// variational multiscale method puts the dissipation in the unresolved scales alone (Hughes,
/// Mazzei & Jansen 2000, Comput. Vis. Sci. 3, 47–59; the spectral vanishing viscosity of
/// Tadmor 1989 is the same idea in Fourier space).
///
/// Why: the consistent gradients need a viscosity to keep the particle arrangement calm (a
/// tank at rest drifts without one), and on the whole velocity that viscosity damps a wave by
/// Lamb's 2 ν k² / c_g per metre, 2.25 %/λ at kh 2.0 in a 0.2 m tank at ν = 1e-4. On a wave of
/// wavenumber k the filter passes 1 − Ŵ(k) ≈ k² σ²/2, with σ² = 0.278 h'² the Wendland C2
/// kernel's second moment per direction: 7e-4 at kh 2.0 and the suite's dp = 0.0047 m (k h' =
/// 0.07), while disorder of wavelength 4 dp keeps about half. Near the surface, where the
/// support is cut, the average is biased and the wave keeps more than that.
///
/// The term stays a sum of pair terms odd in i, j, so momentum is kept exactly; its power has
/// no sign (ṽ ≠ v), so unlike the plain term it is not dissipative by construction
/// (docs/validation-notes.md measures what that does at rest). ⟨v⟩ is the average of the last
/// evaluation that advanced the state, summed inside the pair loop rather than in a pass of its
/// own (the particles have moved by a small fraction of dp since).
#[derive(Debug, Clone, Copy)]
pub struct LaminarViscosity {
    /// Kinematic viscosity ν, m²/s.
    pub nu: f64,
    /// η² = 0.01 h'², m².
    pub eta2: f64,
    /// Act on v − ⟨v⟩ rather than v.
    pub filtered: bool,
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

impl ViscousTerm {
    /// Whether this is the filtered laminar viscosity, which reads and sums ⟨v⟩.
    pub fn is_filtered(&self) -> bool {
        matches!(self, ViscousTerm::Laminar(l) if l.filtered)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kernel::{Kernel, KernelAverage, WendlandC2};

    /// Spacing of the test lattice, m.
    const DP: f64 = 0.01;

    /// The laminar viscous acceleration of the lattice's middle particle for the velocity
    /// field `v(i, j)` of a square lattice of spacing DP, plain and filtered (⟨v⟩ summed over
    /// each neighbour's own support as the pair loop sums it).
    fn acceleration(v: impl Fn(i32, i32) -> (f64, f64)) -> ((f64, f64), (f64, f64)) {
        let (rho, vol) = (1000.0, DP * DP);
        let k = WendlandC2::new(1.5 * DP);
        let reach = (k.support() / DP).ceil() as i32;
        let r_of = |di: i32, dj: i32| (di as f64 * DP, dj as f64 * DP);
        let average = |i: i32, j: i32| {
            let mut a = KernelAverage::default();
            for di in -reach..=reach {
                for dj in -reach..=reach {
                    let r = r_of(di, dj);
                    let r = r.0.hypot(r.1);
                    if r < k.support() {
                        a.add(vol * k.w(r), v(i + di, j + dj));
                    }
                }
            }
            a.mean()
        };
        let lv = LaminarViscosity {
            nu: 1e-3,
            eta2: 0.01 * (1.5 * DP) * (1.5 * DP),
            filtered: true,
        };
        let (a_0, v_0) = (average(0, 0), v(0, 0));
        let (mut plain, mut filtered) = ((0.0, 0.0), (0.0, 0.0));
        for di in -reach..=reach {
            for dj in -reach..=reach {
                let rij = r_of(-di, -dj);
                let r2 = rij.0 * rij.0 + rij.1 * rij.1;
                if r2 == 0.0 || r2 >= k.support().powi(2) {
                    continue;
                }
                let c = lv.coefficient(rho * vol, r2 * k.grad_factor(r2.sqrt()), r2, rho, rho);
                let (v_j, a_j) = (v(di, dj), average(di, dj));
                let q = (v_0.0 - v_j.0, v_0.1 - v_j.1);
                plain = (plain.0 + c * q.0, plain.1 + c * q.1);
                let qf = (q.0 - (a_0.0 - a_j.0), q.1 - (a_0.1 - a_j.1));
                filtered = (filtered.0 + c * qf.0, filtered.1 + c * qf.1);
            }
        }
        (plain, filtered)
    }

    /// The filtered viscosity's claim: it hardly acts on a flow the kernel resolves and acts
    /// on the particle-scale disorder nearly as the plain one does. A shear wave of 40 dp
    /// (k h' = 0.24: 1 − Ŵ(k) ≈ 0.139 (k h')² = 0.008) and a checkerboard of ±1 m/s.
    #[test]
    fn filtered_viscosity_spares_the_resolved_flow_and_damps_the_disorder() {
        let k = 2.0 * std::f64::consts::PI / (40.0 * DP);
        let shear = |_: i32, j: i32| ((k * j as f64 * DP + 0.3).sin(), 0.0);
        let (plain, filtered) = acceleration(shear);
        // The plain Morris term gives ν ∇²v = −ν k² v here.
        let want = -1e-3 * k * k * 0.3f64.sin();
        assert!(
            (plain.0 / want - 1.0).abs() < 0.05,
            "{plain:?} against {want}"
        );
        let ratio = filtered.0 / plain.0;
        println!("resolved shear: filtered/plain = {ratio:.5}");
        assert!(
            ratio.abs() < 0.02,
            "resolved shear: filtered/plain = {ratio}"
        );
        let checkerboard = |i: i32, j: i32| (if (i + j) % 2 == 0 { 1.0 } else { -1.0 }, 0.0);
        let (plain, filtered) = acceleration(checkerboard);
        let ratio = filtered.0 / plain.0;
        println!("checkerboard: filtered/plain = {ratio:.4}");
        assert!(
            plain.0 < 0.0 && ratio > 0.8,
            "checkerboard: plain {plain:?}, filtered/plain = {ratio}"
        );
    }
}
