//! `report RUN.mcap --html FILE`: the report as one self-contained page (`crate::html`): the
//! run's status and provenance, the notices (a log cut short, warnings), the `--plots` figures
//! inline, the report's tables (theory, gauges, wavelength, Eq. 17, reflection, decay, energy,
//! dam break) and the resolved case.
//!
//! The tables are made from the same JSON object `report --json` prints, key by key, so the
//! page shows every number the report has and cannot drift from it; the gauge table picks the
//! columns a reader compares first and leaves the rest to the JSON.

use std::path::Path;

use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::html::{Figure, Notice, NoticeKind, Page, Table};
use crate::log_reader::Log;
use crate::plots;

use super::output::Analysis;

/// The gauge table's columns: report key and heading.
const GAUGE_COLUMNS: &[(&str, &str)] = &[
    ("name", "gauge"),
    ("x", "x / m"),
    ("window", "window / s"),
    ("waves", "waves"),
    ("period", "T / s"),
    ("period_theory", "T theory / s"),
    ("period_error_pct", "T error %"),
    ("height", "H / m"),
    ("height_theory", "H Eq. (15) / m"),
    ("height_error_pct", "H error %"),
    ("height_zero_crossing", "H zero-crossing / m"),
    ("second_harmonic_ratio", "H2/H1"),
    ("reason", "reason"),
];

/// The sections shown as key/value tables: report key and caption.
const SECTIONS: &[(&str, &str)] = &[
    ("theory", "Linear theory (dispersion relation, Eq. 15)"),
    ("wavelength", "Wavelength"),
    ("eq17", "Surface profile against Eq. (17)"),
    ("reflection", "Reflection"),
    ("decay", "Height decay along the tank"),
    ("energy", "Energy budget (per m width)"),
    ("dam_break", "Dam-break surge front"),
];

/// Build the page of one analysed log.
pub fn page(log: &Log, a: &Analysis) -> anyhow::Result<Page> {
    let r = &a.report;
    let json = serde_json::to_value(r)?;
    let run = log.metadata_last(wavetank::messages::METADATA_RUN);
    let get = |k: &str| run.and_then(|m| m.get(k)).cloned();

    let file_name = Path::new(&log.path)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| log.path.clone());
    let mut provenance: Vec<(String, String)> = vec![
        ("file".into(), file_name),
        ("file size".into(), format!("{} bytes", log.file_len)),
        ("file SHA-256".into(), file_sha256(Path::new(&log.path))?),
    ];
    for (key, label) in [
        ("version", "wavetank version"),
        ("revision", "revision"),
        ("started_utc", "started (UTC)"),
        ("threads", "threads"),
        ("command", "command"),
        ("wall_seconds", "wall time / s"),
        ("end_t", "simulated time reached / s"),
        ("format_version", "log format version"),
    ] {
        provenance.push((label.into(), get(key).unwrap_or_else(|| "unknown".into())));
    }
    if let Some((t0, t1)) = log.time_span() {
        provenance.push((
            "data span / s".into(),
            format!("{} to {}", num(t0 as f64 * 1e-9), num(t1 as f64 * 1e-9)),
        ));
    }

    let mut notices = Vec::new();
    if let Some(t) = &log.truncated {
        notices.push(Notice {
            kind: NoticeKind::Incomplete,
            text: format!(
                "{}. This report covers the data up to the last complete chunk only.",
                t.describe()
            ),
        });
    }
    let truncation = r.truncated.as_deref();
    for w in r.warnings.iter().filter(|w| Some(w.as_str()) != truncation) {
        notices.push(Notice {
            kind: NoticeKind::Warning,
            text: w.clone(),
        });
    }

    let mut tables = vec![gauge_table(&json["gauges"])];
    for (key, caption) in SECTIONS {
        if let Value::Object(o) = &json[*key] {
            tables.push(Table {
                caption: caption.to_string(),
                header: vec!["key".into(), "value".into()],
                rows: o.iter().map(|(k, v)| vec![k.clone(), cell(v)]).collect(),
            });
        }
    }

    let figures = plots::render_all(a)?
        .into_iter()
        .map(|f| Figure {
            caption: figure_caption(&f.name),
            svg: f.svg,
        })
        .collect();

    let case_json = log
        .case_json()
        .ok()
        .map(|c| serde_json::to_string_pretty(&c))
        .transpose()?;

    Ok(Page {
        title: format!(
            "wavetank report: {}",
            r.case.as_deref().unwrap_or("(no case name)")
        ),
        status: Some(match (r.status.as_deref(), &log.truncated) {
            // The last `run` record of a cut file is the one written at the start.
            (Some("running"), Some(_)) => {
                "running when the file was cut (killed, or still being written)".into()
            }
            (s, _) => s.unwrap_or("unknown").into(),
        }),
        provenance,
        notices,
        tables,
        figures,
        case_json,
    })
}

fn gauge_table(gauges: &Value) -> Table {
    let rows = gauges
        .as_array()
        .map(|gs| {
            gs.iter()
                .map(|g| GAUGE_COLUMNS.iter().map(|(k, _)| cell(&g[*k])).collect())
                .collect()
        })
        .unwrap_or_default();
    Table {
        caption: "Gauges: period and height against linear theory".into(),
        header: GAUGE_COLUMNS.iter().map(|(_, h)| h.to_string()).collect(),
        rows,
    }
}

fn figure_caption(file_name: &str) -> String {
    let stem = file_name.trim_end_matches(".svg");
    match stem.strip_prefix("gauge_") {
        Some(g) => format!("gauge {g}: elevation, analysis window and harmonic fit"),
        None => match stem {
            "surface" => "surface profile against Eq. (17)".into(),
            "transfer" => "flap transfer function H/S against kh, Eq. (15)".into(),
            "energy" => "energy terms against time".into(),
            "dam_break" => "dam-break surge front against Martin & Moyce".into(),
            other => other.to_string(),
        },
    }
}

/// A JSON value as one table cell: numbers to six significant digits, `null` as a dash, a
/// pair of numbers as a range, lists of names joined, long lists of records counted.
fn cell(v: &Value) -> String {
    match v {
        Value::Null => "—".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => num(x),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Array(xs) => {
            if xs.len() == 2 && xs.iter().all(Value::is_number) {
                format!("{} to {}", cell(&xs[0]), cell(&xs[1]))
            } else if xs.iter().all(|x| x.is_string() || x.is_number()) {
                xs.iter().map(cell).collect::<Vec<_>>().join(", ")
            } else {
                format!("({} records, in --json)", xs.len())
            }
        }
        Value::Object(_) => v.to_string(),
    }
}

/// Six significant digits, without trailing zeros; exponent form outside 1e-4..1e6.
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{x:.5e}");
    }
    let decimals = (5 - mag).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The log file's SHA-256, hex, so an archived page names exactly the file it describes.
fn file_sha256(path: &Path) -> anyhow::Result<String> {
    let mut f = std::fs::File::open(path)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = std::io::Read::read(&mut f, &mut buf)
            .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<String>())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_six_significant_digits() {
        assert_eq!(num(0.022512345), "0.0225123");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(-0.4), "-0.4");
        assert_eq!(num(123456.0), "123456");
        assert_eq!(num(1234567.0), "1.23457e6");
        assert_eq!(num(2.0e-6), "2.00000e-6");
        assert_eq!(num(0.0), "0");
        assert_eq!(cell(&serde_json::json!([1.25, 3.5])), "1.25 to 3.5");
        assert_eq!(cell(&serde_json::json!(["W1", "W2"])), "W1, W2");
        assert_eq!(cell(&serde_json::json!(null)), "—");
        assert_eq!(cell(&serde_json::json!(7)), "7");
    }
}
