//! `report --plots DIR`: SVG figures drawn with plotters' SVG backend, which writes text as SVG
//! `<text>` elements and needs no system font library (plotters' built-in "naive" font only
//! estimates text extents for layout).
//!
//! Figures: each gauge's time series with the fitted first and second harmonics and the
//! analysis window shaded; the surface profile against the Eq. (17) fit (the paper's Fig. 5b);
//! H/S against kh on the Eq. (15) curve (Fig. 5a); the energy terms against time; a dam
//! break's surge front Z against T with Martin & Moyce's points and Ritter's line. The same
//! figures go inline into `report --html` (`render_all` gives them as text).

use std::error::Error as StdError;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use wavetank::theory;

use crate::report::{Analysis, Eq17Fit};

type DrawResult = Result<(), Box<dyn StdError>>;

const SIZE: (u32, u32) = (960, 540);
const FONT: &str = "sans-serif";

/// One figure: the file name `--plots` gives it and its SVG document.
pub struct Figure {
    pub name: String,
    pub svg: String,
}

/// Write every figure the analysis can support; returns the files written.
pub fn write_all(dir: &Path, a: &Analysis) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot create the plot directory {}: {e}", dir.display()))?;
    let mut written = Vec::new();
    for f in render_all(a)? {
        let path = dir.join(&f.name);
        std::fs::write(&path, f.svg)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

/// Every figure the analysis can support, as SVG text (for `--plots` and the HTML page).
pub fn render_all(a: &Analysis) -> anyhow::Result<Vec<Figure>> {
    let mut figures = Vec::new();
    let mut draw = |name: String,
                    f: &dyn Fn(&DrawingArea<SVGBackend, Shift>) -> DrawResult|
     -> anyhow::Result<()> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            root.fill(&WHITE)
                .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            f(&root).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            root.present().map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        }
        figures.push(Figure { name, svg });
        Ok(())
    };
    for g in &a.gauges {
        if g.t.is_empty() {
            continue;
        }
        draw(format!("gauge_{}.svg", sanitize(&g.name)), &|root| {
            gauge_plot(root, g)
        })?;
    }
    if a.surface_snapshot.is_some() && a.eq17_fit.is_some() {
        draw("surface.svg".into(), &|root| surface_plot(root, a))?;
    }
    if a.theory.is_some() {
        draw("transfer.svg".into(), &|root| transfer_plot(root, a))?;
    }
    if !a.energy.is_empty() {
        draw("energy.svg".into(), &|root| energy_plot(root, a))?;
    }
    if let Some(d) = a.report.dam_break.as_ref().filter(|d| !d.front.is_empty()) {
        draw("dam_break.svg".into(), &|root| dam_break_plot(root, d))?;
    }
    Ok(figures)
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Runs of consecutive wet samples, so dry gaps show as gaps.
pub(crate) fn runs(t: &[f64], y: &[Option<f64>]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![];
    let mut cur = vec![];
    for (&ti, v) in t.iter().zip(y) {
        match v {
            Some(v) if v.is_finite() => cur.push((ti, *v)),
            _ => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

pub(crate) fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-9);
    (lo - pad, hi + pad)
}

fn gauge_plot(root: &DrawingArea<SVGBackend, Shift>, g: &crate::report::GaugeSeries) -> DrawResult {
    let (t0, t1) = (g.t[0], g.t[g.t.len() - 1].max(g.t[0] + 1e-9));
    let (y0, y1) = range(g.eta.iter().flatten().copied());
    let x_txt = g.x.map(|x| format!(" at x = {x} m")).unwrap_or_default();
    let mut chart = ChartBuilder::on(root)
        .caption(format!("gauge {}{x_txt}", g.name), (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("t / s")
        .y_desc("eta / m")
        .draw()?;
    if let Some(w) = g.window {
        shade(&mut chart, w, (y0, y1), "analysis window")?;
    }
    measured(&mut chart, &g.t, &g.eta, 1, "measured")?;
    if let (Some(f), Some((w0, w1))) = (&g.fit, g.window) {
        let n = 800;
        let pts = (0..=n).map(|i| {
            let t = w0 + (w1 - w0) * i as f64 / n as f64;
            let y = f.mean
                + f.harmonics
                    .iter()
                    .enumerate()
                    .map(|(k, h)| h.amplitude * ((k + 1) as f64 * f.sigma * t - h.phase).cos())
                    .sum::<f64>();
            (t, y)
        });
        chart
            .draw_series(LineSeries::new(pts, RED.stroke_width(2)))?
            .label(format!("fit: H = {:.5} m", 2.0 * f.harmonics[0].amplitude))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

/// A 2D chart of this module's figures: f64 on both axes.
pub(crate) type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2dF64>;
type Cartesian2dF64 =
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>;

/// The legend every figure draws: framed on white, where its series leave room.
pub(crate) fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, at: SeriesLabelPosition) -> DrawResult {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(at)
        .draw()?;
    Ok(())
}

/// Shade the stretch `(a, b)` of the horizontal axis over the whole height, labelled.
fn shade(chart: &mut Chart, (a, b): (f64, f64), (y0, y1): (f64, f64), label: &str) -> DrawResult {
    let band = RGBColor(255, 220, 120);
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(a, y0), (b, y1)],
            band.mix(0.35).filled(),
        )))?
        .label(label)
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], band.filled()));
    Ok(())
}

/// The measured series in blue, one line per run of wet samples, labelled once.
fn measured(
    chart: &mut Chart,
    xs: &[f64],
    ys: &[Option<f64>],
    width: u32,
    label: &str,
) -> DrawResult {
    for (i, r) in runs(xs, ys).into_iter().enumerate() {
        let line = chart.draw_series(LineSeries::new(r, BLUE.stroke_width(width)))?;
        if i == 0 {
            line.label(label)
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
        }
    }
    Ok(())
}

fn surface_plot(root: &DrawingArea<SVGBackend, Shift>, a: &Analysis) -> DrawResult {
    let s = a.surface_snapshot.as_ref().ok_or("no surface snapshot")?;
    let Eq17Fit {
        k,
        sigma,
        amplitude: amp,
        phase,
        mean,
    } = a.eq17_fit.ok_or("no Eq. 17 fit")?;
    let (x0, x1) = (s.x[0], s.x[s.x.len() - 1].max(s.x[0] + 1e-9));
    let (y0, y1) = range(
        s.eta
            .iter()
            .flatten()
            .copied()
            .chain([mean + amp, mean - amp]),
    );
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("surface at t = {:.3} s against Eq. (17)", s.t),
            (FONT, 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("x / m")
        .y_desc("eta / m")
        .draw()?;
    shade(
        &mut chart,
        (s.valid.0, s.valid.1.max(s.valid.0)),
        (y0, y1),
        "fitted stretch (developed, unreflected)",
    )?;
    measured(&mut chart, &s.x, &s.eta, 2, "SPH /surface")?;
    let n = 600;
    let pts = (0..=n).map(|i| {
        let x = x0 + (x1 - x0) * i as f64 / n as f64;
        (x, mean + amp * (k * x - sigma * s.t - phase).cos())
    });
    chart
        .draw_series(LineSeries::new(pts, RED.stroke_width(1)))?
        .label(format!("a cos(kx - wt), a = {amp:.5} m, k = {k:.4} /m"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
    Ok(())
}

fn transfer_plot(root: &DrawingArea<SVGBackend, Shift>, a: &Analysis) -> DrawResult {
    let th = a.theory.as_ref().ok_or("no theory")?;
    let kh_max = (th.kh * 1.6).max(3.0);
    let pts: Vec<(f64, f64)> = a
        .report
        .gauges
        .iter()
        .filter_map(|g| Some((th.kh, g.height_over_stroke?)))
        .collect();
    let y_max = pts
        .iter()
        .map(|p| p.1)
        .chain([theory::flap_height_over_stroke(kh_max)])
        .fold(0.0f64, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(root)
        .caption("flap transfer function H/S against kh (Eq. 15)", (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..kh_max, 0.0..y_max.max(0.1))?;
    chart.configure_mesh().x_desc("kh").y_desc("H/S").draw()?;
    let n = 300;
    let curve = (1..=n).map(|i| {
        let kh = kh_max * i as f64 / n as f64;
        (kh, theory::flap_height_over_stroke(kh))
    });
    chart
        .draw_series(LineSeries::new(curve, BLACK.stroke_width(2)))?
        .label("Eq. (15)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    let shallow = (0..=n)
        .map(|i| {
            let kh = kh_max * i as f64 / n as f64;
            (kh, theory::flap_height_over_stroke_shallow(kh))
        })
        .filter(|p| p.1 <= y_max);
    chart
        .draw_series(LineSeries::new(shallow, BLACK.mix(0.4).stroke_width(1)))?
        .label("Eq. (16), shallow water kh/2")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
    chart
        .draw_series(pts.iter().map(|&p| Circle::new(p, 5, RED.filled())))?
        .label("SPH gauges")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

fn energy_plot(root: &DrawingArea<SVGBackend, Shift>, a: &Analysis) -> DrawResult {
    let e = &a.energy;
    let t0 = e[0].t;
    let t1 = e[e.len() - 1].t.max(t0 + 1e-9);
    let total0 = e[0].total;
    type Get = fn(&wavetank::messages::Energy) -> f64;
    let terms: [(&str, Get, RGBColor); 6] = [
        ("kinetic", |x| x.kinetic, BLUE),
        ("potential", |x| x.potential, GREEN),
        ("internal", |x| x.internal, MAGENTA),
        ("wall", |x| x.wall, CYAN),
        ("total - total(0)", |x| x.total, BLACK),
        ("flap work", |x| x.flap_work, RED),
    ];
    let val = |i: usize, x: &wavetank::messages::Energy| {
        let v = (terms[i].1)(x);
        if i == 4 {
            v - total0
        } else {
            v
        }
    };
    let (y0, y1) = range((0..terms.len()).flat_map(|i| e.iter().map(move |x| val(i, x))));
    let mut chart = ChartBuilder::on(root)
        .caption("energy per m width", (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("t / s")
        .y_desc("J/m")
        .draw()?;
    for (i, (name, _, color)) in terms.iter().enumerate() {
        let c = *color;
        chart
            .draw_series(LineSeries::new(
                e.iter().map(|x| (x.t, val(i, x))),
                c.stroke_width(2),
            ))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

fn dam_break_plot(
    root: &DrawingArea<SVGBackend, Shift>,
    d: &crate::report::DamBreakOut,
) -> DrawResult {
    use crate::dam_break::{ritter, MARTIN_MOYCE};
    let t_max = d
        .front
        .iter()
        .map(|p| p.big_t)
        .chain([3.2])
        .fold(0.0f64, f64::max);
    let z_max = d
        .front
        .iter()
        .map(|p| p.z)
        .chain(MARTIN_MOYCE.iter().map(|p| p.1))
        .filter(|z| z.is_finite())
        .fold(0.0f64, f64::max)
        .max(4.0)
        * 1.08;
    let mut chart = ChartBuilder::on(root)
        .caption(
            "dam-break surge front: Z = x/a against T = t sqrt(2g/a)",
            (FONT, 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_max, 0.0..z_max)?;
    chart.configure_mesh().x_desc("T").y_desc("Z").draw()?;
    chart
        .draw_series(LineSeries::new(
            d.front.iter().map(|p| (p.big_t, p.z)),
            BLUE.stroke_width(2),
        ))?
        .label("SPH front (/particles)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart
        .draw_series(
            MARTIN_MOYCE
                .iter()
                .map(|&p| Circle::new(p, 5, RED.filled())),
        )?
        .label("Martin & Moyce (1952)")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    let t_ritter = ((z_max - 1.0) / 2.0).min(t_max);
    chart
        .draw_series(LineSeries::new(
            [(0.0, ritter(0.0)), (t_ritter, ritter(t_ritter))],
            BLACK.mix(0.5).stroke_width(1),
        ))?
        .label("Ritter, Z = 1 + 2T")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}
