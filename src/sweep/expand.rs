//! The sweep file → its runs. `grid` is a Cartesian product, `list` adds explicit override
//! sets after it; each override is applied with `--set`'s own machinery (`Case::from_json_with_sets`), so a
//! bad key or value gets the same error, naming the same key, as on the command line, and the
//! run it belongs to.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use crate::case::Case;

/// The keys a sweep file may have. A case file never has `base`, which is how `check` tells
/// the two apart.
const SWEEP_KEYS: [&str; 5] = ["name", "description", "base", "grid", "list"];

/// Checkpoints per run that a sweep asks for when its base case sets no
/// `output.checkpoint_interval`, so that a run cut short (killed, out of its allocation) is
/// resumed by the next `wavetank sweep` rather than started again. Ten bound the lost work to a
/// tenth of a run and cost little room: a checkpoint is ~64 B per particle after zstd, so ten
/// add ~640 B per particle to a run's log (a 100 000-particle run: ~64 MB). A sweep that
/// wants another interval (or to measure without them) sets `output.checkpoint_interval` in
/// its base case or its grid; checkpoints do not change any other channel.
pub const CHECKPOINTS_PER_RUN: f64 = 10.0;

/// Why a sweep file cannot be used; the message names the file, then the key (and the run).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {message}")]
pub struct SweepError {
    pub file: String,
    pub message: String,
}

/// One expanded run: its place in the sweep, its overrides and the case they give.
#[derive(Debug, Clone)]
pub struct SweepRun {
    pub index: usize,
    /// Key path → value, in key-path order (as JSON objects are read); grid keys first.
    pub overrides: Vec<(String, Value)>,
    /// The overrides as `--set` expressions.
    pub sets: Vec<String>,
    /// `<sweep>-<index>-<hash of the overrides>`: the log is `<stem>.mcap`.
    pub stem: String,
    /// The resolved, validated case.
    pub case: Case,
}

impl SweepRun {
    /// The overrides as one `key=value, key=value` string for tables and messages.
    pub fn label(&self) -> String {
        if self.sets.is_empty() {
            "(the base case)".into()
        } else {
            self.sets.join(", ")
        }
    }

    /// The log's file name.
    pub fn log_name(&self) -> String {
        format!("{}.mcap", self.stem)
    }
}

/// A sweep file, expanded.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub name: String,
    pub description: String,
    /// The sweep file as given.
    pub file: PathBuf,
    pub runs: Vec<SweepRun>,
}

/// Whether `text` is a sweep file rather than a case file: a JSON object with a `base` key.
pub fn is_sweep_file(text: &str) -> bool {
    serde_json::from_str::<Value>(text)
        .ok()
        .and_then(|v| v.as_object().map(|o| o.contains_key("base")))
        .unwrap_or(false)
}

impl Sweep {
    /// Read and expand a sweep file, validating every run's case.
    pub fn load(file: &Path) -> Result<Sweep, SweepError> {
        let text = std::fs::read_to_string(file).map_err(|e| SweepError {
            file: file.display().to_string(),
            message: format!("cannot read the sweep file: {e}"),
        })?;
        Self::from_json_str(&text, file)
    }

    /// Expand a sweep file's text; `file` names it in errors and locates a relative `base`.
    pub fn from_json_str(text: &str, file: &Path) -> Result<Sweep, SweepError> {
        let err = |message: String| SweepError {
            file: file.display().to_string(),
            message,
        };
        let value: Value = serde_json::from_str(text).map_err(|e| {
            err(format!(
                "malformed JSON at line {}, column {}",
                e.line(),
                e.column()
            ))
        })?;
        let Value::Object(top) = value else {
            return Err(err("a sweep file is a JSON object".into()));
        };
        if let Some(k) = top.keys().find(|k| !SWEEP_KEYS.contains(&k.as_str())) {
            return Err(err(format!(
                "{k}: unknown key (a sweep file has {})",
                SWEEP_KEYS.join(", ")
            )));
        }
        let name = match top.get("name") {
            Some(Value::String(s)) if valid_name(s) => s.clone(),
            Some(_) => {
                return Err(err(
                    "name: must be a non-empty string of letters, digits, '_', '-' and '.' \
                     (it starts every log's file name)"
                        .into(),
                ))
            }
            None => return Err(err("name: missing".into())),
        };
        let description = match top.get("description") {
            None => String::new(),
            Some(Value::String(s)) => s.clone(),
            Some(_) => return Err(err("description: must be a string".into())),
        };
        let base = match top.get("base") {
            Some(Value::String(path)) => {
                let dir = file.parent().unwrap_or(Path::new(""));
                let p = dir.join(path);
                let text = std::fs::read_to_string(&p)
                    .map_err(|e| err(format!("base: cannot read {}: {e}", p.display())))?;
                serde_json::from_str::<Value>(&text).map_err(|e| {
                    err(format!(
                        "base: {} is malformed JSON at line {}, column {}",
                        p.display(),
                        e.line(),
                        e.column()
                    ))
                })?
            }
            Some(v @ Value::Object(_)) => v.clone(),
            Some(_) => return Err(err(
                "base: must be a case file's path (relative to the sweep file) or a case object"
                    .into(),
            )),
            None => return Err(err("base: missing".into())),
        };
        let mut sets = grid_sets(top.get("grid")).map_err(&err)?;
        sets.extend(list_sets(top.get("list")).map_err(&err)?);
        if sets.is_empty() {
            return Err(err(
                "grid, list: the sweep has no run (give a grid, a list, or both)".into(),
            ));
        }
        let mut runs = Vec::with_capacity(sets.len());
        for (index, overrides) in sets.into_iter().enumerate() {
            let set_exprs: Vec<String> = overrides
                .iter()
                .map(|(k, v)| format!("{k}={}", serde_json::to_string(v).unwrap_or_default()))
                .collect();
            let mut case = Case::from_json_with_sets(&base.to_string(), &set_exprs)
                .map_err(|e| err(format!("run {index} ({}): {e}", set_exprs.join(", "))))?;
            if case.output.checkpoint_interval.is_none() {
                case.output.checkpoint_interval = Some(case.duration / CHECKPOINTS_PER_RUN);
            }
            let stem = format!("{name}-{index}-{}", short_hash(&base, &set_exprs));
            runs.push(SweepRun {
                index,
                overrides,
                sets: set_exprs,
                stem,
                case,
            });
        }
        Ok(Sweep {
            name,
            description,
            file: file.to_path_buf(),
            runs,
        })
    }

    /// The default output directory, `runs/<name>`.
    pub fn default_out_dir(&self) -> PathBuf {
        Path::new("runs").join(&self.name)
    }

    /// The keys the sweep varies, in the order of the first run that sets each.
    pub fn varied_keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = Vec::new();
        for r in &self.runs {
            for (k, _) in &r.overrides {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
        keys
    }

    /// One line per run for `check`.
    pub fn render_runs(&self) -> String {
        let mut s = String::new();
        for r in &self.runs {
            let _ = writeln!(s, "run {:>3}  {}  → {}", r.index, r.label(), r.log_name());
        }
        s
    }
}

/// A name that can start a file name anywhere.
fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && !s.starts_with('.')
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// `grid`: key path → non-empty list of values, expanded as a Cartesian product with the keys
/// in key-path order and the last varying fastest.
fn grid_sets(grid: Option<&Value>) -> Result<Vec<Vec<(String, Value)>>, String> {
    let Some(grid) = grid else {
        return Ok(Vec::new());
    };
    let Value::Object(grid) = grid else {
        return Err("grid: must be an object of key path → list of values".into());
    };
    let mut sets: Vec<Vec<(String, Value)>> = vec![Vec::new()];
    for (key, values) in grid {
        let values = match values {
            Value::Array(v) if !v.is_empty() => v,
            _ => return Err(format!("grid.{key}: must be a non-empty list of values")),
        };
        sets = sets
            .into_iter()
            .flat_map(|set| {
                values.iter().map(move |v| {
                    let mut s = set.clone();
                    s.push((key.clone(), v.clone()));
                    s
                })
            })
            .collect();
    }
    Ok(if grid.is_empty() { Vec::new() } else { sets })
}

/// `list`: explicit override sets, each an object of key path → value.
fn list_sets(list: Option<&Value>) -> Result<Vec<Vec<(String, Value)>>, String> {
    let Some(list) = list else {
        return Ok(Vec::new());
    };
    let Value::Array(items) = list else {
        return Err("list: must be a list of objects of key path → value".into());
    };
    items
        .iter()
        .enumerate()
        .map(|(i, item)| match item {
            Value::Object(m) => Ok(to_pairs(m)),
            _ => Err(format!("list[{i}]: must be an object of key path → value")),
        })
        .collect()
}

fn to_pairs(m: &Map<String, Value>) -> Vec<(String, Value)> {
    m.iter().map(|(k, v)| (k.clone(), v.clone())).collect()
}

/// Eight hex digits of the FNV-1a hash of the base case (as written) and the `--set`
/// expressions, sorted: the same override set on the same base gets the same log name whatever
/// order its keys are written in, and an edited sweep file (a value changed at the same index,
/// or a changed base case) gets a new name instead of passing an old log off as finished.
fn short_hash(base: &Value, sets: &[String]) -> String {
    let base = base.to_string();
    let mut sorted: Vec<&String> = sets.iter().collect();
    sorted.sort();
    sorted.insert(0, &base);
    // FNV-1a, 64 bit (Fowler, Noll, Vo): offset basis and prime of the published algorithm.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for s in sorted {
        for b in s.bytes().chain(std::iter::once(b'\n')) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{:08x}", (h >> 32) ^ (h & 0xffff_ffff))
}
