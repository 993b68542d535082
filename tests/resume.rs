//! `wavetank resume` on the real binary: a run killed (SIGKILL), interrupted (SIGINT) or failed
//! (unstable) continues from its last checkpoint into a new log, which holds exactly the
//! messages a run that never stopped writes; a log of another revision or without a checkpoint
//! is refused with a clear message; the old file is never touched.
//!
//! The tests signal child processes once a checkpoint is in the file, so they run one at a time.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use common::{fresh_dir, solver_bin, tiny_case, write_case, Log};
use serde_json::Value;
use wavetank::log::reader::{read_stored, StoredLog};
use wavetank::messages::{self, Checkpoint};

/// Simulated end of the test runs, s.
const T: f64 = 0.6;
/// Simulated seconds between checkpoints.
const INTERVAL: f64 = 0.1;

static SERIAL: Mutex<()> = Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// The tiny tank to T with a checkpoint every INTERVAL.
fn checkpointed_case(dir: &Path, name: &str) -> PathBuf {
    let mut c = tiny_case(name);
    c["duration"] = T.into();
    c["output"]["checkpoint_interval"] = INTERVAL.into();
    write_case(dir, &c)
}

fn wavetank(args: &[&str]) -> Output {
    Command::new(solver_bin())
        .args(args)
        .output()
        .expect("wavetank runs")
}

fn spawn_run(case: &Path, out: &Path, threads: &str) -> Child {
    Command::new(solver_bin())
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--quiet", "--threads", threads])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("wavetank starts")
}

fn kill(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([format!("-{sig}"), child.id().to_string()])
        .status()
        .expect("the kill command runs");
    assert!(st.success(), "kill -{sig} failed");
}

/// The checkpoints in the file as it is now (a running log: up to its last flush).
fn checkpoints(path: &Path) -> Vec<Checkpoint> {
    let Ok(log) = read_stored(path) else {
        return Vec::new();
    };
    log.messages
        .iter()
        .filter(|m| m.topic == messages::TOPIC_CHECKPOINT)
        .map(|m| serde_json::from_slice(&m.data).expect("a checkpoint decodes"))
        .collect()
}

/// Wait until the running child's log holds a checkpoint at or beyond `t`; returns its time.
fn wait_for_checkpoint(child: &mut Child, path: &Path, t: f64) -> f64 {
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        if let Some(c) = checkpoints(path).iter().rev().find(|c| c.t >= t - 1e-12) {
            return c.t;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before a checkpoint at t ≥ {t} was flushed");
        }
        assert!(
            Instant::now() < deadline,
            "no checkpoint at t ≥ {t} in 300 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn hash(path: &Path) -> (u64, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let mtime = std::fs::metadata(path).unwrap().modified().unwrap();
    let ns = mtime
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    (ns, bytes)
}

/// `wavetank resume ARGS…`, asserting it exits with `code`; returns stderr.
fn resume(args: &[&str], code: i32) -> String {
    let out = wavetank(&[&["resume"], args].concat());
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "resume {args:?}: {stderr}");
    stderr
}

fn run_record(path: &Path) -> BTreeMap<String, String> {
    Log::read(path)
        .last_metadata(messages::METADATA_RUN)
        .expect("a run record")
        .clone()
}

/// Every message of every topic but `/checkpoint`, per topic in file order: (log_time,
/// publish_time, payload bytes).
fn channel_data(log: &StoredLog) -> BTreeMap<String, Vec<(u64, u64, Vec<u8>)>> {
    let mut by_topic: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for m in log.messages.iter() {
        if m.topic != messages::TOPIC_CHECKPOINT {
            let msg = (m.log_time, m.publish_time, m.data.clone());
            by_topic.entry(m.topic.clone()).or_default().push(msg);
        }
    }
    by_topic
}

/// Every channel of the log at `resumed` but `/checkpoint` holds exactly the messages of the one
/// at `straight`.
fn assert_same_channels(straight: &Path, resumed: &Path, label: &str) {
    let (a, b) = (
        channel_data(&read_stored(straight).unwrap()),
        channel_data(&read_stored(resumed).unwrap()),
    );
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (topic, msgs) in &a {
        assert!(
            msgs == &b[topic],
            "{label}: {topic} differs from the straight run"
        );
    }
}

/// Run T straight through; separately run the same case in a child killed with SIGKILL once a
/// checkpoint at or beyond T/2 is flushed, and resume it: `wavetank-analyze diff` with zero
/// tolerance finds the two logs identical, checkpoints included, although the straight run
/// used two threads, the killed one one thread and the resumed one two.
#[test]
fn a_killed_run_resumes_exactly() {
    let _lock = serial();
    let dir = fresh_dir("resume_killed");
    let case = checkpointed_case(&dir, "resume_killed");
    let straight = dir.join("straight.mcap");
    common::run_solver(&case, &straight, Some(2));
    let killed = dir.join("killed.mcap");
    let mut child = spawn_run(&case, &killed, "1");
    let at = wait_for_checkpoint(&mut child, &killed, 0.5 * T);
    kill(&child, "KILL");
    let status = child.wait().unwrap();
    assert_eq!(
        status.code(),
        None,
        "killed by a signal, not ended: {status}"
    );
    let cut = read_stored(&killed).unwrap();
    assert!(!cut.finished, "the killed log has no footer");
    assert_eq!(
        cut.last_metadata(messages::METADATA_RUN).unwrap()["status"],
        "running"
    );
    let last = checkpoints(&killed).last().unwrap().t;
    assert!(last >= at && last < T, "last checkpoint at {last} s");
    let before = hash(&killed);
    let resumed = dir.join("resumed.mcap");
    let stderr = resume(
        &[
            killed.to_str().unwrap(),
            "--out",
            resumed.to_str().unwrap(),
            "--threads",
            "2",
        ],
        0,
    );
    assert!(hash(&killed) == before, "resume changed the old log");
    eprintln!("killed at a checkpoint at {at} s (last in the file: {last} s): {stderr}");
    let run = run_record(&resumed);
    assert_eq!(run["status"], "finished");
    assert_eq!(run["resumed_from"], killed.to_str().unwrap());
    assert_eq!(run["resumed_at_t"].parse::<f64>().unwrap(), last);
    assert!(!run.contains_key("mismatch") && !run.contains_key("resumed_with"));
    let analyzer = common::analyzer_bin();
    let Some(analyzer) = analyzer else {
        common::skip("wavetank-analyze is not built: the zero-tolerance diff");
        return;
    };
    let diff = Command::new(&analyzer)
        .args([
            "diff",
            straight.to_str().unwrap(),
            resumed.to_str().unwrap(),
        ])
        .args(["--rtol", "0", "--atol", "0"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&diff.stdout);
    assert_eq!(diff.status.code(), Some(0), "{text}");
    assert!(text.contains("identical: yes"), "{text}");
    // The analyzer reads the resumed log as one run, and says where it was resumed.
    let info = Command::new(&analyzer)
        .args(["info", resumed.to_str().unwrap()])
        .output()
        .unwrap();
    let info = String::from_utf8_lossy(&info.stdout);
    assert!(info.contains("status finished"), "{info}");
    assert!(
        info.contains(&format!("resumed   from {}", killed.display())),
        "{info}"
    );
    let report = Command::new(&analyzer)
        .args(["report", "--json", resumed.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(report.status.code(), Some(0));
    let report: Value = serde_json::from_slice(&report.stdout).unwrap();
    assert_eq!(report["status"], "finished");
    assert!(report["truncated"].is_null());
    checkpoints_keep_the_contract(&straight, T);
}

/// Every checkpoint validates against schemas/checkpoint.schema.json, there is one per
/// interval to `end` s, and the contract's independent readers accept a log with checkpoints.
fn checkpoints_keep_the_contract(path: &Path, end: f64) {
    let schema_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/checkpoint.schema.json");
    let schema: Value =
        serde_json::from_str(&std::fs::read_to_string(schema_path).unwrap()).unwrap();
    let validator = jsonschema::validator_for(&schema).expect("a valid JSON Schema");
    let log = read_stored(path).unwrap();
    let mut n = 0;
    for m in log
        .messages
        .iter()
        .filter(|m| m.topic == messages::TOPIC_CHECKPOINT)
    {
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        let errors: Vec<String> = validator.iter_errors(&v).map(|e| e.to_string()).collect();
        assert!(
            errors.is_empty(),
            "checkpoint at {} ns: {errors:?}",
            m.log_time
        );
        n += 1;
    }
    assert_eq!(
        n,
        (end / INTERVAL).round() as usize,
        "one checkpoint per interval"
    );
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/contract/check-log");
    if !script.is_file() {
        common::skip("../shared/contract/check-log is missing");
        return;
    }
    let out = Command::new(&script)
        .arg(path)
        .output()
        .expect("check-log runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    if out.status.code() == Some(2) {
        common::skip("check-log could not set up its readers (exit 2)");
        return;
    }
    assert!(
        out.status.success(),
        "check-log rejects a log with checkpoints:\n{text}"
    );
}

/// Ctrl-C: the stop writes a checkpoint of the state it stopped at, before its event and final
/// samples; the resumed log holds every channel exactly as the run that was not interrupted.
#[test]
fn an_interrupted_run_resumes_exactly() {
    let _lock = serial();
    let dir = fresh_dir("resume_interrupted");
    let case = checkpointed_case(&dir, "resume_interrupted");
    let straight = dir.join("straight.mcap");
    common::run_solver(&case, &straight, Some(1));
    let stopped = dir.join("stopped.mcap");
    let mut child = spawn_run(&case, &stopped, "2");
    wait_for_checkpoint(&mut child, &stopped, 0.2);
    kill(&child, "INT");
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    let run = run_record(&stopped);
    assert_eq!(run["status"], "interrupted");
    let end_t: f64 = run["end_t"].parse().unwrap();
    let last = checkpoints(&stopped).last().unwrap().clone();
    assert_eq!(last.t, end_t, "the stop wrote a checkpoint of its state");
    let before = hash(&stopped);
    let resumed = dir.join("resumed.mcap");
    resume(
        &[
            stopped.to_str().unwrap(),
            "--out",
            resumed.to_str().unwrap(),
        ],
        0,
    );
    assert!(hash(&stopped) == before, "resume changed the old log");
    assert_same_channels(&straight, &resumed, "interrupted");
    // The checkpoints: the straight run's, plus the one of the stop.
    let mut cps = checkpoints(&straight);
    if !cps.contains(&last) {
        cps.push(last);
    }
    cps.sort_by(|x, y| x.t.total_cmp(&y.t));
    assert_eq!(checkpoints(&resumed), cps);
    eprintln!("interrupted at t = {end_t} s, resumed to {T} s: every channel identical");
}

/// An unstable run writes the checkpoint of the last good state (the step before the one that
/// failed). Resumed as it is, the continuation fails at the same step with the same event: the
/// new log is identical to the old one. Resumed with a smaller `physics.cfl` (what a user tries
/// after an instability), it continues from there, and the new log records the change.
#[test]
fn a_failed_run_resumes_from_its_last_good_state() {
    let _lock = serial();
    let dir = fresh_dir("resume_failed");
    // The unstable case of tests/faults.rs: a sound speed far too low for a violent flap.
    let mut c = tiny_case("resume_failed");
    c["duration"] = 2.0.into();
    c["physics"]["sound_speed"] = 3.0.into();
    c["wavemaker"]["amplitude"] = 0.05.into();
    c["wavemaker"]["ramp"] = 0.1.into();
    c["output"]["checkpoint_interval"] = 0.05.into();
    let case = write_case(&dir, &c);
    let failed = dir.join("failed.mcap");
    let out = wavetank(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        failed.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1), "the case goes unstable");
    let log = Log::read(&failed);
    assert_eq!(log.last_metadata("run").unwrap()["status"], "failed");
    let solver: Vec<messages::Solver> = log.decode(messages::TOPIC_SOLVER);
    let failed_step = solver.last().unwrap().step;
    let last = checkpoints(&failed).last().unwrap().clone();
    assert_eq!(
        last.step + 1,
        failed_step,
        "the checkpoint is of the step before"
    );
    // It comes before the error event in the file.
    let order: Vec<&str> = log.messages.iter().map(|m| m.topic.as_str()).collect();
    let cp_at = order.iter().rposition(|t| *t == "/checkpoint").unwrap();
    let ev_at = order.iter().position(|t| *t == "/events").unwrap();
    assert!(cp_at < ev_at);
    let before = hash(&failed);

    let again = dir.join("again.mcap");
    resume(
        &[
            failed.to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
            "--quiet",
        ],
        1,
    );
    let (a, b) = (read_stored(&failed).unwrap(), read_stored(&again).unwrap());
    assert!(
        a.messages == b.messages,
        "the same failure, message for message"
    );

    let smaller = dir.join("smaller_cfl.mcap");
    let output = wavetank(&[
        "resume",
        failed.to_str().unwrap(),
        "--out",
        smaller.to_str().unwrap(),
        "--set",
        "physics.cfl=0.05",
        "--duration",
        &format!("{}", last.t + 0.01),
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    // Whether the smaller step saves this state is the physics' business; either way the run
    // continued and its log is finished.
    assert!(matches!(output.status.code(), Some(0 | 1)), "{stderr}");
    assert!(hash(&failed) == before, "resume changed the old log");
    let run = run_record(&smaller);
    assert!(
        ["finished", "failed"].contains(&run["status"].as_str()),
        "{stderr}"
    );
    assert_eq!(run["resumed_at_step"], last.step.to_string());
    assert_eq!(
        run["resumed_with"],
        format!("physics.cfl=0.05 duration={}", last.t + 0.01)
    );
    let new = Log::read(&smaller);
    let case_json: Value =
        serde_json::from_str(&new.last_metadata("case").unwrap()["json"]).unwrap();
    assert_eq!(case_json["physics"]["cfl"], 0.05);
    // The old messages up to the checkpoint, then at least one step of the continuation.
    assert!(new.messages[..=cp_at] == log.messages[..=cp_at]);
    let steps: Vec<messages::Solver> = new.decode(messages::TOPIC_SOLVER);
    assert!(steps.last().unwrap().step > last.step);
    eprintln!(
        "failed at step {failed_step}; resumed from step {} with cfl 0.05: {} at step {}",
        last.step,
        run["status"],
        steps.last().unwrap().step
    );
}

/// Refusals, each with a clear message, exit 2, nothing written and the old file untouched: a
/// log without a checkpoint; a log written by another version and revision (accepted with
/// --allow-mismatch, and then the new log says so); the old log as --out even with --force;
/// an existing --out without --force.
#[test]
fn resume_refuses_what_it_cannot_continue_exactly() {
    let _lock = serial();
    let dir = fresh_dir("resume_refusals");
    let mut c = tiny_case("resume_plain");
    c["duration"] = 0.1.into();
    let plain_case = write_case(&dir, &c);
    let plain = dir.join("plain.mcap");
    common::run_solver(&plain_case, &plain, None);
    let before = hash(&plain);
    let out = dir.join("never.mcap");
    let o = out.to_str().unwrap();
    let stderr = resume(&[plain.to_str().unwrap(), "--out", o], 2);
    assert!(stderr.contains("no complete checkpoint"), "{stderr}");
    assert!(!out.exists());
    assert!(hash(&plain) == before);

    // A checkpointed log, copied into one whose run record names another version and revision.
    let mut c = tiny_case("resume_other");
    c["duration"] = 0.2.into();
    c["output"]["checkpoint_interval"] = INTERVAL.into();
    let case = write_case(&dir, &c);
    let ours = dir.join("ours.mcap");
    common::run_solver(&case, &ours, None);
    let other = dir.join("other.mcap");
    relabel(
        &ours,
        &other,
        &[("version", "0.0.1"), ("revision", "0123abc")],
    );
    let before = hash(&other);
    let stderr = resume(
        &[other.to_str().unwrap(), "--out", o, "--duration", "0.3"],
        2,
    );
    for part in ["version 0.0.1", "revision 0123abc", "--allow-mismatch"] {
        assert!(stderr.contains(part), "{part:?} missing: {stderr}");
    }
    assert!(!out.exists());
    let forced = resume(
        &[
            other.to_str().unwrap(),
            "--out",
            other.to_str().unwrap(),
            "--force",
            "--allow-mismatch",
            "--duration",
            "0.3",
        ],
        2,
    );
    assert!(forced.contains("never overwrites"), "{forced}");
    resume(
        &[
            other.to_str().unwrap(),
            "--out",
            o,
            "--duration",
            "0.3",
            "--allow-mismatch",
            "--quiet",
        ],
        0,
    );
    assert!(hash(&other) == before, "resume changed the old log");
    let run = run_record(&out);
    assert!(run["mismatch"].contains("revision 0123abc"), "{run:?}");
    assert_eq!(run["revision"], env!("WAVETANK_REVISION"));
    let again = resume(
        &[
            other.to_str().unwrap(),
            "--out",
            o,
            "--allow-mismatch",
            "--duration",
            "0.3",
        ],
        2,
    );
    assert!(again.contains("exists (use --force"), "{again}");
    // What a sweep asks before it resumes a run instead of starting it again.
    use wavetank::commands::resume::resumable;
    let none = resumable(&plain).err().expect("no checkpoint");
    assert!(none.contains("no complete checkpoint"), "{none}");
    let found = resumable(&ours).unwrap();
    assert!(found.mismatches.is_empty(), "{:?}", found.mismatches);
    assert_eq!(found.checkpoint.t, 0.2);
    assert_eq!(resumable(&other).unwrap().mismatches.len(), 2);
    // A finished log's last checkpoint is at its end: it continues only to a later time.
    let at_end = resume(&[ours.to_str().unwrap(), "--out", o, "--force"], 2);
    assert!(at_end.contains("--duration"), "{at_end}");
}

/// Copy the log at `from` to `to` with these keys of the `run` record replaced.
fn relabel(from: &Path, to: &Path, keys: &[(&str, &str)]) {
    rewrite(from, to, keys, |_, data| data.to_vec());
}

/// Copy the log at `from` to `to` with `keys` added to its run record and each message's
/// payload replaced by `edit(topic, payload)`.
fn rewrite(from: &Path, to: &Path, keys: &[(&str, &str)], edit: impl Fn(&str, &[u8]) -> Vec<u8>) {
    use wavetank::case::Case;
    use wavetank::log::writer::{LogWriter, RunInfo, RunStatus};
    let log = read_stored(from).unwrap();
    let json = &log.last_metadata("case").unwrap()["json"];
    let case = Case::from_json_with_sets(json, &[]).unwrap();
    let info = RunInfo {
        started_utc: "2000-01-01T00:00:00Z".into(),
        threads: 1,
        command: "relabelled".into(),
    };
    let extra = keys
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let mut w = LogWriter::create_with(to, true, &case, info, extra).unwrap();
    for m in &log.messages {
        let data = edit(&m.topic, &m.data);
        w.copy(&m.topic, m.log_time, m.publish_time, m.sequence, &data)
            .unwrap();
    }
    let end_t = log.last_metadata("run").unwrap()["end_t"].parse().unwrap();
    w.finish(RunStatus::Finished, end_t).unwrap();
}

/// The consistent pressure gradients and δ⁺ shifting hand state on between steps beyond the
/// particles (the supports, taken before the shift, the filtered gradient's remainder R, and
/// the filtered viscosity's velocity average ⟨v⟩); checkpoints hold it, so such a run, stopped at T/2 and resumed to T, writes every channel
/// exactly as the run straight to T does: for the `consistent` preset, with shifting, and for
/// the pair-averaged form.
#[test]
fn consistent_and_shifted_runs_resume_exactly() {
    let _lock = serial();
    let dir = fresh_dir("resume_consistent");
    for (name, shifting, gradient) in [
        ("filtered", 0.0, None),
        ("shifted", 0.25, None),
        ("pair_averaged", 0.0, Some("pair_averaged")),
    ] {
        let mut c = tiny_case(&format!("resume_{name}"));
        c["duration"] = T.into();
        c["scheme"] = "consistent".into();
        c["physics"]["shifting"] = shifting.into();
        if let Some(g) = gradient {
            c["physics"]["pressure_gradient"] = g.into();
        }
        c["output"]["checkpoint_interval"] = INTERVAL.into();
        let case = write_case(&dir, &c);
        let straight = dir.join(format!("{name}-straight.mcap"));
        common::run_solver(&case, &straight, Some(2));
        let half = dir.join(format!("{name}-half.mcap"));
        let out = wavetank(&[
            "run",
            case.to_str().unwrap(),
            "--out",
            half.to_str().unwrap(),
            "--duration",
            &(0.5 * T).to_string(),
            "--threads",
            "1",
            "--quiet",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let resumed = dir.join(format!("{name}-resumed.mcap"));
        let stderr = resume(
            &[
                half.to_str().unwrap(),
                "--out",
                resumed.to_str().unwrap(),
                "--duration",
                &T.to_string(),
            ],
            0,
        );
        let run = run_record(&resumed);
        assert!(!run.contains_key("mismatch"), "{name}: {stderr} {run:?}");
        let last = checkpoints(&half).last().unwrap().clone();
        assert!(!last.support.is_empty() && !last.support_interior.is_empty());
        assert_eq!(last.remainder.is_empty(), gradient.is_some(), "{name}");
        assert!(!last.velocity_average.is_empty(), "{name}");
        assert_same_channels(&straight, &resumed, name);
        checkpoints_keep_the_contract(&straight, T);
    }
}

/// A checkpoint of a consistent run written before checkpoints held the supports and the
/// remainder, or the velocity average (here: those fields emptied, as an older wavetank wrote
/// them) cannot be continued exactly: resume says so and writes nothing, unless
/// --allow-mismatch.
#[test]
fn resume_refuses_a_consistent_checkpoint_without_its_supports() {
    let _lock = serial();
    let dir = fresh_dir("resume_old_checkpoint");
    let mut c = tiny_case("resume_old_checkpoint");
    c["duration"] = 0.2.into();
    c["scheme"] = "consistent".into();
    c["output"]["checkpoint_interval"] = INTERVAL.into();
    let case = write_case(&dir, &c);
    let log = dir.join("new.mcap");
    common::run_solver(&case, &log, None);
    let stripped: [(&str, &[&str], &str); 2] = [
        (
            "supports",
            &["support", "support_interior", "remainder"],
            "does not hold the supports",
        ),
        (
            "average",
            &["velocity_average"],
            "does not hold the velocity average",
        ),
    ];
    for (name, keys, why) in stripped {
        let old = dir.join(format!("old-{name}.mcap"));
        strip_checkpoints(&log, &old, keys);
        let before = hash(&old);
        let out = dir.join(format!("never-{name}.mcap"));
        let args = [
            old.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "0.3",
        ];
        let stderr = resume(&args, 2);
        assert!(stderr.contains(why), "{name}: {stderr}");
        assert!(!out.exists(), "{name}");
        assert!(hash(&old) == before, "{name}");
        resume(&[&args[..], &["--allow-mismatch"]].concat(), 0);
        assert!(run_record(&out)["mismatch"].contains(why), "{name}");
    }
}

/// Copy the log at `from` to `to` with the fields `keys` of every checkpoint emptied.
fn strip_checkpoints(from: &Path, to: &Path, keys: &[&str]) {
    rewrite(from, to, &[], |topic, data| {
        if topic != messages::TOPIC_CHECKPOINT {
            return data.to_vec();
        }
        let mut c: Value = serde_json::from_slice(data).unwrap();
        for key in keys {
            c[key] = "".into();
        }
        serde_json::to_vec(&c).unwrap()
    });
}
