//! Regression: particles leaked through the wall particles at the beach toe.
//!
//! With the wall-corner fix of the session's review, the beach's deeper rows below y = 0 were
//! dropped where the bed rows did not reach, leaving a hole under the toe: the quickstart
//! (toe 4.0 m, slope 1:3, dp 12.5 mm) stopped at t = 0.20 s, "particle left the tank at
//! (4.0557, −0.0012) m". Verified fixed over the quickstart's first 0.5 s.

use wavetank::case::Case;
use wavetank::simulation::Simulation;

#[test]
fn quickstart_beach_toe_holds_the_water() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/cases/quickstart.json"
    ))
    .unwrap();
    let case = Case::from_json_str(&text).unwrap();
    let mut sim = Simulation::new(&case).unwrap();
    while sim.t < 0.5 {
        let dt = sim.stable_dt();
        sim.advance(dt).unwrap_or_else(|e| panic!("{e}"));
    }
    let toe = case.tank.beach.unwrap().toe;
    let p = &sim.particles;
    for i in 0..p.len() {
        assert!(
            p.y[i] >= -1e-3 && p.y[i] >= case.bed_height(p.x[i]) - 0.5 * case.resolution.dp,
            "particle {} at ({}, {}) is below the bed or beach (toe {toe})",
            p.id[i],
            p.x[i],
            p.y[i]
        );
    }
}
