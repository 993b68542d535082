//! Every case file the project ships is built and stepped, not only schema-checked: a case that
//! parses but cannot run (a beach the lattice leaks through, a flap the grid does not reach, a
//! scheme whose time step collapses) fails here before a user meets it. Case files are the
//! `.json` files under `cases/`, except `ci_bounds.json` (the CI suite's bounds) and sweep
//! files under `cases/sweeps/`. A sweep file elsewhere (`cases/studies/`) is expanded, every
//! run's case validated, and its first and last runs stepped.

use std::path::{Path, PathBuf};

use wavetank::case::Case;
use wavetank::simulation::Simulation;
use wavetank::sweep::{is_sweep_file, Sweep};

/// Steps taken per case: enough for the rates to feed back into the state through both
/// halves of a step and a neighbour reorder.
const STEPS: usize = 20;

fn case_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "sweeps") {
                case_files(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "json")
            && path.file_name().is_some_and(|n| n != "ci_bounds.json")
        {
            out.push(path);
        }
    }
}

/// Each particle's mass, in id order (the solver reorders particles by cell).
fn by_id(sim: &Simulation) -> Vec<f64> {
    let p = &sim.particles;
    let mut m = vec![f64::NAN; p.len()];
    for (&id, &mass) in p.id.iter().zip(&p.mass) {
        m[id as usize] = mass;
    }
    m
}

#[test]
fn every_case_file_builds_and_steps() {
    let mut files = Vec::new();
    case_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("cases"),
        &mut files,
    );
    files.sort();
    assert!(files.len() >= 10, "found only {files:?}");
    let mut cases = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        if is_sweep_file(&text) {
            let sweep = Sweep::load(path).unwrap_or_else(|e| panic!("{e}"));
            let (first, last) = (&sweep.runs[0], &sweep.runs[sweep.runs.len() - 1]);
            cases.push((path.join(&first.stem), first.case.clone()));
            if last.index != first.index {
                cases.push((path.join(&last.stem), last.case.clone()));
            }
            continue;
        }
        let case = Case::from_json_with_sets(&text, &[])
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        cases.push((path.clone(), case));
    }
    for (path, case) in &cases {
        let mut sim = Simulation::new(case).unwrap();
        let masses = by_id(&sim);
        let n = sim.particles.len();
        assert!(n > 0, "{}: no fluid particles", path.display());
        for _ in 0..STEPS {
            let dt = sim.stable_dt();
            assert!(dt > 0.0 && dt.is_finite(), "{}: dt {dt}", path.display());
            sim.advance(dt)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
        assert_eq!(sim.particles.len(), n, "{}", path.display());
        assert!(by_id(&sim) == masses, "{}: a mass changed", path.display());
        assert!(sim.t > 0.0, "{}", path.display());
        eprintln!(
            "{}: {n} particles, {STEPS} steps to t = {:.2e} s",
            path.display(),
            sim.t
        );
    }
}
