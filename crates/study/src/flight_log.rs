//! Flight logs in: a CSV with a header row and columns for the time (s), the reference flown and the
//! measured output (the axis' unit), at any steady rate. The log is checked against the plan it
//! claims to be, resampled onto the plan's grid (linear interpolation) and fitted.

use shareguard::experiment::{fit_response, ExperimentPlan, FrequencyResponseSample};

use serde::{Deserialize, Serialize};

use crate::alignment::{align, Alignment, Planned};
use crate::text::{number, quote, shorten_numbers};

/// Which CSV columns hold the time, the reference and the output (header names).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Columns {
    pub time: String,
    pub reference: String,
    pub output: String,
}

impl Default for Columns {
    fn default() -> Self {
        Self {
            time: "t".into(),
            reference: "reference".into(),
            output: "output".into(),
        }
    }
}

impl Columns {
    /// The time, reference and output are three different columns.
    pub fn check(&self) -> Result<(), LogError> {
        let roles = [
            ("time", &self.time),
            ("reference", &self.reference),
            ("output", &self.output),
        ];
        for (i, (first, a)) in roles.iter().enumerate() {
            for (second, b) in &roles[i + 1..] {
                if a == b {
                    return Err(LogError::SameColumn {
                        column: a.to_string(),
                        first,
                        second,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The largest relative error of the logged reference's fitted sinusoid against the planned one
/// (amplitude and phase together, |r̂/r − 1|) for the log to count as that plan.
pub const MAX_REFERENCE_ERROR: f64 = 0.02;
/// The largest harmonic content (2ω, 3ω relative to the fundamental) of the output accepted as a
/// linear response.
pub const MAX_HARMONIC_RATIO: f64 = 0.05;
/// Time stamps may deviate from a steady rate by this fraction of the median step.
const MAX_STEP_JITTER: f64 = 0.5;
/// A gap of at most this many missing samples (a dropped radio packet or two) is bridged by the
/// linear interpolation onto the plan's grid, counted and reported.
pub const MAX_FILLED_SAMPLES: usize = 5;
/// … and of at most this many seconds missing.
pub const MAX_FILLED_SECONDS: f64 = 0.05;

/// The unit of a log's time column.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeUnit {
    #[default]
    S,
    Ms,
    Us,
    Ns,
}

impl TimeUnit {
    /// Seconds per unit.
    pub fn seconds(self) -> f64 {
        match self {
            Self::S => 1.0,
            Self::Ms => 1e-3,
            Self::Us => 1e-6,
            Self::Ns => 1e-9,
        }
    }
}

impl std::str::FromStr for TimeUnit {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "s" => Ok(Self::S),
            "ms" => Ok(Self::Ms),
            "us" => Ok(Self::Us),
            "ns" => Ok(Self::Ns),
            other => Err(format!(
                "time unit `{}`: give s, ms, us or ns",
                quote(other)
            )),
        }
    }
}

/// How a log's rows are read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReadOptions {
    pub time_unit: TimeUnit,
    /// Bridge gaps of up to [`MAX_FILLED_SAMPLES`] samples and [`MAX_FILLED_SECONDS`] s.
    pub bridge_gaps: bool,
}

/// What reading a log repaired: the gaps bridged and the samples they miss.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Repairs {
    pub gaps_filled: usize,
    pub samples_filled: usize,
}

/// How an accepted log was read and aligned, as `study ingest` reports and stores it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogReport {
    /// The log time (s, from its first row) at which the plan's t = 0 was flown.
    pub offset_s: f64,
    /// Log seconds per plan second.
    pub rate: f64,
    pub gaps_filled: usize,
    pub samples_filled: usize,
    /// The seconds the log spans: the robot's time in the air for it.
    pub seconds_logged: f64,
}

impl LogReport {
    pub(crate) fn new(alignment: Alignment, repairs: Repairs, time: &[f64]) -> Self {
        Self {
            offset_s: alignment.offset_s,
            rate: alignment.rate,
            gaps_filled: repairs.gaps_filled,
            samples_filled: repairs.samples_filled,
            seconds_logged: time.last().copied().unwrap_or(0.0)
                - time.first().copied().unwrap_or(0.0),
        }
    }
}

/// Why a log was rejected; `line` is the 1-based line of the CSV file. Inputs are quoted cut to
/// [`crate::text::MAX_QUOTED_CHARS`] characters, numbers with a few significant digits.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LogError {
    #[error("the log is empty: give a header row with columns {0}")]
    Empty(String),
    #[error(
        "column `{}` is missing (header has: {}); name it with the column options",
        quote(.missing),
        quote(.header)
    )]
    MissingColumn { missing: String, header: String },
    #[error("line {line}: column `{}` appears twice in the header; give every column its own name", quote(.column))]
    DuplicateColumn { line: usize, column: String },
    #[error("`{}` is named as both the {first} and the {second} column: each needs its own (--{first}-column, --{second}-column)", quote(.column))]
    SameColumn {
        column: String,
        first: &'static str,
        second: &'static str,
    },
    #[error("line {line}: expected {expected} fields, found {found}")]
    FieldCount {
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("line {line}, column `{}`: `{}` is not a finite number", quote(.column), quote(.value))]
    NotANumber {
        line: usize,
        column: String,
        value: String,
    },
    #[error("line {line}: the log has more than {limit} rows (the limit of one signal); log at a lower rate")]
    TooManyRows { line: usize, limit: usize },
    #[error("line {line}: time {} s does not increase (previous {} s)", number(*.time), number(*.previous))]
    NotMonotonic {
        line: usize,
        time: f64,
        previous: f64,
    },
    #[error("line {line}: the time step {} s is far from the log's median step {} s (a gap or a stall in logging; at most {MAX_FILLED_SAMPLES} missing samples and {} s are bridged): fly again", number(*.step), number(*.median), number(MAX_FILLED_SECONDS))]
    Gap { line: usize, step: f64, median: f64 },
    #[error("line {line}: the time step {} s is shorter than half the log's median step {} s (a stall or a duplicated row)", number(*.step), number(*.median))]
    Stall { line: usize, step: f64, median: f64 },
    #[error("the logged reference matches the plan flown from {} s to {} s of the log, which spans 0 to {} s: log the whole plan, from before its reference starts until it ends", number(*.start), number(*.end), number(*.span))]
    NotCovered { start: f64, end: f64, span: f64 },
    #[error("the time column looks like {unit}, not seconds: pass --time-unit {unit}")]
    TimeUnit { unit: &'static str },

    #[error("the log lasts {} s but the plan needs {} s (settle {} s plus {} periods); fly the whole plan", number(*.got), number(*.needed), number(*.settle), number(*.periods))]
    TooShort {
        got: f64,
        needed: f64,
        settle: f64,
        periods: f64,
    },
    #[error("the log lasts {} s but the flight needs {} s (settle {} s plus a window of {} s); fly the whole plan", number(*.got), number(*.needed), number(*.settle), number(*.window))]
    FlightTooShort {
        got: f64,
        needed: f64,
        settle: f64,
        window: f64,
    },
    #[error("the logged reference is not the planned {} sin({} t): its fitted sinusoid is off by {} % (was the plan flown from t = 0?)", number(*.amplitude), number(*.omega), number(*.error))]
    WrongReference {
        omega: f64,
        amplitude: f64,
        error: f64,
    },
    #[error("the output is not a sinusoid at {} rad/s: harmonic content {} % (clipped or nonlinear; fly a smaller amplitude)", number(*.omega), number(*.ratio))]
    Nonlinear { omega: f64, ratio: f64 },
    #[error("the output does not respond at {} rad/s (no sinusoid in it: constant or zero); check the output column", number(*.omega))]
    NoResponse { omega: f64 },
    #[error("column `{}`: its values are too large for a finite ‖·‖₂ (not a position log in the axis' unit?)", quote(.column))]
    Overflow { column: String },
    #[error("fitting the response: {0}")]
    Fit(String),
}

impl LogError {
    /// True when the flight itself is at fault and should be flown again (cut short, a long gap,
    /// the reference not flown as planned, a response that is not linear), false when the
    /// command or the file named is (columns, units, a file that is not a log).
    pub fn is_flight_fault(&self) -> bool {
        matches!(
            self,
            Self::Gap { .. }
                | Self::Stall { .. }
                | Self::TooShort { .. }
                | Self::FlightTooShort { .. }
                | Self::NotCovered { .. }
                | Self::WrongReference { .. }
                | Self::Nonlinear { .. }
                | Self::Fit(_)
        )
    }
}

/// A parsed log: time (s from its first row), reference and output samples in file order, and the
/// gaps its reading bridged.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightLog {
    pub time_s: Vec<f64>,
    pub reference: Vec<f64>,
    pub output: Vec<f64>,
    pub repairs: Repairs,
}

/// Reads the columns `names` (the first one the time, s) of a CSV with a header row: every value a
/// finite number, time increasing at a steady rate, at most
/// [`shareguard::limits::MAX_SIGNAL_SAMPLES`] rows. A leading byte-order mark, blank lines,
/// quotes around fields and CRLF line ends are ignored; lines are 1-based. The header names every
/// column once. The reading is [`shareguard::csv::read_columns`]'s; the steady rate is a log's
/// own rule.
pub fn read_columns(text: &str, names: &[&str]) -> Result<Vec<Vec<f64>>, LogError> {
    read_log(text, names, ReadOptions::default()).map(|(columns, _)| columns)
}

/// [`read_columns`] with `options`: the time column in `options.time_unit`, rebased to its first
/// row (absolute time stamps become seconds from the log's start), and short gaps bridged.
pub fn read_log(
    text: &str,
    names: &[&str],
    options: ReadOptions,
) -> Result<(Vec<Vec<f64>>, Repairs), LogError> {
    use shareguard::csv::CsvError;
    let quoted = || {
        names
            .iter()
            .map(|w| format!("`{}`", quote(w)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let read = shareguard::csv::read_columns(text, names).map_err(|e| match e {
        CsvError::Empty => LogError::Empty(quoted()),
        CsvError::MissingColumn { missing, header } => LogError::MissingColumn { missing, header },
        CsvError::DuplicateColumn { line, column, .. } => {
            LogError::DuplicateColumn { line, column }
        }
        CsvError::FieldCount {
            line,
            expected,
            found,
        } => LogError::FieldCount {
            line,
            expected,
            found,
        },
        CsvError::NotANumber {
            line,
            column,
            value,
            ..
        } => LogError::NotANumber {
            line,
            column,
            value,
        },
        CsvError::TooManyRows { line, limit } => LogError::TooManyRows { line, limit },
        CsvError::NotMonotonic {
            line,
            time,
            previous,
            ..
        } => LogError::NotMonotonic {
            line,
            time,
            previous,
        },
    })?;
    let (mut columns, line_numbers) = (read.columns, read.lines);
    if columns[0].len() < 2 {
        return Err(LogError::Empty(quoted()));
    }
    let first = columns[0][0];
    let scale = options.time_unit.seconds();
    for t in &mut columns[0] {
        *t = (*t - first) * scale;
    }
    let repairs = check_steps(&columns[0], &line_numbers, options.bridge_gaps)?;
    Ok((columns, repairs))
}

/// Every time step within [`MAX_STEP_JITTER`] of the median, or (with `bridge`) a gap of at
/// most [`MAX_FILLED_SAMPLES`] missing samples and [`MAX_FILLED_SECONDS`] s.
fn check_steps(time: &[f64], lines: &[usize], bridge: bool) -> Result<Repairs, LogError> {
    let median = median_step(time);
    let mut repairs = Repairs::default();
    for (k, w) in time.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - median).abs() <= MAX_STEP_JITTER * median {
            continue;
        }
        let line = lines[k + 1];
        if step < median {
            return Err(LogError::Stall { line, step, median });
        }
        let missing = (step / median).round() as usize - 1;
        if bridge && missing <= MAX_FILLED_SAMPLES && step - median <= MAX_FILLED_SECONDS + 1e-9 {
            repairs.gaps_filled += 1;
            repairs.samples_filled += missing;
            continue;
        }
        return Err(LogError::Gap { line, step, median });
    }
    Ok(repairs)
}

/// The median time step of a log (s); 0 for fewer than two rows.
pub(crate) fn median_step(time: &[f64]) -> f64 {
    let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
    if steps.is_empty() {
        return 0.0;
    }
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2]
}

/// A log of a robot flying y_d, as `shareguard fly` and `shareguard transfer` write it: columns
/// `t` and, per axis, `AXIS_d` (desired) and `AXIS_a` (measured).
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingLog {
    /// The `t` column, s.
    pub time: Vec<f64>,
    /// Per axis, the `AXIS_d` column: the y_d the robot flew (checked against the trajectory by
    /// `shareguard::soundness::check_logged_trajectory`).
    pub desired: Vec<Vec<f64>>,
    /// Per axis, ‖y_a − y_d‖₂ (a baseline log gives ‖e_{t,b}‖₂ as their root sum of squares).
    pub errors: Vec<f64>,
    /// Per axis, ‖y_d‖₂.
    pub desired_norms: Vec<f64>,
    /// Per axis, the `AXIS_a` column: the output the robot flew.
    pub outputs: Vec<Vec<f64>>,
}

/// Reads a [`TrackingLog`] for `axes` ([`TrackingLog::new`] on its columns).
pub fn tracking_log(text: &str, axes: &[String]) -> Result<TrackingLog, LogError> {
    let mut names = vec!["t".to_string()];
    for axis in axes {
        names.push(format!("{axis}_d"));
        names.push(format!("{axis}_a"));
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut columns = read_columns(text, &refs)?.into_iter();
    let time = columns.next().unwrap_or_default();
    let (mut desired, mut outputs) = (Vec::new(), Vec::new());
    while let (Some(d), Some(a)) = (columns.next(), columns.next()) {
        desired.push(d);
        outputs.push(a);
    }
    TrackingLog::new(axes, time, desired, outputs)
}

impl TrackingLog {
    /// The log of `axes` flown at `time` (s): per axis y_d (`desired`) and y_a (`outputs`), each
    /// with one sample per time. Norms are sums of squares times the median time step, scaled
    /// by the largest |value| so that only a norm beyond f64 overflows (refused, naming the
    /// column as `AXIS_a` for an error, `AXIS_d` for y_d).
    pub fn new(
        axes: &[String],
        time: Vec<f64>,
        desired: Vec<Vec<f64>>,
        outputs: Vec<Vec<f64>>,
    ) -> Result<Self, LogError> {
        let dt = median_step(&time);
        let norm = |values: &[f64]| {
            let largest = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if largest == 0.0 {
                return 0.0;
            }
            largest * (values.iter().map(|v| (v / largest).powi(2)).sum::<f64>() * dt).sqrt()
        };
        let mut errors = Vec::with_capacity(axes.len());
        let mut desired_norms = Vec::with_capacity(axes.len());
        for ((axis, d), a) in axes.iter().zip(&desired).zip(&outputs) {
            let error: Vec<f64> = d.iter().zip(a).map(|(d, a)| a - d).collect();
            for (values, suffix, out) in [
                (error.as_slice(), "a", &mut errors),
                (d.as_slice(), "d", &mut desired_norms),
            ] {
                let value = norm(values);
                if !value.is_finite() {
                    return Err(LogError::Overflow {
                        column: format!("{axis}_{suffix}"),
                    });
                }
                out.push(value);
            }
        }
        Ok(Self {
            time,
            desired,
            errors,
            desired_norms,
            outputs,
        })
    }
}

/// ‖y_a − y_d‖₂ and ‖y_d‖₂ per axis from a log of a robot flying y_d ([`tracking_log`]'s
/// norms). Returns (errors, desired norms).
pub fn tracking_errors(text: &str, axes: &[String]) -> Result<(Vec<f64>, Vec<f64>), LogError> {
    tracking_log(text, axes).map(|log| (log.errors, log.desired_norms))
}

impl FlightLog {
    /// Reads a CSV (comma-separated, header row first, blank lines ignored, time in seconds, no
    /// gaps); the three columns must be three different ones.
    pub fn parse(text: &str, columns: &Columns) -> Result<Self, LogError> {
        Self::parse_with(text, columns, ReadOptions::default())
    }

    /// [`FlightLog::parse`] with `options` (time unit, gaps bridged).
    pub fn parse_with(
        text: &str,
        columns: &Columns,
        options: ReadOptions,
    ) -> Result<Self, LogError> {
        columns.check()?;
        let (read, repairs) = read_log(
            text,
            &[&columns.time, &columns.reference, &columns.output],
            options,
        )?;
        let Ok([time_s, reference, output]) = <[Vec<f64>; 3]>::try_from(read) else {
            unreachable!("read_log returns one column per name")
        };
        Ok(Self {
            time_s,
            reference,
            output,
            repairs,
        })
    }

    /// Checks the log against `plan` (long enough, the planned reference, a linear response),
    /// aligns it to the plan from its reference ([`crate::alignment`]) and fits the response on
    /// the plan's grid against the reference as flown: Ĝ = Ŷ/R̂ at ω.
    pub fn fit(
        &self,
        plan: &ExperimentPlan,
    ) -> Result<(FrequencyResponseSample, LogReport), LogError> {
        let n = self.time_s.len();
        if n < 2 || self.reference.len() != n || self.output.len() != n {
            return Err(LogError::Empty(
                "time, reference and output, of equal lengths".into(),
            ));
        }
        let needed = plan.duration_s();
        let got = self.time_s[n - 1] - self.time_s[0];
        // The plan's last sample is at (count − 1)·Δt.
        if got + 0.5 * plan.sample_period_s < needed - plan.sample_period_s {
            return Err(LogError::TooShort {
                got,
                needed,
                settle: plan.settle_s,
                periods: plan.periods,
            });
        }
        let count = plan.sample_count();
        let dt = plan.sample_period_s;
        let value = |_: usize, u: f64| plan.reference_at(u);
        let planned = Planned {
            axes: 1,
            count,
            sample_period_s: dt,
            settle_s: plan.settle_s,
            value: &value,
        };
        let alignment = align(&self.time_s, &[&self.reference], &planned)?;
        let reference = alignment.resample(&self.time_s, &self.reference, dt, count);
        let fitted = fit_response(plan, &reference)
            .map_err(|e| LogError::Fit(shorten_numbers(&e.to_string())))?;
        let flown = fitted.response();
        let error = (flown - 1.0).norm();
        if error.is_nan() || error > MAX_REFERENCE_ERROR {
            return Err(LogError::WrongReference {
                omega: plan.omega_rad_s,
                amplitude: plan.amplitude,
                error: 100.0 * error,
            });
        }
        let output = alignment.resample(&self.time_s, &self.output, dt, count);
        let mut sample = fit_response(plan, &output)
            .map_err(|e| LogError::Fit(shorten_numbers(&e.to_string())))?;
        // A fundamental at the rounding level of the output's values is no response at all.
        let [re, im] = sample.response;
        let scale = output.iter().fold(0.0f64, |m, y| m.max(y.abs()));
        let fundamental = re.hypot(im) * plan.amplitude;
        if !(sample.harmonic_ratio.is_finite() && fundamental > 1e-9 * scale) {
            return Err(LogError::NoResponse {
                omega: plan.omega_rad_s,
            });
        }
        if sample.harmonic_ratio > MAX_HARMONIC_RATIO {
            return Err(LogError::Nonlinear {
                omega: plan.omega_rad_s,
                ratio: 100.0 * sample.harmonic_ratio,
            });
        }
        against_flown(&mut sample, flown);
        Ok((
            sample,
            LogReport::new(alignment, self.repairs, &self.time_s),
        ))
    }
}

/// A sample measured against the planned reference, re-expressed against the reference as
/// flown (`flown` = R̂/R at its ω): Ĝ/`flown`, its standard error scaled alike.
pub(crate) fn against_flown(
    sample: &mut FrequencyResponseSample,
    flown: shareguard_lti::Complex64,
) {
    *sample = sample.rescaled(flown);
}

#[cfg(test)]
mod tests {
    use super::*;
    use shareguard::experiment::DurationPolicy;

    fn plan() -> ExperimentPlan {
        DurationPolicy::default().plan(2.0, 0.25)
    }

    /// A log of `plan` flown on G = gain·e^{−jφ} (steady state from t = 0), at `dt`.
    fn log(plan: &ExperimentPlan, dt: f64, gain: f64, phase: f64, clip: f64) -> String {
        let mut text = String::from("t,reference,output,extra\n");
        let n = (plan.duration_s() / dt).ceil() as usize + 1;
        for k in 0..n {
            let t = k as f64 * dt;
            let r = plan.amplitude * (plan.omega_rad_s * t).sin();
            let y =
                (gain * plan.amplitude * (plan.omega_rad_s * t - phase).sin()).clamp(-clip, clip);
            text.push_str(&format!("{t},{r},{y},0\n"));
        }
        text
    }

    #[test]
    fn fits_a_log_at_another_rate() {
        let p = plan();
        let text = log(&p, 0.004, 0.8, 0.3, f64::INFINITY);
        let (sample, _) = FlightLog::parse(&text, &Columns::default())
            .unwrap()
            .fit(&p)
            .unwrap();
        let [re, im] = sample.response;
        assert!(
            (re - 0.8 * 0.3f64.cos()).abs() < 1e-3 && (im + 0.8 * 0.3f64.sin()).abs() < 1e-3,
            "{sample:?}"
        );
    }

    #[test]
    fn bad_logs_name_what_is_wrong() {
        let p = plan();
        let good = log(&p, 0.01, 0.8, 0.3, f64::INFINITY);
        let columns = Columns::default();
        let parse = |text: &str| FlightLog::parse(text, &columns);
        assert!(matches!(parse(""), Err(LogError::Empty(_))));
        let renamed = good.replacen("output", "y", 1);
        assert!(matches!(
            parse(&renamed),
            Err(LogError::MissingColumn { .. })
        ));
        let mut lines: Vec<&str> = good.lines().collect();
        lines[5] = "0.04,0.1,NaN,0";
        match parse(&lines.join("\n")) {
            Err(LogError::NotANumber {
                line: 6, column, ..
            }) => assert_eq!(column, "output"),
            other => panic!("{other:?}"),
        }
        let mut lines: Vec<&str> = good.lines().collect();
        lines.swap(3, 4);
        assert!(matches!(
            parse(&lines.join("\n")),
            Err(LogError::NotMonotonic { line: 5, .. })
        ));
        let mut lines: Vec<&str> = good.lines().collect();
        lines.remove(10);
        lines.remove(10);
        assert!(matches!(
            parse(&lines.join("\n")),
            Err(LogError::Gap { line: 11, .. })
        ));
        let short: Vec<&str> = good.lines().take(200).collect();
        assert!(matches!(
            parse(&short.join("\n")).unwrap().fit(&p),
            Err(LogError::TooShort { .. })
        ));
        let other = DurationPolicy::default().plan(2.5, 0.25);
        assert!(matches!(
            parse(&good).unwrap().fit(&other),
            Err(LogError::WrongReference { .. })
        ));
        let clipped = log(&p, 0.01, 0.8, 0.3, 0.1);
        assert!(matches!(
            parse(&clipped).unwrap().fit(&p),
            Err(LogError::Nonlinear { .. })
        ));
    }

    #[test]
    fn headers_columns_and_responses_are_checked() {
        let p = plan();
        let good = log(&p, 0.01, 0.8, 0.3, f64::INFINITY);
        let columns = Columns::default();
        let quoted = good.replacen(
            "t,reference,output,extra",
            "\u{feff}\"t\", \"reference\",\"output\",extra",
            1,
        );
        assert_eq!(
            FlightLog::parse(&quoted, &columns).unwrap(),
            FlightLog::parse(&good, &columns).unwrap()
        );
        let twice = good.replacen("extra", "output", 1);
        assert!(matches!(
            FlightLog::parse(&twice, &columns),
            Err(LogError::DuplicateColumn { line: 1, .. })
        ));
        let same = Columns {
            output: "reference".into(),
            ..Columns::default()
        };
        assert!(matches!(
            FlightLog::parse(&good, &same),
            Err(LogError::SameColumn { .. })
        ));
        for constant in [0.0, 0.5] {
            let mut flat = FlightLog::parse(&good, &columns).unwrap();
            flat.output.iter_mut().for_each(|y| *y = constant);
            let error = flat.fit(&p).unwrap_err();
            assert!(matches!(error, LogError::NoResponse { .. }), "{error}");
            assert!(!error.to_string().contains("inf"), "{error}");
        }
        let huge = format!("{}x", "9".repeat(10_000));
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        lines[3] = format!("0.02,0,{huge},0");
        let error = FlightLog::parse(&lines.join("\n"), &columns).unwrap_err();
        assert!(error.to_string().len() < 200, "{error}");
        let overflow = "t,x_d,x_a\n0,1.7e308,-1.7e308\n0.01,1.7e308,-1.7e308\n0.02,0,0\n";
        assert!(matches!(
            tracking_errors(overflow, &["x".to_string()]),
            Err(LogError::Overflow { .. })
        ));
        let two = "t,x_d,x_a,y_d,y_a\n0,1,1.5,0,0\n0.5,2,2,3,3\n1,0,0,0,0.5\n";
        let log = tracking_log(two, &["x".to_string(), "y".to_string()]).unwrap();
        assert_eq!(log.time, [0.0, 0.5, 1.0]);
        assert_eq!(log.desired, [vec![1.0, 2.0, 0.0], vec![0.0, 3.0, 0.0]]);
        assert_eq!(log.errors, [0.5 * 0.5f64.sqrt(), 0.5 * 0.5f64.sqrt()]);
    }
}
