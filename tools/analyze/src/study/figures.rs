//! The study's figures as SVG text (plotters' SVG backend), chosen by the parameter the sweep
//! varies, each with its linear-theory curve: the paper's Figs. 6–11. The drawing functions are
//! public and return the SVG, so a report can embed them; [`write_all`] writes them to files.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use wavetank::theory::WaveTheory;

use super::{Row, Study};
use crate::plots::{legend, range, runs};

const SIZE: (u32, u32) = (960, 540);
const FONT: &str = "sans-serif";

/// A gauge's time series for a time-history figure.
pub struct Series {
    pub label: String,
    pub t: Vec<f64>,
    pub eta: Vec<Option<f64>>,
    /// ±a of Eq. (15), drawn dashed in the series' colour.
    pub theory_amplitude: Option<f64>,
}

/// Measured points of one group of runs (the runs that differ only in the primary parameter).
pub struct Points {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// A theory curve.
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub dashed: bool,
}

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("drawing a figure: {e}")
}

/// Time histories η(t) of several runs at one gauge (Figs. 6, 8a, 11).
pub fn time_histories(title: &str, series: &[Series]) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let t_all = series.iter().flat_map(|s| s.t.iter().copied());
        let (t0, t1) = range(t_all);
        let y_all = series.iter().flat_map(|s| {
            s.eta
                .iter()
                .flatten()
                .copied()
                .chain(s.theory_amplitude.into_iter().flat_map(|a| [a, -a]))
        });
        let (y0, y1) = range(y_all);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(t0.max(0.0)..t1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t / s")
            .y_desc("eta / m")
            .draw()
            .map_err(err)?;
        for (i, s) in series.iter().enumerate() {
            let c = Palette99::pick(i).to_rgba();
            let mut first = true;
            for r in runs(&s.t, &s.eta) {
                let drawn = chart
                    .draw_series(LineSeries::new(r, c.stroke_width(1)))
                    .map_err(err)?;
                if first {
                    drawn
                        .label(s.label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                    first = false;
                }
            }
            if let Some(a) = s.theory_amplitude {
                for y in [a, -a] {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(t0.max(0.0), y), (t1, y)],
                            6,
                            4,
                            c.stroke_width(1),
                        ))
                        .map_err(err)?;
                }
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Measured points against a parameter, with theory curves (Figs. 7, 8b, 9, 10).
pub fn parameter_figure(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    measured: &[Points],
    theory: &[Curve],
) -> anyhow::Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let xs = measured
            .iter()
            .flat_map(|p| p.points.iter().map(|q| q.0))
            .chain(theory.iter().flat_map(|c| c.points.iter().map(|q| q.0)));
        let ys = measured
            .iter()
            .flat_map(|p| p.points.iter().map(|q| q.1))
            .chain(theory.iter().flat_map(|c| c.points.iter().map(|q| q.1)));
        let (x0, x1) = range(xs);
        let (y0, y1) = range(ys.chain([0.0]));
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .draw()
            .map_err(err)?;
        for (i, c) in theory.iter().enumerate() {
            let col = if i == 0 {
                BLACK
            } else {
                RGBColor(110, 110, 110)
            };
            let drawn = if c.dashed {
                chart
                    .draw_series(DashedLineSeries::new(
                        c.points.iter().copied(),
                        8,
                        5,
                        col.stroke_width(1),
                    ))
                    .map_err(err)?
            } else {
                chart
                    .draw_series(LineSeries::new(
                        c.points.iter().copied(),
                        col.stroke_width(2),
                    ))
                    .map_err(err)?
            };
            drawn
                .label(c.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
        }
        for (i, p) in measured.iter().enumerate() {
            let c = Palette99::pick(i + 1).to_rgba();
            chart
                .draw_series(p.points.iter().map(|&q| Circle::new(q, 5, c.filled())))
                .map_err(err)?
                .label(p.label.clone())
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The parameters the study figures know, with their symbol and unit.
const PRIMARY: [(&str, &str, &str); 4] = [
    ("wavemaker.amplitude", "A_f", "m"),
    ("wavemaker.period", "T_f", "s"),
    ("tank.water_depth", "h", "m"),
    ("tank.beach.slope", "slope", "rise/run"),
];

/// The varied parameter the figures plot against, if the study varies a known one.
pub fn primary(study: &Study) -> Option<(&'static str, &'static str, &'static str)> {
    PRIMARY
        .iter()
        .copied()
        .find(|(k, _, _)| study.varied.iter().any(|v| v == k))
}

/// A run's value of `key`, from its overrides.
fn value(row: &Row, key: &str) -> Option<f64> {
    row.overrides.get(key).and_then(|v| v.as_f64())
}

/// The other varied keys' values of a row: the group it belongs to in the parameter figures.
fn group_label(study: &Study, row: &Row, key: &str) -> String {
    let g: Vec<String> = study
        .varied
        .iter()
        .filter(|k| k.as_str() != key)
        .filter_map(|k| {
            row.overrides
                .get(k)
                .map(|v| format!("{k}={}", v.to_string().trim_matches('"')))
        })
        .collect();
    if g.is_empty() {
        "SPH".into()
    } else {
        format!("SPH {}", g.join(", "))
    }
}

/// The measured value `f` per group, against the primary parameter.
fn points(study: &Study, rows: &[Row], key: &str, f: impl Fn(&Row) -> Option<f64>) -> Vec<Points> {
    let mut groups: Vec<Points> = Vec::new();
    for r in rows {
        let (Some(x), Some(y)) = (value(r, key), f(r)) else {
            continue;
        };
        let label = group_label(study, r, key);
        match groups.iter_mut().find(|g| g.label == label) {
            Some(g) => g.points.push((x, y)),
            None => groups.push(Points {
                label,
                points: vec![(x, y)],
            }),
        }
    }
    groups
}

/// Linear theory along the primary parameter, from a run's theory with that parameter replaced.
fn theory_along(
    base: &WaveTheory,
    key: &str,
    lo: f64,
    hi: f64,
    f: impl Fn(&WaveTheory) -> f64,
) -> Vec<(f64, f64)> {
    let n = 80;
    (0..=n)
        .map(|i| {
            let x = lo + (hi - lo) * i as f64 / n as f64;
            let (mut period, mut amp, mut depth) = (base.period, base.stroke / 2.0, base.depth);
            match key {
                "wavemaker.amplitude" => amp = x,
                "wavemaker.period" => period = x,
                "tank.water_depth" => depth = x,
                _ => {}
            }
            let th = WaveTheory::from_parts(period, amp, base.ramp, depth, base.gravity);
            (x, f(&th))
        })
        .collect()
}

/// A gauge's series of each run, for time histories.
/// `gauge` `None` takes each run's study gauge (W1, else its first measured one).
fn gauge_series(
    study: &Study,
    rows: &[Row],
    gauge: Option<&str>,
    key: Option<&str>,
) -> Vec<Series> {
    study
        .runs
        .iter()
        .zip(rows)
        .filter_map(|(run, row)| {
            let a = run.analysis.as_ref()?;
            let gauge = gauge.or(row.gauge.as_deref())?;
            let g = a.gauges.iter().find(|g| g.name == gauge)?;
            let label = match key {
                Some(k) => format!(
                    "{k} = {}",
                    row.overrides.get(k).map_or("?".into(), |v| v.to_string())
                ),
                None => format!("run {}", row.index),
            };
            let label = match group_label(study, row, key.unwrap_or("")).strip_prefix("SPH ") {
                Some(rest) => format!("{label}, {rest}"),
                None => label,
            };
            let th = a
                .report
                .gauges
                .iter()
                .find(|o| o.name == gauge)
                .and_then(|o| o.height_theory);
            Some(Series {
                label,
                t: g.t.clone(),
                eta: g.eta.clone(),
                theory_amplitude: th.map(|h| h / 2.0),
            })
        })
        .collect()
}

/// Every figure the study supports, as (file name, SVG text).
pub fn figures(study: &Study, rows: &[Row]) -> anyhow::Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    let prim = primary(study);
    let key = prim.map(|p| p.0);
    let w1 = gauge_series(study, rows, None, key);
    if !w1.is_empty() {
        let what = prim.map_or("each run".to_string(), |p| format!("each {}", p.1));
        out.push((
            "w1_time_histories.svg".into(),
            time_histories(
                &format!(
                    "{}: wave elevation at W1 for {what} (dashed: ±a of Eq. 15)",
                    study.name
                ),
                &w1,
            )?,
        ));
    }
    let Some((key, sym, unit)) = prim else {
        return Ok(out);
    };
    let base = study.runs.iter().find_map(|r| r.analysis.as_ref()?.theory);
    let xs: Vec<f64> = rows.iter().filter_map(|r| value(r, key)).collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let x_desc = format!("{sym} / {unit}");
    let curves = |f: &dyn Fn(&WaveTheory) -> f64, label: &str, dashed: bool| -> Vec<Curve> {
        match base {
            Some(b) if lo < hi && key != "tank.beach.slope" => vec![Curve {
                label: label.into(),
                points: theory_along(&b, key, lo, hi, f),
                dashed,
            }],
            Some(b) if lo.is_finite() => vec![Curve {
                label: label.into(),
                points: vec![(lo, f(&b)), (hi.max(lo), f(&b))],
                dashed,
            }],
            _ => Vec::new(),
        }
    };
    if key == "tank.beach.slope" {
        for (run, row) in study.runs.iter().zip(rows) {
            let Some(a) = run.analysis.as_ref() else {
                continue;
            };
            let series: Vec<Series> = ["W1", "W4"]
                .iter()
                .filter_map(|name| {
                    let g = a.gauges.iter().find(|g| g.name == *name)?;
                    Some(Series {
                        label: (*name).into(),
                        t: g.t.clone(),
                        eta: g.eta.clone(),
                        theory_amplitude: a
                            .report
                            .gauges
                            .iter()
                            .find(|o| o.name == *name)
                            .and_then(|o| o.height_theory)
                            .map(|h| h / 2.0),
                    })
                })
                .collect();
            if series.is_empty() {
                continue;
            }
            let v = value(row, key).map_or("?".into(), |v| format!("{v}"));
            out.push((
                format!("w1_w4_slope_{}.svg", v.replace('.', "_")),
                time_histories(&format!("{}: W1 and W4, slope {v}", study.name), &series)?,
            ));
        }
        let w4 = gauge_series(study, rows, Some("W4"), Some(key));
        if !w4.is_empty() {
            out.push((
                "w4_per_slope.svg".into(),
                time_histories(&format!("{}: W4 for each slope", study.name), &w4)?,
            ));
        }
        let a = points(study, rows, key, |r| r.a_numerical);
        out.push((
            "slope_a.svg".into(),
            parameter_figure(
                &format!("{}: slope → a at W1", study.name),
                &x_desc,
                "a / m",
                &a,
                &curves(&|t| t.height / 2.0, "Eq. (15), exact k", false),
            )?,
        ));
        return Ok(out);
    }
    if key == "wavemaker.period" {
        let t = points(study, rows, key, |r| r.period_numerical);
        out.push((
            "period_T.svg".into(),
            parameter_figure(
                &format!("{}: T_f → wave period T", study.name),
                &x_desc,
                "T / s",
                &t,
                &curves(&|t| t.period, "T = T_f", false),
            )?,
        ));
    }
    let a = points(study, rows, key, |r| r.a_numerical);
    let mut a_theory = curves(&|t| t.height / 2.0, "Eq. (15), exact k", false);
    a_theory.extend(curves(
        &|t| t.height_shallow / 2.0,
        "Eq. (16), shallow-water k",
        true,
    ));
    let stem = key.rsplit('.').next().unwrap_or(key);
    out.push((
        format!("{stem}_a.svg"),
        parameter_figure(
            &format!("{}: {sym} → wave amplitude a at W1", study.name),
            &x_desc,
            "a / m",
            &a,
            &a_theory,
        )?,
    ));
    let l = points(study, rows, key, |r| r.lambda_numerical);
    let mut l_theory = curves(&|t| t.wavelength, "full dispersion", false);
    l_theory.extend(curves(
        &|t| t.wavelength_shallow,
        "shallow water √(gh)·T",
        true,
    ));
    out.push((
        format!("{stem}_lambda.svg"),
        parameter_figure(
            &format!("{}: {sym} → wavelength λ", study.name),
            &x_desc,
            "λ / m",
            &l,
            &l_theory,
        )?,
    ));
    Ok(out)
}

/// Write every figure into `dir` (created if missing); returns the files written.
pub fn write_all(dir: &Path, study: &Study, rows: &[Row]) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot create the plot directory {}: {e}", dir.display()))?;
    let mut written = Vec::new();
    for (name, svg) in figures(study, rows)? {
        let p = dir.join(name);
        std::fs::write(&p, svg).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
        written.push(p);
    }
    Ok(written)
}
