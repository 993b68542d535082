//! `wavetank sweep` end to end on the tiny tank: a failed run does not stop the sweep, a
//! re-run skips finished logs, `--task i` runs exactly case i, and SIGINT to the sweep leaves
//! every log finished and the index naming each, after which a re-run completes the rest; a
//! run SIGKILLed after a checkpoint is resumed by the re-run, into a log whose channel data are
//! those of the same run done straight, and the sweep's runs are in its directory's catalogue.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

use serde_json::{json, Value};

use common::{fresh_dir, solver_bin, tiny_case, write_case};

/// A sweep file beside the tiny case, with these overrides, short runs.
fn write_sweep(dir: &Path, name: &str, duration: f64, list: Value) -> PathBuf {
    write_case(dir, &tiny_case("tiny"));
    let mut sweep = json!({"name": name, "base": "tiny.json",
        "grid": {"duration": [duration]}});
    sweep["grid"]["wavemaker.amplitude"] = json!([0.005, 0.01]);
    if !list.is_null() {
        sweep["list"] = list;
    }
    let p = dir.join(format!("{name}.json"));
    std::fs::write(&p, serde_json::to_string_pretty(&sweep).unwrap()).unwrap();
    p
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> Output {
    let o = Command::new(solver_bin())
        .arg("sweep")
        .arg(file)
        .arg("--out-dir")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    eprintln!("{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn index(out: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap()
}

fn statuses(idx: &Value) -> Vec<String> {
    idx["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["status"].as_str().unwrap().to_string())
        .collect()
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

/// The last `run` record's status, read with the mcap crate (the summary's metadata index).
fn log_status(p: &Path) -> Option<String> {
    let buf = std::fs::read(p).ok()?;
    let summary = mcap::read::Summary::read(&buf).ok()??;
    let idx = summary
        .metadata_indexes
        .iter()
        .filter(|m| m.name == "run")
        .max_by_key(|m| m.offset)?;
    mcap::read::metadata(&buf, idx)
        .ok()?
        .metadata
        .get("status")
        .cloned()
}

#[test]
fn a_failed_run_does_not_stop_the_sweep_and_a_rerun_skips_finished_logs() {
    let dir = fresh_dir("sweep-fail-resume");
    // Run 2 is valid but goes unstable at its first step (c0 far too low for the flap).
    let file = write_sweep(
        &dir,
        "fr",
        0.3,
        json!([{"duration": 0.3, "physics.sound_speed": 0.2}]),
    );
    let out = dir.join("out");
    let o = sweep(&file, &out, &["--jobs", "2", "--threads", "1"]);
    assert_eq!(o.status.code(), Some(1), "not every run finished");
    let idx = index(&out);
    assert_eq!(statuses(&idx), ["finished", "finished", "failed"]);
    let failed = &idx["runs"][2];
    assert_eq!(failed["exit_code"], 1);
    assert!(
        failed["reason"].as_str().unwrap().contains("unstable"),
        "{failed}"
    );
    assert_eq!(failed["overrides"]["physics.sound_speed"], 0.2);
    for r in idx["runs"].as_array().unwrap() {
        let log = out.join(r["log"].as_str().unwrap());
        assert_eq!(
            log_status(&log).as_deref(),
            Some(r["status"].as_str().unwrap())
        );
    }
    let logs: Vec<PathBuf> = (0..2)
        .map(|i| out.join(idx["runs"][i]["log"].as_str().unwrap()))
        .collect();
    let before: Vec<SystemTime> = logs.iter().map(|l| mtime(l)).collect();

    // Again: the two finished logs are left alone, the failed run is tried again.
    let o = sweep(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("1 of 3 runs to do (2 finished already)"),
        "{stderr}"
    );
    let after: Vec<SystemTime> = logs.iter().map(|l| mtime(l)).collect();
    assert_eq!(before, after, "finished logs were rewritten");
    assert_eq!(statuses(&index(&out)), ["finished", "finished", "failed"]);
    // The failed run's first log was kept aside, not deleted.
    let stem = idx["runs"][2]["log"]
        .as_str()
        .unwrap()
        .trim_end_matches(".mcap");
    assert!(out.join(format!("{stem}.previous.mcap")).is_file());
}

#[test]
fn task_i_runs_exactly_case_i() {
    let dir = fresh_dir("sweep-task");
    let file = write_sweep(&dir, "tk", 0.2, Value::Null);
    let out = dir.join("out");
    let o = sweep(&file, &out, &["--task", "1", "--threads", "1"]);
    assert!(o.status.success());
    let idx = index(&out);
    assert_eq!(statuses(&idx), ["pending", "finished"]);
    assert!(!out.join(idx["runs"][0]["log"].as_str().unwrap()).exists());
    let log = out.join(idx["runs"][1]["log"].as_str().unwrap());
    assert_eq!(log_status(&log).as_deref(), Some("finished"));
    // The log is of case 1: its amplitude.
    let o = sweep(&file, &out, &["--task", "5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--task 5: the sweep tk has 2 runs"));
    let case: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join(format!(
            "{}.case.json",
            idx["runs"][1]["log"].as_str().unwrap().trim_end_matches(".mcap")
        )))
        .unwrap(),
    )
    .unwrap();
    assert_eq!(case["wavemaker"]["amplitude"], 0.01);
}

#[test]
fn a_bad_key_refuses_the_whole_sweep_naming_key_and_run() {
    let dir = fresh_dir("sweep-bad-key");
    let file = write_sweep(&dir, "bk", 0.2, json!([{"wavemaker.perod": 1.0}]));
    let out = dir.join("out");
    let o = sweep(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("run 2 (wavemaker.perod=1.0): wavemaker.perod"),
        "{stderr}"
    );
    assert!(!out.join("index.json").exists(), "nothing is written");
    let c = Command::new(solver_bin())
        .arg("check")
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(c.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&c.stderr).contains("wavemaker.perod"));
}

#[test]
fn check_prints_every_run_and_the_total() {
    let dir = fresh_dir("sweep-check");
    let file = write_sweep(&dir, "ck", 0.2, Value::Null);
    let o = Command::new(solver_bin())
        .arg("check")
        .arg(&file)
        .output()
        .unwrap();
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.starts_with("sweep ck (2 runs), valid"), "{s}");
    assert_eq!(s.lines().filter(|l| l.contains(" → ck-")).count(), 2, "{s}");
    assert!(s.contains("\ntotal: estimated "), "{s}");
}

#[test]
fn sigint_leaves_every_log_finished_and_a_rerun_completes_the_rest() {
    let dir = fresh_dir("sweep-sigint");
    // Four runs of ~6 s wall each (on one thread), two at once.
    let file = write_sweep(
        &dir,
        "si",
        1.0,
        json!([{"duration": 1.0, "wavemaker.period": 0.7},
               {"duration": 1.0, "wavemaker.period": 0.9}]),
    );
    let out = dir.join("out");
    let child = Command::new(solver_bin())
        .arg("sweep")
        .arg(&file)
        .arg("--out-dir")
        .arg(&out)
        .args(["--jobs", "2", "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until both first runs are writing their logs, then Ctrl-C the sweep alone.
    let t0 = Instant::now();
    loop {
        let running = std::fs::read_to_string(out.join("index.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            .map(|idx| {
                idx["runs"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter(|r| {
                        r["status"] == "running" && out.join(r["log"].as_str().unwrap()).exists()
                    })
                    .count()
            });
        if running == Some(2) {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the runs did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    // SAFETY: kill(2) on the child this test started.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    eprintln!("{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.code(), Some(130));
    let idx = index(&out);
    let st = statuses(&idx);
    assert_eq!(st[2..], ["pending", "pending"], "{st:?}");
    assert!(st[..2].iter().any(|s| s == "interrupted"), "{st:?}");
    for r in idx["runs"].as_array().unwrap() {
        let log = out.join(r["log"].as_str().unwrap());
        match r["status"].as_str().unwrap() {
            "pending" => assert!(!log.exists()),
            s => assert_eq!(log_status(&log).as_deref(), Some(s), "{}", log.display()),
        }
    }
    let finished_before: Vec<(PathBuf, SystemTime)> = idx["runs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["status"] == "finished")
        .map(|r| {
            let l = out.join(r["log"].as_str().unwrap());
            let t = mtime(&l);
            (l, t)
        })
        .collect();

    let o = sweep(&file, &out, &["--jobs", "2", "--threads", "1"]);
    assert!(o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    let todo = 4 - finished_before.len();
    assert!(
        stderr.contains(&format!("{todo} of 4 runs to do")),
        "{stderr}"
    );
    assert_eq!(statuses(&index(&out)), ["finished"; 4]);
    for (l, t) in finished_before {
        assert_eq!(mtime(&l), t, "{} was run again", l.display());
    }
}

/// The checkpoint times in a (possibly still running) log, up to its last flush.
fn checkpoint_times(log: &Path) -> Vec<f64> {
    let Ok(stored) = wavetank::log::reader::read_stored(log) else {
        return Vec::new();
    };
    stored
        .messages
        .iter()
        .filter(|m| m.topic == wavetank::messages::TOPIC_CHECKPOINT)
        .map(|m| {
            serde_json::from_slice::<wavetank::messages::Checkpoint>(&m.data)
                .unwrap()
                .t
        })
        .collect()
}

/// The pids of the children of `pid` (Linux: /proc/PID/task/PID/children).
fn children(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

#[test]
fn a_killed_run_is_resumed_by_the_rerun_and_the_sweep_catalogues_its_runs() {
    let dir = fresh_dir("sweep-kill-resume");
    let mut base = tiny_case("tiny");
    base["duration"] = json!(0.6);
    base["output"]["checkpoint_interval"] = json!(0.1);
    write_case(&dir, &base);
    let file = dir.join("kr.json");
    std::fs::write(
        &file,
        json!({"name": "kr", "base": "tiny.json", "list": [{"wavemaker.amplitude": 0.008}]})
            .to_string(),
    )
    .unwrap();
    let out = dir.join("out");
    let mut sweep_child = Command::new(solver_bin())
        .arg("sweep")
        .arg(&file)
        .arg("--out-dir")
        .arg(&out)
        .args(["--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Once the run's log holds a checkpoint at or beyond T/2, SIGKILL the run (not the sweep).
    let t0 = Instant::now();
    let log = loop {
        let log = std::fs::read_dir(&out).ok().and_then(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .find(|p| p.extension().is_some_and(|x| x == "mcap"))
        });
        if let Some(log) = log.filter(|l| checkpoint_times(l).iter().any(|&t| t >= 0.3 - 1e-12)) {
            break log;
        }
        assert!(
            sweep_child.try_wait().unwrap().is_none(),
            "the sweep ended first"
        );
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "no checkpoint in 300 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let run = children(sweep_child.id());
    assert_eq!(run.len(), 1, "one run at a time: {run:?}");
    // SAFETY: kill(2) on the sweep's child, which the sweep has not reaped yet.
    unsafe { libc::kill(run[0] as libc::pid_t, libc::SIGKILL) };
    let o = sweep_child.wait_with_output().unwrap();
    eprintln!("{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.code(), Some(1), "the run did not finish");
    assert_eq!(statuses(&index(&out)), ["killed"]);
    let last = *checkpoint_times(&log).last().unwrap();
    assert!(
        (0.3 - 1e-12..0.6).contains(&last),
        "last checkpoint at {last} s"
    );

    // Again: the run is continued from its last checkpoint, not started over.
    let o = sweep(&file, &out, &["--threads", "1"]);
    assert!(o.status.success());
    let stem = log.file_stem().unwrap().to_str().unwrap().to_string();
    let previous = format!("{stem}.previous.mcap");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains(&format!("resuming {previous} from t = {last} s")),
        "{stderr}"
    );
    let idx = index(&out);
    let entry = &idx["runs"][0];
    assert_eq!(entry["status"], "finished", "{entry}");
    assert_eq!(entry["resumed_from"], previous.as_str(), "{entry}");
    assert_eq!(entry["resumed_at_t"].as_f64(), Some(last), "{entry}");
    assert_eq!(log_status(&log).as_deref(), Some("finished"));

    // The same run done straight, from the case file the sweep wrote: identical channel data.
    let straight = dir.join("straight.mcap");
    let case_file = out.join(format!("{stem}.case.json"));
    common::run_solver(&case_file, &straight, Some(1));
    let Some(analyzer) = common::analyzer_bin() else {
        common::skip("wavetank-analyze is not built: the zero-tolerance diff and the catalogue");
        return;
    };
    let diff = Command::new(&analyzer)
        .arg("diff")
        .args([&straight, &log])
        .args(["--rtol", "0", "--atol", "0"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&diff.stdout);
    assert_eq!(diff.status.code(), Some(0), "{text}");
    assert!(text.contains("identical: yes"), "{text}");

    // The sweep catalogued its directory (the database is there before anyone queries), and
    // `query` lists the run's log, finished.
    assert!(stderr.contains("sweep: catalogue "), "{stderr}");
    assert!(out.join(".wavetank-catalogue.sqlite").is_file());
    let q = Command::new(&analyzer)
        .arg("query")
        .arg(&out)
        .args(["--json", "--columns", "path,status"])
        .output()
        .unwrap();
    assert_eq!(
        q.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&q.stderr)
    );
    let rows: Vec<Value> = serde_json::from_slice(&q.stdout).unwrap();
    let row = rows
        .iter()
        .find(|r| r["path"] == log.file_name().unwrap().to_str().unwrap())
        .unwrap_or_else(|| panic!("{} is not in {rows:?}", log.display()));
    assert_eq!(row["status"], "finished");
}
