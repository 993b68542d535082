//! `/checkpoint` messages: the solver state, the samplers' memory and the clocks, packed so a
//! resumed run continues bit for bit, and unpacked again for `wavetank resume`.
//!
//! Scalars are JSON numbers (serde_json writes the shortest decimal that reads back to the
//! same f64, and reads it back exactly with its `float_roundtrip` feature); the per-particle
//! arrays are base64 of little-endian arrays, 76 bytes a particle before base64 (100 with the
//! kernel correction, 117 with the consistent gradients' supports and remainder, 133 with the
//! filtered viscosity's average as well), which keeps a checkpoint of 100 k particles near 10
//! to 18 MB before zstd.

use base64::engine::general_purpose::STANDARD as B64;
use base64::Engine;

use crate::log::messages::{Checkpoint, CheckpointClocks};
use crate::particles::Particles;
use crate::physics::kernel_correction::Moment;
use crate::physics::rates::{Rate, Support};
use crate::simulation::SolverState;

use super::clock::Clocks;
use super::sampler::Sampler;

fn f64s<'a>(values: impl Iterator<Item = &'a f64>) -> String {
    let bytes: Vec<u8> = values.flat_map(|v| v.to_le_bytes()).collect();
    B64.encode(bytes)
}

fn read_f64s(field: &str, text: &str, n: usize) -> Result<Vec<f64>, String> {
    let bytes = B64
        .decode(text)
        .map_err(|e| format!("/checkpoint.{field}: not base64: {e}"))?;
    if bytes.len() != 8 * n {
        return Err(format!(
            "/checkpoint.{field}: {} bytes where {n} float64 take {}",
            bytes.len(),
            8 * n
        ));
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("chunks of 8")))
        .collect())
}

/// The checkpoint of `state` with the samplers and clocks as they are now.
pub(super) fn pack(state: &SolverState, out: &Sampler, clocks: &Clocks) -> Checkpoint {
    let p = &state.particles;
    let (potential0, last_sampled) = out.memory();
    let ids: Vec<u8> = p.id.iter().flat_map(|v| v.to_le_bytes()).collect();
    Checkpoint {
        t: state.t,
        step: state.step,
        dt: state.dt,
        evaluations: state.evaluations,
        flap_work: state.flap_work,
        last_power: state.last_power,
        first_dt: state.first_dt,
        potential0,
        clocks: CheckpointClocks {
            gauges: clocks.gauges.next_index(),
            surface: clocks.surface.next_index(),
            energy: clocks.energy.next_index(),
            snapshot: clocks.snapshot.next_index(),
            checkpoint: clocks.checkpoint.next_index(),
        },
        last_sampled,
        particles: p.len() as u64,
        x: f64s(p.x.iter()),
        y: f64s(p.y.iter()),
        vx: f64s(p.vx.iter()),
        vy: f64s(p.vy.iter()),
        rho: f64s(p.rho.iter()),
        mass: f64s(p.mass.iter()),
        id: B64.encode(ids),
        ax: f64s(state.rates.iter().map(|r| &r.ax)),
        ay: f64s(state.rates.iter().map(|r| &r.ay)),
        drho: f64s(state.rates.iter().map(|r| &r.drho)),
        correction: f64s(state.correction.iter().flatten()),
        support: f64s(state.support.iter().flat_map(|s| &s.moment)),
        support_interior: B64.encode(
            state
                .support
                .iter()
                .map(|s| u8::from(s.interior))
                .collect::<Vec<u8>>(),
        ),
        remainder: f64s(state.remainder.iter().flat_map(|r| [&r.0, &r.1])),
        velocity_average: f64s(state.velocity_average.iter().flat_map(|a| [&a.0, &a.1])),
    }
}

/// The solver state a checkpoint holds, or what is wrong with it (naming the field).
pub fn unpack(c: &Checkpoint) -> Result<SolverState, String> {
    let n = usize::try_from(c.particles).map_err(|_| "/checkpoint.particles: too many")?;
    let arr = |field: &str, text: &str| read_f64s(field, text, n);
    let ids = B64
        .decode(&c.id)
        .map_err(|e| format!("/checkpoint.id: not base64: {e}"))?;
    if ids.len() != 4 * n {
        return Err(format!(
            "/checkpoint.id: {} bytes for {n} uint32",
            ids.len()
        ));
    }
    let (ax, ay, drho) = (arr("ax", &c.ax)?, arr("ay", &c.ay)?, arr("drho", &c.drho)?);
    let correction = if c.correction.is_empty() {
        Vec::new()
    } else {
        read_f64s("correction", &c.correction, 3 * n)?
            .chunks_exact(3)
            .map(|b| [b[0], b[1], b[2]])
            .collect()
    };
    let support = if c.support.is_empty() {
        Vec::new()
    } else {
        let moments = read_f64s("support", &c.support, 3 * n)?;
        let interior = B64
            .decode(&c.support_interior)
            .map_err(|e| format!("/checkpoint.support_interior: not base64: {e}"))?;
        if interior.len() != n {
            return Err(format!(
                "/checkpoint.support_interior: {} bytes for {n} uint8",
                interior.len()
            ));
        }
        moments
            .chunks_exact(3)
            .zip(interior)
            .map(|(a, inside)| {
                let (xx, xy, yy) = (a[0], a[1], a[2]);
                Support::new(Moment { xx, xy, yy }, inside != 0)
            })
            .collect()
    };
    let pairs = |field: &str, text: &str| -> Result<Vec<(f64, f64)>, String> {
        if text.is_empty() {
            return Ok(Vec::new());
        }
        let values = read_f64s(field, text, 2 * n)?;
        Ok(values.chunks_exact(2).map(|r| (r[0], r[1])).collect())
    };
    let remainder = pairs("remainder", &c.remainder)?;
    let velocity_average = pairs("velocity_average", &c.velocity_average)?;
    let particles = Particles {
        x: arr("x", &c.x)?,
        y: arr("y", &c.y)?,
        vx: arr("vx", &c.vx)?,
        vy: arr("vy", &c.vy)?,
        rho: arr("rho", &c.rho)?,
        mass: arr("mass", &c.mass)?,
        id: ids
            .chunks_exact(4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("chunks of 4")))
            .collect(),
    };
    let rates = (0..n)
        .map(|i| Rate {
            ax: ax[i],
            ay: ay[i],
            drho: drho[i],
            flap_moment: 0.0,
        })
        .collect();
    Ok(SolverState {
        particles,
        t: c.t,
        step: c.step,
        dt: c.dt,
        flap_work: c.flap_work,
        evaluations: c.evaluations,
        rates,
        correction,
        support,
        remainder,
        velocity_average,
        last_power: c.last_power,
        first_dt: c.first_dt,
    })
}

/// Put the samplers and clocks back as the checkpoint found them.
pub(super) fn restore_run(c: &Checkpoint, out: &mut Sampler, clocks: &mut Clocks) {
    out.restore_memory(c.potential0, c.last_sampled);
    let k = c.clocks;
    clocks.gauges.set_next_index(k.gauges);
    clocks.surface.set_next_index(k.surface);
    clocks.energy.set_next_index(k.energy);
    clocks.snapshot.set_next_index(k.snapshot);
    clocks.checkpoint.set_next_index(k.checkpoint);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;
    use crate::simulation::Simulation;

    /// A state after some steps, through the message's JSON and back: every number the same
    /// bits, the particles in the same order.
    #[test]
    fn a_checkpoint_reads_back_bit_for_bit() {
        let json = include_str!("../../tests/cases/tiny.json");
        let case =
            Case::from_json_with_sets(json, &["physics.kernel_correction=0.5".into()]).unwrap();
        let mut sim = Simulation::new(&case).unwrap();
        for _ in 0..20 {
            let dt = sim.stable_dt();
            sim.advance(dt).unwrap();
        }
        let mut state = SolverState::default();
        sim.save_state(&mut state);
        assert!(!state.correction.is_empty());
        let mut out = Sampler::new(&mut sim);
        out.restore_memory(-1.0 / 3.0, Default::default());
        let clocks = Clocks::new(&case.output);
        let text = serde_json::to_string(&pack(&state, &out, &clocks)).unwrap();
        let back: Checkpoint = serde_json::from_str(&text).unwrap();
        assert_eq!(back.potential0.to_bits(), (-1.0f64 / 3.0).to_bits());
        let s = unpack(&back).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (a, b) = (&state.particles, &s.particles);
        for (u, v) in [
            (&a.x, &b.x),
            (&a.vy, &b.vy),
            (&a.rho, &b.rho),
            (&a.mass, &b.mass),
        ] {
            assert_eq!(bits(u), bits(v));
        }
        assert_eq!(a.id, b.id);
        assert_eq!(
            bits(&state.rates.iter().map(|r| r.drho).collect::<Vec<_>>()),
            bits(&s.rates.iter().map(|r| r.drho).collect::<Vec<_>>())
        );
        assert_eq!(state.correction, s.correction);
        assert_eq!(
            (s.t.to_bits(), s.step, s.flap_work.to_bits(), s.first_dt),
            (
                state.t.to_bits(),
                state.step,
                state.flap_work.to_bits(),
                state.first_dt
            )
        );
        // A damaged array is refused by its field.
        let mut bad = back.clone();
        bad.vx.truncate(8);
        assert!(unpack(&bad).unwrap_err().contains("/checkpoint.vx"));
    }

    /// The `consistent` preset's supports (moment, interior flag and the inverse rebuilt from
    /// the moment) and remainder read back exactly; a damaged flag array is refused by name.
    #[test]
    fn a_consistent_checkpoint_reads_back_its_supports() {
        let json = include_str!("../../tests/cases/tiny.json");
        let case = Case::from_json_with_sets(json, &["scheme=consistent".into()]).unwrap();
        let mut sim = Simulation::new(&case).unwrap();
        for _ in 0..5 {
            let dt = sim.stable_dt();
            sim.advance(dt).unwrap();
        }
        let mut state = SolverState::default();
        sim.save_state(&mut state);
        let n = state.particles.len();
        assert_eq!((state.support.len(), state.remainder.len()), (n, n));
        assert!(
            state.support.iter().any(|s| s.interior) && state.support.iter().any(|s| !s.interior)
        );
        let out = Sampler::new(&mut sim);
        let c = pack(&state, &out, &Clocks::new(&case.output));
        let back: Checkpoint = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        let s = unpack(&back).unwrap();
        assert_eq!(s.support, state.support);
        let bits = |r: &[(f64, f64)]| {
            r.iter()
                .map(|v| (v.0.to_bits(), v.1.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&s.remainder), bits(&state.remainder));
        let mut bad = back;
        bad.support_interior = B64.encode([1u8; 3]);
        assert!(unpack(&bad)
            .unwrap_err()
            .contains("/checkpoint.support_interior"));
    }
}
