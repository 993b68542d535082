//! Smoothing kernels W(r, h') in 2D, with h' the smoothing length and support radius 2h'
//! (the paper's convention, s = r / h'). Each kernel is a unit behind [`Kernel`]; the hot loop
//! is generic over it, so the choice costs nothing per pair.

use std::f64::consts::PI;

/// A 2D smoothing kernel of support 2h'.
pub trait Kernel: Send + Sync + Copy {
    /// W(r).
    fn w(&self, r: f64) -> f64;
    /// (1/r) dW/dr, so that ∇_i W_ij = r_ij · grad_factor(|r_ij|). Finite at r → 0.
    fn grad_factor(&self, r: f64) -> f64;
    /// Support radius 2h'.
    fn support(&self) -> f64;
}

/// Cubic spline of Monaghan & Lattanzio (1985), the paper's Eq. (10):
/// W = 15/(7π h'²) · {2/3 − s² + s³/2 for s < 1; (2 − s)³/6 for 1 ≤ s < 2; 0 beyond}.
#[derive(Debug, Clone, Copy)]
pub struct CubicSpline {
    h: f64,
    norm: f64,
    /// norm/h'², the factor of (1/r) dW/dr, worked out once rather than per pair.
    grad_norm: f64,
}

impl CubicSpline {
    pub fn new(h: f64) -> Self {
        let norm = 15.0 / (7.0 * PI * h * h);
        Self {
            h,
            norm,
            grad_norm: norm / (h * h),
        }
    }
}

impl Kernel for CubicSpline {
    #[inline]
    fn w(&self, r: f64) -> f64 {
        let s = r / self.h;
        if s < 1.0 {
            self.norm * (2.0 / 3.0 - s * s + 0.5 * s * s * s)
        } else if s < 2.0 {
            let t = 2.0 - s;
            self.norm * t * t * t / 6.0
        } else {
            0.0
        }
    }

    #[inline]
    fn grad_factor(&self, r: f64) -> f64 {
        let s = r / self.h;
        // dW/dr = norm/h · dW/ds; divided by r = s h.
        let c = self.grad_norm;
        if s < 1.0 {
            c * (-2.0 + 1.5 * s)
        } else if s < 2.0 {
            let t = 2.0 - s;
            -c * 0.5 * t * t / s
        } else {
            0.0
        }
    }

    fn support(&self) -> f64 {
        2.0 * self.h
    }
}

/// Wendland (1995) C2 kernel in 2D: W = 7/(4π h'²) (1 − s/2)⁴ (2s + 1), s < 2.
/// Positive Fourier transform, so no pairing instability (Dehnen & Aly 2012).
#[derive(Debug, Clone, Copy)]
pub struct WendlandC2 {
    h: f64,
    norm: f64,
    /// −5 norm/h'², the factor of (1/r) dW/dr, worked out once rather than per pair.
    grad_norm: f64,
}

impl WendlandC2 {
    pub fn new(h: f64) -> Self {
        let norm = 7.0 / (4.0 * PI * h * h);
        Self {
            h,
            norm,
            grad_norm: -5.0 * norm / (h * h),
        }
    }
}

impl Kernel for WendlandC2 {
    #[inline]
    fn w(&self, r: f64) -> f64 {
        let s = r / self.h;
        if s < 2.0 {
            let t = 1.0 - 0.5 * s;
            let t2 = t * t;
            self.norm * t2 * t2 * (2.0 * s + 1.0)
        } else {
            0.0
        }
    }

    #[inline]
    fn grad_factor(&self, r: f64) -> f64 {
        let s = r / self.h;
        if s < 2.0 {
            // dW/ds = −5 s (1 − s/2)³; (1/r) dW/dr = norm/h² · (−5)(1 − s/2)³.
            let t = 1.0 - 0.5 * s;
            self.grad_norm * t * t * t
        } else {
            0.0
        }
    }

    fn support(&self) -> f64 {
        2.0 * self.h
    }
}

/// A kernel (Shepard) average ⟨f⟩_i = Σ_j V_j W_ij f_j / Σ_j V_j W_ij of a vector field f, as
/// a pair loop sums it: start with particle i's own term, add each neighbour's.
#[derive(Debug, Clone, Copy, Default)]
pub struct KernelAverage {
    x: f64,
    y: f64,
    weight: f64,
}

impl KernelAverage {
    /// Add f_j with weight V_j W_ij.
    #[inline]
    pub fn add(&mut self, weight: f64, f: (f64, f64)) {
        self.x += weight * f.0;
        self.y += weight * f.1;
        self.weight += weight;
    }

    /// ⟨f⟩.
    #[inline]
    pub fn mean(&self) -> (f64, f64) {
        (self.x / self.weight, self.y / self.weight)
    }
}

/// The kernel chosen by the case. The pair loop is monomorphised per kernel; this enum only
/// dispatches once per evaluation (and per sample for gauges).
#[derive(Debug, Clone, Copy)]
pub enum KernelChoice {
    CubicSpline(CubicSpline),
    WendlandC2(WendlandC2),
}

impl Kernel for KernelChoice {
    fn w(&self, r: f64) -> f64 {
        match self {
            KernelChoice::CubicSpline(k) => k.w(r),
            KernelChoice::WendlandC2(k) => k.w(r),
        }
    }
    fn grad_factor(&self, r: f64) -> f64 {
        match self {
            KernelChoice::CubicSpline(k) => k.grad_factor(r),
            KernelChoice::WendlandC2(k) => k.grad_factor(r),
        }
    }
    fn support(&self) -> f64 {
        match self {
            KernelChoice::CubicSpline(k) => k.support(),
            KernelChoice::WendlandC2(k) => k.support(),
        }
    }
}

/// Run `$body` with `$k` bound to the concrete kernel of a [`KernelChoice`], so the code in
/// it is monomorphised per kernel.
macro_rules! with_kernel {
    ($choice:expr, |$k:ident| $body:expr) => {
        match $choice {
            $crate::physics::kernel::KernelChoice::CubicSpline($k) => $body,
            $crate::physics::kernel::KernelChoice::WendlandC2($k) => $body,
        }
    };
}
pub(crate) use with_kernel;

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ W dA over the plane by the midpoint rule on a fine polar grid.
    fn integral<K: Kernel>(k: &K) -> f64 {
        let n = 20_000;
        let dr = k.support() / n as f64;
        (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                2.0 * PI * r * k.w(r) * dr
            })
            .sum()
    }

    fn check_gradient<K: Kernel>(k: &K) {
        for i in 1..200 {
            let r = k.support() * i as f64 / 200.0;
            let e = 1e-7 * k.support();
            let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            let an = k.grad_factor(r) * r;
            assert!(
                (fd - an).abs() < 1e-5 * k.w(0.0) / k.support(),
                "r={r}: {fd} vs {an}"
            );
        }
    }

    #[test]
    fn cubic_spline_is_normalised_and_matches_eq10() {
        let h = 0.013;
        let k = CubicSpline::new(h);
        assert!((integral(&k) - 1.0).abs() < 1e-6);
        // W(0) = 15/(7π h²) · 2/3 = 10/(7π h²).
        assert!((k.w(0.0) - 10.0 / (7.0 * PI * h * h)).abs() < 1e-9 * k.w(0.0));
        assert_eq!(k.w(2.0 * h), 0.0);
        check_gradient(&k);
    }

    #[test]
    fn wendland_is_normalised() {
        let h = 0.02;
        let k = WendlandC2::new(h);
        assert!((integral(&k) - 1.0).abs() < 1e-6);
        assert!((k.w(0.0) - 7.0 / (4.0 * PI * h * h)).abs() < 1e-9 * k.w(0.0));
        assert_eq!(k.w(2.0 * h), 0.0);
        check_gradient(&k);
    }
}
