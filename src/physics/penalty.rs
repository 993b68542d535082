//! The paper's collision treatment, Algorithm 1 (after Kelager 2006), read as DESIGN.md §2 states
//! it (the paper writes the test twice with opposite signs): with d = (r_w − r_i)·n the penetration behind a wall of inward normal n,
//! a particle with d > ε gets the acceleration f_s = (kp d − kd n·(q_i − q_w)) n, where q_w is
//! the wall's own velocity. kp is in s⁻², kd in s⁻¹.
//!
//! A particle stands for a parcel of water of size dp, so it touches a wall when its centre is
//! dp/2 from it: d is measured from the wall moved dp/2 into the water (`contact_offset`).
//! The initial lattice is cell-centred, so every wall particle starts exactly touching, and the
//! water column does not settle by dp/2 onto the bed (which measurably over-compresses the
//! bottom layer: +35 % bed pressure on a tank at rest with the offset at 0).

use crate::geometry::{TankWalls, WallKind};

/// Penetrations below ε count as touching, not colliding.
const EPSILON: f64 = 0.0;

#[derive(Debug, Clone, Copy)]
pub struct Penalty {
    pub kp: f64,
    pub kd: f64,
    /// Distance from a wall at which a particle touches it, dp/2, m.
    pub contact_offset: f64,
}

/// What the walls do to one particle.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WallContact {
    /// Acceleration, m/s².
    pub ax: f64,
    pub ay: f64,
    /// Moment per unit mass the particle exerts on the flap about the hinge, + in the +angle
    /// sense: the reaction −f_s·n acting at lever arm s.
    pub flap_moment_per_mass: f64,
    /// Spring energy per unit mass ½ kp d², J/kg.
    pub energy_per_mass: f64,
}

impl Penalty {
    /// Algorithm 1 for a particle at (x, y) moving at (vx, vy).
    #[inline]
    pub fn contact(&self, walls: &TankWalls, x: f64, y: f64, vx: f64, vy: f64) -> WallContact {
        let mut c = WallContact::default();
        for w in &walls.walls {
            let d = w.penetration(x, y) + self.contact_offset;
            if d <= EPSILON {
                continue;
            }
            // The wall point nearest the particle lies (d − offset) along n from it.
            let reach = d - self.contact_offset;
            let (wx, wy) = w.velocity_at(x, y, reach);
            let vn = (vx - wx) * w.nx + (vy - wy) * w.ny;
            let f = self.kp * d - self.kd * vn;
            c.ax += f * w.nx;
            c.ay += f * w.ny;
            c.energy_per_mass += 0.5 * self.kp * d * d;
            if w.kind == WallKind::Flap {
                c.flap_moment_per_mass -= f * w.lever_arm(x + reach * w.nx, y + reach * w.ny);
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;
    use crate::geometry::Tank;
    use crate::wavemaker::FlapState;

    fn tank() -> Tank {
        let case = Case::from_json_str(
            r#"{"name":"t","tank":{"length":1,"height":0.5,"water_depth":0.2},
            "resolution":{"dp":0.01},"duration":1,"scheme":"paper",
            "output":{"gauge_rate":10,"surface_rate":10,"snapshot_rate":1,"energy_rate":10}}"#,
        )
        .unwrap();
        Tank::new(&case)
    }

    #[test]
    fn spring_pushes_back_along_the_normal() {
        let walls = tank().walls(FlapState::AT_REST);
        let p = Penalty {
            kp: 2e6,
            kd: 100.0,
            contact_offset: 0.005,
        };
        // 1e-4 closer to the bed than touching, moving down at 0.1 m/s.
        let c = p.contact(&walls, 0.5, 0.005 - 1e-4, 0.0, -0.1);
        assert!((c.ay - (2e6 * 1e-4 + 100.0 * 0.1)).abs() < 1e-6);
        assert_eq!(c.ax, 0.0);
        assert_eq!(
            p.contact(&walls, 0.5, 0.0051, 0.0, -0.1),
            WallContact::default()
        );
    }

    #[test]
    fn flap_moment_opposes_water_pushing_on_it() {
        let flap = FlapState {
            angle: 0.05,
            angular_velocity: 0.3,
            angular_acceleration: 0.0,
            displacement: 0.0,
        };
        let walls = tank().walls(flap);
        let p = Penalty {
            kp: 2e6,
            kd: 0.0,
            contact_offset: 0.0,
        };
        // A particle just behind the leaning flap, 0.1 m up.
        let (x, y) = (0.1 * 0.05f64.tan() - 1e-4, 0.1);
        let c = p.contact(&walls, x, y, 0.0, 0.0);
        assert!(c.ax > 0.0, "pushed toward +x");
        // The water pushes the flap toward −angle: negative moment, lever arm ≈ 0.1 m.
        let f = (c.ax * c.ax + c.ay * c.ay).sqrt();
        assert!((c.flap_moment_per_mass + f * 0.1 / 0.05f64.cos()).abs() < 1e-3 * f * 0.1);
    }
}
