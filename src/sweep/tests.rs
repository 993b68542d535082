//! Sweep expansion: grid × list, key paths as `--set` takes them, errors naming the key and
//! the run, fixed log names.

use std::path::Path;

use serde_json::{json, Value};

use super::*;

fn tiny() -> Value {
    serde_json::from_str(include_str!("../../tests/cases/tiny.json")).unwrap()
}

fn expand(sweep: Value) -> Result<Sweep, SweepError> {
    Sweep::from_json_str(&sweep.to_string(), Path::new("s.json"))
}

#[test]
fn a_grid_is_a_cartesian_product_and_a_list_follows_it() {
    let s = expand(json!({
        "name": "g", "base": tiny(),
        "grid": {"wavemaker.amplitude": [0.005, 0.01], "wavemaker.period": [0.7, 0.8, 0.9]},
        "list": [{"tank.water_depth": 0.11, "gauges[1].x": 0.7}]
    }))
    .unwrap();
    assert_eq!(s.runs.len(), 2 * 3 + 1);
    let amps: Vec<f64> = s.runs[..6]
        .iter()
        .map(|r| r.case.wavemaker.as_ref().unwrap().amplitude)
        .collect();
    assert_eq!(amps, [0.005, 0.005, 0.005, 0.01, 0.01, 0.01]);
    let periods: Vec<f64> = s.runs[..6]
        .iter()
        .map(|r| r.case.wavemaker.as_ref().unwrap().period)
        .collect();
    assert_eq!(periods, [0.7, 0.8, 0.9, 0.7, 0.8, 0.9]);
    let last = &s.runs[6];
    assert_eq!(last.case.tank.water_depth, 0.11);
    // The key path with an index reached the second gauge; the base's amplitude is kept.
    assert_eq!(last.case.gauges[1].x, 0.7);
    assert_eq!(last.case.wavemaker.as_ref().unwrap().amplitude, 0.01);
    assert_eq!(
        s.varied_keys(),
        [
            "wavemaker.amplitude",
            "wavemaker.period",
            "gauges[1].x",
            "tank.water_depth"
        ]
    );
    for (i, r) in s.runs.iter().enumerate() {
        assert_eq!(r.index, i);
        assert!(r.stem.starts_with(&format!("g-{i}-")), "{}", r.stem);
    }
}

#[test]
fn log_names_are_fixed_by_the_override_set() {
    let a = expand(json!({"name": "n", "base": tiny(),
        "list": [{"wavemaker.period": 0.7, "wavemaker.amplitude": 0.005}]}))
    .unwrap();
    let b = expand(json!({"name": "n", "base": tiny(),
        "list": [{"wavemaker.amplitude": 0.005, "wavemaker.period": 0.7}]}))
    .unwrap();
    let c = expand(json!({"name": "n", "base": tiny(),
        "list": [{"wavemaker.amplitude": 0.006, "wavemaker.period": 0.7}]}))
    .unwrap();
    assert_eq!(a.runs[0].stem, b.runs[0].stem);
    assert_ne!(a.runs[0].stem, c.runs[0].stem);
    let mut other_base = tiny();
    other_base["duration"] = json!(1.0);
    let d = expand(json!({"name": "n", "base": other_base,
        "list": [{"wavemaker.period": 0.7, "wavemaker.amplitude": 0.005}]}))
    .unwrap();
    assert_ne!(
        a.runs[0].stem, d.runs[0].stem,
        "a changed base case gets new log names"
    );
    assert_eq!(a.runs[0].log_name(), format!("{}.mcap", a.runs[0].stem));
}

#[test]
fn a_relative_base_is_read_beside_the_sweep_file() {
    let dir = std::env::temp_dir().join(format!("wavetank-sweep-base-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(dir.join("tiny.json"), tiny().to_string()).unwrap();
    let file = dir.join("sub/s.json");
    let text = json!({"name": "r", "base": "../tiny.json",
        "grid": {"duration": [0.5, 1.0]}})
    .to_string();
    let s = Sweep::from_json_str(&text, &file).unwrap();
    assert_eq!(s.runs.len(), 2);
    assert_eq!(s.runs[1].case.duration, 1.0);
    let e = Sweep::from_json_str(&text.replace("../tiny", "../none"), &file).unwrap_err();
    assert!(e.message.starts_with("base: cannot read"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Each bad sweep is refused with a message naming the key (and the run, for a case error).
#[test]
fn bad_sweeps_name_the_key() {
    let cases: Vec<(Value, &str)> = vec![
        (
            json!({"name": "b", "base": tiny(), "grid": {"wavemaker.amplitud": [0.01]}}),
            "run 0 (wavemaker.amplitud=0.01): wavemaker.amplitud",
        ),
        (
            json!({"name": "b", "base": tiny(), "list": [{}, {"wavemaker.period": -1.0}]}),
            "run 1 (wavemaker.period=-1.0): wavemaker.period",
        ),
        (
            json!({"name": "b", "base": tiny(), "list": [{"gauges[5].x": 0.3}]}),
            "run 0 (gauges[5].x=0.3): --set gauges[5].x=0.3: index 5 is past the end",
        ),
        (
            json!({"name": "b", "base": tiny(), "grid": {"duration": []}}),
            "grid.duration: must be a non-empty list",
        ),
        (
            json!({"name": "b", "base": tiny(), "list": [3]}),
            "list[0]:",
        ),
        (
            json!({"name": "b", "base": tiny()}),
            "grid, list: the sweep has no run",
        ),
        (json!({"base": tiny(), "list": [{}]}), "name: missing"),
        (
            json!({"name": "a/b", "base": tiny(), "list": [{}]}),
            "name: must be",
        ),
        (json!({"name": "b", "list": [{}]}), "base: missing"),
        (
            json!({"name": "b", "base": 4, "list": [{}]}),
            "base: must be",
        ),
        (
            json!({"name": "b", "base": tiny(), "list": [{}], "grids": {}}),
            "grids: unknown key",
        ),
    ];
    for (sweep, want) in cases {
        let e = expand(sweep.clone()).expect_err(&sweep.to_string());
        assert!(e.to_string().starts_with("s.json: "), "{e}");
        assert!(
            e.message.starts_with(want),
            "{sweep}\n  gave: {e}\n  want: {want}"
        );
    }
}

#[test]
fn a_sweep_file_is_told_from_a_case_file_by_its_base() {
    assert!(is_sweep_file(
        r#"{"name": "s", "base": "c.json", "list": []}"#
    ));
    assert!(!is_sweep_file(include_str!("../../tests/cases/tiny.json")));
    assert!(!is_sweep_file("not json"));
}

#[test]
fn the_slurm_array_covers_every_run_and_sizes_its_tasks() {
    let s = expand(json!({"name": "sl", "base": tiny(), "grid": {"duration": [0.5, 1.0, 1.5]}}))
        .unwrap();
    let task = SlurmTask::for_sweep(&s, 2);
    assert_eq!(task.cpus, 1, "the tiny tank is one thread's work");
    assert!(task.memory_mb >= 256);
    let script = slurm_script(
        &s,
        task,
        Path::new("/bin/wavetank"),
        Path::new("/d/s.json"),
        Path::new("/d/out"),
    );
    assert!(script.starts_with("#!/bin/bash\n"));
    for line in [
        "#SBATCH --array=0-2\n",
        "#SBATCH --cpus-per-task=1\n",
        "#SBATCH --output=/d/out/slurm-%A_%a.out\n",
        "exec /bin/wavetank sweep /d/s.json --out-dir /d/out --task \"$SLURM_ARRAY_TASK_ID\"",
    ] {
        assert!(script.contains(line), "missing {line:?} in\n{script}");
    }
}

/// Eight tasks recording their runs at once (each its own open of the lock file, as separate
/// processes would be) lose none of each other's entries.
#[test]
fn concurrent_index_updates_lose_no_entry() {
    let dir = std::env::temp_dir().join(format!("wavetank-index-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let s = expand(json!({"name": "c", "base": tiny(),
        "grid": {"duration": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]}}))
    .unwrap();
    std::thread::scope(|scope| {
        for i in 0..8 {
            let (dir, s) = (&dir, &s);
            scope.spawn(move || {
                Index::update(dir, s, |idx| {
                    idx.runs[i].status = RunStatus::Refused;
                    idx.runs[i].exit_code = Some(2);
                    idx.runs[i].reason = Some(format!("task {i}"));
                })
                .unwrap();
            });
        }
    });
    let idx = Index::read(&dir).unwrap();
    for (i, e) in idx.runs.iter().enumerate() {
        assert_eq!(e.status, RunStatus::Refused, "entry {i} lost: {e:?}");
        assert_eq!(e.reason.as_deref(), Some(format!("task {i}").as_str()));
    }
    // A later update keeps them: the old entry's states that no log can show survive.
    Index::update(&dir, &s, |_| {}).unwrap();
    assert_eq!(Index::read(&dir).unwrap(), idx);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The committed golden log is finished; cut in half it is cut short; absent it is missing.
#[test]
fn a_logs_state_comes_from_its_last_run_record() {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/golden.mcap");
    assert_eq!(LogState::of(&golden), LogState::Closed("finished".into()));
    assert!(LogState::of(&golden).is_finished());
    let dir = std::env::temp_dir().join(format!("wavetank-logstate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bytes = std::fs::read(&golden).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert_eq!(LogState::of(&cut), LogState::CutShort);
    assert_eq!(LogState::of(&dir.join("none.mcap")), LogState::Missing);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A base case without checkpoints gets CHECKPOINTS_PER_RUN of them per run (so a cut-short
/// run can be resumed); one that sets its own interval keeps it.
#[test]
fn sweep_runs_carry_checkpoints() {
    let s = expand(json!({"name": "c", "base": tiny(),
        "grid": {"duration": [1.0, 2.0]}}))
    .unwrap();
    let intervals: Vec<Option<f64>> = s
        .runs
        .iter()
        .map(|r| r.case.output.checkpoint_interval)
        .collect();
    assert_eq!(intervals, [Some(0.1), Some(0.2)]);
    let mut base = tiny();
    base["output"]["checkpoint_interval"] = json!(0.25);
    let s = expand(json!({"name": "c", "base": base, "grid": {"duration": [1.0]}})).unwrap();
    assert_eq!(s.runs[0].case.output.checkpoint_interval, Some(0.25));
}
