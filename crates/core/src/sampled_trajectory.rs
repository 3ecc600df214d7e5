//! Desired trajectories given as samples: waypoints, minimum-snap splines, hand-drawn paths, the
//! y_d column of a log — any trajectory a lab flies, not only sums of sinusoids.
//!
//! The CSV form ([`parse_csv`]): a header row with a `t` column (seconds) and one column per axis,
//! `x`, `y` and/or `z` (any subset, in any order; metres), then one row per sample, by the rules
//! of [`crate::csv`] (byte-order mark, quoted fields, CRLF and blank lines accepted):
//!
//! ```text
//! t,x,z
//! 0.00,0.000,0.000
//! 0.01,0.001,0.000
//! ```
//!
//! Time must strictly increase but need not be uniform; it is taken from the first row (a file
//! starting at t = 12.3 s starts the trajectory at 0). The trajectory is the linear interpolant of
//! the rows on [0, T), held at the last row over its last step, and zero from T on (so ‖y_d‖₂ is
//! finite, (A3)), where T = t_last − t_first plus the last step: a file of the samples y(kΔt),
//! k = 0 … n − 1, of a signal lasts nΔt, as [`crate::SumOfSinusoids::sample`] at Δt does. Every
//! consumer resamples it onto its own uniform grid kΔt by that interpolation
//! ([`SampledTrajectory::sample`]), so the flown, the logged and the certified y_d are the same
//! samples; its frequency content is read from those samples' spectrum (`soundness`), never
//! assumed.

use std::sync::Arc;

use crate::csv::{self, CsvError};
use crate::limits::MAX_SIGNAL_SECONDS;
use crate::text::{number, quote};
use crate::trajectory::{Onset, TrajectoryError, MAX_TRAJECTORY_AMPLITUDE};

/// The axis columns a trajectory CSV may have, besides `t`.
pub const AXIS_COLUMNS: [&str; 3] = ["x", "y", "z"];

/// One axis of a sampled desired trajectory (see the module documentation for its definition).
#[derive(Clone, Debug, PartialEq)]
pub struct SampledTrajectory {
    /// Where the samples came from, for reports (the file as the user named it).
    pub source: String,
    /// The axis column the values were read from (`x`, `y` or `z`).
    pub axis: String,
    /// Sample times, s, from 0, strictly increasing (shared by the axes of one file).
    times: Arc<[f64]>,
    /// y_d at `times`, m.
    values: Vec<f64>,
    /// T, s: the last time plus the last step.
    duration_s: f64,
    /// The start from rest applied on top of the samples ([`Onset::NONE`] as read).
    pub onset: Onset,
}

/// Why a trajectory CSV was refused: where (1-based line and column of the text) and what would
/// fix it. The front end prefixes the file's name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("line {line}, column {column}: {message}")]
pub struct CsvTrajectoryError {
    pub line: usize,
    pub column: usize,
    pub message: String,
}

fn refuse<T>(line: usize, column: usize, message: String) -> Result<T, CsvTrajectoryError> {
    Err(CsvTrajectoryError {
        line,
        column,
        message,
    })
}

/// Reads a trajectory CSV (module documentation): one [`SampledTrajectory`] per axis column, in
/// the header's order, named `source`. Refused, with the line and column: no header, no `t`, a
/// column other than `t`, `x`, `y`, `z`, a column twice, no axis column, a row with another
/// number of fields, a value that is not a finite number or beyond ±[`MAX_TRAJECTORY_AMPLITUDE`],
/// time not increasing, fewer than two rows, more than [`crate::limits::MAX_SIGNAL_SAMPLES`] rows
/// (checked before each row is stored), or a duration beyond [`MAX_SIGNAL_SECONDS`].
pub fn parse_csv(source: &str, text: &str) -> Result<Vec<SampledTrajectory>, CsvTrajectoryError> {
    const FORM: &str = "a header `t,x` (time in s, then one column per axis x, y, z in m)";
    let (header_line, header) = csv::header(text).or_else(|e| match e {
        CsvError::DuplicateColumn {
            line,
            field,
            column,
        } => refuse(
            line,
            field,
            format!(
                "column `{}` appears twice in the header: give each axis one column",
                quote(&column)
            ),
        ),
        _ => refuse(
            1,
            1,
            format!("the file is empty: write {FORM} and a row per sample"),
        ),
    })?;
    if !header.iter().any(|h| h == "t") {
        return refuse(
            header_line,
            1,
            format!(
                "no `t` column (header: {}): write {FORM}",
                quote(&header.join(","))
            ),
        );
    }
    let mut axes = Vec::new();
    for (i, name) in header.iter().enumerate() {
        if name == "t" {
            continue;
        }
        if !AXIS_COLUMNS.contains(&name.as_str()) {
            return refuse(
                header_line,
                i + 1,
                format!(
                    "column `{}` is not `t`, `x`, `y` or `z`: name the time `t` and each axis x, y or z, nothing else",
                    quote(name)
                ),
            );
        }
        axes.push(name.as_str());
    }
    if axes.is_empty() {
        return refuse(
            header_line,
            header.len() + 1,
            "no axis column: add `x`, `y` or `z` (m) beside `t`".into(),
        );
    }
    let mut names = vec!["t"];
    names.extend(&axes);
    let read = csv::read_columns(text, &names).or_else(|e| match e {
        CsvError::FieldCount {
            line,
            expected,
            found,
        } => refuse(
            line,
            1,
            format!("{found} fields where the header has {expected}: give every row one value per column"),
        ),
        CsvError::NotANumber {
            line,
            field,
            column,
            value,
        } => refuse(
            line,
            field,
            format!(
                "`{}` in column `{}` is not a finite number: write a decimal number (no NaN, inf or empty field)",
                quote(&value),
                quote(&column)
            ),
        ),
        CsvError::TooManyRows { line, limit } => refuse(
            line,
            1,
            format!("more than {limit} rows (the limit of one signal): resample the file at a longer step"),
        ),
        CsvError::NotMonotonic {
            line,
            field,
            time,
            previous,
        } => refuse(
            line,
            field,
            format!(
                "time {} s does not increase (previous row {} s): sort the rows by `t`, one row per time",
                number(time),
                number(previous)
            ),
        ),
        other => refuse(header_line, 1, other.to_string()),
    })?;
    let time = &read.columns[0];
    if time.len() < 2 {
        let line = read.lines.first().copied().unwrap_or(header_line + 1);
        return refuse(
            line,
            1,
            format!(
                "{} data row(s): give at least two (the trajectory's duration and steps are read from them)",
                time.len()
            ),
        );
    }
    for (values, &field) in read.columns[1..].iter().zip(&read.fields[1..]) {
        if let Some(k) = values
            .iter()
            .position(|v| v.abs() > MAX_TRAJECTORY_AMPLITUDE)
        {
            return refuse(
                read.lines[k],
                field,
                format!(
                    "{} m is beyond ±{MAX_TRAJECTORY_AMPLITUDE:e} m: give positions in metres",
                    number(values[k])
                ),
            );
        }
    }
    let n = time.len();
    let first = time[0];
    let last_step = time[n - 1] - time[n - 2];
    let duration_s = time[n - 1] - first + last_step;
    if !(duration_s.is_finite() && duration_s <= MAX_SIGNAL_SECONDS) {
        return refuse(
            read.lines[n - 1],
            read.fields[0],
            format!(
                "the trajectory lasts {} s from its first row, beyond {MAX_SIGNAL_SECONDS} s: split it",
                number(duration_s)
            ),
        );
    }
    let times: Arc<[f64]> = time.iter().map(|t| t - first).collect();
    Ok(axes
        .iter()
        .zip(read.columns.into_iter().skip(1))
        .map(|(axis, values)| SampledTrajectory {
            source: source.to_string(),
            axis: axis.to_string(),
            times: times.clone(),
            values,
            duration_s,
            onset: Onset::NONE,
        })
        .collect())
}

impl SampledTrajectory {
    /// A trajectory of `values` (m) at `times` (s, strictly increasing from 0, at least two, as
    /// long as `values`), or `None` when they are not.
    pub fn new(source: &str, axis: &str, times: Vec<f64>, values: Vec<f64>) -> Option<Self> {
        let n = times.len();
        let increasing = times.windows(2).all(|w| w[1] > w[0]);
        let finite = times.iter().chain(&values).all(|v| v.is_finite());
        if n < 2 || values.len() != n || times[0] != 0.0 || !increasing || !finite {
            return None;
        }
        let duration_s = 2.0 * times[n - 1] - times[n - 2];
        Some(Self {
            source: source.to_string(),
            axis: axis.to_string(),
            times: times.into(),
            values,
            duration_s,
            onset: Onset::NONE,
        })
    }

    /// The same trajectory started with `onset`.
    pub fn with_onset(self, onset: Onset) -> Self {
        Self { onset, ..self }
    }

    /// T in seconds.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The sample times, s, from 0.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The samples as read, m (before the onset).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The interpolant at `t` given the index `k` of the last time ≤ t.
    fn interpolate(&self, k: usize, t: f64) -> f64 {
        match (self.times.get(k), self.times.get(k + 1)) {
            (Some(&t0), Some(&t1)) => {
                let u = (t - t0) / (t1 - t0);
                self.values[k] + u * (self.values[k + 1] - self.values[k])
            }
            _ => self.values[self.values.len() - 1],
        }
    }

    /// y_d(t) (m): the linear interpolant of the samples times the onset, zero outside [0, T).
    pub fn value(&self, t: f64) -> f64 {
        if !(0.0..self.duration_s).contains(&t) {
            return 0.0;
        }
        let k = self.times.partition_point(|&s| s <= t).saturating_sub(1);
        self.onset.weight(t) * self.interpolate(k, t)
    }

    /// The number of samples [`SampledTrajectory::sample`] gives at `sample_period` (⌈T/Δt⌉), or
    /// why that sampling is refused before any allocation: Δt ≥ MIN_SAMPLE_PERIOD_S and below T,
    /// at most MAX_SIGNAL_SAMPLES samples.
    pub fn sample_count(&self, sample_period: f64) -> Result<usize, TrajectoryError> {
        crate::trajectory::uniform_sample_count(self.duration_s, sample_period)
    }

    /// y_d(kΔt) for k = 0 … ⌈T/Δt⌉ − 1: the samples resampled onto the uniform grid by linear
    /// interpolation, in one pass (see [`SampledTrajectory::sample_count`] for the limits).
    pub fn sample(&self, sample_period: f64) -> Result<Vec<f64>, TrajectoryError> {
        let count = self.sample_count(sample_period)?;
        let mut k = 0;
        Ok((0..count)
            .map(|i| {
                let t = i as f64 * sample_period;
                while k + 1 < self.times.len() && self.times[k + 1] <= t {
                    k += 1;
                }
                self.onset.weight(t) * self.interpolate(k, t)
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::soundness::{self, AxisEstimate, AxisEvidence, CertifiedVerdict, Evidence};
    use crate::trajectory::{SumOfSinusoids, Trajectory};
    use crate::Verdict;
    use shareguard_lti::two_norm;

    /// The CSV of `y` sampled every `step` s on [0, T) (k = 0 … ⌈T/step⌉ − 1), times and values
    /// written to shortest round-trip precision.
    fn csv_of(y: &SumOfSinusoids, step: f64) -> String {
        let mut text = String::from("t,x\n");
        for (k, v) in y.sample(step).unwrap().iter().enumerate() {
            text.push_str(&format!("{},{v}\n", k as f64 * step));
        }
        text
    }

    fn read(text: &str) -> Trajectory {
        Trajectory::Sampled(parse_csv("y.csv", text).unwrap().remove(0))
    }

    /// The certificate of `samples` for a pair with Ê* = U(ω) = `e_hat` on `band` and baseline
    /// error `baseline`, by the rules every front end uses.
    fn certify(samples: &[f64], dt: f64, band: (f64, f64), e_hat: f64) -> CertifiedVerdict {
        let desired_norm = two_norm(samples, dt);
        let spectrum = soundness::signal_spectrum("x", samples, dt, band, |_| e_hat, None).unwrap();
        soundness::certify(&Evidence {
            axes: vec![AxisEvidence {
                axis: "x".into(),
                desired_norm,
                has_content: desired_norm > 0.0,
                estimate: Some(AxisEstimate {
                    e_hat,
                    omega_star_rad_s: 0.5 * (band.0 + band.1),
                    converged: true,
                    read_low_rad_s: Vec::new(),
                    transient_gross_rad_s: Vec::new(),
                }),
                band,
                module: None,
                spectrum: Some(spectrum),
            }],
            baseline_error: Some(1.0),
        })
        .unwrap()
    }

    #[test]
    fn a_csv_of_an_expression_on_the_same_grid_is_the_expression() {
        // Written every 10 ms, read back every 10 ms: the rows' times are the grid's to an ulp, so
        // the samples agree to |ẏ|·ulp(t) ≈ 1e-15 m; ‖y_d‖₂, the spectrum and the bound to 1e-12.
        let y = SumOfSinusoids::parse("0.25*sin(1.087*t) + 0.1*cos(0.5*t + 0.3)", 20.0)
            .unwrap()
            .with_onset(Onset::FROM_HOVER);
        let sampled = read(&csv_of(&y, 0.01));
        assert!((sampled.duration_s() - 20.0).abs() < 1e-12);
        assert_eq!(sampled.name(), "y.csv");
        let expression = Trajectory::from(y);
        let (a, b) = (
            expression.sample(0.01).unwrap(),
            sampled.sample(0.01).unwrap(),
        );
        assert_eq!(a.len(), b.len());
        let worst = a
            .iter()
            .zip(&b)
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-14, "{worst}");
        let band = (0.1, 5.0);
        let (ca, cb) = (certify(&a, 0.01, band, 0.3), certify(&b, 0.01, band, 0.3));
        assert!((ca.bound - cb.bound).abs() < 1e-12 * ca.bound);
        assert!((ca.paper_bound - cb.paper_bound).abs() < 1e-12 * ca.paper_bound);
        assert_eq!(ca.verdict, cb.verdict);
        assert_eq!(ca.kind, cb.kind);
    }

    #[test]
    fn a_coarse_csv_of_an_expression_resampled_finer_agrees_to_the_interpolation_error() {
        // Rows every h = 20 ms, resampled every 1 ms: linear interpolation errs by at most
        // h²/8·max|ÿ| per sample, max|ÿ| ≤ Σ aω² (the ramp adds at most a few times that; the
        // check uses 4×), so ‖y_lin − y‖₂ ≤ √T·h²/8·4Σaω² = δ. ‖·‖₂, √(energy outside W) and the
        // in-band bound (a seminorm scaled by sup U) are Lipschitz in y: each moves by ≤ δ (×U).
        let expression = "0.3*sin(0.8*t) + 0.1*sin(2.2*t)";
        let y = SumOfSinusoids::parse(expression, 30.0)
            .unwrap()
            .with_onset(Onset::FROM_HOVER);
        let (h, dt, duration): (f64, f64, f64) = (0.02, 0.001, 30.0);
        let acceleration = 4.0 * (0.3 * 0.8f64.powi(2) + 0.1 * 2.2f64.powi(2));
        let delta = duration.sqrt() * h * h / 8.0 * acceleration;
        let sampled = read(&csv_of(&y, h));
        let (a, b) = (y.sample(dt).unwrap(), sampled.sample(dt).unwrap());
        assert_eq!(a.len(), b.len());
        let difference: Vec<f64> = a.iter().zip(&b).map(|(u, v)| u - v).collect();
        assert!(
            two_norm(&difference, dt) <= delta,
            "{}",
            two_norm(&difference, dt)
        );
        let (na, nb) = (two_norm(&a, dt), two_norm(&b, dt));
        assert!((na - nb).abs() <= delta, "‖y_d‖₂ {na} vs {nb}");
        let band = (0.1, 1.5);
        let (sa, sb) = (
            soundness::signal_spectrum("x", &a, dt, band, |_| 0.3, None).unwrap(),
            soundness::signal_spectrum("x", &b, dt, band, |_| 0.3, None).unwrap(),
        );
        let outside = |s: &soundness::SignalSpectrum| (s.energy_outside * s.norm * s.norm).sqrt();
        // Both see the 2.2 rad/s term outside W: about (0.1/0.3)²/(1 + (0.1/0.3)²) = 10 %.
        assert!(sa.energy_outside > 0.05 && sb.energy_outside > 0.05);
        // The upper fractions are computed per spectral cell: 1 % of the energy in slack.
        let slack = 0.01 * na;
        assert!((outside(&sa) - outside(&sb)).abs() <= delta + slack);
        assert!((sa.in_band_bound - sb.in_band_bound).abs() <= 0.3 * (delta + slack));
        // Energy outside W: neither is certified, exactly as for the expression.
        let (ca, cb) = (certify(&a, dt, band, 0.3), certify(&b, dt, band, 0.3));
        assert_eq!(ca.verdict, Verdict::NotCertified);
        assert_eq!(cb.verdict, Verdict::NotCertified);
        assert!((ca.paper_bound - cb.paper_bound).abs() <= 0.3 * delta);
    }

    #[test]
    fn non_uniform_rows_are_interpolated_onto_the_grid() {
        let text = "t,z,x\n10,0,1\n10.5,1,1\n12,4,1\n";
        let axes = parse_csv("w.csv", text).unwrap();
        assert_eq!(axes.len(), 2);
        let z = &axes[0];
        assert_eq!((z.axis.as_str(), z.duration_s()), ("z", 3.5));
        assert_eq!(z.times(), &[0.0, 0.5, 2.0]);
        assert_eq!(
            z.sample(0.25).unwrap(),
            vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0]
        );
        assert_eq!(z.value(1.25), 2.5);
        assert_eq!(z.value(3.5), 0.0);
        assert_eq!(z.value(-0.1), 0.0);
        assert!(Trajectory::Sampled(axes[1].clone()).has_content());
        let flat = SampledTrajectory::new("f", "x", vec![0.0, 1.0], vec![0.0, 0.0]).unwrap();
        assert!(!Trajectory::Sampled(flat).has_content());
    }

    fn error_of(text: &str) -> CsvTrajectoryError {
        parse_csv("bad.csv", text).unwrap_err()
    }

    #[test]
    fn bad_files_name_the_line_and_column_and_the_fix() {
        let at = |text: &str, line: usize, column: usize, words: &str| {
            let e = error_of(text);
            assert_eq!((e.line, e.column), (line, column), "{e}");
            assert!(e.to_string().contains(words), "{e}");
        };
        at("", 1, 1, "empty");
        at("x,y\n0,1\n", 1, 1, "no `t` column");
        at("t\n0\n1\n", 1, 2, "no axis column");
        at("t,x,speed\n0,1,2\n", 1, 3, "not `t`, `x`, `y` or `z`");
        at("t,x,x\n", 1, 3, "twice");
        at("t,x\n0,0\n1,nan\n", 3, 2, "not a finite number");
        at("t,x\n0,0\n1,\n", 3, 2, "not a finite number");
        at("t,x\n0,0\n\n2,1\n1,1\n", 5, 1, "sort the rows");
        at("t,x\n0,0\n", 2, 1, "at least two");
        at("t,x\n0,0\n1,0,3\n", 3, 1, "one value per column");
        at("t,x\n0,0\n1,2e7\n", 3, 2, "metres");
        at("t,x\n0,0\n4000,1\n", 3, 1, "beyond 3600 s");
        // A byte-order mark, quoted header fields and CRLF line ends are read as plain CSV.
        let axes = parse_csv("ok.csv", "\u{feff}\"t\",\"x\"\r\n0,0\r\n1,2\r\n").unwrap();
        assert_eq!(axes[0].values(), &[0.0, 2.0]);
    }

    #[test]
    fn sampling_is_bounded_before_allocation() {
        let y = &parse_csv("a.csv", "t,x\n0,0\n1000,1\n2000,1\n").unwrap()[0];
        assert!(matches!(
            y.sample_count(1e-3),
            Err(TrajectoryError::Samples { .. })
        ));
        assert!(y.sample(f64::NAN).is_err());
        assert_eq!(y.sample_count(1.0), Ok(3000));
    }

    proptest::proptest! {
        /// Whatever the text, a CSV is read into finite samples of increasing time or refused
        /// with a line and column inside the text, never a panic.
        #[test]
        fn any_text_reads_or_refuses_with_a_place(text in "[tx,yz0-9.e\\-\n\r\" ]{0,80}") {
            match parse_csv("f.csv", &text) {
                Ok(axes) => {
                    for y in axes {
                        proptest::prop_assert!(y.times().windows(2).all(|w| w[1] > w[0]));
                        if let Ok(samples) = y.sample(0.01) {
                            proptest::prop_assert!(samples.iter().all(|v| v.is_finite()));
                        }
                    }
                }
                Err(e) => {
                    proptest::prop_assert!(e.line >= 1 && e.column >= 1);
                    // A missing row is placed on the line after the last.
                    proptest::prop_assert!(e.line <= text.lines().count() + 1);
                }
            }
        }
    }
}
