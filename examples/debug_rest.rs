use wavetank::case::Case;
use wavetank::simulation::Simulation;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string("cases/rest.json").unwrap();
    let case = Case::from_json_with_sets(&text, &a[2..]).unwrap();
    let t_end: f64 = a[1].parse().unwrap();
    let mut sim = Simulation::new(&case);
    while sim.t < t_end - 1e-12 {
        let dt = sim.stable_dt().min(t_end - sim.t);
        if let Err(e) = sim.advance(dt) {
            println!("{e}");
            return;
        }
    }
    let p = &sim.particles;
    let dp = case.resolution.dp;
    let bottom: Vec<usize> = (0..p.len()).filter(|&i| p.y[i] < dp).collect();
    let bed: f64 = bottom
        .iter()
        .map(|&i| sim.eos.pressure(p.rho[i]) + 9810.0 * p.y[i])
        .sum::<f64>()
        / bottom.len() as f64;
    let ke: f64 = (0..p.len())
        .map(|i| 0.5 * p.mass[i] * (p.vx[i].powi(2) + p.vy[i].powi(2)))
        .sum();
    let pe = 0.5 * 1000.0 * 9.81 * 0.04 * 1.0;
    println!(
        "{:?} bed {:+.2}% KE/PE {:.2e} vmax {:.4}",
        &a[2..],
        (bed / 1962.0 - 1.0) * 100.0,
        ke / pe,
        sim.max_speed()
    );
}
