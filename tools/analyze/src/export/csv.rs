//! The time series of a log as comma-separated tables with one header row, for spreadsheets
//! and scripts: `<stem>_gauges.csv` (one column per gauge), `<stem>_flap.csv`,
//! `<stem>_energy.csv` and `<stem>_solver.csv` (one column per message field), each written
//! only when the log has that channel.
//!
//! Headers give the unit in brackets, as DualSPHysics' gauge files do (`time [s]`); a gauge
//! column is headed `<name> x=<x> [m]` with the gauge position from its channel metadata.
//! Numbers are written in full precision (Rust's shortest round-trip form, never an exponent),
//! so a value read back is the logged value exactly. An `eta` that the log has as `null` (the
//! gauge was dry) is an **empty cell**, as is a gauge that has no sample at a row's time (only
//! possible at the end of a cut-short log): spreadsheets and `pandas.read_csv` read both as
//! missing, never as 0. Rows are in time order; a gauge row's time is the gauges' common
//! sample time.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::de::DeserializeOwned;
use wavetank::messages::{self, Energy, Flap, Gauge, Solver};

use super::{write_atomically, Written};
use crate::error::Error;
use crate::log_reader::{ChannelLog, Log};

pub fn export(log: &Log, dir: &Path, stem: &str) -> Result<Vec<Written>, Error> {
    let mut written = Vec::new();
    let mut put = |suffix: &str, table: Option<Table>| -> Result<(), Error> {
        if let Some(t) = table {
            let path = dir.join(format!("{stem}_{suffix}.csv"));
            write_atomically(&path, t.text.as_bytes())?;
            written.push(Written {
                path,
                what: format!("{} rows", t.rows),
            });
        }
        Ok(())
    };
    put("gauges", gauges(log)?)?;
    put(
        "flap",
        series::<Flap>(
            log,
            messages::TOPIC_FLAP,
            "time [s],angle [rad],displacement [m],angular_velocity [rad/s],moment [N m/m],power [W/m]",
            |f| vec![f.t, f.angle, f.displacement, f.angular_velocity, f.moment, f.power],
        )?,
    )?;
    put(
        "energy",
        series::<Energy>(
            log,
            messages::TOPIC_ENERGY,
            "time [s],kinetic [J/m],potential [J/m],internal [J/m],wall [J/m],flap_work [J/m],total [J/m],mass [kg/m]",
            |e| {
                vec![
                    e.t, e.kinetic, e.potential, e.internal, e.wall, e.flap_work, e.total, e.mass,
                ]
            },
        )?,
    )?;
    put(
        "solver",
        series::<Solver>(
            log,
            messages::TOPIC_SOLVER,
            "time [s],step [-],dt [s],max_speed [m/s],max_density_ratio [-],particles [-]",
            |s| {
                vec![
                    s.t,
                    s.step as f64,
                    s.dt,
                    s.max_speed,
                    s.max_density_ratio,
                    s.particles as f64,
                ]
            },
        )?,
    )?;
    Ok(written)
}

/// A table's text and its number of data rows.
struct Table {
    text: String,
    rows: usize,
}

fn decoded<T: DeserializeOwned>(log: &Log, ch: &ChannelLog) -> Result<Vec<T>, Error> {
    ch.decode::<T>().map_err(|detail| Error::Undecodable {
        path: log.path.clone(),
        detail,
    })
}

/// One row per message of `topic`, its fields in the order `row` gives (integers such as
/// `step` are exact in an f64 far beyond any run's length).
fn series<T: DeserializeOwned>(
    log: &Log,
    topic: &str,
    header: &str,
    row: impl Fn(&T) -> Vec<f64>,
) -> Result<Option<Table>, Error> {
    let Some(ch) = log.channel(topic) else {
        return Ok(None);
    };
    let mut text = format!("{header}\n");
    let values = decoded::<T>(log, ch)?;
    for v in &values {
        let cells: Vec<String> = row(v).iter().map(|x| x.to_string()).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    Ok(Some(Table {
        text,
        rows: values.len(),
    }))
}

/// A header cell, quoted (RFC 4180) when a gauge name holds a comma, quote or line break.
fn quoted(cell: &str) -> String {
    if cell.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", cell.replace('"', "\"\""))
    } else {
        cell.to_string()
    }
}

/// The gauges side by side, in the case's order (gauges the case does not list follow in topic
/// order), one row per sample time.
fn gauges(log: &Log) -> Result<Option<Table>, Error> {
    let mut channels: Vec<&ChannelLog> = log.gauge_channels().collect();
    if channels.is_empty() {
        return Ok(None);
    }
    let case_order: Vec<String> = log
        .case_json()
        .ok()
        .and_then(|c| {
            c["gauges"].as_array().map(|g| {
                g.iter()
                    .filter_map(|g| g["name"].as_str().map(messages::gauge_topic))
                    .collect()
            })
        })
        .unwrap_or_default();
    channels.sort_by_key(|c| {
        case_order
            .iter()
            .position(|t| *t == c.topic)
            .unwrap_or(usize::MAX)
    });
    let mut header = String::from("time [s]");
    // log_time → (t, one cell per gauge).
    let mut rows: BTreeMap<u64, (f64, Vec<Option<f64>>)> = BTreeMap::new();
    for (k, ch) in channels.iter().enumerate() {
        let name = &ch.topic[messages::TOPIC_GAUGE_PREFIX.len()..];
        let title = match ch.metadata.get("x") {
            Some(x) => format!("{name} x={x} [m]"),
            None => format!("{name} [m]"),
        };
        let _ = write!(header, ",{}", quoted(&title));
        let samples = decoded::<Gauge>(log, ch)?;
        for (m, g) in ch.messages.iter().zip(samples) {
            let row = rows
                .entry(m.log_time)
                .or_insert_with(|| (g.t, vec![None; channels.len()]));
            row.1[k] = g.eta;
        }
    }
    let mut text = format!("{header}\n");
    for (t, cells) in rows.values() {
        text.push_str(&t.to_string());
        for c in cells {
            text.push(',');
            if let Some(v) = c {
                text.push_str(&v.to_string());
            }
        }
        text.push('\n');
    }
    Ok(Some(Table {
        text,
        rows: rows.len(),
    }))
}
