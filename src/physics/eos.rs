//! Tait equation of state, the paper's Eq. (14): p = B[(ρ/ρ0)^γ − 1], B = c0² ρ0 / γ.

/// The Tait equation of state with its derived stiffness B.
#[derive(Debug, Clone, Copy)]
pub struct Tait {
    pub rho0: f64,
    pub gamma: f64,
    pub c0: f64,
    /// B = c0² ρ0 / γ, Pa.
    pub b: f64,
}

impl Tait {
    pub fn new(rho0: f64, c0: f64, gamma: f64) -> Self {
        Self {
            rho0,
            gamma,
            c0,
            b: c0 * c0 * rho0 / gamma,
        }
    }

    /// Pressure at density ρ, Eq. (14).
    #[inline]
    pub fn pressure(&self, rho: f64) -> f64 {
        self.b * ((rho / self.rho0).powf(self.gamma) - 1.0)
    }

    /// The density at which Eq. (14) gives pressure p (its inverse).
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 * (1.0 + p / self.b).powf(1.0 / self.gamma)
    }

    /// Elastic energy per unit mass stored by compressing from ρ0 to ρ:
    /// e(ρ) = ∫ p/ρ'² dρ' = B[(ρ^(γ−1) − ρ0^(γ−1)) / ((γ−1) ρ0^γ) + 1/ρ − 1/ρ0].
    /// With continuity and symmetric momentum, d/dt Σ m e = pressure work, so it closes the budget.
    pub fn internal_energy(&self, rho: f64) -> f64 {
        let g = self.gamma;
        let r = rho / self.rho0;
        self.b / self.rho0 * ((r.powf(g - 1.0) - 1.0) / (g - 1.0) + 1.0 / r - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_inverts_pressure() {
        let eos = Tait::new(1000.0, 14.0, 7.0);
        for p in [-5000.0, 0.0, 100.0, 2452.5, 30_000.0] {
            let rho = eos.density(p);
            assert!((eos.pressure(rho) - p).abs() < 1e-9 * eos.b);
        }
        assert_eq!(eos.pressure(1000.0), 0.0);
    }

    #[test]
    fn internal_energy_derivative_is_p_over_rho_squared() {
        let eos = Tait::new(1000.0, 14.0, 7.0);
        assert_eq!(eos.internal_energy(1000.0), 0.0);
        for rho in [990.0, 1000.0, 1003.0, 1020.0] {
            let e = 1e-4;
            let d = (eos.internal_energy(rho + e) - eos.internal_energy(rho - e)) / (2.0 * e);
            let want = eos.pressure(rho) / (rho * rho);
            assert!(
                (d - want).abs() < 1e-6 * (1.0 + want.abs()),
                "{d} vs {want}"
            );
        }
    }
}
