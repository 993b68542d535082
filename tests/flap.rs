//! The wavemaker's tests, on the real `wavetank` binary: `/flap` follows Eq. (7) with the
//! ramp of DESIGN.md §2 and θ = arctan(x_d/h) to rounding, its angular velocity and power are
//! consistent, and a gauge 3 h from the flap oscillates with the flap period within 2 % once the
//! ramp and the wave front have passed.

mod common;

use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::OnceLock;

use common::Log;
use wavetank::messages::{self, Flap, Gauge};
use wavetank::theory;

const DEPTH: f64 = 0.1;
const AMPLITUDE: f64 = 0.01;
const PERIOD: f64 = 0.8;
const RAMP: f64 = 0.5;
const DURATION: f64 = 5.0;
const GAUGE_X: f64 = 3.0 * DEPTH;
const ENERGY_RATE: f64 = 200.0;

/// A 2 m tank (the end-wall reflection reaches the gauge at (2L − x)/c_g = 5.15 s), dp = h/8,
/// 5 s: about 4.1 flap periods at the gauge after ramp + x/c_g + T.
fn flap_log() -> &'static (PathBuf, Log) {
    static LOG: OnceLock<(PathBuf, Log)> = OnceLock::new();
    LOG.get_or_init(|| {
        let dir = common::fresh_dir("flap");
        let mut case = common::tiny_case("flaptank");
        case["tank"]["length"] = 2.0.into();
        case["tank"]["water_depth"] = DEPTH.into();
        case["wavemaker"]["amplitude"] = AMPLITUDE.into();
        case["wavemaker"]["period"] = PERIOD.into();
        case["wavemaker"]["ramp"] = RAMP.into();
        case["resolution"]["dp"] = 0.0125.into();
        case["duration"] = DURATION.into();
        case["gauges"] = serde_json::json!([{"name": "G3h", "x": GAUGE_X}]);
        case["output"] = serde_json::json!({
            "gauge_rate": 100.0, "surface_rate": 2.0, "snapshot_rate": 0.0, "energy_rate": ENERGY_RATE
        });
        let path = common::write_case(&dir, &case);
        let out = dir.join("flap.mcap");
        common::run_solver(&path, &out, None);
        let log = Log::read(&out);
        (out, log)
    })
}

#[test]
fn flap_follows_eq7_with_the_ramp_to_rounding() {
    let (_, log) = flap_log();
    let flap: Vec<Flap> = log.decode(messages::TOPIC_FLAP);
    assert_eq!(flap.len(), (DURATION * ENERGY_RATE) as usize + 1);
    let sigma = 2.0 * PI / PERIOD;
    let (mut max_d, mut max_a) = (0.0f64, 0.0f64);
    let (mut n_ramp, mut n_after) = (0, 0);
    for f in &flap {
        let xd = AMPLITUDE * (sigma * f.t).sin() * common::ramp_factor(f.t, RAMP);
        let theta = (xd / DEPTH).atan();
        let (ed, ea) = ((f.displacement - xd).abs(), (f.angle - theta).abs());
        max_d = max_d.max(ed);
        max_a = max_a.max(ea);
        // To rounding: a few ulps of the amplitude.
        assert!(
            ed <= 1e-14 * AMPLITUDE,
            "displacement {} vs Eq. 7 {xd} at t = {}",
            f.displacement,
            f.t
        );
        assert!(
            ea <= 1e-14 * (AMPLITUDE / DEPTH).atan(),
            "angle {} vs arctan(x_d/h) {theta} at t = {}",
            f.angle,
            f.t
        );
        if f.t < RAMP {
            n_ramp += 1;
        } else {
            n_after += 1;
        }
    }
    println!("Eq. 7: max |Δx_d| = {max_d:.2e} m, max |Δθ| = {max_a:.2e} rad over {n_ramp} ramp + {n_after} later samples");
    assert!(n_ramp >= 50 && n_after >= 500);
    // Full stroke reached after the ramp: the extreme displacement is A_f.
    let peak = flap
        .iter()
        .filter(|f| f.t >= RAMP)
        .map(|f| f.displacement.abs())
        .fold(0.0, f64::max);
    assert!((peak - AMPLITUDE).abs() < 1e-3 * AMPLITUDE, "peak {peak}");
    assert_eq!(flap[0].angle, 0.0);
    assert_eq!(flap[0].angular_velocity, 0.0);
}

#[test]
fn flap_angular_velocity_and_power_are_consistent() {
    let (_, log) = flap_log();
    let flap: Vec<Flap> = log.decode(messages::TOPIC_FLAP);
    let omega_max = flap
        .iter()
        .map(|f| f.angular_velocity.abs())
        .fold(0.0, f64::max);
    // Amplitude of dθ/dt after the ramp: σ A_f / h (θ ≈ x_d / h, small angles).
    let want = 2.0 * PI / PERIOD * AMPLITUDE / DEPTH;
    assert!(
        (omega_max / want - 1.0).abs() < 0.01,
        "max dθ/dt {omega_max} vs σ A_f/h {want}"
    );
    // Central differences of the angle at 200 samples/s: truncation error θ‴Δt²/6, about
    // (σΔt)²/6 ≈ 2.6e-4 of the amplitude after the ramp and ≤ 9e-4 inside it. At t = ramp the
    // second derivative of r(t) jumps by ½(π/ramp)², which costs the one stencil across it
    // about jump·Δt/4 ≈ 2e-3 of the amplitude: it gets its own bound.
    let (mut worst, mut worst_t, mut at_ramp) = (0.0f64, 0.0, 0.0f64);
    for w in flap.windows(3) {
        let fd = (w[2].angle - w[0].angle) / (w[2].t - w[0].t);
        let e = (fd - w[1].angular_velocity).abs();
        if w[0].t < RAMP && w[2].t > RAMP {
            at_ramp = at_ramp.max(e);
        } else if e > worst {
            (worst, worst_t) = (e, w[1].t);
        }
    }
    println!(
        "angular velocity vs central difference: max error {:.2e} of its amplitude \
         (at t = {worst_t}), {:.2e} across the end of the ramp",
        worst / omega_max,
        at_ramp / omega_max
    );
    assert!(
        worst < 1e-3 * omega_max,
        "dθ/dt departs from the finite difference by {worst} at t = {worst_t}"
    );
    assert!(
        at_ramp < 4e-3 * omega_max,
        "dθ/dt departs from the finite difference by {at_ramp} at the end of the ramp"
    );
    // serde_json's default float parser may land one ulp off the written value, so "equal"
    // here means within a few ulps.
    for f in &flap {
        let want = -f.moment * f.angular_velocity;
        assert!(
            (f.power - want).abs() <= 4.0 * f64::EPSILON * want.abs(),
            "power {} vs −moment·angular_velocity {want} at t = {}",
            f.power,
            f.t
        );
    }
    // At rest the water pushes the flap toward −x: the hydrostatic moment −ρ0 g h³/6.
    let hydro = -1000.0 * 9.81 * DEPTH.powi(3) / 6.0;
    let m0 = flap[0].moment;
    println!("moment at rest {m0:.4} N·m/m vs −ρ0 g h³/6 = {hydro:.4}");
    assert!(
        (m0 / hydro - 1.0).abs() < 0.05,
        "moment at rest {m0} vs {hydro}"
    );
    // Over whole periods after the ramp the flap puts energy into the water.
    let n = (PERIOD * ENERGY_RATE).round() as usize;
    let start = flap.iter().position(|f| f.t >= RAMP + PERIOD).unwrap();
    let periods = (flap.len() - 1 - start) / n;
    let seg = &flap[start..=start + periods * n];
    let mean_power: f64 = seg
        .windows(2)
        .map(|w| 0.5 * (w[0].power + w[1].power) * (w[1].t - w[0].t))
        .sum::<f64>()
        / (seg.last().unwrap().t - seg[0].t);
    println!("mean flap power over {periods} periods after the ramp: {mean_power:.4} W/m");
    assert!(
        mean_power > 0.0,
        "the flap takes energy out: {mean_power} W/m"
    );
}

#[test]
fn gauge_3h_from_the_flap_oscillates_with_the_flap_period() {
    let (_, log) = flap_log();
    let gauges: Vec<Gauge> = log.decode("/gauges/G3h");
    let sigma = 2.0 * PI / PERIOD;
    let k = theory::wavenumber(sigma, DEPTH, 9.81);
    let cg = theory::group_velocity(sigma, k, DEPTH);
    let t0 = RAMP + GAUGE_X / cg + PERIOD;
    let window: Vec<(f64, f64)> = gauges
        .iter()
        .filter(|g| g.t >= t0)
        .map(|g| {
            (
                g.t,
                g.eta.unwrap_or_else(|| panic!("gauge dry at t = {}", g.t)),
            )
        })
        .collect();
    let mean = window.iter().map(|w| w.1).sum::<f64>() / window.len() as f64;
    let mut ups = Vec::new();
    for w in window.windows(2) {
        let (a, b) = (w[0].1 - mean, w[1].1 - mean);
        if a < 0.0 && b >= 0.0 {
            ups.push(w[0].0 + (w[1].0 - w[0].0) * (-a) / (b - a));
        }
    }
    let (lo, hi) = window
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), w| (l.min(w.1), h.max(w.1)));
    println!(
        "gauge at x = {GAUGE_X} m: window {t0:.3}–{DURATION} s (c_g = {cg:.4} m/s), \
         range {:.5} m, up-crossings {ups:.3?}",
        hi - lo
    );
    assert!(
        ups.len() >= 5,
        "need ≥ 4 periods in the window, got {} up-crossings",
        ups.len()
    );
    let period = (ups.last().unwrap() - ups[0]) / (ups.len() - 1) as f64;
    let err = period / PERIOD - 1.0;
    println!(
        "mean zero up-crossing period {period:.4} s vs flap period {PERIOD} s ({:+.2} %)",
        err * 100.0
    );
    assert!(
        err.abs() < 0.02,
        "period {period} s off by {:.2} %",
        err * 100.0
    );
    // Each single period too, so one spurious crossing cannot hide in the mean.
    for w in ups.windows(2) {
        let p = w[1] - w[0];
        assert!((p / PERIOD - 1.0).abs() < 0.1, "single period {p} s");
    }
    // A real wave, not noise: height of the order of Eq. (15).
    let h_theory = theory::flap_height_over_stroke(k * DEPTH) * 2.0 * AMPLITUDE;
    assert!(
        (hi - lo) > 0.5 * h_theory && (hi - lo) < 2.0 * h_theory,
        "range {} vs H(Eq. 15) {h_theory}",
        hi - lo
    );
}

#[test]
fn water_gains_no_more_energy_than_the_flap_puts_in() {
    // DESIGN.md §3: flap_work − (total − total(0)) is the energy dissipated, so over whole flap
    // periods the water's energy can grow by at most the flap's work. Compared at the same flap
    // phase (θ = −θmax, t = (n + ¾)T), so the water the flap displaces is the same at both ends.
    let (_, log) = flap_log();
    let e: Vec<wavetank::messages::Energy> = log.decode(messages::TOPIC_ENERGY);
    let at = |t: f64| {
        e.iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .unwrap()
    };
    let first = ((RAMP / PERIOD - 0.75).ceil() + 0.75) * PERIOD;
    let n = ((DURATION - first) / PERIOD).floor();
    let (a, b) = (at(first), at(first + n * PERIOD));
    let work = b.flap_work - a.flap_work;
    let gain = b.total - a.total;
    let (dk, dp, di) = (
        b.kinetic - a.kinetic,
        b.potential - a.potential,
        b.internal - a.internal,
    );
    println!(
        "t {:.2}–{:.2} s: flap work {work:.4} J/m, water energy gain {gain:.4} J/m \
         (kinetic {dk:+.4}, potential {dp:+.4}, internal {di:+.4}); dissipated {:.4} J/m",
        a.t,
        b.t,
        work - gain
    );
    assert!(work > 0.0, "the flap puts energy in: {work}");
    assert!(
        gain <= 1.05 * work,
        "the water gains {gain:.4} J/m but the flap put in only {work:.4} J/m: \
         energy is created (dissipation {:.4} J/m < 0)",
        work - gain
    );
}
