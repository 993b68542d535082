//! Incremental indexing of a directory of logs (`index_dir`).
//!
//! Each `*.mcap` file under the directory (hidden entries skipped, files in path order, so a
//! rebuilt catalogue numbers its rows the same) is matched to a row:
//! - same path, size and modification time: unchanged, not read;
//! - same path, other size or time: hashed; the same hash only updates size and time, another
//!   hash re-indexes the row (a changed file);
//! - a new path whose hash is that of a row whose file is gone: moved, the row's path is
//!   updated and its metrics kept;
//! - otherwise a new row.
//!
//! Rows whose file is no longer there are marked `removed = 1` (kept, so a file that comes back
//! or turns up elsewhere is found again). A file that cannot be read, is not MCAP or is corrupt
//! gets a row with `integrity = 'unreadable'` and the reason; a cut-short log is analysed as far
//! as it reaches, with `integrity = 'truncated'`. One bad file never stops the indexing.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

use rusqlite::types::Value as Sql;
use rusqlite::{params, params_from_iter, Connection, Transaction};
use serde_json::Value;
use sha2::{Digest, Sha256};
use wavetank::messages;

use super::flatten::flatten_case;
use super::schema::{open_for_writing, refresh_views, sqlite_error};
use crate::error::Error;
use crate::log_reader;
use crate::report::{self, Report};

/// What one indexing did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct IndexSummary {
    /// New rows (files not seen before).
    pub added: usize,
    /// Same path, size and modification time.
    pub unchanged: usize,
    /// Same path and hash, new size or time (e.g. `touch`): not re-analysed.
    pub touched: usize,
    /// Same path, new content: re-analysed.
    pub changed: usize,
    /// Found again under another path by their hash: not re-analysed.
    pub moved: usize,
    /// Rows newly marked removed.
    pub removed: usize,
    /// Files (relative path, reason) newly indexed as unreadable.
    pub unreadable: Vec<(String, String)>,
    /// Sub-directories (path, reason) that could not be listed, and so were not searched.
    pub unlisted_dirs: Vec<(String, String)>,
}

impl IndexSummary {
    pub fn describe(&self) -> String {
        format!(
            "{} new, {} changed, {} moved, {} removed, {} unchanged, {} touched ({} unreadable)",
            self.added,
            self.changed,
            self.moved,
            self.removed,
            self.unchanged,
            self.touched,
            self.unreadable.len()
        )
    }
}

/// A file found under the directory.
struct Found {
    rel: String,
    abs: PathBuf,
    size: i64,
    mtime_ns: i64,
}

/// A row as the indexing needs it.
struct Known {
    id: i64,
    hash: Option<String>,
    size: i64,
    mtime_ns: i64,
    removed: bool,
}

/// Index every log under `dir` into the catalogue `db` (created if missing), incrementally.
/// Callable by any command that writes logs into a directory (e.g. a sweep's out dir).
pub fn index_dir(dir: &Path, db: &Path) -> Result<IndexSummary, Error> {
    if !dir.is_dir() {
        return Err(Error::BadArgument(format!(
            "{} is not a directory",
            dir.display()
        )));
    }
    let (files, unlisted_dirs) = find_logs(dir)?;
    let mut conn = open_for_writing(db)?;
    let sql = |e: rusqlite::Error| sqlite_error(db, e);
    let on_disk: HashSet<&str> = files.iter().map(|f| f.rel.as_str()).collect();
    let known = known_rows(&conn).map_err(sql)?;
    let mut s = IndexSummary {
        unlisted_dirs,
        ..Default::default()
    };

    for f in &files {
        let tx = conn.transaction().map_err(sql)?;
        match known.get(&f.rel) {
            Some(k) if k.size == f.size && k.mtime_ns == f.mtime_ns => {
                if k.removed {
                    tx.execute("UPDATE runs SET removed = 0 WHERE id = ?1", [k.id])
                        .map_err(sql)?;
                }
                s.unchanged += 1;
            }
            Some(k) => {
                let e = examine(&f.abs);
                if e.hash.is_some() && e.hash == k.hash {
                    set_stat(&tx, k.id, f).map_err(sql)?;
                    s.touched += 1;
                } else {
                    note_unreadable(&mut s, f, &e);
                    write_entry(&tx, Some(k.id), f, &e).map_err(sql)?;
                    s.changed += 1;
                }
            }
            None => {
                let e = examine(&f.abs);
                match moved_row(&tx, e.hash.as_deref(), &on_disk).map_err(sql)? {
                    Some(id) => {
                        tx.execute(
                            "UPDATE runs SET path = ?1 WHERE id = ?2",
                            params![f.rel, id],
                        )
                        .map_err(sql)?;
                        set_stat(&tx, id, f).map_err(sql)?;
                        s.moved += 1;
                    }
                    None => {
                        note_unreadable(&mut s, f, &e);
                        write_entry(&tx, None, f, &e).map_err(sql)?;
                        s.added += 1;
                    }
                }
            }
        }
        tx.commit().map_err(sql)?;
    }

    // Rows whose file is gone (after the moves took theirs).
    let tx = conn.transaction().map_err(sql)?;
    let present: Vec<(i64, String)> = tx
        .prepare("SELECT id, path FROM runs WHERE removed = 0")
        .map_err(sql)?
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
        .map_err(sql)?
        .collect::<Result<_, _>>()
        .map_err(sql)?;
    for (id, path) in present {
        if !on_disk.contains(path.as_str()) {
            tx.execute("UPDATE runs SET removed = 1 WHERE id = ?1", [id])
                .map_err(sql)?;
            s.removed += 1;
        }
    }
    refresh_views(&tx).map_err(sql)?;
    tx.commit().map_err(sql)?;
    Ok(s)
}

fn note_unreadable(s: &mut IndexSummary, f: &Found, e: &Entry) {
    if e.integrity == "unreadable" {
        s.unreadable
            .push((f.rel.clone(), e.reason.clone().unwrap_or_default()));
    }
}

/// The logs found, and the sub-directories (path, reason) that could not be listed.
type Listing = (Vec<Found>, Vec<(String, String)>);

/// Every `*.mcap` file under `dir`, hidden entries and symbolic links to directories skipped,
/// sorted by relative path. A sub-directory that cannot be listed is reported, not fatal;
/// `dir` itself must be listable.
fn find_logs(dir: &Path) -> Result<Listing, Error> {
    let io = |p: &Path| {
        let path = p.display().to_string();
        move |source| Error::Io { path, source }
    };
    let mut out = Vec::new();
    let mut unlisted = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = match std::fs::read_dir(&d) {
            Ok(e) => e,
            Err(e) if d != dir => {
                unlisted.push((d.display().to_string(), e.to_string()));
                continue;
            }
            Err(e) => return Err(io(&d)(e)),
        };
        for entry in entries {
            let entry = entry.map_err(io(&d))?;
            let p = entry.path();
            if entry.file_name().to_string_lossy().starts_with('.') {
                continue;
            }
            let ty = entry.file_type().map_err(io(&p))?;
            if ty.is_dir() {
                stack.push(p);
                continue;
            }
            let is_log = p
                .extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("mcap"));
            // A link to a file counts; a link to a directory is not followed (no loops).
            let Ok(meta) = std::fs::metadata(&p) else {
                continue; // a dangling link
            };
            if !is_log || !meta.is_file() {
                continue;
            }
            let rel = p
                .strip_prefix(dir)
                .unwrap_or(&p)
                .components()
                .map(|c| c.as_os_str().to_string_lossy())
                .collect::<Vec<_>>()
                .join("/");
            let mtime_ns = meta
                .modified()
                .ok()
                .and_then(|t| t.duration_since(UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_nanos() as i64);
            out.push(Found {
                rel,
                abs: p,
                size: meta.len() as i64,
                mtime_ns,
            });
        }
    }
    out.sort_by(|a, b| a.rel.cmp(&b.rel));
    Ok((out, unlisted))
}

fn known_rows(conn: &Connection) -> rusqlite::Result<HashMap<String, Known>> {
    conn.prepare("SELECT path, id, hash, size, mtime_ns, removed FROM runs")?
        .query_map([], |r| {
            Ok((
                r.get(0)?,
                Known {
                    id: r.get(1)?,
                    hash: r.get(2)?,
                    size: r.get(3)?,
                    mtime_ns: r.get(4)?,
                    removed: r.get::<_, i64>(5)? != 0,
                },
            ))
        })?
        .collect()
}

/// A row with this hash whose file is no longer at its path: the file was moved here.
fn moved_row(
    tx: &Transaction,
    hash: Option<&str>,
    on_disk: &HashSet<&str>,
) -> rusqlite::Result<Option<i64>> {
    let Some(h) = hash else { return Ok(None) };
    let rows: Vec<(i64, String, i64)> = tx
        .prepare("SELECT id, path, removed FROM runs WHERE hash = ?1 ORDER BY id")?
        .query_map([h], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))?
        .collect::<Result<_, _>>()?;
    Ok(rows
        .into_iter()
        .find(|(_, path, removed)| *removed != 0 || !on_disk.contains(path.as_str()))
        .map(|(id, _, _)| id))
}

fn set_stat(tx: &Transaction, id: i64, f: &Found) -> rusqlite::Result<usize> {
    tx.execute(
        "UPDATE runs SET size = ?1, mtime_ns = ?2, removed = 0 WHERE id = ?3",
        params![f.size, f.mtime_ns, id],
    )
}

/// What a file says, as a row.
struct Entry {
    hash: Option<String>,
    integrity: &'static str,
    reason: Option<String>,
    run: BTreeMap<String, String>,
    case: Option<Value>,
    report: Option<Report>,
    sim_time: Option<f64>,
}

/// Read, hash and analyse one file; never fails (an unreadable file is an entry too).
fn examine(path: &Path) -> Entry {
    let mut e = Entry {
        hash: None,
        integrity: "unreadable",
        reason: None,
        run: BTreeMap::new(),
        case: None,
        report: None,
        sim_time: None,
    };
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(err) => {
            e.reason = Some(format!("cannot read: {err}"));
            return e;
        }
    };
    e.hash = Some(sha256_hex(&bytes));
    // A fixed label rather than the path, so that a moved file's row reads the same as a
    // freshly indexed one (the path is its own column).
    let log = match log_reader::read_bytes("this file", &bytes) {
        Ok(l) => l,
        Err(err) => {
            e.reason = Some(err.to_string());
            return e;
        }
    };
    (e.integrity, e.reason) = match &log.truncated {
        Some(t) => ("truncated", Some(t.describe())),
        None => ("complete", None),
    };
    e.run = log
        .metadata_last(messages::METADATA_RUN)
        .cloned()
        .unwrap_or_default();
    e.case = log.case_json().ok();
    e.sim_time = log.time_span().map(|(_, end)| end as f64 * 1e-9);
    e.report = Some(report::analyse(&log, None).report);
    e
}

fn sha256_hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(64);
    for b in Sha256::digest(bytes) {
        let _ = write!(s, "{b:02x}");
    }
    s
}

/// Insert (`id` None) or re-write the row of file `f`, with its case values and gauges.
fn write_entry(tx: &Transaction, id: Option<i64>, f: &Found, e: &Entry) -> rusqlite::Result<()> {
    let cols = columns(f, e);
    let id = match id {
        Some(id) => {
            let set: Vec<String> = cols
                .iter()
                .enumerate()
                .map(|(i, (c, _))| format!("{c} = ?{}", i + 1))
                .collect();
            let sql = format!(
                "UPDATE runs SET {} WHERE id = ?{}",
                set.join(", "),
                cols.len() + 1
            );
            let mut vals: Vec<Sql> = cols.into_iter().map(|(_, v)| v).collect();
            vals.push(Sql::Integer(id));
            tx.execute(&sql, params_from_iter(vals))?;
            tx.execute("DELETE FROM case_values WHERE run_id = ?1", [id])?;
            tx.execute("DELETE FROM gauges WHERE run_id = ?1", [id])?;
            id
        }
        None => {
            let names: Vec<&str> = cols.iter().map(|(c, _)| *c).collect();
            let marks: Vec<String> = (1..=cols.len()).map(|i| format!("?{i}")).collect();
            let sql = format!(
                "INSERT INTO runs ({}) VALUES ({})",
                names.join(", "),
                marks.join(", ")
            );
            tx.execute(&sql, params_from_iter(cols.into_iter().map(|(_, v)| v)))?;
            tx.last_insert_rowid()
        }
    };
    if let Some(case) = &e.case {
        let mut ins =
            tx.prepare("INSERT INTO case_values (run_id, key, value) VALUES (?1, ?2, ?3)")?;
        for (k, v) in flatten_case(case) {
            ins.execute(params![id, k, v])?;
        }
    }
    if let Some(r) = &e.report {
        let mut ins = tx.prepare(
            "INSERT INTO gauges (run_id, ord, name, x, window_t0, window_t1, period,
             period_theory, period_error_pct, height, height_theory, height_error_pct,
             height_zero_crossing, second_harmonic_ratio, reason)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15)",
        )?;
        for (i, g) in r.gauges.iter().enumerate() {
            ins.execute(params![
                id,
                i as i64,
                g.name,
                g.x,
                g.window.map(|w| w[0]),
                g.window.map(|w| w[1]),
                g.period,
                g.period_theory,
                g.period_error_pct,
                g.height,
                g.height_theory,
                g.height_error_pct,
                g.height_zero_crossing,
                g.second_harmonic_ratio,
                g.reason,
            ])?;
        }
    }
    Ok(())
}

/// The `runs` columns of a file and what it says.
fn columns(f: &Found, e: &Entry) -> Vec<(&'static str, Sql)> {
    let text = |s: Option<&String>| s.map_or(Sql::Null, |s| Sql::Text(s.clone()));
    let real = |x: Option<f64>| x.filter(|v| v.is_finite()).map_or(Sql::Null, Sql::Real);
    let run_text = |k: &str| text(e.run.get(k));
    let run_real = |k: &str| real(e.run.get(k).and_then(|v| v.parse().ok()));
    let r = e.report.as_ref();
    let report_json = r.and_then(|r| {
        let mut v = serde_json::to_value(r).ok()?;
        // The path is the row's own column (and changes when the file moves).
        v.as_object_mut()?.remove("file");
        Some(v.to_string())
    });
    vec![
        ("path", Sql::Text(f.rel.clone())),
        ("hash", text(e.hash.as_ref())),
        ("size", Sql::Integer(f.size)),
        ("mtime_ns", Sql::Integer(f.mtime_ns)),
        ("removed", Sql::Integer(0)),
        ("integrity", Sql::Text(e.integrity.into())),
        ("reason", text(e.reason.as_ref())),
        ("status", run_text("status")),
        ("format_version", run_text("format_version")),
        ("version", run_text("version")),
        ("revision", run_text("revision")),
        ("started_utc", run_text("started_utc")),
        (
            "threads",
            e.run
                .get("threads")
                .and_then(|t| t.parse().ok())
                .map_or(Sql::Null, Sql::Integer),
        ),
        ("command", run_text("command")),
        ("end_t", run_real("end_t")),
        ("sim_time", real(e.sim_time)),
        ("wall_seconds", run_real("wall_seconds")),
        (
            "case_hash",
            e.case.as_ref().map_or(Sql::Null, |c| {
                Sql::Text(sha256_hex(c.to_string().as_bytes()))
            }),
        ),
        (
            "case_json",
            e.case
                .as_ref()
                .map_or(Sql::Null, |c| Sql::Text(c.to_string())),
        ),
        ("report_json", text(report_json.as_ref())),
        ("theory_kh", real(r.and_then(|r| r.theory.kh))),
        ("theory_period", real(r.and_then(|r| r.theory.period))),
        ("theory_height", real(r.and_then(|r| r.theory.height))),
        (
            "theory_wavelength",
            real(r.and_then(|r| r.theory.wavelength)),
        ),
        ("wavelength", real(r.and_then(|r| r.wavelength.measured))),
        (
            "wavelength_error_pct",
            real(r.and_then(|r| r.wavelength.error_pct)),
        ),
        (
            "wavelength_stokes3_error_pct",
            real(r.and_then(|r| r.wavelength.error_stokes3_pct)),
        ),
        (
            "ursell_measured",
            real(r.and_then(|r| r.wavelength.ursell_measured)),
        ),
        (
            "wavelength_surface",
            real(r.and_then(|r| r.wavelength.surface_measured)),
        ),
        ("reflection", real(r.and_then(|r| r.reflection.coefficient))),
        (
            "reflection_incident_height",
            real(r.and_then(|r| r.reflection.incident_height)),
        ),
        (
            "reflection_reflected_height",
            real(r.and_then(|r| r.reflection.reflected_height)),
        ),
        (
            "decay_pct_per_wavelength",
            real(r.and_then(|r| r.decay.pct_per_wavelength)),
        ),
        (
            "eq17_rms_relative",
            real(r.and_then(|r| r.eq17.rms_relative)),
        ),
        ("flap_work", real(r.and_then(|r| r.energy.flap_work))),
        (
            "dissipated_pct",
            real(r.and_then(|r| r.energy.dissipated_pct_of_flap_work)),
        ),
        (
            "mass_drift_pct",
            real(r.and_then(|r| r.energy.mass_drift_pct)),
        ),
    ]
}
