//! Everything the pair loop evaluates: the kernels, the equation of state, the wall treatments
//! (Algorithm 1's penalty springs, Adami's wall particles), the absorber, and the SPH rates of
//! change, each term a unit of its own with its equation cited, summed over the neighbours of
//! one particle in [`rates::fluid_rates`] (or, for `consistent`, over each pair once in
//! [`pairwise::filtered_rates`]).

pub mod absorber;
pub mod continuity;
pub mod density_diffusion;
pub mod eos;
pub mod kernel;
pub mod kernel_correction;
pub mod momentum;
pub mod pairwise;
pub mod penalty;
pub mod rates;
pub mod shifting;
pub mod viscosity;
pub mod wall_particles;
