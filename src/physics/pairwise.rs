//! The filtered pair-averaged form's pair loop with every optional term on ([`every_term_on`]:
//! `consistent` from its second evaluation), each pair worked out once for both particles.
//!
//! Why: in the gather form of [`super::rates`] each particle sums its own neighbours, so every
//! pair is worked out twice, once from each side, though most of the work is the same both
//! times: the square root, the kernel and its gradient, the pair correction inv((A_i + A_j)/2)
//! with its determinant and division, the compatible continuity's v_ij·G_ij, and the
//! coefficients of the diffusion and the viscosity. Here the particle that comes first in cell
//! order works the pair out and adds both particles' shares; each share is the gather form's
//! term for that particle:
//! - continuity (Eq. 11 with G_ij): m_j v_ij·G_ij to i and m_i v_ij·G_ij to j (v_ji·G_ji is the
//!   same product, since G_ji = −G_ij: the pair's correction is symmetric);
//! - density diffusion: D_ij V_j to i and −D_ij V_i to j, D_ij odd in ψ_i − ψ_j;
//! - the filtered laminar viscosity: k_ij m_j q_ij to i and −k_ij m_i q_ij to j;
//! - pressure: −m_j (p_i/ρ_i² + p_j/ρ_j²) G_ij to i, the same with m_i and +G_ij to j, and each
//!   particle's share of the remainder ∇W − G_ij;
//! - the kernel averages: weight V_j W_ij for j's R and v in i's, V_i W_ij for i's in j's; the
//!   moment matrices, V_j and V_i times the same r_ij ⊗ r_ij.
//!
//! The sums are the gather form's up to their order, which is a different one, so the results
//! agree to rounding, not bit for bit (`the_pairwise_loop_agrees_with_the_gather_loop`).
//!
//! Determinism: the sums are written by tasks over groups of `GROUP` (4) lines of cells (columns:
//! see [`crate::neighbours::CellOrder`]). A particle's pairs reach at most
//! [`REACH`] lines beyond its own, so the lines a task writes end before the next group but one
//! begins. The even groups run first, in parallel, then the odd ones: every particle's sums
//! take their terms in an order fixed by the grid alone, whatever the thread count.

use rayon::prelude::*;

use super::density_diffusion::DensityDiffusion;
use super::kernel_correction::Moment;
use super::rates::{
    add_wall_terms, every_term_on, pair_gradient, particle_scale, Lagged, Moments, Neighbour, Own,
    Rate, Terms,
};
use super::viscosity::LaminarViscosity;
use crate::neighbours::{CellGrid, REACH};
use crate::particles::Particles;
use crate::physics::kernel::Kernel;

/// Lines of cells per task. At least [`REACH`], so that tasks two groups apart never write the
/// same particle; small, so that a flume's columns make many tasks of even size.
const GROUP: usize = 4;

/// What the pairs add up for one particle, in cell order. Each is the sum of the gather
/// form's name (see [`super::rates`]) over the particle's neighbours.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairSums {
    /// Dρ_i/Dt: continuity and diffusion.
    drho: f64,
    /// The pressure and viscous accelerations.
    a: (f64, f64),
    /// A_i over the fluid.
    moment: Moment,
    /// The remainder R_i.
    remainder: (f64, f64),
    /// Σ_j V_j W_ij, particle i's own included.
    weight: f64,
    /// Σ_j V_j W_ij R_j and Σ_j V_j W_ij v_j (the last evaluation's R; the velocity now).
    remainder_sum: (f64, f64),
    velocity_sum: (f64, f64),
}

impl PairSums {
    fn add(&mut self, o: &PairSums) {
        self.drho += o.drho;
        self.a.0 += o.a.0;
        self.a.1 += o.a.1;
        self.moment.xx += o.moment.xx;
        self.moment.xy += o.moment.xy;
        self.moment.yy += o.moment.yy;
        self.remainder.0 += o.remainder.0;
        self.remainder.1 += o.remainder.1;
        self.weight += o.weight;
        self.remainder_sum.0 += o.remainder_sum.0;
        self.remainder_sum.1 += o.remainder_sum.1;
        self.velocity_sum.0 += o.velocity_sum.0;
        self.velocity_sum.1 += o.velocity_sum.1;
    }

    /// Add `f` with weight `w` to both kernel averages' sums.
    #[inline(always)]
    fn average(&mut self, w: f64, remainder: (f64, f64), v: (f64, f64)) {
        self.weight += w;
        self.remainder_sum.0 += w * remainder.0;
        self.remainder_sum.1 += w * remainder.1;
        self.velocity_sum.0 += w * v.0;
        self.velocity_sum.1 += w * v.1;
    }
}

/// The terms of the pair loop that [`every_term_on`] fixes, and the kernel's constants.
struct PairTerms<K: Kernel> {
    kernel: K,
    diffusion: DensityDiffusion,
    viscosity: LaminarViscosity,
    /// The support radius squared, and W(0) for each particle's own weight in the averages.
    support2: f64,
    w0: f64,
}

/// [`super::rates::fluid_rates`] where [`every_term_on`] holds, with the filtered laminar
/// viscosity `viscosity`: each particle's rate and [`Moments`] by particle index into `out`
/// and `moments`.
#[allow(clippy::too_many_arguments)]
pub fn filtered_rates<K: Kernel>(
    terms: &Terms<K>,
    viscosity: LaminarViscosity,
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    own: Own,
    out: &mut Vec<Rate>,
    moments: &mut Vec<Moments>,
) {
    debug_assert!(every_term_on(terms, own));
    debug_assert_eq!(packed.len(), own.lagged.len());
    let pair_terms = PairTerms {
        kernel: terms.kernel,
        diffusion: terms.diffusion,
        viscosity,
        support2: terms.kernel.support().powi(2),
        w0: terms.kernel.w(0.0),
    };
    let sums = pair_terms.sums(grid, packed, own.lagged);
    // The cell-order position of each particle.
    let mut position = vec![0u32; packed.len()];
    for (q, nj) in packed.iter().enumerate() {
        position[nj.index as usize] = q as u32;
    }
    (0..p.len())
        .into_par_iter()
        .map(|i| finish(terms, p, own, i, &sums[position[i] as usize]))
        .unzip_into_vecs(out, moments);
}

impl<K: Kernel> PairTerms<K> {
    /// Every particle's [`PairSums`], in cell order: the groups of lines of one colour in
    /// parallel, then those of the other.
    fn sums(&self, grid: &CellGrid, packed: &[Neighbour], lagged: &[Lagged]) -> Vec<PairSums> {
        let mut sums = vec![PairSums::default(); packed.len()];
        for colour in 0..2 {
            tasks(&mut sums, grid, colour).into_par_iter().for_each(
                |Task { particles, written }| {
                    let first = particles.start;
                    for q in particles {
                        self.particle(grid, (packed, lagged), q, (first, &mut *written));
                    }
                },
            );
        }
        sums
    }

    /// The pairs of the particle at cell-order position q with the particles after it, each
    /// particle's share added to `written`, the sums from position `first` on.
    #[inline]
    fn particle(
        &self,
        grid: &CellGrid,
        (packed, lagged): (&[Neighbour], &[Lagged]),
        q: usize,
        (first, written): (usize, &mut [PairSums]),
    ) {
        let (ni, li) = (&packed[q], &lagged[q]);
        let a_i = li.interior.then_some(li.moment);
        let mut si = PairSums::default();
        si.average(self.w0 * li.volume, li.remainder, (ni.vx, ni.vy));
        grid.for_each_range_after(q, ni.x, ni.y, |a, b| {
            for (k, (nj, lj)) in packed[a..b].iter().zip(&lagged[a..b]).enumerate() {
                let rij = (ni.x - nj.x, ni.y - nj.y);
                let r2 = rij.0 * rij.0 + rij.1 * rij.1;
                if r2 < self.support2 && r2 > 0.0 {
                    let sj = &mut written[a + k - first];
                    self.pair((ni, li, a_i), (nj, lj), rij, r2, &mut si, sj);
                }
            }
        });
        written[q - first].add(&si);
    }

    /// Work out the pair (i, j), r_ij = r_i − r_j with |r_ij|² = r2, and add each particle's
    /// share to its sums. `a_i`: A_i where i is interior.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn pair(
        &self,
        (ni, li, a_i): (&Neighbour, &Lagged, Option<[f64; 3]>),
        (nj, lj): (&Neighbour, &Lagged),
        rij: (f64, f64),
        r2: f64,
        si: &mut PairSums,
        sj: &mut PairSums,
    ) {
        let r = r2.sqrt();
        let f = self.kernel.grad_factor(r);
        let grad = (rij.0 * f, rij.1 * f);
        let g = pair_gradient(a_i, lj, grad, 1.0);
        let (m_i, m_j) = (ni.mass, nj.mass);
        let (vol_i, vol_j) = (li.volume, lj.volume);
        let vij = (ni.vx - nj.vx, ni.vy - nj.vy);
        let vg = vij.0 * g.0 + vij.1 * g.1;
        let d = self
            .diffusion
            .scaled(ni.diffused - nj.diffused, r2 * f, r2, 1.0);
        si.drho += m_j * vg + d * vol_j;
        sj.drho += m_i * vg - d * vol_i;
        // The viscosity per unit mass of the other particle, and the pressure coefficient.
        let k = self.viscosity.coefficient(1.0, r2 * f, r2, ni.rho, nj.rho);
        let q = particle_scale(vij, Some(li.velocity_average), lj);
        let s = ni.p_over_rho2 + nj.p_over_rho2;
        let (c_i, c_j) = (m_j * s, m_i * s);
        let (k_i, k_j) = (k * m_j, k * m_i);
        si.a.0 += k_i * q.0 - c_i * g.0;
        si.a.1 += k_i * q.1 - c_i * g.1;
        sj.a.0 += c_j * g.0 - k_j * q.0;
        sj.a.1 += c_j * g.1 - k_j * q.1;
        let rest = (grad.0 - g.0, grad.1 - g.1);
        si.remainder.0 += c_i * rest.0;
        si.remainder.1 += c_i * rest.1;
        sj.remainder.0 -= c_j * rest.0;
        sj.remainder.1 -= c_j * rest.1;
        si.moment.add(vol_j, rij, f);
        sj.moment.add(vol_i, rij, f);
        let w = self.kernel.w(r);
        si.average(w * vol_j, lj.remainder, (nj.vx, nj.vy));
        sj.average(w * vol_i, li.remainder, (ni.vx, ni.vy));
    }
}

/// One group of [`GROUP`] lines: the cell-order positions of its particles, and the sums it
/// writes, from the first of those positions to the end of the [`REACH`] lines after the group.
struct Task<'a> {
    particles: std::ops::Range<usize>,
    written: &'a mut [PairSums],
}

/// The tasks of one colour (0 or 1), the groups of lines of that colour: their sums are
/// disjoint.
fn tasks<'a>(sums: &'a mut [PairSums], grid: &CellGrid, colour: usize) -> Vec<Task<'a>> {
    let lines = grid.lines().0;
    let line_start = |l: usize| grid.line_start(l.min(lines));
    let mut tasks = Vec::new();
    let (mut rest, mut offset) = (sums, 0);
    for g in (colour..lines.div_ceil(GROUP)).step_by(2) {
        let first = g * GROUP;
        let (start, end) = (line_start(first), line_start(first + GROUP + REACH));
        let (_, tail) = rest.split_at_mut(start - offset);
        let (written, tail) = tail.split_at_mut(end - start);
        (rest, offset) = (tail, end);
        tasks.push(Task {
            particles: start..line_start(first + GROUP),
            written,
        });
    }
    tasks
}

/// Particle i's rate and [`Moments`] from its pair sums `s`: the ordering term (the remainder
/// less its kernel average), gravity, and the walls' terms.
fn finish<K: Kernel>(
    terms: &Terms<K>,
    p: &Particles,
    own: Own,
    i: usize,
    s: &PairSums,
) -> (Rate, Moments) {
    let mean = |(x, y): (f64, f64)| (x / s.weight, y / s.weight);
    let remainder_mean = mean(s.remainder_sum);
    let mut r = Rate {
        drho: s.drho,
        ax: s.a.0 - (s.remainder.0 - remainder_mean.0),
        ay: s.a.1 - (s.remainder.1 - remainder_mean.1) - terms.gravity,
        flap_moment: 0.0,
    };
    let mut total = s.moment;
    add_wall_terms(terms, p, own, i, &mut r, Some(&mut total));
    let moments = Moments {
        total,
        fluid: s.moment,
        remainder: s.remainder,
        velocity_average: mean(s.velocity_sum),
    };
    (r, moments)
}
