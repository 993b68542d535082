//! `wavetank resume RUN.mcap`: continue a run from the last complete `/checkpoint` of its log
//! (finished, interrupted, failed or killed) into a new log that holds every message of the
//! old one up to that checkpoint, then the continued run. The old file is only read.
//!
//! It refuses, before anything is written, what it cannot continue exactly (a log of another
//! version or revision, a case this program resolves differently) unless `--allow-mismatch`,
//! and a log without a complete checkpoint.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::case::Case;
use crate::check::Resources;
use crate::cli::ResumeArgs;
use crate::log::messages::{self, Checkpoint};
use crate::log::reader::{read_stored, StoredLog};
use crate::log::writer::{LogWriter, RunInfo};
use crate::run::{resume_with_log, unpack_checkpoint, RunOptions};
use crate::simulation::Simulation;
use crate::utc;

use super::run::{report, start};
use super::{Ended, Refused};

/// What `resume` found in a log: its resolved case, its last complete checkpoint (and the
/// index of that message in file order), and why this program could not continue it exactly.
pub struct Resumable {
    pub case_json: String,
    pub checkpoint: Checkpoint,
    pub checkpoint_index: usize,
    /// Empty when this program continues the log exactly.
    pub mismatches: Vec<String>,
}

/// Find where `log` can be continued from, or why it cannot (the message names the file).
/// A sweep asks this of a cut-short run to choose between resuming and starting again.
pub fn resumable(path: &Path) -> Result<Resumable, String> {
    let stored = read_stored(path)?;
    inspect(path, &stored)
}

fn inspect(path: &Path, log: &StoredLog) -> Result<Resumable, String> {
    let name = path.display();
    let case_json = log
        .last_metadata(messages::METADATA_CASE)
        .and_then(|m| m.get("json"))
        .ok_or_else(|| format!("{name} has no `case` metadata: not a wavetank log"))?
        .clone();
    let run = log
        .last_metadata(messages::METADATA_RUN)
        .ok_or_else(|| format!("{name} has no `run` metadata: not a wavetank log"))?;
    let mut mismatches = Vec::new();
    for (key, ours) in [
        ("version", env!("CARGO_PKG_VERSION")),
        ("revision", env!("WAVETANK_REVISION")),
    ] {
        let theirs = run.get(key).map_or("(none)", String::as_str);
        if theirs != ours {
            mismatches.push(format!("written by {key} {theirs}, this is {key} {ours}"));
        }
    }
    if let Some(why) = resolves_differently(&case_json) {
        mismatches.push(why);
    }
    let (checkpoint_index, message) = log
        .messages
        .iter()
        .enumerate()
        .rfind(|(_, m)| m.topic == messages::TOPIC_CHECKPOINT)
        .ok_or_else(|| {
            format!(
                "{name} has no complete checkpoint to resume from (its case has no \
                 output.checkpoint_interval, or the run was stopped before the first one was \
                 written)"
            )
        })?;
    let checkpoint: Checkpoint = serde_json::from_slice(&message.data)
        .map_err(|e| format!("{name}: the last /checkpoint does not decode: {e}"))?;
    if let Some(why) = not_held_by_checkpoint(&case_json, &checkpoint) {
        mismatches.push(why);
    }
    Ok(Resumable {
        case_json,
        checkpoint,
        checkpoint_index,
        mismatches,
    })
}

/// Why this checkpoint of this case cannot be continued exactly, if it cannot: δ⁺ shifting and
/// the consistent pressure gradients hand the supports of one step's end (with shifting, taken
/// before the shift) on to the next evaluation, the filtered gradient its remainder R as
/// well, and the filtered viscosity the velocity average ⟨v⟩. Checkpoints hold them since 22
/// Dec 2026; one written before, after the first step, lacks them, and the continuation would
/// recompute the supports at the shifted positions and start the averages afresh, drifting
/// from the straight run.
fn not_held_by_checkpoint(case_json: &str, c: &Checkpoint) -> Option<String> {
    let case: serde_json::Value = serde_json::from_str(case_json).ok()?;
    let physics = &case["physics"];
    let shifting = physics["shifting"].as_f64().unwrap_or(0.0);
    let gradient = physics["pressure_gradient"].as_str().unwrap_or("symmetric");
    let after_first_step = c.step > 0;
    let supports = shifting > 0.0 || gradient != "symmetric";
    let filtered = gradient == "pair_averaged_filtered";
    let filtered_viscosity = physics["viscosity"]["filtered"].as_bool().unwrap_or(false);
    let gradients =
        || format!("physics.shifting = {shifting} / physics.pressure_gradient = {gradient}");
    let (settings, missing) = if supports && after_first_step && c.support.is_empty() {
        (gradients(), "the supports")
    } else if filtered && after_first_step && c.remainder.is_empty() {
        (gradients(), "the remainder R")
    } else if filtered_viscosity && after_first_step && c.velocity_average.is_empty() {
        (
            "physics.viscosity.filtered".to_string(),
            "the velocity average ⟨v⟩",
        )
    } else {
        return None;
    };
    Some(format!(
        "{settings}: its checkpoint (written by an older wavetank) does not hold {missing} these \
         hand on between steps, so the continuation would not be exact"
    ))
}

/// Why the logged (fully resolved) case does not resolve to itself here, if it does not: the
/// first key whose value this program's case parsing gives differently (a preset or a default
/// that changed), or the error it raises.
fn resolves_differently(case_json: &str) -> Option<String> {
    let ours = match Case::from_json_with_sets(case_json, &[]) {
        Ok(c) => c.to_json_pretty(),
        Err(e) => return Some(format!("the logged case does not resolve here: {e}")),
    };
    let parse = |s: &str| serde_json::from_str::<Value>(s).ok();
    let (Some(theirs), Some(ours)) = (parse(case_json), parse(&ours)) else {
        return Some("the logged case is not JSON".into());
    };
    first_difference("", &theirs, &ours)
        .map(|key| format!("the logged case resolves differently here (at `{key}`)"))
}

/// The key path of the first value that differs between two JSON values.
fn first_difference(at: &str, a: &Value, b: &Value) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            keys.into_iter().find_map(|k| {
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => first_difference(&path, u, v),
                    _ => Some(path),
                }
            })
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (u, v))| first_difference(&format!("{at}[{i}]"), u, v)),
        _ => (a != b).then(|| at.to_string()),
    }
}

/// The new log's default path: beside the old one, `<old name>-resumed-<UTC start>.mcap`.
fn default_out(old: &Path, started: &utc::Utc) -> PathBuf {
    let stem = old
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy());
    old.with_file_name(format!("{stem}-resumed-{}.mcap", started.compact()))
}

/// Continue the log into a new one and print how it ended, then the new log's path.
pub fn resume(args: &ResumeArgs) -> Result<Ended, Refused> {
    let bad = Refused::BadInput;
    let stored = read_stored(&args.log).map_err(bad)?;
    let found = inspect(&args.log, &stored).map_err(bad)?;
    if !found.mismatches.is_empty() && !args.allow_mismatch {
        return Err(bad(format!(
            "{}: this program cannot continue it exactly: {} (use --allow-mismatch to continue \
             anyway; the new log will say so)",
            args.log.display(),
            found.mismatches.join("; ")
        )));
    }
    let sets = args.sets();
    let case = Case::from_json_with_sets(&found.case_json, &sets)
        .map_err(|e| bad(format!("{}: the logged case: {e}", args.log.display())))?;
    let cp = &found.checkpoint;
    if cp.t >= case.duration - 1e-12 {
        return Err(bad(format!(
            "--duration: the last checkpoint of {} is at t = {} s, the end is at {} s: give a \
             later --duration to continue",
            args.log.display(),
            cp.t,
            case.duration
        )));
    }
    let started = utc::now();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.log, &started));
    refuse_output(&args.log, &out, args.force)?;
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let res = Resources::estimate(&case);
    if let Some(why) = res.refusal(Some(dir)) {
        if !args.force {
            return Err(bad(format!(
                "{}: the case {why}; {} (use --force to run anyway)",
                args.log.display(),
                res.render()
            )));
        }
        eprintln!("warning: the case {why}; running anyway (--force)");
    }
    let (stop, progress) = start(args.threads, args.quiet)?;
    let mut sim = Simulation::new(&case)
        .map_err(|e| bad(format!("{}: the logged case: {e}", args.log.display())))?;
    let state = unpack_checkpoint(cp).map_err(|e| bad(format!("{}: {e}", args.log.display())))?;
    sim.restore_state(state).map_err(|e| {
        bad(format!(
            "{}: cannot continue from its checkpoint: {e}",
            args.log.display()
        ))
    })?;
    let mut extra = BTreeMap::new();
    extra.insert("resumed_from".into(), args.log.display().to_string());
    extra.insert("resumed_at_t".into(), format!("{}", cp.t));
    extra.insert("resumed_at_step".into(), cp.step.to_string());
    if !sets.is_empty() {
        extra.insert("resumed_with".into(), sets.join(" "));
    }
    if !found.mismatches.is_empty() {
        extra.insert("mismatch".into(), found.mismatches.join("; "));
    }
    let info = RunInfo {
        started_utc: started.iso8601(),
        threads: rayon::current_num_threads(),
        command: std::env::args().collect::<Vec<_>>().join(" "),
    };
    let mut log = LogWriter::create_with(&out, args.force, &case, info, extra)
        .map_err(|e| bad(format!("--out: {e}")))?;
    let copied = stored.messages[..=found.checkpoint_index]
        .iter()
        .try_for_each(|m| log.copy(&m.topic, m.log_time, m.publish_time, m.sequence, &m.data))
        .and_then(|()| log.flush());
    if let Err(e) = copied {
        // The new log is ours and unusable: remove it (never the old one).
        drop(log);
        let _ = std::fs::remove_file(&out);
        return Err(Refused::CannotStart(format!(
            "cannot copy {} into {}: {e}",
            args.log.display(),
            out.display()
        )));
    }
    if progress != crate::run::Progress::Quiet {
        eprintln!(
            "resuming {} from t = {} s (step {}) into {}",
            args.log.display(),
            cp.t,
            cp.step,
            out.display()
        );
    }
    let opts = RunOptions {
        stop: &stop,
        progress,
        max_steps: None,
    };
    let mut r = resume_with_log(sim, cp, &opts, log);
    // The steps this process took, for the rate it reports.
    r.steps -= cp.step;
    let ended = report(&r, &out);
    crate::outln!("{}", out.display());
    Ok(ended)
}

/// The new log may not be the old one (whatever `--force` says), and may only replace an
/// existing file with `--force`; its directory must exist.
fn refuse_output(old: &Path, out: &Path, force: bool) -> Result<(), Refused> {
    let same = match (old.canonicalize(), out.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(Refused::BadInput(format!(
            "--out: {} is the log being resumed; resume never overwrites it",
            out.display()
        )));
    }
    let dir = out
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(Refused::BadInput(format!(
            "--out: directory {} does not exist",
            dir.display()
        )));
    }
    if out.exists() && !force {
        return Err(Refused::BadInput(format!(
            "--out: {} exists (use --force to overwrite)",
            out.display()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_first_differing_key_is_named() {
        let a = json!({"a": 1, "b": {"c": [1, 2], "d": true}});
        assert_eq!(first_difference("", &a, &a), None);
        let b = json!({"a": 1, "b": {"c": [1, 3], "d": true}});
        assert_eq!(first_difference("", &a, &b).as_deref(), Some("b.c[1]"));
        let c = json!({"a": 1, "b": {"c": [1, 2], "d": true, "e": 0}});
        assert_eq!(first_difference("", &a, &c).as_deref(), Some("b.e"));
    }

    /// A resolved case resolves to itself; one this version would resolve differently is named.
    #[test]
    fn a_resolved_case_resolves_to_itself() {
        let case = Case::from_json_with_sets(include_str!("../../tests/cases/tiny.json"), &[])
            .unwrap()
            .to_json_pretty();
        assert_eq!(resolves_differently(&case), None);
        let mut v: Value = serde_json::from_str(&case).unwrap();
        v["physics"]["not_a_setting"] = json!(1);
        let why = resolves_differently(&v.to_string()).unwrap();
        assert!(why.contains("not_a_setting"), "{why}");
    }
}
