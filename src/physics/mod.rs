//! The SPH rates of change: each term a unit of its own with its equation cited, summed over
//! the neighbours of one particle in [`rates::fluid_rates`].

pub mod continuity;
pub mod density_diffusion;
pub mod kernel_correction;
pub mod momentum;
pub mod penalty;
pub mod rates;
pub mod viscosity;
