//! How fast the wave height falls along the tank, from the gauges' fitted heights.

use crate::fit;

use super::gauges::{far_gauges, on_flat_bed};
use super::output::{DecayOut, GaugeOut};

/// Wave-height decay along the tank: least squares of ln H against x, as % lost per wavelength.
pub(super) fn analyse(
    gauges: &[GaugeOut],
    depth: Option<f64>,
    lambda: Option<f64>,
    x_reflect: Option<f64>,
) -> DecayOut {
    let mut out = DecayOut::default();
    let Some(lambda) = lambda else {
        out.reason =
            Some("no wavelength (measured or theory) to express the decay per wavelength".into());
        return out;
    };
    let pts: Vec<(f64, (f64, String))> = gauges
        .iter()
        .filter_map(|g| Some((g.x?, (g.height.filter(|h| *h > 0.0)?, g.name.clone()))))
        .filter(|p| on_flat_bed(p.0, x_reflect))
        .collect();
    let pts = far_gauges(pts, depth);
    let mut xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
    xs.dedup();
    if pts.len() < 2 || xs.iter().all(|x| (x - xs[0]).abs() < 1e-9) {
        out.reason = Some(format!(
            "needs heights at two or more gauge positions (has {})",
            pts.len()
        ));
        return out;
    }
    let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let ln: Vec<f64> = pts.iter().map(|p| p.1 .0.ln()).collect();
    match fit::line_fit(&x, &ln) {
        Some((a, slope)) => {
            out.pct_per_wavelength = Some(100.0 * (1.0 - (slope * lambda).exp()));
            out.pct_per_wavelength_stderr = slope_stderr(&x, &ln, (a, slope))
                .map(|se| 100.0 * lambda * (slope * lambda).exp() * se);
            out.gauges = pts.iter().map(|p| p.1 .1.clone()).collect();
        }
        None => out.reason = Some("the ln H fit is singular".into()),
    }
    out
}

/// The standard error of the fitted slope, √(Σ r² / (n − 2) / Σ (x − x̄)²), from the scatter of
/// the gauges about the line: it says how far a decay differs from another by chance of where
/// the gauges stand in the wave field (a reflected wave, bound harmonics), not only by physics.
/// None with fewer than three gauges.
fn slope_stderr(x: &[f64], y: &[f64], (a, b): (f64, f64)) -> Option<f64> {
    let n = x.len();
    if n < 3 {
        return None;
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let sxx: f64 = x.iter().map(|xi| (xi - mean).powi(2)).sum();
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(xi, yi)| (yi - a - b * xi).powi(2))
        .sum();
    (sxx > 0.0).then(|| (rss / (n - 2) as f64 / sxx).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slope_error_is_zero_on_a_line_and_grows_with_the_scatter() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let line: Vec<f64> = x.iter().map(|v| 1.0 - 0.1 * v).collect();
        assert!(slope_stderr(&x, &line, (1.0, -0.1)).unwrap() < 1e-15);
        // Residuals +e, −e, −e, +e: Σ r² = 4 e², n − 2 = 2, Σ (x − x̄)² = 5.
        let e = 0.01;
        let bent = [1.0 + e, 0.9 - e, 0.8 - e, 0.7 + e];
        let fit = fit::line_fit(&x, &bent).unwrap();
        let se = slope_stderr(&x, &bent, fit).unwrap();
        assert!(
            (se - (4.0 * e * e / 2.0 / 5.0f64).sqrt()).abs() < 1e-12,
            "{se}"
        );
        assert_eq!(slope_stderr(&x[..2], &line[..2], (1.0, -0.1)), None);
    }
}
