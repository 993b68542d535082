//! The seed paper's Table 1 (Prayogo & Wiryanto, "Numerical simulation of linear water waves
//! using SPH"): wave amplitude and wavelength at W1 for four flap strokes, as printed. Its
//! "analytical" amplitudes come from a curve fit, not Eq. (15), and its λ from the shallow-water
//! relation; the paper states no depth, period, tank or dp for it (DESIGN.md §5).

use serde::Serialize;

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Table1Row {
    pub no: u32,
    /// Flap stroke length A_f, m (the paper's amplitude at the still-water level).
    pub amplitude: f64,
    pub a_numerical: f64,
    pub a_analytical: f64,
    pub a_error_pct: f64,
    pub lambda_numerical: f64,
    pub lambda_analytical: f64,
    pub lambda_error_pct: f64,
}

pub const TABLE1: [Table1Row; 4] = [
    row(1, 0.125, 0.074336, 0.072796, 2.11, 2.00041, 1.989, 0.57),
    row(2, 0.15, 0.097927, 0.081046, 20.82, 1.97746, 1.989, 0.58),
    row(3, 0.175, 0.113400, 0.091243, 24.28, 1.99892, 1.989, 0.49),
    row(4, 0.2, 0.117853, 0.098565, 19.56, 1.9853, 1.989, 0.18),
];

#[allow(clippy::too_many_arguments)]
const fn row(
    no: u32,
    amplitude: f64,
    a_numerical: f64,
    a_analytical: f64,
    a_error_pct: f64,
    lambda_numerical: f64,
    lambda_analytical: f64,
    lambda_error_pct: f64,
) -> Table1Row {
    Table1Row {
        no,
        amplitude,
        a_numerical,
        a_analytical,
        a_error_pct,
        lambda_numerical,
        lambda_analytical,
        lambda_error_pct,
    }
}

/// A study is the paper's Table 1 when its sweep is named so.
pub fn is_table1(sweep_name: &str) -> bool {
    sweep_name.starts_with("paper-table1")
}
