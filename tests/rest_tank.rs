//! A tank at rest (no wavemaker) must stay at rest: the physics the paper's scheme and the
//! modern scheme both have to get right before any wave.

use wavetank::case::Case;
use wavetank::simulation::Simulation;

/// The rest tank with `scheme=…` (a preset name) followed by any further `--set` overrides.
fn rest_case(scheme: &str) -> Case {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/cases/rest.json")).unwrap();
    let mut sets = vec![];
    for (k, part) in scheme.split(' ').enumerate() {
        sets.push(if k == 0 {
            format!("scheme={part}")
        } else {
            part.to_string()
        });
    }
    Case::from_json_with_sets(&text, &sets).unwrap()
}

fn run_to(sim: &mut Simulation, t_end: f64) {
    while sim.t < t_end - 1e-12 {
        let dt = sim.stable_dt().min(t_end - sim.t);
        sim.advance(dt).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// What a rest tank must keep: containment, mass, stillness, and the interior pressure.
/// Returns the bed pressure error (bottom layer extrapolated to the bed) for the caller.
fn check_rest(scheme: &str) -> f64 {
    let case = rest_case(scheme);
    let mut sim = Simulation::new(&case).unwrap();
    let mass0 = sim.particles.total_mass();
    run_to(&mut sim, 2.0);
    let p = &sim.particles;
    let (len, height, h) = (case.tank.length, case.tank.height, case.tank.water_depth);
    let rho0 = case.physics.rho0;
    let g = case.physics.gravity;
    // No particle outside the tank (above `height` counts as outside).
    for i in 0..p.len() {
        assert!(
            p.x[i] >= -1e-3 && p.x[i] <= len + 1e-3 && p.y[i] >= -1e-3 && p.y[i] <= height,
            "{scheme}: particle {} at ({}, {}) left the tank",
            p.id[i],
            p.x[i],
            p.y[i]
        );
    }
    // Mass exactly conserved: the same particles with the same masses, summed in id order.
    let mut by_id = vec![0.0; p.len()];
    for i in 0..p.len() {
        by_id[p.id[i] as usize] = p.mass[i];
    }
    assert_eq!(by_id.iter().sum::<f64>(), mass0, "{scheme}: mass changed");
    // Interior particles (a kernel support away from bed and surface) against ρ0 g (h − y).
    let dp = case.resolution.dp;
    let support = 2.0 * sim.h;
    let interior: Vec<usize> = (0..p.len())
        .filter(|&i| p.y[i] > support && p.y[i] < h - support)
        .collect();
    let mean_interior: f64 = interior
        .iter()
        .map(|&i| (sim.eos.pressure(p.rho[i]) - rho0 * g * (h - p.y[i])) / (rho0 * g * h))
        .sum::<f64>()
        / interior.len() as f64;
    println!(
        "{scheme}: interior pressure − ρ0 g (h − y): mean {:+.2} % of ρ0 g h",
        mean_interior * 100.0
    );
    assert!(
        mean_interior.abs() < 0.05,
        "{scheme}: interior off hydrostatic"
    );
    // Bottom layer pressure, extrapolated to the bed along the hydrostatic gradient.
    let bottom: Vec<usize> = (0..p.len()).filter(|&i| p.y[i] < dp).collect();
    assert!(bottom.len() > 10);
    let mean_bed: f64 = bottom
        .iter()
        .map(|&i| sim.eos.pressure(p.rho[i]) + rho0 * g * p.y[i])
        .sum::<f64>()
        / bottom.len() as f64;
    let want = rho0 * g * h;
    let err = (mean_bed - want) / want;
    println!(
        "{scheme}: bed pressure {mean_bed:.1} Pa vs ρ0 g h = {want:.1} Pa ({:+.2} %)",
        err * 100.0
    );
    // Kinetic energy below 1e-3 of the column's potential energy ½ ρ0 g h² L.
    let ke: f64 = (0..p.len())
        .map(|i| 0.5 * p.mass[i] * (p.vx[i].powi(2) + p.vy[i].powi(2)))
        .sum();
    let pe = 0.5 * rho0 * g * h * h * len;
    println!(
        "{scheme}: KE/PE = {:.2e}, max |v| = {:.4} m/s",
        ke / pe,
        sim.max_speed()
    );
    assert!(ke < 1e-3 * pe, "{scheme}: KE/PE = {:.2e}", ke / pe);
    err
}

#[test]
fn modern_scheme_tank_stays_at_rest() {
    let bed = check_rest("modern");
    assert!(
        bed.abs() < 0.05,
        "modern: bed pressure off by {:.2} %",
        bed * 100.0
    );
}

/// The options of the modern preset that touch the pressure must keep the tank at rest too.
#[test]
fn modern_options_keep_the_tank_at_rest() {
    for options in [
        "modern physics.kernel_correction=0.75",
        "modern physics.density_diffusion.kind=antuono",
    ] {
        let bed = check_rest(options);
        assert!(
            bed.abs() < 0.05,
            "{options}: bed pressure off by {:.2} %",
            bed * 100.0
        );
    }
}

#[test]
fn paper_scheme_tank_stays_at_rest() {
    check_rest("paper");
}

/// The bed-pressure target, ρ0 g h within 5 %, for the paper's scheme. NOT MET: +34 % (h'/dp = 1.3;
/// +12 % at h'/dp = 1.0, +52 % at 2.0). Fluid-only SPH with penalty walls truncates the
/// kernel of the bottom rows, which then need extra pressure to carry the column; the paper's
/// Algorithm 1 has nothing to correct it. Wall particles (the modern preset) fix it: +1.1 %.
#[test]
#[ignore = "target not met by the paper's scheme: bed pressure +34 % (see docs/validation.md)"]
fn paper_scheme_bed_pressure_within_5_pct() {
    let bed = check_rest("paper");
    assert!(
        bed.abs() < 0.05,
        "paper: bed pressure off by {:.2} %",
        bed * 100.0
    );
}
