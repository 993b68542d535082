//! Signal estimators for gauge records (DESIGN.md §5): least-squares harmonic fits at a known
//! frequency, zero up-crossing statistics, and the spectral peak.
//!
//! Every function takes the samples as they are (uneven spacing allowed; gaps where a gauge
//! was dry are simply absent) and returns `None` where the estimate cannot be made, so the
//! caller can say why instead of printing a number.

use std::f64::consts::PI;

/// Solve the dense system `a x = b` by Gaussian elimination with partial pivoting.
/// `None` when the matrix is singular to working precision.
pub fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let scale = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return None;
    }
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-13 * scale {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            if f != 0.0 {
                let (top, rest) = a.split_at_mut(row);
                for (r, p) in rest[0][col..].iter_mut().zip(&top[col][col..]) {
                    *r -= f * p;
                }
                b[row] -= f * b[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Linear least squares `y ≈ Σ c_j f_j(x)` through the normal equations.
pub fn least_squares<F>(
    n_basis: usize,
    samples: impl Iterator<Item = (f64, f64)>,
    basis: F,
) -> Option<Vec<f64>>
where
    F: Fn(f64, &mut [f64]),
{
    let mut ata = vec![vec![0.0; n_basis]; n_basis];
    let mut atb = vec![0.0; n_basis];
    let mut row = vec![0.0; n_basis];
    let mut count = 0usize;
    for (x, y) in samples {
        basis(x, &mut row);
        for i in 0..n_basis {
            atb[i] += row[i] * y;
            for j in 0..n_basis {
                ata[i][j] += row[i] * row[j];
            }
        }
        count += 1;
    }
    if count < n_basis {
        return None;
    }
    solve(ata, atb)
}

/// One harmonic of a fit: η contribution `amplitude · cos(nσt − phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    pub amplitude: f64,
    /// rad, in (−π, π].
    pub phase: f64,
    /// Coefficients of cos(nσt) and sin(nσt).
    pub c: f64,
    pub s: f64,
}

/// Least-squares fit `η ≈ m + Σ_n (c_n cos nσt + s_n sin nσt)` at a known frequency σ.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicFit {
    pub sigma: f64,
    pub mean: f64,
    /// harmonics[0] is the first harmonic (n = 1).
    pub harmonics: Vec<Harmonic>,
    /// RMS of the residual.
    pub residual_rms: f64,
    pub samples: usize,
}

/// Fit the mean and the first `n_harmonics` harmonics of σ to `(t, η)` by least squares.
/// Fitting several harmonics together keeps the second harmonic of a weakly nonlinear wave
/// from leaking into the first-harmonic amplitude that defines `height` (DESIGN.md §5).
pub fn fit_harmonics(t: &[f64], y: &[f64], sigma: f64, n_harmonics: usize) -> Option<HarmonicFit> {
    let nb = 1 + 2 * n_harmonics;
    if t.len() < 2 * nb || sigma.is_nan() || sigma <= 0.0 {
        return None;
    }
    let basis = |x: f64, row: &mut [f64]| {
        row[0] = 1.0;
        for n in 1..=n_harmonics {
            let (s, c) = (n as f64 * sigma * x).sin_cos();
            row[2 * n - 1] = c;
            row[2 * n] = s;
        }
    };
    let coef = least_squares(nb, t.iter().copied().zip(y.iter().copied()), basis)?;
    let mut row = vec![0.0; nb];
    let mut ss = 0.0;
    for (&ti, &yi) in t.iter().zip(y) {
        basis(ti, &mut row);
        let model: f64 = row.iter().zip(&coef).map(|(a, b)| a * b).sum();
        ss += (yi - model).powi(2);
    }
    let harmonics = (1..=n_harmonics)
        .map(|n| {
            let (c, s) = (coef[2 * n - 1], coef[2 * n]);
            Harmonic {
                amplitude: c.hypot(s),
                phase: s.atan2(c),
                c,
                s,
            }
        })
        .collect();
    Some(HarmonicFit {
        sigma,
        mean: coef[0],
        harmonics,
        residual_rms: (ss / t.len() as f64).sqrt(),
        samples: t.len(),
    })
}

/// Zero up-crossing statistics of a record about a level.
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroCrossings {
    /// Up-crossing times, s.
    pub times: Vec<f64>,
    /// Mean up-crossing period, s.
    pub period: f64,
    /// Standard deviation of the individual periods, s.
    pub period_spread: f64,
    /// Mean crest-to-trough height of the individual waves, m.
    pub height: f64,
    pub waves: usize,
}

/// Zero up-crossing analysis about `level` (the fitted mean).
///
/// Noise near the level would make spurious crossings, so a crossing only counts once the
/// record has gone below `level − band` before and above `level + band` after it (a hysteresis
/// band of 20 % of the record's RMS deviation). Each crossing time is then refined by a straight-line
/// fit over the samples within 8 % of a period of it, where a sinusoid is close to straight;
/// this averages the noise instead of trusting the two samples that bracket the crossing.
pub fn zero_crossings(t: &[f64], y: &[f64], level: f64) -> Option<ZeroCrossings> {
    if t.len() < 8 {
        return None;
    }
    let d: Vec<f64> = y.iter().map(|v| v - level).collect();
    let rms = (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt();
    if rms.is_nan() || rms <= 0.0 {
        return None;
    }
    let band = 0.2 * rms;
    // Raw crossings with hysteresis.
    let mut raw = Vec::new();
    let mut low = false;
    let mut candidate: Option<f64> = None;
    for i in 0..d.len() {
        if d[i] < -band {
            low = true;
            candidate = None;
        } else if low {
            if i > 0 && d[i - 1] < 0.0 && d[i] >= 0.0 {
                let f = -d[i - 1] / (d[i] - d[i - 1]);
                candidate = Some(t[i - 1] + f * (t[i] - t[i - 1]));
            }
            if d[i] > band {
                if let Some(c) = candidate.take() {
                    raw.push(c);
                }
                low = false;
            }
        }
    }
    if raw.len() < 2 {
        return None;
    }
    let rough = (raw[raw.len() - 1] - raw[0]) / (raw.len() - 1) as f64;
    let half = 0.08 * rough;
    let times: Vec<f64> = raw
        .iter()
        .map(|&tc| {
            let lo = t.partition_point(|&v| v < tc - half);
            let hi = t.partition_point(|&v| v <= tc + half);
            if hi - lo < 4 {
                return tc;
            }
            let n = (hi - lo) as f64;
            let (mut st, mut sy, mut stt, mut sty) = (0.0, 0.0, 0.0, 0.0);
            for i in lo..hi {
                let x = t[i] - tc;
                st += x;
                sy += d[i];
                stt += x * x;
                sty += x * d[i];
            }
            let den = n * stt - st * st;
            if den <= 0.0 {
                return tc;
            }
            let slope = (n * sty - st * sy) / den;
            let icpt = (sy - slope * st) / n;
            if slope <= 0.0 {
                return tc;
            }
            let r = tc - icpt / slope;
            if (r - tc).abs() < half {
                r
            } else {
                tc
            }
        })
        .collect();
    let periods: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let n = periods.len() as f64;
    let period = (times[times.len() - 1] - times[0]) / n;
    let period_spread = (periods.iter().map(|p| (p - period).powi(2)).sum::<f64>() / n).sqrt();
    let mut heights = Vec::new();
    for w in times.windows(2) {
        let lo = t.partition_point(|&v| v < w[0]);
        let hi = t.partition_point(|&v| v < w[1]);
        if hi > lo {
            let (mn, mx) = d[lo..hi]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            heights.push(mx - mn);
        }
    }
    let height = heights.iter().sum::<f64>() / heights.len().max(1) as f64;
    Some(ZeroCrossings {
        waves: periods.len(),
        times,
        period,
        period_spread,
        height,
    })
}

/// Periodogram power |Σ (η − mean) e^{−iωt}|² at angular frequency ω.
fn power(t: &[f64], d: &[f64], omega: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (&ti, &di) in t.iter().zip(d) {
        let (s, c) = (omega * ti).sin_cos();
        re += di * c;
        im -= di * s;
    }
    re * re + im * im
}

/// Frequency (Hz) of the highest periodogram peak, searched on a grid eight times finer than
/// the record's resolution 1/duration up to the Nyquist frequency of the mean spacing (at most
/// 20 000 grid points), then refined by golden-section search around the best grid point.
/// Frequencies below 1.5/duration are skipped: they hold the record's trend, not waves.
pub fn spectral_peak(t: &[f64], y: &[f64]) -> Option<f64> {
    if t.len() < 8 {
        return None;
    }
    let dur = t[t.len() - 1] - t[0];
    if dur.is_nan() || dur <= 0.0 {
        return None;
    }
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let d: Vec<f64> = y.iter().map(|v| v - mean).collect();
    let nyq = 0.5 * (t.len() - 1) as f64 / dur;
    let df = 1.0 / (8.0 * dur);
    let f_lo = 1.5 / dur;
    if f_lo >= nyq {
        return None;
    }
    let n = (((nyq - f_lo) / df) as usize).clamp(1, 20_000);
    let step = (nyq - f_lo) / n as f64;
    let mut best = (f_lo, -1.0);
    for i in 0..=n {
        let f = f_lo + i as f64 * step;
        let p = power(t, &d, 2.0 * PI * f);
        if p > best.1 {
            best = (f, p);
        }
    }
    if best.1 <= 0.0 {
        return None;
    }
    // Golden-section refinement of the peak on [f − step, f + step].
    let lo = (best.0 - step).max(f_lo * 0.5);
    Some(golden_section_max(
        |f| power(t, &d, 2.0 * PI * f),
        lo,
        best.0 + step,
        60,
    ))
}

/// The maximum of a function that is unimodal on `[a, b]`, by golden-section search: each of
/// the `iterations` steps keeps the part of the bracket holding the larger of two interior
/// values and evaluates `f` once more, shrinking the bracket by the golden ratio. Returns the
/// midpoint of the last bracket. The caller brackets the peak (say from a grid search).
pub fn golden_section_max(f: impl Fn(f64) -> f64, a: f64, b: f64, iterations: usize) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let mut c = b - g * (b - a);
    let mut e = a + g * (b - a);
    let (mut fc, mut fe) = (f(c), f(e));
    for _ in 0..iterations {
        if fc > fe {
            b = e;
            e = c;
            fe = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = e;
            fc = fe;
            e = a + g * (b - a);
            fe = f(e);
        }
    }
    0.5 * (a + b)
}

/// The minimum of a function that is unimodal on `[a, b]`: [`golden_section_max`] of −f.
pub fn golden_section_min(f: impl Fn(f64) -> f64, a: f64, b: f64, iterations: usize) -> f64 {
    golden_section_max(|x| -f(x), a, b, iterations)
}

/// Least-squares straight line `y ≈ a + b x`: (a, b).
pub fn line_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let c = least_squares(2, x.iter().copied().zip(y.iter().copied()), |xi, r| {
        r[0] = 1.0;
        r[1] = xi;
    })?;
    Some((c[0], c[1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave(n: usize, dt: f64, a: f64, t_per: f64, ph: f64) -> (Vec<f64>, Vec<f64>) {
        let s = 2.0 * PI / t_per;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let y = t
            .iter()
            .map(|&x| 0.003 + a * (s * x - ph).cos() + 0.1 * a * (2.0 * s * x).cos())
            .collect();
        (t, y)
    }

    #[test]
    fn harmonic_fit_recovers_amplitude_phase_and_mean() {
        let (t, y) = wave(1000, 0.01, 0.02, 1.3, 0.7);
        let f = fit_harmonics(&t, &y, 2.0 * PI / 1.3, 2).unwrap();
        assert!((f.harmonics[0].amplitude - 0.02).abs() < 1e-12);
        assert!((f.harmonics[0].phase - 0.7).abs() < 1e-10);
        assert!((f.harmonics[1].amplitude - 0.002).abs() < 1e-12);
        assert!((f.mean - 0.003).abs() < 1e-12);
        assert!(f.residual_rms < 1e-12);
    }

    #[test]
    fn zero_crossing_period_and_height_of_a_sinusoid() {
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.005).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&x| 0.05 * (2.0 * PI * x / 0.8).sin())
            .collect();
        let z = zero_crossings(&t, &y, 0.0).unwrap();
        assert!((z.period - 0.8).abs() < 1e-6, "{}", z.period);
        assert!(z.period_spread < 1e-6);
        assert!((z.height - 0.1).abs() < 2e-4, "{}", z.height);
        assert_eq!(z.waves, 11);
    }

    #[test]
    fn spectral_peak_finds_the_frequency() {
        let (t, y) = wave(1500, 0.01, 0.02, 1.1, 0.3);
        let f = spectral_peak(&t, &y).unwrap();
        assert!((f * 1.1 - 1.0).abs() < 2e-3, "{}", 1.0 / f);
    }

    #[test]
    fn golden_section_finds_the_extremum_inside_the_bracket() {
        let x = golden_section_max(|x| -(x - 0.3).powi(2), 0.0, 1.0, 60);
        assert!((x - 0.3).abs() < 1e-7, "max at {x}");
        let x = golden_section_min(|x| (x - 2.0).powi(2) + 5.0, 1.5, 2.8, 60);
        assert!((x - 2.0).abs() < 1e-7, "min at {x}");
        // A monotone function: the search runs to the end of the bracket that is best.
        let x = golden_section_max(|x| x, 0.0, 1.0, 60);
        assert!((x - 1.0).abs() < 1e-9, "max at {x}");
    }

    #[test]
    fn solve_rejects_singular_and_solves_regular() {
        assert!(solve(vec![vec![1.0, 2.0], vec![2.0, 4.0]], vec![1.0, 2.0]).is_none());
        let x = solve(vec![vec![0.0, 2.0], vec![3.0, 1.0]], vec![4.0, 5.0]).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-14 && (x[1] - 2.0).abs() < 1e-14);
    }
}
