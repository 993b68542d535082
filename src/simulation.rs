//! The solver state: the case's scheme resolved into physics terms, the particles, and the
//! evaluation of their rates, which the [`crate::integrator`] advances step by step.

use rayon::prelude::*;

use crate::case::{Boundary, Case, IntegratorName, KernelName, PressureGradient, Viscosity};
use crate::error::CaseError;
use crate::geometry::{initial_particles, Tank, TankWalls};
use crate::integrator::{Instability, Integrator, StabilityLimits, System};
use crate::neighbours::{CellGrid, CellOrder};
use crate::particles::Particles;
use crate::physics::absorber::Absorber;
use crate::physics::density_diffusion::DensityDiffusion;
use crate::physics::eos::Tait;
use crate::physics::kernel::{with_kernel, CubicSpline, Kernel, KernelChoice, WendlandC2};
use crate::physics::momentum::PressureForm;
use crate::physics::penalty::Penalty;
use crate::physics::rates::{
    correction_matrices, diffusion_gradients, fluid_rates, near_surface, pack, pack_lagged,
    support_sums, Lagged, Moments, Neighbour, Own, Rate, Support, Terms, WallTerm,
};
use crate::physics::shifting::{SupportSums, MAX_SHIFT};
use crate::physics::viscosity::{ArtificialViscosity, LaminarViscosity, ViscousTerm};
use crate::physics::wall_particles::WallParticles;
use crate::surface::SurfaceProbe;
use crate::timing::{Lap, PhaseTimes};
use crate::wavemaker::{flap_lean, Flap, FlapState};

/// Particles are put back in cell order every this many steps (memory locality only).
const REORDER_EVERY: u64 = 16;

/// Everything of a simulation that one step hands to the next, beyond what the case fixes:
/// what a `/checkpoint` holds so that a resumed run takes the very same steps. The particles
/// stay in their current (cell) order, since the pair loop's sums follow it; the neighbour
/// grid, the pressures and the integrator's saved copies are rebuilt from these by the next
/// evaluation, and the reorder phase is the step counter's.
#[derive(Debug, Clone, Default)]
pub struct SolverState {
    pub particles: Particles,
    pub t: f64,
    pub step: u64,
    pub dt: f64,
    pub flap_work: f64,
    pub evaluations: u64,
    /// The rates at the current state (the leapfrog's aⁿ and Dⁿ, the next time step's limit);
    /// `flap_moment` is not read again and is not kept.
    pub rates: Vec<Rate>,
    /// The kernel correction handed on from the last evaluation (empty without it).
    pub correction: Vec<[f64; 3]>,
    /// The supports the consistent pressure gradients read in the next evaluation (empty
    /// with the symmetric gradient and no shifting): with shifting they are taken before the
    /// shift, so they cannot be recomputed from the positions handed on.
    pub support: Vec<Support>,
    /// The filtered gradient's remainder R of the last evaluation (empty for the other forms).
    pub remainder: Vec<(f64, f64)>,
    /// The filtered viscosity's ⟨v⟩ of the last evaluation (empty without it).
    pub velocity_average: Vec<(f64, f64)>,
    /// Flap power at the last evaluation (the leapfrog's trapezoid), W per m.
    pub last_power: f64,
    /// The first stable time step, the instability check's reference.
    pub first_dt: Option<f64>,
}

/// A running simulation.
pub struct Simulation {
    pub case: Case,
    pub particles: Particles,
    /// Simulated time, s.
    pub t: f64,
    pub step: u64,
    /// The last time step taken, s.
    pub dt: f64,
    /// ∫ power dt so far, J per m.
    pub flap_work: f64,
    /// Wall time per phase of the steps taken so far (the run loop adds its sampling).
    pub phases: PhaseTimes,
    /// Rate evaluations the integrator asked for so far (one per step for the leapfrog, two
    /// for the symplectic scheme).
    pub evaluations: u64,
    pub kernel: KernelChoice,
    pub eos: Tait,
    /// Smoothing length h', m.
    pub h: f64,
    /// Algorithm 1's springs, when the boundary is `penalty`.
    penalty: Option<Penalty>,
    /// Wall particles, when the boundary is `adami`, with their neighbour grid.
    wall_particles: Option<(WallParticles, CellGrid)>,
    viscosity: ViscousTerm,
    diffusion: DensityDiffusion,
    tank: Tank,
    flap: Option<Flap>,
    absorber: Option<Absorber>,
    grid: CellGrid,
    grid_current: bool,
    rates: Vec<Rate>,
    pressure: Vec<f64>,
    p_over_rho2: Vec<f64>,
    diffused: Vec<f64>,
    /// ∇ψ^L of the Antuono diffusion (empty for the other forms).
    diffusion_gradient: Vec<(f64, f64)>,
    /// Kernel gradient correction matrices B_i (empty without it), from the last evaluation
    /// that advanced the state.
    correction: Vec<[f64; 3]>,
    /// The kernel moment matrices A_i the pair loop summed (empty without the correction or a
    /// consistent gradient).
    moments: Vec<Moments>,
    packed: Vec<Neighbour>,
    pressure_form: PressureForm,
    /// The support sums of the last shifting pass (empty without shifting: a consistent
    /// gradient reads only the supports of them).
    support_sums: Vec<SupportSums>,
    /// What the consistent pressure gradients read of those sums, by particle index.
    support: Vec<Support>,
    /// The filtered form's remainder R_i from the last evaluation that advanced the state
    /// (empty for the other forms): its ordering term subtracts the kernel average of this R
    /// from the current one, so that the average is summed inside the pair loop rather than
    /// in a neighbour pass of its own after it (the particles have moved by a small fraction
    /// of dp in between, as for the correction B).
    remainder: Vec<(f64, f64)>,
    /// The filtered viscosity's kernel average ⟨v⟩_i from the last evaluation that advanced the
    /// state (empty without it), handed on for the same reason as the remainder.
    velocity_average: Vec<(f64, f64)>,
    /// The last three packed in cell order for the pair loop (empty for the schemes that read
    /// none of them).
    lagged: Vec<Lagged>,
    /// Whether each particle has a surface particle within its support (shifting only).
    near_surface: Vec<bool>,
    integrator: Integrator,
    scratch: Vec<f64>,
    /// Flap power at the last evaluation, W per m.
    last_power: f64,
    limits: StabilityLimits,
    first_dt: Option<f64>,
}

impl Simulation {
    /// Build the tank and the particles of a resolved case, at rest at t = 0. A case can be
    /// built in code without [`Case::validate`]; a boundary the solver does not have is refused
    /// here too, by its field.
    pub fn new(case: &Case) -> Result<Self, CaseError> {
        let ph = case.physics;
        ph.boundary.built()?;
        let dp = case.resolution.dp;
        let h = ph.smoothing_length(dp);
        let eos = Tait::new(ph.rho0, ph.sound_speed, ph.gamma);
        let kernel = match ph.kernel {
            KernelName::CubicSpline => KernelChoice::CubicSpline(CubicSpline::new(h)),
            KernelName::WendlandC2 => KernelChoice::WendlandC2(WendlandC2::new(h)),
        };
        let support = kernel.support();
        let lean = flap_lean(
            case.wavemaker.as_ref(),
            case.tank.water_depth,
            case.tank.height,
        );
        let new_grid = || {
            CellGrid::new(
                -lean - support,
                case.tank.length + support,
                -support,
                case.tank.height + support,
                support,
            )
        };
        let mut dt_fixed = f64::INFINITY;
        let (penalty, wall_particles) = match ph.boundary {
            Boundary::Penalty { kp, kd } => {
                // The spring has period 2π/√kp and little damping: resolve it with ten steps.
                dt_fixed = 0.1 * 2.0 * std::f64::consts::PI / kp.sqrt();
                let penalty = Penalty {
                    kp,
                    kd,
                    contact_offset: 0.5 * dp,
                };
                (Some(penalty), None)
            }
            Boundary::Mdbc => unreachable!("refused by Boundary::built above"),
            Boundary::Adami => {
                let w = WallParticles::new(case, WallParticles::layers(support, dp), &eos);
                (None, Some((w, new_grid())))
            }
        };
        let viscosity = match ph.viscosity {
            Viscosity::Artificial { alpha, beta, tau } => {
                ViscousTerm::Artificial(ArtificialViscosity {
                    alpha,
                    beta,
                    tau2: tau * tau,
                    h,
                    c: ph.sound_speed,
                })
            }
            Viscosity::Laminar { nu, filtered } => {
                if nu > 0.0 {
                    dt_fixed = dt_fixed.min(0.125 * h * h / nu);
                }
                ViscousTerm::Laminar(LaminarViscosity {
                    nu,
                    eta2: 0.01 * h * h,
                    filtered,
                })
            }
        };
        let diffusion = DensityDiffusion::new(
            ph.density_diffusion.kind,
            ph.density_diffusion.delta,
            h,
            ph.sound_speed,
            ph.rho0,
            ph.gravity,
            case.tank.water_depth,
        );
        let particles = initial_particles(case, &eos);
        // The filtered form's pair loop splits its work by lines of cells
        // ([`crate::physics::pairwise`]): a flume has many more columns than rows.
        let order = match ph.pressure_gradient {
            PressureGradient::PairAveragedFiltered => CellOrder::Columns,
            _ => CellOrder::Rows,
        };
        let grid = new_grid().with_order(order);
        let mut sim = Simulation {
            case: case.clone(),
            particles,
            t: 0.0,
            step: 0,
            dt: 0.0,
            flap_work: 0.0,
            phases: PhaseTimes::default(),
            evaluations: 0,
            kernel,
            eos,
            h,
            penalty,
            wall_particles,
            viscosity,
            diffusion,
            tank: Tank::new(case),
            absorber: Absorber::for_case(case),
            flap: case.wavemaker.map(|w| Flap::new(&w, case.tank.water_depth)),
            grid,
            grid_current: false,
            rates: Vec::new(),
            pressure: Vec::new(),
            p_over_rho2: Vec::new(),
            diffused: Vec::new(),
            diffusion_gradient: Vec::new(),
            correction: Vec::new(),
            moments: Vec::new(),
            packed: Vec::new(),
            pressure_form: match ph.pressure_gradient {
                PressureGradient::Symmetric => PressureForm::Symmetric,
                PressureGradient::PairAveraged => PressureForm::PairAveraged,
                PressureGradient::PairAveragedFiltered => PressureForm::PairAveragedFiltered,
                PressureGradient::Difference => PressureForm::Difference,
            },
            support_sums: Vec::new(),
            support: Vec::new(),
            remainder: Vec::new(),
            velocity_average: Vec::new(),
            lagged: Vec::new(),
            near_surface: Vec::new(),
            integrator: Integrator::new(ph.integrator),
            scratch: Vec::new(),
            last_power: 0.0,
            limits: StabilityLimits {
                h,
                c0: eos.c0,
                cfl: ph.cfl,
                dt_fixed,
                rho0: eos.rho0,
                tank_height: case.tank.height,
            },
            first_dt: None,
        };
        let mut rates = Vec::new();
        sim.last_power = sim.evaluate(0.0, &mut rates, true);
        sim.rates = rates;
        // The phases time the steps; building the state is not one.
        sim.phases = PhaseTimes::default();
        Ok(sim)
    }

    /// The flap's state at time t (at rest without a wavemaker).
    pub fn flap_state(&self, t: f64) -> FlapState {
        self.flap.map_or(FlapState::AT_REST, |f| f.state(t))
    }

    /// The walls at time t.
    pub fn walls(&self, t: f64) -> TankWalls {
        self.tank.walls(self.flap_state(t))
    }

    /// The penalty springs, when the scheme's boundary has them.
    pub fn penalty(&self) -> Option<Penalty> {
        self.penalty
    }

    /// The wall particles, when the scheme's boundary has them.
    pub fn wall_particles(&self) -> Option<&WallParticles> {
        self.wall_particles.as_ref().map(|w| &w.0)
    }

    /// Evaluate the rates at the current state into scratch memory, so sampling never changes
    /// the run, and return the moment of the water on the flap about the hinge, N·m per m.
    /// The wall particles are left placed and extrapolated at the current state too, so what a
    /// snapshot shows of them does not depend on which other channels were sampled.
    ///
    /// The scratch rates and the packed copies of the fluid are freed before it returns: the
    /// next step's evaluation packs the fluid afresh anyway, and a snapshot, which is encoded
    /// right after this, is the largest allocation a run makes besides them (about 48 bytes a
    /// particle, against 72 for the packed copy, 64 for its lagged fields and 32 for the
    /// rates). Freed, the run's peak memory is that of a step instead of a step's buffers plus
    /// a snapshot.
    pub fn sample_state(&mut self) -> f64 {
        let mut rates = Vec::new();
        self.evaluate(self.t, &mut rates, false);
        self.packed = Vec::new();
        self.lagged = Vec::new();
        rates.iter().map(|r| r.flap_moment).sum()
    }

    /// The neighbour grid binned at the current positions, with the particles it indexes.
    pub fn neighbours(&mut self) -> (&CellGrid, &Particles) {
        if !self.grid_current {
            self.grid.bin(&self.particles.x, &self.particles.y);
            self.grid_current = true;
        }
        (&self.grid, &self.particles)
    }

    /// The free-surface probe on the current particles (gauges and `/surface`): it scans
    /// at a third of dp and knows where the flap stands, to leave out the lines it covers.
    pub fn surface_probe(&mut self) -> SurfaceProbe<'_, KernelChoice> {
        let kernel = self.kernel;
        let step = self.case.resolution.dp / 3.0;
        let depth = self.case.tank.water_depth;
        let flap_angle = self.flap_state(self.t).angle;
        let (grid, particles) = self.neighbours();
        SurfaceProbe {
            kernel,
            grid,
            particles,
            step,
            depth,
            flap_angle,
        }
    }

    /// The fluid particles' data the pair loop reads besides their positions and velocities.
    fn own(&self) -> Own<'_> {
        Own {
            p_over_rho2: &self.p_over_rho2,
            diffused: &self.diffused,
            gradient: &self.diffusion_gradient,
            correction: &self.correction,
            support: &self.support,
            remainder: &self.remainder,
            velocity_average: &self.velocity_average,
            lagged: &self.lagged,
        }
    }

    /// Evaluate every rate at the current particle state and time t into `out`; returns the
    /// flap power −M ω. `advancing` evaluations (not samples) keep their kernel moments as the
    /// next evaluation's correction B: taking B from one step earlier, when the particles have
    /// moved by a small fraction of dp, saves a second pass over the neighbours.
    fn evaluate(&mut self, t: f64, out: &mut Vec<Rate>, advancing: bool) -> f64 {
        let mut lap = Lap::start();
        let mut phases = PhaseTimes::default();
        let flap = self.flap_state(t);
        let walls = self.tank.walls(flap);
        self.grid.bin(&self.particles.x, &self.particles.y);
        self.grid_current = true;
        phases.neighbours += lap.split();
        let eos = self.eos;
        self.particles
            .rho
            .par_iter()
            .map(|&rho| eos.pressure(rho))
            .collect_into_vec(&mut self.pressure);
        self.particles
            .rho
            .par_iter()
            .zip(&self.pressure)
            .map(|(&rho, &p)| p / (rho * rho))
            .collect_into_vec(&mut self.p_over_rho2);
        phases.pair_loop += lap.split();
        if let Some((w, wgrid)) = &mut self.wall_particles {
            w.place_flap(flap);
            wgrid.bin(&w.x, &w.y);
            let g = self.case.physics.gravity;
            let (grid, p, pr) = (&self.grid, &self.particles, &self.pressure);
            with_kernel!(self.kernel, |k| w.extrapolate(&k, grid, p, pr, g, &eos));
        }
        phases.wall_pressure += lap.split();
        let wall = match (&self.penalty, &self.wall_particles) {
            (Some(pen), _) => WallTerm::Penalty(*pen, &walls),
            (None, Some((w, wgrid))) => WallTerm::Particles(w, wgrid),
            (None, None) => unreachable!("every scheme has a wall treatment"),
        };
        let (viscosity, diffusion, gravity) =
            (self.viscosity, self.diffusion, self.case.physics.gravity);
        self.particles
            .rho
            .par_iter()
            .zip(&self.particles.y)
            .map(|(&rho, &y)| diffusion.diffused(&eos, rho, y))
            .collect_into_vec(&mut self.diffused);
        phases.pair_loop += lap.split();
        pack(
            &self.grid,
            &self.particles,
            &self.p_over_rho2,
            &self.diffused,
            &mut self.packed,
        );
        phases.neighbours += lap.split();
        if diffusion.needs_gradient() {
            let (grid, p, psi) = (&self.grid, &self.particles, &self.diffused);
            let (packed, out) = (&self.packed, &mut self.diffusion_gradient);
            with_kernel!(self.kernel, |k| diffusion_gradients(
                &k, grid, packed, p, psi, out
            ));
        }
        let strength = self.case.physics.kernel_correction;
        if strength > 0.0 && self.correction.len() != self.particles.len() {
            let (grid, p, packed) = (&self.grid, &self.particles, &self.packed);
            let walls = self.wall_particles.as_ref().map(|(w, g)| (w, g));
            let out = &mut self.correction;
            with_kernel!(self.kernel, |k| correction_matrices(
                &k, grid, packed, p, walls, strength, out
            ));
        }
        if self.needs_support() && self.support.len() != self.particles.len() {
            let rule = self.support_rule();
            let walls = self.wall_particles.as_ref().map(|(w, g)| (w, g));
            support_pass(
                self.kernel,
                (&self.grid, &self.packed, &self.particles, walls),
                rule,
                (&mut self.support_sums, &mut self.support),
            );
        }
        if self.pressure_form != PressureForm::Symmetric || viscosity.is_filtered() {
            let (support, remainder) = (&self.support, &self.remainder);
            let (average, out) = (&self.velocity_average, &mut self.lagged);
            pack_lagged(
                &self.grid,
                &self.particles,
                support,
                remainder,
                average,
                out,
            );
        }
        let (grid, p, packed) = (&self.grid, &self.particles, &self.packed);
        // Taken out for the loop, which reads the rest of the state through `own`.
        let mut moments = std::mem::take(&mut self.moments);
        with_kernel!(self.kernel, |kernel| {
            let terms = Terms {
                kernel,
                viscosity,
                diffusion,
                wall,
                gravity,
                pressure: self.pressure_form,
            };
            fluid_rates(&terms, grid, packed, p, self.own(), out, &mut moments)
        });
        self.moments = moments;
        if self.pressure_form == PressureForm::PairAveragedFiltered && advancing {
            self.moments
                .par_iter()
                .map(|m| m.remainder)
                .collect_into_vec(&mut self.remainder);
        }
        if viscosity.is_filtered() && advancing {
            self.moments
                .par_iter()
                .map(|m| m.velocity_average)
                .collect_into_vec(&mut self.velocity_average);
        }
        if strength > 0.0 && advancing {
            self.moments
                .par_iter()
                .map(|a| a.total.correction(strength))
                .collect_into_vec(&mut self.correction);
        }
        // Summed in index order: deterministic.
        let moment: f64 = out.iter().map(|r| r.flap_moment).sum();
        phases.pair_loop += lap.split();
        if advancing {
            self.phases.neighbours += phases.neighbours;
            self.phases.wall_pressure += phases.wall_pressure;
            self.phases.pair_loop += phases.pair_loop;
        }
        -moment * flap.angular_velocity
    }

    /// The time step the current state allows (see [`StabilityLimits::time_step`]).
    pub fn stable_dt(&self) -> f64 {
        let amax2 = self
            .rates
            .iter()
            .map(|r| r.ax * r.ax + r.ay * r.ay)
            .fold(0.0, f64::max);
        self.limits
            .time_step(self.particles.max_speed(), amax2.sqrt())
    }

    /// Advance by dt with the case's integrator; stops at the first sign of instability.
    pub fn advance(&mut self, dt: f64) -> Result<(), Instability> {
        let mut lap = Lap::start();
        if self.step.is_multiple_of(REORDER_EVERY) {
            self.reorder();
            self.phases.neighbours += lap.split();
        }
        let evaluation_before = self.phases.evaluation();
        // The integrator drives `self` as its system, so it and the rates step out of it for
        // the step (moving them costs no allocation).
        let mut rates = std::mem::take(&mut self.rates);
        let fresh = Integrator::new(self.case.physics.integrator);
        let mut integrator = std::mem::replace(&mut self.integrator, fresh);
        let work = integrator.step(self, &mut rates, self.last_power, self.t, dt);
        self.integrator = integrator;
        self.rates = rates;
        self.flap_work += work.work;
        self.last_power = work.power;
        if let Some(a) = &self.absorber {
            a.damp(&mut self.particles, dt);
        }
        if self.needs_support() {
            self.regularise(self.t + dt, dt);
        }
        self.t += dt;
        self.step += 1;
        self.dt = dt;
        self.grid_current = false;
        // The collapse test uses the step the state allows, not the one taken: landing on a
        // sample time may legitimately shorten a step by any amount.
        let stable = self.stable_dt();
        let first = *self.first_dt.get_or_insert(stable);
        let walls = self.walls(self.t);
        let checked =
            self.limits
                .check(&self.particles, &walls, (self.step, self.t), stable, first);
        // Everything since the reordering that the evaluations did not claim.
        let stepped = lap.split();
        self.phases.integration += stepped - (self.phases.evaluation() - evaluation_before);
        checked
    }

    /// Copy the state the next step reads into `into` (reusing its memory).
    pub fn save_state(&self, into: &mut SolverState) {
        into.particles.clone_from(&self.particles);
        into.t = self.t;
        into.step = self.step;
        into.dt = self.dt;
        into.flap_work = self.flap_work;
        into.evaluations = self.evaluations;
        into.rates.clone_from(&self.rates);
        into.correction.clone_from(&self.correction);
        into.support.clone_from(&self.support);
        into.remainder.clone_from(&self.remainder);
        into.velocity_average.clone_from(&self.velocity_average);
        into.last_power = self.last_power;
        into.first_dt = self.first_dt;
    }

    /// Continue from a saved state: the next step is the one the saved simulation would have
    /// taken. Refused (with the reason) when the state does not fit this simulation's case,
    /// e.g. a `--set resolution.dp` that changes the particle count.
    pub fn restore_state(&mut self, s: SolverState) -> Result<(), String> {
        let n = self.particles.len();
        let p = &s.particles;
        let lens = [p.y.len(), p.vx.len(), p.vy.len(), p.rho.len(), p.mass.len()];
        if p.len() != n || lens.iter().any(|&l| l != n) || p.id.len() != n || s.rates.len() != n {
            return Err(format!(
                "the checkpoint holds {} fluid particles, this case builds {n}",
                p.len()
            ));
        }
        let mut seen = vec![false; n];
        for &id in &p.id {
            match seen.get_mut(id as usize) {
                Some(b) if !*b => *b = true,
                _ => return Err(format!("the checkpoint's particle ids are not 0..{n}")),
            }
        }
        if !s.correction.is_empty() && s.correction.len() != n {
            return Err("the checkpoint's kernel correction does not match its particles".into());
        }
        if !s.support.is_empty() && s.support.len() != n {
            return Err("the checkpoint's supports do not match its particles".into());
        }
        if !s.remainder.is_empty() && s.remainder.len() != n {
            return Err("the checkpoint's remainder does not match its particles".into());
        }
        if !s.velocity_average.is_empty() && s.velocity_average.len() != n {
            return Err("the checkpoint's velocity average does not match its particles".into());
        }
        self.particles = s.particles;
        self.t = s.t;
        self.step = s.step;
        self.dt = s.dt;
        self.flap_work = s.flap_work;
        self.evaluations = s.evaluations;
        self.rates = s.rates;
        // Without the correction in this case, none is applied: drop what was handed on.
        self.correction = if self.case.physics.kernel_correction > 0.0 {
            s.correction
        } else {
            Vec::new()
        };
        // Likewise the supports and the remainder: a case that does not read them starts
        // without, and one that does but finds none recomputes them (not exactly the run that
        // wrote the checkpoint; `wavetank resume` says so before it gets here).
        self.support = if self.needs_support() {
            s.support
        } else {
            Vec::new()
        };
        self.remainder = if self.pressure_form == PressureForm::PairAveragedFiltered {
            s.remainder
        } else {
            Vec::new()
        };
        self.velocity_average = if self.viscosity.is_filtered() {
            s.velocity_average
        } else {
            Vec::new()
        };
        self.last_power = s.last_power;
        self.first_dt = s.first_dt;
        self.grid_current = false;
        Ok(())
    }

    /// Whether a step needs the [`support_sums`] pass: for shifting, or for a consistent
    /// pressure gradient.
    fn needs_support(&self) -> bool {
        self.case.physics.shifting > 0.0 || self.pressure_form != PressureForm::Symmetric
    }

    /// What the support pass needs of the case: dp, whether the sums are kept for a shift, and
    /// `physics.correction_near_walls`.
    fn support_rule(&self) -> (f64, bool, bool) {
        let physics = &self.case.physics;
        (
            self.case.resolution.dp,
            physics.shifting > 0.0,
            physics.correction_near_walls,
        )
    }

    /// The support sums at the particles' current positions, and what the pressure gradient
    /// reads of them. The grid and the packed fluid must be at those positions.
    fn support_pass(&mut self) {
        let rule = self.support_rule();
        let walls = self.wall_particles.as_ref().map(|(w, g)| (w, g));
        support_pass(
            self.kernel,
            (&self.grid, &self.packed, &self.particles, walls),
            rule,
            (&mut self.support_sums, &mut self.support),
        );
    }

    /// After a step that ended at time t: the support pass, then the δ⁺-SPH shift of every
    /// fluid particle with the first-order correction of its density and velocity (see
    /// [`crate::physics::shifting`]). The leapfrog's last evaluation was at the step's end
    /// positions, so its grid and packed fluid serve; the symplectic scheme's was at the
    /// midpoint, and they are rebuilt. Without shifting, the leapfrog's evaluation has summed
    /// the very moments the pass would (the same neighbours, volumes and order), so the
    /// supports are read from them and the pass is skipped.
    fn regularise(&mut self, t: f64, dt: f64) {
        let leapfrog = self.case.physics.integrator == IntegratorName::Leapfrog;
        if leapfrog && self.case.physics.shifting <= 0.0 {
            let near_walls = self.case.physics.correction_near_walls;
            self.moments
                .par_iter()
                .map(|m| Support::of_moments(m.total, m.fluid, near_walls))
                .collect_into_vec(&mut self.support);
            return;
        }
        if !leapfrog {
            let flap = self.flap_state(t);
            if let Some((w, wgrid)) = &mut self.wall_particles {
                w.place_flap(flap);
                wgrid.bin(&w.x, &w.y);
            }
            self.grid.bin(&self.particles.x, &self.particles.y);
            pack(
                &self.grid,
                &self.particles,
                &self.p_over_rho2,
                &self.diffused,
                &mut self.packed,
            );
        }
        self.support_pass();
        let strength = self.case.physics.shifting;
        if strength <= 0.0 {
            return;
        }
        // Sun et al.'s CFL·Ma·(2h)² with U = c0/10 (see the module).
        let scale = strength * 4.0 * self.h * 0.1 * self.eos.c0 * dt;
        let max_shift = MAX_SHIFT * self.h;
        let (grid, packed, sums) = (&self.grid, &self.packed, &self.support_sums);
        let (p, near) = (&self.particles, &mut self.near_surface);
        with_kernel!(self.kernel, |k| near_surface(
            &k, grid, packed, p, sums, near
        ));
        let p = &mut self.particles;
        (&mut p.x, &mut p.y, &mut p.rho)
            .into_par_iter()
            .zip((&mut p.vx, &mut p.vy).into_par_iter())
            .zip(sums.par_iter().zip(&self.near_surface))
            .for_each(|(((x, y, rho), (vx, vy)), (s, &near))| {
                let d = s.shift(scale, max_shift, near);
                let (drho, dv) = s.corrections(d);
                *x += d.0;
                *y += d.1;
                *rho += drho;
                *vx += dv.0;
                *vy += dv.1;
            });
    }

    /// Put the particles (and their current rates) in cell order.
    fn reorder(&mut self) {
        self.neighbours();
        let order = self.grid.cell_order().to_vec();
        self.particles.permute(&order, &mut self.scratch);
        permute(&mut self.rates, &order);
        permute(&mut self.correction, &order);
        permute(&mut self.support, &order);
        permute(&mut self.remainder, &order);
        permute(&mut self.velocity_average, &order);
        self.grid_current = false;
    }

    /// Largest particle speed, m/s.
    pub fn max_speed(&self) -> f64 {
        self.particles.max_speed()
    }

    /// Largest ρ/ρ0.
    pub fn max_density_ratio(&self) -> f64 {
        self.particles.rho.iter().fold(0.0, |m: f64, &r| m.max(r)) / self.eos.rho0
    }
}

/// The [`support_sums`] of the fluid at its current positions (`grid` and `packed` at those
/// positions, with the wall particles and their grid), and the [`Support`] read of them. The
/// sums are kept for the shift, which reads them next; without shifting nothing does, and they
/// are freed (144 bytes a particle, which would otherwise stay allocated for the whole run).
fn support_pass(
    kernel: KernelChoice,
    (grid, packed, p, walls): (
        &CellGrid,
        &[Neighbour],
        &Particles,
        Option<(&WallParticles, &CellGrid)>,
    ),
    (dp, shifting, near_walls): (f64, bool, bool),
    (sums, support): (&mut Vec<SupportSums>, &mut Vec<Support>),
) {
    with_kernel!(kernel, |k| support_sums(
        &k, grid, packed, p, walls, dp, sums
    ));
    sums.par_iter()
        .map(|s| Support::of_sums(s, near_walls))
        .collect_into_vec(support);
    if !shifting {
        *sums = Vec::new();
    }
}

/// The pair loop as the integrator's system: every evaluation it asks for advances the state,
/// so it hands its kernel moments on as the next correction.
impl System for Simulation {
    fn particles(&mut self) -> &mut Particles {
        &mut self.particles
    }

    fn evaluate(&mut self, t: f64, out: &mut Vec<Rate>) -> f64 {
        self.evaluations += 1;
        Simulation::evaluate(self, t, out, true)
    }
}

/// Put a per-particle array handed on between evaluations in the new particle `order`
/// (`v[i]` becomes the old `v[order[i]]`); an empty one (a term the case does not use) stays
/// empty.
fn permute<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
    if !v.is_empty() {
        *v = order.iter().map(|&o| v[o as usize]).collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::rates::{every_term_on, filtered_rates_by_gather};

    /// A case built in code, past validation, with a boundary the solver does not have is
    /// refused by its field rather than run with another boundary.
    #[test]
    fn an_unbuilt_boundary_is_refused() {
        let mut case =
            Case::from_json_with_sets(include_str!("../cases/quickstart.json"), &[]).unwrap();
        case.physics.boundary = Boundary::Mdbc;
        let err = Simulation::new(&case).err().expect("mdbc refused");
        assert_eq!(err.field(), Some("physics.boundary.kind"));
    }

    /// The quickstart at dp = 0.025 m with `set`, a few steps past the first reordering of
    /// the particles into cell order.
    fn quickstart_past_a_reordering(set: &str) -> Simulation {
        let case = Case::from_json_with_sets(
            include_str!("../cases/quickstart.json"),
            &[set.into(), "resolution.dp=0.025".into()],
        )
        .unwrap();
        let mut sim = Simulation::new(&case).unwrap();
        for _ in 0..(REORDER_EVERY + 3) {
            let dt = sim.stable_dt();
            sim.advance(dt).unwrap();
        }
        sim
    }

    /// Without shifting, the leapfrog takes the consistent gradient's supports from the
    /// moments its evaluation summed instead of a pass of their own: they are the pass's (the
    /// same neighbours and volumes at the same positions) to rounding, since `consistent`'s pair
    /// loop adds them in another order ([`crate::physics::pairwise`]), also across a reordering
    /// of the particles.
    #[test]
    fn supports_from_the_pair_loop_equal_the_pass() {
        let mut sim = quickstart_past_a_reordering("scheme=consistent");
        let from_loop = sim.support.clone();
        assert_eq!(from_loop.len(), sim.particles.len());
        assert!(from_loop.iter().any(|s| !s.interior) && from_loop.iter().any(|s| s.interior));
        // The pass, on the grid and packed fluid the step's evaluation left.
        sim.support_pass();
        let scale = from_loop
            .iter()
            .flat_map(|s| s.moment)
            .fold(0.0, |m: f64, a| m.max(a.abs()));
        for (i, (a, b)) in from_loop.iter().zip(&sim.support).enumerate() {
            for k in 0..3 {
                let d = (a.moment[k] - b.moment[k]).abs();
                assert!(d <= 1e-12 * scale, "particle {i}: A differs by {d:e}");
            }
            assert_eq!(a.interior, b.interior, "particle {i}");
        }
    }

    /// `consistent`'s pair loop works each pair out once from its second evaluation
    /// ([`every_term_on`]): its rates and moments must be the gather loop's to rounding (the
    /// sums take their terms in another order), and the same bit for bit whatever the thread
    /// count.
    #[test]
    fn the_pairwise_loop_agrees_with_the_gather_loop() {
        let mut sim = quickstart_past_a_reordering("scheme=consistent");
        // An evaluation that does not advance: its grid, packed fluid and lagged data are at
        // the current positions, and the state handed on is left as it is.
        let mut rates = Vec::new();
        sim.evaluate(sim.t, &mut rates, false);
        let (w, wgrid) = sim
            .wall_particles
            .as_ref()
            .expect("consistent has wall particles");
        let own = sim.own();
        with_kernel!(sim.kernel, |kernel| {
            let terms = Terms {
                kernel,
                viscosity: sim.viscosity,
                diffusion: sim.diffusion,
                wall: WallTerm::Particles(w, wgrid),
                gravity: sim.case.physics.gravity,
                pressure: sim.pressure_form,
            };
            assert!(every_term_on(&terms, own));
            let (grid, packed, p) = (&sim.grid, &sim.packed, &sim.particles);
            let pairwise = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("a thread pool");
                let (mut rates, mut moments) = (Vec::new(), Vec::new());
                pool.install(|| {
                    fluid_rates(&terms, grid, packed, p, own, &mut rates, &mut moments)
                });
                (rates, moments)
            };
            let (fast, moments) = pairwise(1);
            assert!(fast == rates, "the rates differ from the evaluation's");
            for threads in [2, 3] {
                assert!(
                    pairwise(threads) == (fast.clone(), moments.clone()),
                    "{threads} threads"
                );
            }
            let (gather, gather_moments) = filtered_rates_by_gather(&terms, grid, packed, p, own);
            // Each field's largest difference over its largest size: rounding is ~1e-15.
            let agree = |name: &str, a: &dyn Fn(usize) -> f64, b: &dyn Fn(usize) -> f64| {
                let n = fast.len();
                let scale = (0..n).map(|i| b(i).abs()).fold(0.0, f64::max);
                let diff = (0..n).map(|i| (a(i) - b(i)).abs()).fold(0.0, f64::max);
                eprintln!("{name}: {:.3e}", diff / scale);
                assert!(diff <= 1e-11 * scale, "{name}: {diff:e} against {scale:e}");
            };
            agree("drho", &|i| fast[i].drho, &|i| gather[i].drho);
            agree("ax", &|i| fast[i].ax, &|i| gather[i].ax);
            agree("ay", &|i| fast[i].ay, &|i| gather[i].ay);
            agree("flap", &|i| fast[i].flap_moment, &|i| gather[i].flap_moment);
            let (m, g) = (&moments, &gather_moments);
            agree("A xx", &|i| m[i].total.xx, &|i| g[i].total.xx);
            agree("A xy", &|i| m[i].total.xy, &|i| g[i].total.xy);
            agree("A yy", &|i| m[i].fluid.yy, &|i| g[i].fluid.yy);
            agree("R x", &|i| m[i].remainder.0, &|i| g[i].remainder.0);
            agree("R y", &|i| m[i].remainder.1, &|i| g[i].remainder.1);
            agree("<u>", &|i| m[i].velocity_average.0, &|i| {
                g[i].velocity_average.0
            });
            agree("<v>", &|i| m[i].velocity_average.1, &|i| {
                g[i].velocity_average.1
            });
        });
    }

    /// The pair loop reads a neighbour's lagged data at the neighbour's place in the packed
    /// fluid: [`pack_lagged`] must put each particle's support, remainder and ⟨v⟩ where
    /// [`pack`] puts its position, also after a reordering.
    #[test]
    fn lagged_data_is_packed_alongside_the_fluid() {
        let mut sim = quickstart_past_a_reordering("scheme=consistent");
        // The particles in reverse, so that index and cell order differ.
        let reverse: Vec<u32> = (0..sim.particles.len() as u32).rev().collect();
        sim.particles.permute(&reverse, &mut sim.scratch);
        permute(&mut sim.support, &reverse);
        permute(&mut sim.remainder, &reverse);
        permute(&mut sim.velocity_average, &reverse);
        sim.grid.bin(&sim.particles.x, &sim.particles.y);
        let (grid, p) = (&sim.grid, &sim.particles);
        pack(grid, p, &sim.p_over_rho2, &sim.diffused, &mut sim.packed);
        let (support, remainder) = (&sim.support, &sim.remainder);
        pack_lagged(
            grid,
            p,
            support,
            remainder,
            &sim.velocity_average,
            &mut sim.lagged,
        );
        assert_eq!(sim.lagged.len(), sim.packed.len());
        assert!(sim
            .packed
            .iter()
            .enumerate()
            .any(|(k, nj)| nj.index as usize != k));
        assert!(sim.remainder.iter().any(|r| r.0 != 0.0));
        assert!(sim.velocity_average.iter().any(|v| v.1 != 0.0));
        for (nj, lj) in sim.packed.iter().zip(&sim.lagged) {
            let j = nj.index as usize;
            assert_eq!(lj.moment, sim.support[j].moment);
            assert_eq!(lj.interior, sim.support[j].interior);
            assert_eq!(lj.remainder, sim.remainder[j]);
            assert_eq!(lj.velocity_average, sim.velocity_average[j]);
            assert_eq!(lj.volume, nj.mass / nj.rho);
        }
    }

    /// The correction the pair loop hands on (B from the moments it summed) is the one a pass
    /// of its own computes at the same positions, also after the particles were put back in
    /// cell order. (Not bit for bit: the leapfrog's evaluation saw the predicted densities in
    /// the volumes m/ρ, the pass sees the corrected ones.)
    #[test]
    fn handed_on_correction_equals_a_fresh_pass() {
        let mut sim = quickstart_past_a_reordering("physics.kernel_correction=0.75");
        let handed_on = sim.correction.clone();
        assert_eq!(handed_on.len(), sim.particles.len());
        assert!(handed_on.iter().any(|b| (b[0] - 1.0).abs() > 1e-3));
        // A fresh pass at the current positions (the leapfrog's last evaluation was here).
        sim.grid.bin(&sim.particles.x, &sim.particles.y);
        let walls = sim.wall_particles.as_ref().map(|(w, g)| (w, g));
        let mut fresh = Vec::new();
        let (grid, p, packed) = (&sim.grid, &sim.particles, &mut sim.packed);
        pack(grid, p, &sim.p_over_rho2, &sim.diffused, packed);
        let packed: &[Neighbour] = packed;
        with_kernel!(sim.kernel, |k| correction_matrices(
            &k, grid, packed, p, walls, 0.75, &mut fresh
        ));
        let worst = handed_on
            .iter()
            .zip(&fresh)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max);
        // The densities differ by dt·Dρ/ρ ~ 1e-5; neighbouring particles' B differ by 1e-3 to
        // 0.05, so a particle paired with another's B would show.
        assert!(worst < 1e-4, "largest difference {worst:e}");
    }
}
