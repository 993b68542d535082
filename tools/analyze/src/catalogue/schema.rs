//! The catalogue's tables and views, and its version.
//!
//! `PRAGMA application_id` marks the file as a wavetank catalogue and `PRAGMA user_version`
//! holds [`SCHEMA_VERSION`]: a catalogue of another version is deleted and rebuilt from the
//! logs (it is a cache), while a database that is not a catalogue is refused, never overwritten.
//!
//! The case columns of the views are generated from the keys present in `case_values`
//! (one correlated sub-select per key), so a new case setting becomes a column without a
//! schema change; [`refresh_views`] runs after every indexing.

use std::path::Path;

use rusqlite::Connection;

use crate::error::Error;

/// Bump on any change of the tables or of what a column means: older catalogues are rebuilt.
pub const SCHEMA_VERSION: i64 = 1;

/// "WTCA" (wavetank catalogue), so that `--db` pointing at someone else's database is refused.
const APPLICATION_ID: i64 = 0x5754_4341;

/// The columns of `runs` that are per file and per run (the metrics follow in [`METRICS`]).
const TABLES: &str = "
CREATE TABLE runs (
    id INTEGER PRIMARY KEY,
    path TEXT NOT NULL UNIQUE,      -- relative to the indexed directory, '/' separated
    hash TEXT,                      -- SHA-256 of the file's bytes (null if it cannot be read)
    size INTEGER NOT NULL,          -- bytes
    mtime_ns INTEGER NOT NULL,      -- modification time, ns since 1970 UTC
    removed INTEGER NOT NULL DEFAULT 0,  -- 1: the file is no longer under the directory
    integrity TEXT NOT NULL,        -- complete | truncated | unreadable
    reason TEXT,                    -- why truncated or unreadable
    status TEXT,                    -- the last `run` record's status
    format_version TEXT,
    version TEXT,
    revision TEXT,
    started_utc TEXT,
    threads INTEGER,
    command TEXT,
    end_t REAL,                     -- `run` record: simulated time reached, s
    sim_time REAL,                  -- the last message's time, s (what a cut log reaches)
    wall_seconds REAL,              -- `run` record: wall-clock seconds at the stop
    case_hash TEXT,                 -- SHA-256 of the resolved case JSON
    case_json TEXT,
    report_json TEXT,               -- the whole `report --json`
    theory_kh REAL,
    theory_period REAL,
    theory_height REAL,
    theory_wavelength REAL,
    wavelength REAL,
    wavelength_error_pct REAL,
    wavelength_stokes3_error_pct REAL,
    ursell_measured REAL,
    wavelength_surface REAL,
    reflection REAL,
    reflection_incident_height REAL,
    reflection_reflected_height REAL,
    decay_pct_per_wavelength REAL,
    eq17_rms_relative REAL,
    flap_work REAL,
    dissipated_pct REAL,
    mass_drift_pct REAL
);
CREATE INDEX runs_hash ON runs(hash);
CREATE TABLE case_values (
    run_id INTEGER NOT NULL REFERENCES runs(id),
    key TEXT NOT NULL,              -- the flattened key path, e.g. wavemaker_period
    value,                          -- number, text, 0/1 for booleans, JSON text for arrays
    PRIMARY KEY (run_id, key)
) WITHOUT ROWID;
CREATE TABLE gauges (
    run_id INTEGER NOT NULL REFERENCES runs(id),
    ord INTEGER NOT NULL,           -- position in the case's gauge list
    name TEXT NOT NULL,
    x REAL,
    window_t0 REAL,
    window_t1 REAL,
    period REAL,
    period_theory REAL,
    period_error_pct REAL,
    height REAL,
    height_theory REAL,
    height_error_pct REAL,
    height_zero_crossing REAL,
    second_harmonic_ratio REAL,
    reason TEXT,
    PRIMARY KEY (run_id, ord)
);
";

/// The columns of `runs` shown by the `catalogue` view (the JSON texts stay in `runs`).
const SHOWN: &[&str] = &[
    "id",
    "path",
    "hash",
    "size",
    "mtime_ns",
    "integrity",
    "reason",
    "status",
    "format_version",
    "version",
    "revision",
    "started_utc",
    "threads",
    "command",
    "end_t",
    "sim_time",
    "wall_seconds",
    "case_hash",
    "theory_kh",
    "theory_period",
    "theory_height",
    "theory_wavelength",
    "wavelength",
    "wavelength_error_pct",
    "wavelength_stokes3_error_pct",
    "ursell_measured",
    "wavelength_surface",
    "reflection",
    "reflection_incident_height",
    "reflection_reflected_height",
    "decay_pct_per_wavelength",
    "eq17_rms_relative",
    "flap_work",
    "dissipated_pct",
    "mass_drift_pct",
];

/// The validation table of docs/validation.md ("Flap cases"), one row per flap run present.
/// First gauge = the first in the case with a height error; worst = the largest |error|.
const VALIDATION_VIEW: &str = "
CREATE VIEW validation AS SELECT
    r.id, r.path,
    (SELECT value FROM case_values WHERE run_id = r.id AND key = 'name') AS case_name,
    (SELECT value FROM case_values WHERE run_id = r.id AND key = 'scheme') AS scheme,
    (SELECT value FROM case_values WHERE run_id = r.id AND key = 'resolution_dp') AS dp,
    r.wall_seconds AS run_s,
    (SELECT height_error_pct FROM gauges WHERE run_id = r.id AND height_error_pct IS NOT NULL
        ORDER BY ord LIMIT 1) AS h_err_first_pct,
    (SELECT height_error_pct FROM gauges WHERE run_id = r.id AND height_error_pct IS NOT NULL
        ORDER BY abs(height_error_pct) DESC, ord LIMIT 1) AS h_err_worst_pct,
    (SELECT period_error_pct FROM gauges WHERE run_id = r.id AND period_error_pct IS NOT NULL
        ORDER BY abs(period_error_pct) DESC, ord LIMIT 1) AS t_err_worst_pct,
    r.wavelength_error_pct AS wavelength_err_pct,
    r.wavelength_stokes3_error_pct AS wavelength_err_stokes3_pct,
    r.ursell_measured AS ursell,
    r.decay_pct_per_wavelength AS decay_pct_per_wavelength,
    r.reflection AS reflection,
    r.dissipated_pct AS dissipated_pct,
    r.revision AS revision
FROM runs r
WHERE r.removed = 0
  AND (SELECT value FROM case_values WHERE run_id = r.id AND key = 'wavemaker_kind') = 'flap'
";

/// The gauge rows of the runs present, with the run's path and case name.
const GAUGES_VIEW: &str = "
CREATE VIEW gauge_rows AS SELECT
    r.path,
    (SELECT value FROM case_values WHERE run_id = r.id AND key = 'name') AS case_name,
    g.*
FROM gauges g JOIN runs r ON r.id = g.run_id
WHERE r.removed = 0
";

/// Open (creating it if missing) the catalogue at `db` for indexing.
pub fn open_for_writing(db: &Path) -> Result<Connection, Error> {
    let sql = |e: rusqlite::Error| sqlite_error(db, e);
    let existed = db.exists();
    let conn = Connection::open(db).map_err(sql)?;
    let (app, version, objects) = describe(&conn).map_err(sql)?;
    if app == APPLICATION_ID && version == SCHEMA_VERSION {
        return Ok(conn);
    }
    if objects > 0 && app != APPLICATION_ID {
        return Err(Error::BadArgument(format!(
            "{} is an SQLite database but not a wavetank catalogue (application_id {app:#x}); \
             refusing to change it: give another --db",
            db.display()
        )));
    }
    let conn = if existed && objects > 0 {
        // A catalogue of another schema version: a cache, so rebuild it from the logs.
        drop(conn);
        std::fs::remove_file(db).map_err(|source| Error::Io {
            path: db.display().to_string(),
            source,
        })?;
        Connection::open(db).map_err(sql)?
    } else {
        conn
    };
    conn.execute_batch(TABLES).map_err(sql)?;
    conn.pragma_update(None, "application_id", APPLICATION_ID)
        .map_err(sql)?;
    conn.pragma_update(None, "user_version", SCHEMA_VERSION)
        .map_err(sql)?;
    refresh_views(&conn).map_err(sql)?;
    Ok(conn)
}

/// `application_id`, `user_version` and the number of schema objects; fails on a file that
/// is not an SQLite database.
fn describe(conn: &Connection) -> rusqlite::Result<(i64, i64, i64)> {
    let app = conn.pragma_query_value(None, "application_id", |r| r.get(0))?;
    let version = conn.pragma_query_value(None, "user_version", |r| r.get(0))?;
    let objects = conn.query_row("SELECT count(*) FROM sqlite_master", [], |r| r.get(0))?;
    Ok((app, version, objects))
}

/// Whether an opened database is a catalogue of this schema version.
pub fn is_current(conn: &Connection) -> bool {
    describe(conn).is_ok_and(|(a, v, _)| a == APPLICATION_ID && v == SCHEMA_VERSION)
}

/// Re-create the views, with one column per case key present in `case_values`.
pub fn refresh_views(conn: &Connection) -> rusqlite::Result<()> {
    let keys: Vec<String> = conn
        .prepare("SELECT DISTINCT key FROM case_values ORDER BY key")?
        .query_map([], |r| r.get(0))?
        .collect::<Result<_, _>>()?;
    let mut cols: Vec<String> = SHOWN.iter().map(|c| format!("r.{c}")).collect();
    for k in &keys {
        // A case key that is also a column of `runs` (none today) is shown as case_<key>.
        let alias = if SHOWN.contains(&k.as_str()) || k == "removed" {
            format!("case_{k}")
        } else {
            k.clone()
        };
        cols.push(format!(
            "(SELECT value FROM case_values WHERE run_id = r.id AND key = {}) AS {}",
            quote_literal(k),
            quote_ident(&alias)
        ));
    }
    let catalogue = format!(
        "CREATE VIEW catalogue AS SELECT {} FROM runs r WHERE r.removed = 0",
        cols.join(",\n    ")
    );
    let latest = "CREATE VIEW latest AS SELECT * FROM catalogue c WHERE c.id = \
        (SELECT c2.id FROM catalogue c2 WHERE c2.case_hash = c.case_hash \
         ORDER BY c2.started_utc DESC, c2.id DESC LIMIT 1)";
    conn.execute_batch(&format!(
        "DROP VIEW IF EXISTS latest; DROP VIEW IF EXISTS catalogue;
         DROP VIEW IF EXISTS validation; DROP VIEW IF EXISTS gauge_rows;
         {catalogue}; {latest}; {VALIDATION_VIEW}; {GAUGES_VIEW};"
    ))
}

/// An SQL identifier in double quotes.
fn quote_ident(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

/// An SQL string literal.
fn quote_literal(s: &str) -> String {
    format!("'{}'", s.replace('\'', "''"))
}

/// An SQLite error on the catalogue `db`, as a bad-input error naming the file.
pub fn sqlite_error(db: &Path, e: rusqlite::Error) -> Error {
    Error::Catalogue {
        path: db.display().to_string(),
        detail: e.to_string(),
    }
}
