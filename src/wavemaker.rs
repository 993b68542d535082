//! The bed-hinged flap of Eq. (7): x_d(y, t) = (y/h) A_f sin(σ t) r(t), hinge at (0, 0),
//! with the smooth start r(t) = ½(1 − cos(π t / ramp)) of DESIGN.md §2.
//! The flap is a straight plate, so its angle is θ = arctan(x_d(h, t) / h).

use std::f64::consts::PI;

use crate::case::Wavemaker;

/// Kinematics of the flap at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlapState {
    /// Rotation about the hinge, rad, positive when the top leans toward +x.
    pub angle: f64,
    /// dθ/dt, rad/s.
    pub angular_velocity: f64,
    /// d²θ/dt², rad/s² (moves the wall particles' pressure condition).
    pub angular_acceleration: f64,
    /// Horizontal displacement at the still-water level, m.
    pub displacement: f64,
}

impl FlapState {
    pub const AT_REST: FlapState = FlapState {
        angle: 0.0,
        angular_velocity: 0.0,
        angular_acceleration: 0.0,
        displacement: 0.0,
    };

    /// Unit normal of the flap pointing into the water: (cos θ, −sin θ).
    pub fn normal(&self) -> (f64, f64) {
        (self.angle.cos(), -self.angle.sin())
    }
}

/// How far the top of a flap of stroke `amplitude` (at the still-water level `depth`) reaches
/// behind the hinge at the tank's full `height`, m: the room the neighbour grid needs at x < 0.
/// Eq. (7) is linear in y, so the top moves (height/depth) times the stroke.
pub fn flap_lean(w: Option<&Wavemaker>, depth: f64, height: f64) -> f64 {
    w.map_or(0.0, |w| w.amplitude / depth) * height
}

/// The prescribed flap motion.
#[derive(Debug, Clone, Copy)]
pub struct Flap {
    amplitude: f64,
    sigma: f64,
    ramp: f64,
    depth: f64,
}

impl Flap {
    pub fn new(w: &Wavemaker, depth: f64) -> Self {
        Self {
            amplitude: w.amplitude,
            sigma: 2.0 * PI / w.period,
            ramp: w.ramp,
            depth,
        }
    }

    /// r(t), dr/dt and d²r/dt².
    fn ramp(&self, t: f64) -> (f64, f64, f64) {
        if self.ramp > 0.0 && t < self.ramp {
            let w = PI / self.ramp;
            let a = w * t;
            (
                0.5 * (1.0 - a.cos()),
                0.5 * w * a.sin(),
                0.5 * w * w * a.cos(),
            )
        } else {
            (1.0, 0.0, 0.0)
        }
    }

    /// Flap state at time t.
    pub fn state(&self, t: f64) -> FlapState {
        let (r, dr, ddr) = self.ramp(t);
        let (s, c) = (self.sigma * t).sin_cos();
        let sg = self.sigma;
        let xd = self.amplitude * s * r;
        let dxd = self.amplitude * (sg * c * r + s * dr);
        let ddxd = self.amplitude * (-sg * sg * s * r + 2.0 * sg * c * dr + s * ddr);
        // θ = atan q with q = x_d/h.
        let (q, dq, ddq) = (xd / self.depth, dxd / self.depth, ddxd / self.depth);
        let k = 1.0 + q * q;
        FlapState {
            angle: q.atan(),
            angular_velocity: dq / k,
            angular_acceleration: ddq / k - 2.0 * q * dq * dq / (k * k),
            displacement: xd,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::WavemakerKind;

    #[test]
    fn follows_eq7_after_ramp_and_differentiates_consistently() {
        let w = Wavemaker {
            kind: WavemakerKind::Flap,
            amplitude: 0.02,
            period: 1.3,
            ramp: 1.0,
        };
        let f = Flap::new(&w, 0.25);
        for i in 0..300 {
            let t = 0.013 * i as f64;
            let s = f.state(t);
            if t >= 1.0 {
                let xd = 0.02 * (2.0 * PI * t / 1.3).sin();
                assert!((s.displacement - xd).abs() < 1e-15);
                assert!((s.angle - (xd / 0.25).atan()).abs() < 1e-15);
            }
            let e = 1e-6;
            let fd = (f.state(t + e).angle - f.state((t - e).max(0.0)).angle)
                / (t + e - (t - e).max(0.0));
            assert!((fd - s.angular_velocity).abs() < 1e-6, "t={t}");
            let fa = (f.state(t + e).angular_velocity - f.state((t - e).max(0.0)).angular_velocity)
                / (t + e - (t - e).max(0.0));
            assert!((fa - s.angular_acceleration).abs() < 1e-4, "t={t}");
        }
        assert_eq!(f.state(0.0), FlapState::AT_REST);
    }
}
