//! Faults on the real binary, as a run meets them on a real machine: Ctrl-C and SIGTERM finish the log, SIGKILL loses at most
//! the last flush interval, an unstable case fails cleanly, a write error mid-run stops the run
//! with a message and a readable file, an unwritable output or a case too big for the machine
//! is refused before the run, and the same case gives the same log however it is run.
//!
//! The signal and kill tests measure wall-clock gaps, so they take a lock and run one at a time.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant, SystemTime};

use common::{fresh_dir, nanos, solver_bin, tiny_case, write_case, Log};
use serde_json::Value;
use wavetank::messages::{self, log_level};

/// Flush interval of the timed tests, wall seconds.
const FLUSH: f64 = 0.2;
/// Wall time a child runs before it is signalled, s.
const RUN_BEFORE_SIGNAL: f64 = 1.0;

static TIMED: Mutex<()> = Mutex::new(());

fn timed() -> std::sync::MutexGuard<'static, ()> {
    TIMED.lock().unwrap_or_else(|e| e.into_inner())
}

/// A tiny case that runs far longer than any test waits, flushed every [`FLUSH`] s.
fn long_case(dir: &Path, name: &str) -> PathBuf {
    let mut c = tiny_case(name);
    c["duration"] = 60.0.into();
    c["output"]["flush_interval"] = FLUSH.into();
    write_case(dir, &c)
}

fn analyzer() -> PathBuf {
    common::analyzer_bin().expect(
        "wavetank-analyze is not built next to wavetank: run `cargo test --release --workspace`",
    )
}

fn spawn_run(case: &Path, out: &Path) -> Child {
    Command::new(solver_bin())
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--quiet", "--threads", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("wavetank starts")
}

/// Send a signal with the `kill` command (no libc dependency).
fn kill(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([format!("-{sig}"), child.id().to_string()])
        .status()
        .expect("the kill command runs");
    assert!(st.success(), "kill -{sig} failed");
}

fn finish(child: Child) -> (Output, String) {
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out, stderr)
}

fn end_t(log: &Log) -> f64 {
    log.last_metadata(messages::METADATA_RUN)
        .expect("a run record")["end_t"]
        .parse()
        .expect("end_t is a number")
}

/// A finished log stopped at `end_t`: every channel decodes, nothing lies beyond the stop, and
/// every sampled channel has its last value exactly at the stop.
fn assert_readable_to_stop(log: &Log, status: &str) -> f64 {
    let run = log.last_metadata(messages::METADATA_RUN).unwrap();
    assert_eq!(run["status"], status);
    let t_end = end_t(log);
    assert!(
        t_end > 0.05,
        "the run got going before the stop: end_t = {t_end}"
    );
    let stop = nanos(t_end);
    for m in &log.messages {
        assert!(
            m.log_time <= stop,
            "{} at {} ns after the stop",
            m.topic,
            m.log_time
        );
        let _: Value = m.json();
    }
    log.decode::<messages::Gauge>("/gauges/G1");
    log.decode::<messages::Surface>(messages::TOPIC_SURFACE);
    log.decode::<messages::Energy>(messages::TOPIC_ENERGY);
    log.decode::<messages::Flap>(messages::TOPIC_FLAP);
    log.decode::<messages::Solver>(messages::TOPIC_SOLVER);
    for topic in [
        "/gauges/G1",
        "/gauges/G2",
        messages::TOPIC_SURFACE,
        messages::TOPIC_ENERGY,
        messages::TOPIC_FLAP,
        messages::TOPIC_SOLVER,
        messages::TOPIC_PARTICLES,
    ] {
        let msgs = log.topic(topic);
        let last = msgs.last().unwrap_or_else(|| panic!("{topic} is empty"));
        assert_eq!(last.log_time, stop, "{topic} ends at the stop");
    }
    let solver: Vec<messages::Solver> = log.decode(messages::TOPIC_SOLVER);
    assert_eq!(solver.last().unwrap().t, t_end);
    t_end
}

fn signal_test(name: &str, first: &str, second: &str, code: i32) {
    let _g = timed();
    let dir = fresh_dir(name);
    let case = long_case(&dir, name);
    let out = dir.join("run.mcap");
    // Not quiet: the run says on stderr when it has taken the first signal, and the second is
    // sent only then. Sent blind a few ms later, both could be pending at once on a loaded
    // machine, and Linux hands pending signals over lowest number first (SIGINT before
    // SIGTERM), so which came first would be lost before the run could see it.
    let mut child = Command::new(solver_bin())
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("wavetank starts");
    let (taken, seen) = std::sync::mpsc::channel();
    let lines = BufReader::new(child.stderr.take().unwrap());
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        for line in lines.lines().map_while(Result::ok) {
            if line.contains("finishing the log") {
                let _ = taken.send(());
            }
            text += &line;
            text.push('\n');
        }
        text
    });
    std::thread::sleep(Duration::from_secs_f64(RUN_BEFORE_SIGNAL));
    kill(&child, first);
    // A second signal while the log is being finished must change nothing.
    let took_first = seen.recv_timeout(Duration::from_secs(60)).is_ok();
    let _ = Command::new("kill")
        .args([format!("-{second}"), child.id().to_string()])
        .status();
    let output = child.wait_with_output().unwrap();
    let stderr = reader.join().unwrap();
    assert!(
        took_first,
        "the run never said it took SIG{first}: {stderr}"
    );
    assert_eq!(output.status.code(), Some(code), "{stderr}");
    assert!(stderr.contains("log finished"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let log = Log::read(&out);
    let t_end = assert_readable_to_stop(&log, "interrupted");
    let events: Vec<messages::Log> = log.decode(messages::TOPIC_EVENTS);
    assert_eq!(events.len(), 1, "one stop event");
    assert_eq!(events[0].level, log_level::WARNING);
    assert!(
        events[0].message.contains(&format!("SIG{first}")),
        "{}",
        events[0].message
    );
    eprintln!(
        "{name}: SIG{first} then SIG{second} after {RUN_BEFORE_SIGNAL} s: exit {code}, end_t = {t_end:.4} s, {} messages, {}",
        log.messages.len(),
        events[0].message
    );
}

#[test]
fn sigint_finishes_the_log_even_if_repeated() {
    signal_test("faults_sigint", "INT", "INT", 130);
}

#[test]
fn sigterm_finishes_the_log_first_signal_wins() {
    signal_test("faults_sigterm", "TERM", "INT", 143);
}

/// Modification time of a file, as a wall-clock instant.
fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn sigkill_loses_at_most_the_flush_interval() {
    let _g = timed();
    let dir = fresh_dir("faults_sigkill");
    let case = long_case(&dir, "faults_sigkill");
    let out = dir.join("run.mcap");
    let started = SystemTime::now();
    let child = spawn_run(&case, &out);
    // At least 1.5 s, and until the flushes have put some 80 messages in the file (32 KiB): on
    // a loaded machine 1.5 s may hold too few for the counts below to mean anything.
    std::thread::sleep(Duration::from_secs_f64(1.5));
    let waited = Instant::now();
    while std::fs::metadata(&out).map_or(0, |m| m.len()) < 32 * 1024
        && waited.elapsed() < Duration::from_secs(60)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    kill(&child, "KILL");
    let killed = SystemTime::now();
    let (output, _) = finish(child);
    assert_eq!(output.status.code(), None, "killed by a signal");
    // The file's last write is its last flush.
    let last_write = mtime(&out);
    let lag = killed.duration_since(last_write).unwrap().as_secs_f64();
    let info = Command::new(analyzer())
        .args(["info", out.to_str().unwrap()])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&info.stdout).into_owned() + &String::from_utf8_lossy(&info.stderr);
    assert_eq!(info.status.code(), Some(0), "{text}");
    assert!(text.contains("truncated"), "{text}");
    assert!(text.contains("status running"), "{text}");
    // "data reaches t = X s, N of M bytes readable"
    let reach: f64 = text
        .split("data reaches t = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no reach in {text}"));
    let bytes: Vec<u64> = text
        .split(" bytes readable")
        .next()
        .unwrap()
        .rsplit(", ")
        .next()
        .unwrap()
        .split(" of ")
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let report = Command::new(analyzer())
        .args(["report", "--json", out.to_str().unwrap()])
        .output()
        .unwrap();
    let json: Value = serde_json::from_slice(&report.stdout)
        .unwrap_or_else(|e| panic!("report --json: {e}: {report:?}"));
    assert_eq!(json["status"], "running");
    assert!(json["truncated"].is_string(), "{json}");
    // Our own streaming read of the complete records agrees.
    let raw = std::fs::read(&out).unwrap();
    let mut last = 0u64;
    let mut count = 0usize;
    for m in mcap::MessageStream::new(&raw).unwrap() {
        match m {
            Ok(m) => {
                last = last.max(m.log_time);
                count += 1;
            }
            Err(_) => break,
        }
    }
    let flushed_wall = last_write.duration_since(started).unwrap().as_secs_f64();
    let rate = reach / flushed_wall;
    eprintln!(
        "sigkill: killed after {:.3} s; last flush {lag:.3} s before the kill (interval {FLUSH} s); \
         {} of {} bytes readable; {count} messages to t = {reach:.3} s; at ~{rate:.3} sim-s per wall-s \
         the kill lost ~{:.3} s of simulated time",
        killed.duration_since(started).unwrap().as_secs_f64(),
        bytes[0],
        bytes[1],
        rate * lag
    );
    assert!(
        lag <= FLUSH + 0.3,
        "the last flush came {lag:.3} s before the kill"
    );
    assert!(bytes[1] - bytes[0] < 64 * 1024, "{bytes:?}");
    assert!(count > 50, "{count} messages recovered");
    assert!(reach > 0.1, "the data reach t = {reach}");
    assert_eq!(
        last,
        nanos(reach),
        "the streaming read ends where the analyzer says"
    );
}

#[test]
fn unstable_case_fails_with_an_error_event_and_a_finished_log() {
    let dir = fresh_dir("faults_unstable");
    // A sound speed far too low for a violent, barely ramped flap: particles are thrown out of
    // the tank within a quarter of a second.
    let mut c = tiny_case("faults_unstable");
    c["duration"] = 2.0.into();
    c["physics"]["sound_speed"] = 3.0.into();
    c["wavemaker"]["amplitude"] = 0.05.into();
    c["wavemaker"]["ramp"] = 0.1.into();
    let case = write_case(&dir, &c);
    let out = dir.join("run.mcap");
    let output = Command::new(solver_bin())
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .arg("--quiet")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("unstable at step"), "{stderr}");
    let log = Log::read(&out);
    let t_end = assert_readable_to_stop(&log, "failed");
    assert!(t_end < 1.0, "went unstable at {t_end} s");
    let events: Vec<messages::Log> = log.decode(messages::TOPIC_EVENTS);
    assert_eq!(events.len(), 1);
    let e = &events[0];
    assert_eq!(e.level, log_level::ERROR);
    for part in ["step ", "t = ", "particle ", ": "] {
        assert!(
            e.message.contains(part),
            "{part:?} missing in {}",
            e.message
        );
    }
    assert_eq!(
        nanos(e.timestamp.sec as f64 + e.timestamp.nsec as f64 * 1e-9),
        nanos(t_end)
    );
    // The final snapshot is of that moment.
    let snaps = log.topic(messages::TOPIC_PARTICLES);
    assert_eq!(snaps.last().unwrap().log_time, nanos(t_end));
    eprintln!("unstable: exit 1 at t = {t_end:.4} s: {}", e.message);
}

/// Run the binary under `ulimit -f` (file size limit) with SIGXFSZ ignored: the write that
/// crosses the limit fails with EFBIG, as on a full disk.
#[test]
fn write_error_mid_run_stops_with_a_message_and_a_readable_log() {
    let dir = fresh_dir("faults_write_error");
    let case = long_case(&dir, "faults_write_error");
    let out = dir.join("run.mcap");
    let limit_blocks = 160; // 80 KiB: the first snapshot and a few flushes fit
    let script = format!(
        "trap '' XFSZ; ulimit -f {limit_blocks} && exec \"$0\" run \"$1\" --out \"$2\" --quiet --threads 1"
    );
    let t0 = Instant::now();
    let output = Command::new("sh")
        .args(["-c", &script])
        .arg(solver_bin())
        .arg(&case)
        .arg(&out)
        .output()
        .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("run stopped at t = "), "{stderr}");
    assert!(stderr.contains("File too large"), "{stderr}");
    assert!(stderr.contains("stay readable"), "{stderr}");
    let flushed: f64 = stderr
        .split("the data up to t = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no flushed time in {stderr}"));
    let size = std::fs::metadata(&out).unwrap().len();
    assert!(size <= limit_blocks * 512);
    let info = Command::new(analyzer())
        .args(["info", out.to_str().unwrap()])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&info.stdout).into_owned() + &String::from_utf8_lossy(&info.stderr);
    assert_eq!(info.status.code(), Some(0), "{text}");
    let reach: f64 = text
        .split("data reaches t = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no reach in {text}"));
    // The analyzer prints 3 decimals; every message up to the flushed time is in the file. It
    // may hold more: a chunk can land whole even when the write after it (its message index)
    // is the one that fails, and the reader keeps every whole chunk.
    assert!(
        reach >= flushed - 1.5e-3,
        "flushed to {flushed}, readable only to {reach}"
    );
    eprintln!(
        "write error: stopped after {wall:.1} s wall, file {size} B (limit {} B), readable to t = {reach:.3} s: {}",
        limit_blocks * 512,
        stderr.trim()
    );
}

fn run_cmd(args: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String) {
    let mut cmd = Command::new(solver_bin());
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = cmd.output().unwrap();
    let s = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    (o.status.code(), s)
}

#[test]
fn unwritable_output_is_refused_before_the_run() {
    let dir = fresh_dir("faults_unwritable");
    let case = write_case(&dir, &tiny_case("faults_unwritable"));
    let case = case.to_str().unwrap();
    // A device that is always full: the header cannot be written.
    let (code, s) = run_cmd(
        &["run", case, "--out", "/dev/full", "--force", "--quiet"],
        &[],
    );
    assert_eq!(code, Some(2), "{s}");
    assert!(s.contains("--out") && s.contains("No space left"), "{s}");
    // A directory no one can create files in (even root: /proc).
    let (code, s) = run_cmd(&["run", case, "--out", "/proc/x.mcap", "--quiet"], &[]);
    assert_eq!(code, Some(2), "{s}");
    assert!(s.contains("--out"), "{s}");
    assert!(!Path::new("/proc/x.mcap").exists());
}

#[test]
fn resources_beyond_the_machine_are_refused_unless_forced() {
    let dir = fresh_dir("faults_resources");
    let mut c = tiny_case("faults_resources");
    c["duration"] = 0.02.into();
    let case = write_case(&dir, &c);
    let case = case.to_str().unwrap();
    let out = dir.join("run.mcap");
    let out_s = out.to_str().unwrap();
    let run = ["run", case, "--out", out_s, "--quiet"];
    let (code, s) = run_cmd(&run, &[("WAVETANK_MEM_AVAILABLE", "1000000")]);
    assert_eq!(code, Some(2), "{s}");
    assert!(
        s.contains("of memory") && s.contains("estimated memory"),
        "{s}"
    );
    assert!(!out.exists(), "nothing written");
    let (code, s) = run_cmd(&run, &[("WAVETANK_DISK_FREE", "1000")]);
    assert_eq!(code, Some(2), "{s}");
    assert!(s.contains("free in"), "{s}");
    assert!(!out.exists(), "nothing written");
    let (code, s) = run_cmd(&["check", case], &[("WAVETANK_MEM_AVAILABLE", "1000000")]);
    assert_eq!(code, Some(2), "{s}");
    let mut forced = run.to_vec();
    forced.push("--force");
    let (code, s) = run_cmd(&forced, &[("WAVETANK_MEM_AVAILABLE", "1000000")]);
    assert_eq!(code, Some(0), "{s}");
    let (code, s) = run_cmd(&["check", case], &[]);
    assert_eq!(code, Some(0), "{s}");
    assert!(s.contains("estimated memory"), "{s}");
    eprintln!("resources: {}", s.lines().last().unwrap_or(""));
}

#[test]
fn same_case_same_log_whatever_the_threads_and_twice() {
    let dir = fresh_dir("faults_determinism");
    let mut c = tiny_case("faults_determinism");
    c["duration"] = 0.6.into();
    c["output"]["snapshot_rate"] = 5.0.into();
    let case = write_case(&dir, &c);
    let logs: Vec<PathBuf> = [(1, "a"), (2, "b"), (2, "c")]
        .iter()
        .map(|(n, tag)| {
            let out = dir.join(format!("{tag}.mcap"));
            common::run_solver(&case, &out, Some(*n));
            out
        })
        .collect();
    for other in &logs[1..] {
        let o = Command::new(analyzer())
            .args(["diff", logs[0].to_str().unwrap(), other.to_str().unwrap()])
            .args(["--rtol", "0", "--atol", "0"])
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let n = Log::read(&logs[0]).messages.len();
    eprintln!("determinism: 1 thread, 2 threads, 2 threads again: {n} messages each, identical");
}
