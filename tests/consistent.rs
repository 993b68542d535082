//! δ⁺-SPH shifting and the consistent pressure gradients (issue 13; the `consistent` preset,
//! its filtered pair-averaged form, and the plain pair-averaged form with and without
//! `physics.shifting`): what they must never break. Their wave and rest-tank targets are
//! measured by `tools/validate.py` (docs/validation-notes.md), not here.

use wavetank::case::Case;
use wavetank::energy;
use wavetank::simulation::Simulation;

fn case(file: &str, sets: &[&str]) -> Case {
    let path = format!("{}/cases/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Case::from_json_with_sets(&text, &sets).unwrap()
}

fn run_to(sim: &mut Simulation, t_end: f64) {
    while sim.t < t_end - 1e-12 {
        let dt = sim.stable_dt().min(t_end - sim.t);
        sim.advance(dt).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// Kinetic + potential + elastic energy of the fluid, J per m.
fn total_energy(sim: &Simulation) -> f64 {
    let g = sim.case.physics.gravity;
    let walls = sim.walls(sim.t);
    let e = energy::measure(&sim.particles, &sim.eos, g, &walls, None);
    e.kinetic + e.potential_abs + e.internal
}

/// Shifting moves particles, never masses, and must not lift the water, and the consistent
/// gradient must not feed the tank at rest: on it (h/dp = 20, 2 s) the mass is the same to the
/// bit, no particle rises more than dp above the still-water level, and the energy does not
/// grow (no work enters a tank at rest).
#[test]
fn tank_at_rest_keeps_its_mass_and_level_and_gains_no_energy() {
    // The preset itself (the filtered form), and the pair-averaged form with `modern`'s
    // artificial viscosity (the preset before 22 Dec) without and with shifting.
    let artificial = r#"physics.viscosity={"kind":"artificial","alpha":0.01,"beta":0,"tau":0.001}"#;
    let pair = "physics.pressure_gradient=pair_averaged";
    let variants: [(&str, &[&str]); 3] = [
        ("pair_averaged_filtered (the preset)", &[]),
        ("pair_averaged", &[pair, artificial]),
        (
            "pair_averaged, shifting 0.25",
            &[pair, artificial, "physics.shifting=0.25"],
        ),
    ];
    for (gradient, sets) in variants {
        let sets: Vec<&str> = std::iter::once("scheme=consistent")
            .chain(sets.iter().copied())
            .collect();
        let c = case("rest.json", &sets);
        let mut sim = Simulation::new(&c).unwrap();
        let mass0 = sim.particles.total_mass();
        let e0 = total_energy(&sim);
        run_to(&mut sim, 2.0);
        let p = &sim.particles;
        let mut by_id = vec![0.0; p.len()];
        for i in 0..p.len() {
            by_id[p.id[i] as usize] = p.mass[i];
        }
        assert_eq!(by_id.iter().sum::<f64>(), mass0, "{gradient}: mass changed");
        let (h, dp) = (c.tank.water_depth, c.resolution.dp);
        let top = p.y.iter().fold(f64::MIN, |m, &y| m.max(y));
        let e1 = total_energy(&sim);
        println!(
            "{gradient}: top {:+.2} dp above h, energy change {:+.3e} J/m of {:.3e}, max |v| {:.4} m/s",
            (top - h) / dp,
            e1 - e0,
            e0,
            sim.max_speed()
        );
        assert!(
            top < h + dp,
            "{gradient}: a particle at {top} m, over h + dp"
        );
        assert!(e1 <= e0, "{gradient}: energy grew by {} J/m", e1 - e0);
    }
}

/// Shifting and the consistent gradients keep the gather form: the state after some steps of
/// a flap case is the same bits with one thread as with two.
#[test]
fn same_state_whatever_the_threads() {
    for gradient in ["pair_averaged", "pair_averaged_filtered", "difference"] {
        let set = format!("physics.pressure_gradient={gradient}");
        let c = case(
            "quickstart.json",
            &[
                "scheme=consistent",
                &set,
                "physics.shifting=0.25",
                "resolution.dp=0.02",
            ],
        );
        let state = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut sim = Simulation::new(&c).unwrap();
                for _ in 0..200 {
                    let dt = sim.stable_dt();
                    sim.advance(dt).unwrap();
                }
                let p = &sim.particles;
                let mut rows: Vec<_> = (0..p.len())
                    .map(|i| {
                        (
                            p.id[i],
                            p.x[i].to_bits(),
                            p.y[i].to_bits(),
                            p.rho[i].to_bits(),
                        )
                    })
                    .collect();
                rows.sort();
                rows
            })
        };
        assert!(state(1) == state(2), "{gradient}: 1 and 2 threads differ");
    }
}
