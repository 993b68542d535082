//! The pair loop: every term of the scheme summed over one particle's neighbours, in gather
//! form (each particle sums its own neighbours in a fixed order), so the result is identical
//! whatever the thread count. `consistent`'s loop, from its second evaluation, works each pair
//! out once for both particles instead ([`super::pairwise`]).

use rayon::prelude::*;

use super::continuity::continuity;
use super::density_diffusion::{DensityDiffusion, GradientSums};
use super::kernel_correction::{apply, Moment, IDENTITY};
use super::momentum::{
    corrected_pressure_acceleration, difference_pressure_acceleration, is_interior, pair_corrected,
    pair_correction, pressure_coefficient, PressureForm, PAIR_CORRECTION_STRENGTH,
};
use super::pairwise;
use super::penalty::Penalty;
use super::shifting::{renormalisation, SupportSums};
use super::viscosity::{LaminarViscosity, ViscousTerm};
use crate::geometry::TankWalls;
use crate::neighbours::CellGrid;
use crate::particles::Particles;
use crate::particles::KIND_FLAP;
use crate::physics::kernel::{Kernel, KernelAverage};
use crate::physics::wall_particles::WallParticles;

/// Rates of change of one particle, and what it does to the flap.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rate {
    pub ax: f64,
    pub ay: f64,
    pub drho: f64,
    /// Moment this particle exerts on the flap about the hinge, N·m per m, + in the +angle sense.
    pub flap_moment: f64,
}

/// A fluid neighbour's data, packed in cell order so the pair loop reads it contiguously.
#[derive(Debug, Clone, Copy, Default)]
pub struct Neighbour {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub rho: f64,
    pub mass: f64,
    pub p_over_rho2: f64,
    /// The density-diffusion quantity ψ.
    pub diffused: f64,
    /// Index in the particle arrays.
    pub index: u32,
}

/// Pack the fluid particles in the grid's cell order.
pub fn pack(
    grid: &CellGrid,
    p: &Particles,
    p_over_rho2: &[f64],
    diffused: &[f64],
    out: &mut Vec<Neighbour>,
) {
    grid.cell_order()
        .par_iter()
        .map(|&j| {
            let j = j as usize;
            Neighbour {
                x: p.x[j],
                y: p.y[j],
                vx: p.vx[j],
                vy: p.vy[j],
                rho: p.rho[j],
                mass: p.mass[j],
                p_over_rho2: p_over_rho2[j],
                diffused: diffused[j],
                index: j as u32,
            }
        })
        .collect_into_vec(out);
}

/// What the consistent pressure gradients and the filtered viscosity read of a fluid neighbour
/// from the last evaluation, packed in the same cell order as [`Neighbour`]: the pair loop then
/// reads it alongside, where reading it by particle index cost a bounds check and an address
/// per field and pair (5 % of `consistent`'s instructions per step). A struct of its own so that
/// the schemes that need none of it keep [`Neighbour`] at 72 bytes.
#[derive(Debug, Clone, Copy, Default)]
pub struct Lagged {
    /// A_j (xx, xy, yy) over fluid and walls, as in [`Support::moment`].
    pub moment: [f64; 3],
    /// [`Support::interior`].
    pub interior: bool,
    /// The filtered form's remainder R_j (zero where there is none yet).
    pub remainder: (f64, f64),
    /// The filtered viscosity's ⟨v⟩_j (zero where there is none yet).
    pub velocity_average: (f64, f64),
    /// V_j = m_j/ρ_j at the current density, not lagged: a division per particle rather than
    /// one per pair.
    pub volume: f64,
}

impl Lagged {
    /// A neighbour's data where there is none.
    const NONE: Lagged = Lagged {
        moment: [0.0; 3],
        interior: false,
        remainder: (0.0, 0.0),
        velocity_average: (0.0, 0.0),
        volume: 0.0,
    };
}

/// Pack the supports, remainders and velocity averages (by particle index, as in [`Own`]) in
/// the grid's cell order, each zero where there is none, with the particles' volumes.
pub fn pack_lagged(
    grid: &CellGrid,
    p: &Particles,
    support: &[Support],
    remainder: &[(f64, f64)],
    velocity_average: &[(f64, f64)],
    out: &mut Vec<Lagged>,
) {
    grid.cell_order()
        .par_iter()
        .map(|&j| {
            let j = j as usize;
            let support = support.get(j);
            Lagged {
                moment: support.map_or([0.0; 3], |s| s.moment),
                interior: support.is_some_and(|s| s.interior),
                remainder: remainder.get(j).copied().unwrap_or_default(),
                velocity_average: velocity_average.get(j).copied().unwrap_or_default(),
                volume: p.mass[j] / p.rho[j],
            }
        })
        .collect_into_vec(out);
}

/// Call `f(neighbour, r_ij, r_ij²)` for every other fluid particle within the kernel support of
/// particle i (support² = `support2`), in the packed (cell) order.
#[inline]
fn for_each_fluid_neighbour(
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    i: usize,
    support2: f64,
    mut f: impl FnMut(&Neighbour, (f64, f64), f64),
) {
    let (xi, yi) = (p.x[i], p.y[i]);
    grid.for_each_range_near(xi, yi, |a, b| {
        for nj in &packed[a..b] {
            let rij = (xi - nj.x, yi - nj.y);
            let r2 = rij.0 * rij.0 + rij.1 * rij.1;
            // r² > 0 also leaves out particle i itself.
            if r2 < support2 && r2 > 0.0 {
                f(nj, rij, r2);
            }
        }
    });
}

/// [`for_each_fluid_neighbour`], handing `f` the neighbour's [`Lagged`] data as well (`lagged`
/// is packed like `packed`).
#[inline]
fn for_each_fluid_neighbour_lagged(
    grid: &CellGrid,
    (packed, lagged): (&[Neighbour], &[Lagged]),
    p: &Particles,
    i: usize,
    support2: f64,
    mut f: impl FnMut(&Neighbour, &Lagged, (f64, f64), f64),
) {
    // A shorter `lagged` would end the zip early and drop neighbours.
    debug_assert_eq!(packed.len(), lagged.len());
    let (xi, yi) = (p.x[i], p.y[i]);
    grid.for_each_range_near(xi, yi, |a, b| {
        for (nj, lj) in packed[a..b].iter().zip(&lagged[a..b]) {
            let rij = (xi - nj.x, yi - nj.y);
            let r2 = rij.0 * rij.0 + rij.1 * rij.1;
            // r² > 0 also leaves out particle i itself.
            if r2 < support2 && r2 > 0.0 {
                f(nj, lj, rij, r2);
            }
        }
    });
}

/// Call `f(j, r_ij, r_ij²)` for every wall particle j within the kernel support of the point
/// (xi, yi) (support² = `support2`).
#[inline]
fn for_each_wall_neighbour(
    w: &WallParticles,
    wgrid: &CellGrid,
    (xi, yi): (f64, f64),
    support2: f64,
    mut f: impl FnMut(usize, (f64, f64), f64),
) {
    wgrid.for_each_near(xi, yi, |j| {
        let rij = (xi - w.x[j], yi - w.y[j]);
        let r2 = rij.0 * rij.0 + rij.1 * rij.1;
        if r2 < support2 && r2 > 0.0 {
            f(j, rij, r2);
        }
    });
}

/// The renormalised gradient ∇ψ^L of every fluid particle (Antuono et al. 2010), by particle
/// index into `out`.
pub fn diffusion_gradients<K: Kernel>(
    kernel: &K,
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    diffused: &[f64],
    out: &mut Vec<(f64, f64)>,
) {
    let support2 = kernel.support().powi(2);
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            let mut sums = GradientSums::default();
            for_each_fluid_neighbour(grid, packed, p, i, support2, |nj, rij, r2| {
                let f = kernel.grad_factor(r2.sqrt());
                sums.add(nj.mass / nj.rho, rij, f, nj.diffused - diffused[i]);
            });
            sums.gradient()
        })
        .collect_into_vec(out);
}

/// The kernel gradient correction B_i of every fluid particle, from its fluid and wall
/// neighbours (see [`kernel_correction`](super::kernel_correction)), by particle index into
/// `out`. A pass of its own, for a state with no previous evaluation; after that the pair loop
/// sums A_i as it goes.
pub fn correction_matrices<K: Kernel>(
    kernel: &K,
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    walls: Option<(&WallParticles, &CellGrid)>,
    strength: f64,
    out: &mut Vec<[f64; 3]>,
) {
    let support2 = kernel.support().powi(2);
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            let (xi, yi) = (p.x[i], p.y[i]);
            let mut a = Moment::default();
            let mut add = |vol: f64, rij: (f64, f64), r2: f64| {
                a.add(vol, rij, kernel.grad_factor(r2.sqrt()));
            };
            for_each_fluid_neighbour(grid, packed, p, i, support2, |nj, rij, r2| {
                add(nj.mass / nj.rho, rij, r2);
            });
            if let Some((w, wgrid)) = walls {
                for_each_wall_neighbour(w, wgrid, (xi, yi), support2, |j, rij, r2| {
                    add(w.mass / w.rho[j], rij, r2);
                });
            }
            a.correction(strength)
        })
        .collect_into_vec(out);
}

/// The [`SupportSums`] of every fluid particle (see [`super::shifting`]), by particle index
/// into `out`: one pass over the fluid and wall neighbours at the particles' current
/// positions. `packed` must hold the fluid at those positions; its densities and velocities
/// may be the integrator's prediction for them (they differ from the final ones by O(dt²)).
pub fn support_sums<K: Kernel>(
    kernel: &K,
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    walls: Option<(&WallParticles, &CellGrid)>,
    dp: f64,
    out: &mut Vec<SupportSums>,
) {
    let support2 = kernel.support().powi(2);
    let w0 = kernel.w(dp);
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            let (xi, yi) = (p.x[i], p.y[i]);
            let (rho_i, vxi, vyi) = (p.rho[i], p.vx[i], p.vy[i]);
            let mut s = SupportSums::default();
            for_each_fluid_neighbour(grid, packed, p, i, support2, |nj, rij, r2| {
                let r = r2.sqrt();
                let (f, vol) = (kernel.grad_factor(r), nj.mass / nj.rho);
                s.add_geometry(vol, rij, f, kernel.w(r) / w0);
                let du = (nj.vx - vxi, nj.vy - vyi);
                s.add_fields(vol, rij, f, nj.rho - rho_i, du);
            });
            s.fluid_moment = s.moment;
            if let Some((w, wgrid)) = walls {
                for_each_wall_neighbour(w, wgrid, (xi, yi), support2, |j, rij, r2| {
                    let r = r2.sqrt();
                    let vol = w.mass / w.rho[j];
                    s.add_wall(vol, rij, kernel.grad_factor(r), kernel.w(r) / w0);
                });
            }
            s
        })
        .collect_into_vec(out);
}

/// Whether each fluid particle has a surface particle ([`SupportSums::is_surface`]) among its
/// fluid neighbours, by particle index into `out`.
pub fn near_surface<K: Kernel>(
    kernel: &K,
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    sums: &[SupportSums],
    out: &mut Vec<bool>,
) {
    let support2 = kernel.support().powi(2);
    let surface: Vec<bool> = sums.par_iter().map(SupportSums::is_surface).collect();
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            let mut near = false;
            for_each_fluid_neighbour(grid, packed, p, i, support2, |nj, _, _| {
                near |= surface[nj.index as usize];
            });
            near
        })
        .collect_into_vec(out);
}

/// What the consistent pressure gradients need of one particle, from its [`SupportSums`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Support {
    /// A_i (xx, xy, yy), fluid and walls.
    pub moment: [f64; 3],
    /// A_i⁻¹ (or I where A_i is near singular).
    pub inverse: [f64; 3],
    /// The particle takes the consistent gradients' correction ([`is_interior`]): the fluid
    /// alone fills the kernel, away from the surface and the walls, or with
    /// `physics.correction_near_walls` fluid and walls together do, from the second row off
    /// a wall.
    pub interior: bool,
}

impl Support {
    /// The support read of a particle's [`SupportSums`].
    pub fn of_sums(s: &SupportSums, near_walls: bool) -> Self {
        Support::of_moments(s.moment, s.fluid_moment, near_walls)
    }

    /// The support of a particle with moment matrices `total` (fluid and walls) and `fluid`.
    pub fn of_moments(total: Moment, fluid: Moment, near_walls: bool) -> Self {
        Support::new(total, is_interior(fluid.det(), total.det(), near_walls))
    }

    /// The support of a particle with moment matrix `a` over fluid and walls; A⁻¹ follows from
    /// it, so a checkpoint holds only `a` and `interior`.
    pub fn new(a: Moment, interior: bool) -> Self {
        Support {
            moment: [a.xx, a.xy, a.yy],
            inverse: renormalisation(&a),
            interior,
        }
    }
}

/// A particle's kernel moment matrix A_i (see [`super::kernel_correction`]) over its fluid
/// and wall neighbours, and over its fluid neighbours alone, as the pair loop sums them; for
/// the filtered pair-averaged form the remainder R_i of Eq. (12) that its correction removed
/// (see [`PressureForm::PairAveragedFiltered`]; zero otherwise); and for the filtered laminar
/// viscosity the kernel average ⟨v⟩_i of the velocity (zero otherwise).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    pub total: Moment,
    pub fluid: Moment,
    pub remainder: (f64, f64),
    pub velocity_average: (f64, f64),
}

/// The wall treatment the pair loop applies.
#[derive(Clone, Copy)]
pub enum WallTerm<'a> {
    /// Algorithm 1's springs on the tank's half-planes.
    Penalty(Penalty, &'a TankWalls),
    /// Wall particles (Adami et al. 2012) with their own neighbour grid.
    Particles(&'a WallParticles, &'a CellGrid),
}

/// Everything the pair loop needs besides the fluid: the scheme's terms.
#[derive(Clone, Copy)]
pub struct Terms<'a, K: Kernel> {
    pub kernel: K,
    pub viscosity: ViscousTerm,
    pub diffusion: DensityDiffusion,
    pub wall: WallTerm<'a>,
    pub gravity: f64,
    pub pressure: PressureForm,
}

/// The fluid particles' own data the pair loop needs besides their positions and velocities.
#[derive(Clone, Copy)]
pub struct Own<'a> {
    /// p_i/ρ_i².
    pub p_over_rho2: &'a [f64],
    /// The density-diffusion quantity ψ_i.
    pub diffused: &'a [f64],
    /// ∇ψ^L by particle index, or empty when the diffusion form does not use it. Kept out of
    /// [`Neighbour`], like B, so the default scheme does not carry it through the pair loop;
    /// a neighbour's is read by its index.
    pub gradient: &'a [(f64, f64)],
    /// B by particle index, or empty without kernel-gradient correction.
    pub correction: &'a [[f64; 3]],
    /// The supports the pair-averaged and difference forms need, by particle index (empty for
    /// the symmetric form).
    pub support: &'a [Support],
    /// The filtered form's remainder R of the last advancing evaluation, by particle index
    /// (empty for the other forms, and before the first evaluation): the field whose kernel
    /// average the ordering term subtracts (see [`PressureForm::PairAveragedFiltered`]).
    pub remainder: &'a [(f64, f64)],
    /// The filtered viscosity's ⟨v⟩ of the last advancing evaluation, by particle index (empty
    /// without it, and before the first evaluation: the viscosity then acts on v itself).
    pub velocity_average: &'a [(f64, f64)],
    /// The three fields above, packed in cell order by [`pack_lagged`] for the neighbours
    /// (empty where the scheme reads none of them).
    pub lagged: &'a [Lagged],
}

/// Compute the rate of every fluid particle into `out`; `packed` is the fluid [`pack`]ed in
/// `grid`'s cell order. With kernel gradient correction, a consistent pressure gradient or the
/// filtered viscosity, each particle's [`Moments`] go into `moments` (the next evaluation's
/// B_i, its [`Support`], ⟨v⟩); otherwise `moments` is left alone.
pub fn fluid_rates<K: Kernel>(
    terms: &Terms<K>,
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    own: Own,
    out: &mut Vec<Rate>,
    moments: &mut Vec<Moments>,
) {
    let all = 0..p.len();
    let lagged = !own.lagged.is_empty();
    match (terms.pressure, own.correction.is_empty()) {
        (PressureForm::Symmetric, true) if !terms.viscosity.is_filtered() => all
            .into_par_iter()
            .map(|i| particle_rate::<K, PLAIN, false>(terms, grid, packed, p, own, i).0)
            .collect_into_vec(out),
        (PressureForm::Symmetric, true) => all
            .into_par_iter()
            .map(|i| particle_rate::<K, PLAIN, true>(terms, grid, packed, p, own, i))
            .unzip_into_vecs(out, moments),
        (PressureForm::Symmetric, false) if lagged => all
            .into_par_iter()
            .map(|i| particle_rate::<K, CORRECTED, true>(terms, grid, packed, p, own, i))
            .unzip_into_vecs(out, moments),
        (PressureForm::Symmetric, false) => all
            .into_par_iter()
            .map(|i| particle_rate::<K, CORRECTED, false>(terms, grid, packed, p, own, i))
            .unzip_into_vecs(out, moments),
        (PressureForm::PairAveragedFiltered, _) => match filtered_viscosity(terms, own) {
            Some(viscosity) => {
                pairwise::filtered_rates(terms, viscosity, grid, packed, p, own, out, moments)
            }
            None => all
                .into_par_iter()
                .map(|i| particle_rate::<K, FILTERED, true>(terms, grid, packed, p, own, i))
                .unzip_into_vecs(out, moments),
        },
        _ => all
            .into_par_iter()
            .map(|i| particle_rate::<K, CONSISTENT, true>(terms, grid, packed, p, own, i))
            .unzip_into_vecs(out, moments),
    }
}

/// The filtered form's rates and moments by the gather loop, which [`fluid_rates`] takes only
/// for the first evaluation: what [`pairwise::filtered_rates`] must agree with to rounding.
#[cfg(test)]
pub fn filtered_rates_by_gather<K: Kernel>(
    terms: &Terms<K>,
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    own: Own,
) -> (Vec<Rate>, Vec<Moments>) {
    assert_eq!(terms.pressure, PressureForm::PairAveragedFiltered);
    (0..p.len())
        .map(|i| particle_rate::<K, FILTERED, true>(terms, grid, packed, p, own, i))
        .unzip()
}

// The pressure path of `particle_rate` is a constant parameter, fixed at compile time like the
// kernel, so that the default scheme's pair loop carries no per-pair test of the other paths
// (removing those tests took 5.8 % of the quickstart's instructions).

/// Whether the filtered form's pair loop has every optional term on, as the `consistent`
/// preset has them from its second evaluation: density diffusion without ∇ψ^L, the filtered
/// laminar viscosity, and the last evaluation's R and ⟨v⟩. [`pairwise::filtered_rates`]
/// then serves, which takes them all as on.
pub fn every_term_on<K: Kernel>(terms: &Terms<K>, own: Own) -> bool {
    filtered_viscosity(terms, own).is_some()
}

/// The filtered laminar viscosity where [`every_term_on`] holds.
fn filtered_viscosity<K: Kernel>(terms: &Terms<K>, own: Own) -> Option<LaminarViscosity> {
    let others_on = terms.diffusion.is_active()
        && own.gradient.is_empty()
        && !own.remainder.is_empty()
        && !own.velocity_average.is_empty();
    match terms.viscosity {
        ViscousTerm::Laminar(lv) if lv.filtered && others_on => Some(lv),
        _ => None,
    }
}

/// Eq. (12) as it stands.
const PLAIN: u8 = 0;
/// Eq. (12) with the kernel gradient correction B_i, summing A_i for the next evaluation.
const CORRECTED: u8 = 1;
/// The pair-averaged or difference form of `physics.pressure_gradient`, summing A_i over the
/// fluid and over fluid and walls (the next step's supports, and with kernel correction the
/// wall terms' B_i).
const CONSISTENT: u8 = 2;
/// The filtered pair-averaged form, summing A_i as [`CONSISTENT`] does.
const FILTERED: u8 = 3;

/// The rate of fluid particle i, and its kernel moment matrices (summed only with kernel
/// gradient correction or a consistent gradient; zero without). `LAGGED`: whether the
/// neighbours' [`Lagged`] data is read (`own.lagged` is then packed; without, the loop reads
/// none, so the default scheme's stays as it was).
#[inline]
fn particle_rate<K: Kernel, const PRESSURE: u8, const LAGGED: bool>(
    terms: &Terms<K>,
    grid: &CellGrid,
    packed: &[Neighbour],
    p: &Particles,
    own: Own,
    i: usize,
) -> (Rate, Moments) {
    let (p_over_rho2, diffused) = (own.p_over_rho2, own.diffused);
    let support2 = terms.kernel.support().powi(2);
    let (vxi, vyi) = (p.vx[i], p.vy[i]);
    let rho_i = p.rho[i];
    let gradient = own.gradient;
    let antuono = !gradient.is_empty();
    let grad_i = gradient.get(i).copied().unwrap_or_default();
    let b_i = own.correction.get(i).copied().unwrap_or(IDENTITY);
    let p_i = p_over_rho2[i] * rho_i * rho_i;
    let mut r = Rate::default();
    let mut moment = Moment::default();
    let mut remainder = (0.0, 0.0);
    let filtered = PRESSURE == FILTERED;
    // V_i W_ii, particle i's own weight in the kernel averages.
    let own_weight = || terms.kernel.w(0.0) * p.mass[i] / rho_i;
    // The filtered form's kernel average of the last R.
    let smoothing = filtered && !own.remainder.is_empty();
    let mut average = KernelAverage::default();
    if smoothing {
        average.add(own_weight(), own.remainder[i]);
    }
    // The filtered viscosity's: the last ⟨v⟩ it reads, and the new one it sums.
    let filtered_viscosity = terms.viscosity.is_filtered();
    let last_average = own.velocity_average.get(i).copied();
    let mut velocity_average = KernelAverage::default();
    if filtered_viscosity {
        velocity_average.add(own_weight(), (vxi, vyi));
    }
    let (mut visc_x, mut visc_y) = (0.0, 0.0);
    let por2_i = p_over_rho2[i];
    let diffusing = terms.diffusion.is_active();
    let psi_i = diffused[i];
    // Whether a neighbour's weight in the kernel averages is needed.
    let averaging = smoothing || filtered_viscosity;
    let s_i = own.support.get(i);
    // A_i where particle i takes the pair correction.
    let interior_moment = s_i.filter(|s| s.interior).map(|s| s.moment);
    // The pair terms of neighbour j, with its lagged data.
    let mut pair = |nj: &Neighbour, lj: &Lagged, rij: (f64, f64), r2: f64| {
        let r_ij = r2.sqrt();
        let f = terms.kernel.grad_factor(r_ij);
        let grad = (rij.0 * f, rij.1 * f);
        let vij = (vxi - nj.vx, vyi - nj.vy);
        let (m_j, rho_j) = (nj.mass, nj.rho);
        let vol_j = if LAGGED { lj.volume } else { m_j / rho_j };
        // V_j W_ij, the weight both kernel averages give neighbour j.
        let weight = if averaging {
            terms.kernel.w(r_ij) * vol_j
        } else {
            0.0
        };
        // The filtered form's pair gradient G_ij, in the continuity equation as in Eq. (12).
        let pair_grad = if filtered {
            pair_gradient(interior_moment, lj, grad, 1.0)
        } else {
            grad
        };
        r.drho += continuity(m_j, vij, pair_grad);
        if diffusing {
            let psi = (psi_i, nj.diffused);
            let difference = if antuono {
                let grad_j = gradient[nj.index as usize];
                let grad_sum = (grad_i.0 + grad_j.0, grad_i.1 + grad_j.1);
                terms.diffusion.difference(psi, grad_sum, rij)
            } else {
                psi.0 - psi.1
            };
            r.drho += terms.diffusion.scaled(difference, r2 * f, r2, vol_j);
        }
        let pi_ij = match terms.viscosity {
            ViscousTerm::Artificial(av) => av.pi(rij, vij, r2, rho_i, rho_j),
            ViscousTerm::Laminar(lv) => {
                let c = lv.coefficient(m_j, r2 * f, r2, rho_i, rho_j);
                let q = if lv.filtered {
                    velocity_average.add(weight, (nj.vx, nj.vy));
                    particle_scale(vij, last_average, lj)
                } else {
                    vij
                };
                visc_x += c * q.0;
                visc_y += c * q.1;
                0.0
            }
        };
        if filtered {
            moment.add(vol_j, rij, f);
            let c = pressure_coefficient(m_j, por2_i, nj.p_over_rho2, 0.0);
            let viscous = (m_j * pi_ij * grad.0, m_j * pi_ij * grad.1);
            r.ax -= c * pair_grad.0 + viscous.0;
            r.ay -= c * pair_grad.1 + viscous.1;
            remainder.0 += c * grad.0 - c * pair_grad.0;
            remainder.1 += c * grad.1 - c * pair_grad.1;
            if smoothing {
                average.add(weight, lj.remainder);
            }
        } else if PRESSURE == CONSISTENT {
            moment.add(vol_j, rij, f);
            let a = consistent_pressure(
                terms.pressure,
                own,
                (i, s_i),
                (nj, lj),
                (p_i, rho_i),
                pi_ij,
                grad,
            );
            r.ax -= a.0;
            r.ay -= a.1;
        } else if PRESSURE == CORRECTED {
            moment.add(vol_j, rij, f);
            let b = (b_i, own.correction[nj.index as usize]);
            let por2 = (por2_i, nj.p_over_rho2);
            let a = corrected_pressure_acceleration(m_j, por2, pi_ij, b, grad);
            r.ax -= a.0;
            r.ay -= a.1;
        } else {
            let c = pressure_coefficient(m_j, por2_i, nj.p_over_rho2, pi_ij);
            r.ax -= c * grad.0;
            r.ay -= c * grad.1;
        }
    };
    if LAGGED {
        let neighbours = (packed, own.lagged);
        for_each_fluid_neighbour_lagged(grid, neighbours, p, i, support2, pair);
    } else {
        for_each_fluid_neighbour(grid, packed, p, i, support2, |nj, rij, r2| {
            pair(nj, &Lagged::NONE, rij, r2)
        });
    }
    if smoothing {
        let mean = average.mean();
        r.ax -= remainder.0 - mean.0;
        r.ay -= remainder.1 - mean.1;
    }
    r.ax += visc_x;
    r.ay += visc_y - terms.gravity;
    let fluid = moment;
    add_wall_terms(
        terms,
        p,
        own,
        i,
        &mut r,
        (PRESSURE != PLAIN).then_some(&mut moment),
    );
    let total = moment;
    (
        r,
        Moments {
            total,
            fluid,
            remainder,
            velocity_average: if filtered_viscosity {
                velocity_average.mean()
            } else {
                (0.0, 0.0)
            },
        },
    )
}

/// Add the wall treatment's terms for fluid particle i to its rate `r`, and the walls' share of
/// A_i to `moment` where there is one.
pub(super) fn add_wall_terms<K: Kernel>(
    terms: &Terms<K>,
    p: &Particles,
    own: Own,
    i: usize,
    r: &mut Rate,
    moment: Option<&mut Moment>,
) {
    match terms.wall {
        WallTerm::Penalty(penalty, walls) => {
            let wall = penalty.contact(walls, p.x[i], p.y[i], p.vx[i], p.vy[i]);
            r.ax += wall.ax;
            r.ay += wall.ay;
            r.flap_moment = p.mass[i] * wall.flap_moment_per_mass;
        }
        WallTerm::Particles(w, wgrid) => {
            wall_particle_terms(&terms.kernel, w, wgrid, p, own, i, (r, moment))
        }
    }
}

/// The filtered viscosity's q_ij = ṽ_i − ṽ_j, ṽ = v − ⟨v⟩ with the last evaluation's ⟨v⟩
/// (`last_i` for particle i, `lj`'s for j); v_ij itself before the first.
#[inline(always)]
pub(super) fn particle_scale(
    vij: (f64, f64),
    last_i: Option<(f64, f64)>,
    lj: &Lagged,
) -> (f64, f64) {
    match last_i {
        Some(a_i) => {
            let a_j = lj.velocity_average;
            (vij.0 - (a_i.0 - a_j.0), vij.1 - (a_i.1 - a_j.1))
        }
        None => vij,
    }
}

/// ∇W moved the fraction `s` of the way to inv((A_i + A_j)/2) ∇W where both particles are
/// interior and that mean is invertible; ∇W elsewhere. `a_i`: A_i where particle i is
/// interior (none where it is not, or has no support yet).
#[inline(always)]
pub(super) fn pair_gradient(
    a_i: Option<[f64; 3]>,
    lj: &Lagged,
    grad: (f64, f64),
    s: f64,
) -> (f64, f64) {
    match a_i {
        Some(a_i) if lj.interior => {
            pair_correction(a_i, lj.moment).map_or(grad, |b| pair_corrected(b, grad, s))
        }
        _ => grad,
    }
}

/// The pressure (and artificial viscosity) term of neighbour j in the pair-averaged or the
/// difference form (see [`PressureForm`]), subtracted from Dq_i/Dt; Eq. (12) where the form's
/// support condition fails.
#[inline(always)]
fn consistent_pressure(
    form: PressureForm,
    own: Own,
    (i, s_i): (usize, Option<&Support>),
    (nj, lj): (&Neighbour, &Lagged),
    (p_i, rho_i): (f64, f64),
    pi_ij: f64,
    grad: (f64, f64),
) -> (f64, f64) {
    let (m_j, rho_j) = (nj.mass, nj.rho);
    let viscous = (m_j * pi_ij * grad.0, m_j * pi_ij * grad.1);
    let pressure = match (form, s_i.filter(|s| s.interior)) {
        (PressureForm::PairAveraged, _) => {
            let c = pressure_coefficient(m_j, own.p_over_rho2[i], nj.p_over_rho2, 0.0);
            let a_i = s_i.filter(|s| s.interior).map(|s| s.moment);
            let g = pair_gradient(a_i, lj, grad, PAIR_CORRECTION_STRENGTH);
            (c * g.0, c * g.1)
        }
        (PressureForm::Difference, Some(interior_i)) => {
            let p_j = nj.p_over_rho2 * rho_j * rho_j;
            let b_i = interior_i.inverse;
            difference_pressure_acceleration(m_j / rho_j, (p_i, p_j), rho_i, b_i, grad)
        }
        _ => {
            let c = pressure_coefficient(m_j, own.p_over_rho2[i], nj.p_over_rho2, 0.0);
            (c * grad.0, c * grad.1)
        }
    };
    (pressure.0 + viscous.0, pressure.1 + viscous.1)
}

/// Continuity and pressure against the wall particles near fluid particle i (free slip: no
/// viscosity), and the reaction of the flap's particles as a moment about the hinge; the
/// walls' share of A_i into `moment`, where there is one.
#[inline]
fn wall_particle_terms<K: Kernel>(
    kernel: &K,
    w: &WallParticles,
    wgrid: &CellGrid,
    p: &Particles,
    own: Own,
    i: usize,
    (r, mut moment): (&mut Rate, Option<&mut Moment>),
) {
    let p_over_rho2_i = own.p_over_rho2[i];
    let corrected = !own.correction.is_empty();
    let b_i = own.correction.get(i).copied().unwrap_or(IDENTITY);
    let support2 = kernel.support().powi(2);
    let (xi, yi) = (p.x[i], p.y[i]);
    let m_w = w.mass;
    for_each_wall_neighbour(w, wgrid, (xi, yi), support2, |j, rij, r2| {
        let f = kernel.grad_factor(r2.sqrt());
        let raw = (rij.0 * f, rij.1 * f);
        let vij = (p.vx[i] - w.vx[j], p.vy[i] - w.vy[j]);
        r.drho += continuity(m_w, vij, raw);
        if let Some(m) = moment.as_deref_mut() {
            m.add(m_w / w.rho[j], rij, f);
        }
        // The pressure term with the fluid particle's correction, when there is one.
        let grad = if corrected { apply(b_i, raw) } else { raw };
        let c = pressure_coefficient(m_w, p_over_rho2_i, w.p_over_rho2[j], 0.0);
        r.ax -= c * grad.0;
        r.ay -= c * grad.1;
        if w.kind[j] == KIND_FLAP {
            // Force on the wall particle: +m_i c ∇W; its +angle lever is (y_w, −x_w).
            let (fx, fy) = (p.mass[i] * c * grad.0, p.mass[i] * c * grad.1);
            r.flap_moment += fx * w.y[j] - fy * w.x[j];
        }
    });
}
