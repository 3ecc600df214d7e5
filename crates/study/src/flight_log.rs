//! Flight logs in: a CSV with a header row and columns for the time (s), the reference flown and the
//! measured output (the axis' unit), at any steady rate. The log is checked against the plan it
//! claims to be, resampled onto the plan's grid (linear interpolation) and fitted.

use shareguard::experiment::{fit_response, ExperimentPlan, FrequencyResponseSample};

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

/// The largest relative error of the logged reference's fitted sinusoid against the planned one
/// (amplitude and phase together, |r̂/r − 1|) for the log to count as that plan.
pub const MAX_REFERENCE_ERROR: f64 = 0.02;
/// The largest harmonic content (2ω, 3ω relative to the fundamental) of the output accepted as a
/// linear response.
pub const MAX_HARMONIC_RATIO: f64 = 0.05;
/// Time stamps may deviate from a steady rate by this fraction of the median step.
const MAX_STEP_JITTER: f64 = 0.5;

/// Why a log was rejected; `line` is the 1-based line of the CSV file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LogError {
    #[error("the log is empty: give a header row with columns {0}")]
    Empty(String),
    #[error(
        "column `{missing}` is missing (header has: {header}); name it with the column options"
    )]
    MissingColumn { missing: String, header: String },
    #[error("line {line}: expected {expected} fields, found {found}")]
    FieldCount {
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("line {line}, column `{column}`: `{value}` is not a finite number")]
    NotANumber {
        line: usize,
        column: String,
        value: String,
    },
    #[error("line {line}: time {time} s does not increase (previous {previous} s)")]
    NotMonotonic {
        line: usize,
        time: f64,
        previous: f64,
    },
    #[error("line {line}: the time step {step} s is far from the log's median step {median} s (a gap or a stall in logging)")]
    Gap { line: usize, step: f64, median: f64 },
    #[error("the log lasts {got:.3} s but the plan needs {needed:.3} s (settle {settle:.3} s plus {periods} periods); fly the whole plan")]
    TooShort {
        got: f64,
        needed: f64,
        settle: f64,
        periods: f64,
    },
    #[error("the logged reference is not the planned {amplitude} sin({omega} t): its fitted sinusoid is off by {error:.1} % (was the plan flown from t = 0?)")]
    WrongReference {
        omega: f64,
        amplitude: f64,
        error: f64,
    },
    #[error("the output is not a sinusoid at {omega} rad/s: harmonic content {ratio:.1} % (clipped or nonlinear; fly a smaller amplitude)")]
    Nonlinear { omega: f64, ratio: f64 },
    #[error("fitting the response: {0}")]
    Fit(String),
}

/// A parsed log: time, reference and output samples in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightLog {
    pub time_s: Vec<f64>,
    pub reference: Vec<f64>,
    pub output: Vec<f64>,
}

/// Reads the columns `names` (the first one the time, s) of a CSV with a header row: every value a
/// finite number, time increasing at a steady rate. Blank lines are ignored; lines are 1-based.
pub fn read_columns(text: &str, names: &[&str]) -> Result<Vec<Vec<f64>>, LogError> {
    let quoted = || {
        names
            .iter()
            .map(|w| format!("`{w}`"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let (_, header) = lines.next().ok_or_else(|| LogError::Empty(quoted()))?;
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    let index: Vec<usize> = names
        .iter()
        .map(|name| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| LogError::MissingColumn {
                    missing: name.to_string(),
                    header: header.join(", "),
                })
        })
        .collect::<Result<_, _>>()?;
    let mut columns = vec![Vec::new(); names.len()];
    let mut line_numbers = Vec::new();
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != header.len() {
            return Err(LogError::FieldCount {
                line,
                expected: header.len(),
                found: fields.len(),
            });
        }
        for ((column, &i), name) in columns.iter_mut().zip(&index).zip(names) {
            let value = fields[i]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| LogError::NotANumber {
                    line,
                    column: name.to_string(),
                    value: fields[i].into(),
                })?;
            column.push(value);
        }
        let time = &columns[0];
        if time.len() >= 2 && time[time.len() - 1] <= time[time.len() - 2] {
            return Err(LogError::NotMonotonic {
                line,
                time: time[time.len() - 1],
                previous: time[time.len() - 2],
            });
        }
        line_numbers.push(line);
    }
    if columns[0].len() < 2 {
        return Err(LogError::Empty(quoted()));
    }
    let steps: Vec<f64> = columns[0].windows(2).map(|w| w[1] - w[0]).collect();
    let median = median_step(&columns[0]);
    if let Some(k) = steps
        .iter()
        .position(|s| (s - median).abs() > MAX_STEP_JITTER * median)
    {
        return Err(LogError::Gap {
            line: line_numbers[k + 1],
            step: steps[k],
            median,
        });
    }
    Ok(columns)
}

fn median_step(time: &[f64]) -> f64 {
    let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2]
}

/// ‖y_a − y_d‖₂ and ‖y_d‖₂ per axis from a log of a robot flying y_d (a baseline log gives
/// ‖e_{t,b}‖₂ as the root sum of squares of the errors): columns `t` and, per axis,
/// `AXIS_d` (desired) and `AXIS_a` (measured), as `shareguard fly` and `shareguard transfer`
/// write them; sums of squares times the median time step. Returns (errors, desired norms).
pub fn tracking_errors(text: &str, axes: &[String]) -> Result<(Vec<f64>, Vec<f64>), LogError> {
    let mut names = vec!["t".to_string()];
    for axis in axes {
        names.push(format!("{axis}_d"));
        names.push(format!("{axis}_a"));
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let columns = read_columns(text, &refs)?;
    let dt = median_step(&columns[0]);
    let norm = |v: &mut dyn Iterator<Item = f64>| (v.map(|x| x * x).sum::<f64>() * dt).sqrt();
    Ok(columns[1..]
        .chunks(2)
        .map(|pair| {
            (
                norm(&mut pair[0].iter().zip(&pair[1]).map(|(d, a)| a - d)),
                norm(&mut pair[0].iter().copied()),
            )
        })
        .unzip())
}

impl FlightLog {
    /// Reads a CSV (comma-separated, header row first, blank lines ignored).
    pub fn parse(text: &str, columns: &Columns) -> Result<Self, LogError> {
        let mut read =
            read_columns(text, &[&columns.time, &columns.reference, &columns.output])?.into_iter();
        Ok(Self {
            time_s: read.next().expect("three columns"),
            reference: read.next().expect("three columns"),
            output: read.next().expect("three columns"),
        })
    }

    /// `samples` linear interpolations at t = k·Δt from the log's start, k = 0, 1, …
    fn resample(&self, values: &[f64], dt: f64, samples: usize) -> Vec<f64> {
        let t0 = self.time_s[0];
        let mut j = 0;
        (0..samples)
            .map(|k| {
                let t = t0 + k as f64 * dt;
                // t in [t_j, t_{j+1}), so that a log on the plan's own grid is read back exactly.
                while j + 2 < self.time_s.len() && self.time_s[j + 1] <= t {
                    j += 1;
                }
                let (ta, tb) = (self.time_s[j], self.time_s[j + 1]);
                let s = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
                values[j] + s * (values[j + 1] - values[j])
            })
            .collect()
    }

    /// Checks the log against `plan` (long enough, the planned reference, a linear response) and
    /// fits the response on the plan's grid.
    pub fn fit(&self, plan: &ExperimentPlan) -> Result<FrequencyResponseSample, LogError> {
        let needed = plan.duration_s();
        let got = self.time_s[self.time_s.len() - 1] - self.time_s[0];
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
        let reference = self.resample(&self.reference, dt, count);
        let fitted = fit_response(plan, &reference).map_err(|e| LogError::Fit(e.to_string()))?;
        let error = (fitted.response() - 1.0).norm();
        if error > MAX_REFERENCE_ERROR {
            return Err(LogError::WrongReference {
                omega: plan.omega_rad_s,
                amplitude: plan.amplitude,
                error: 100.0 * error,
            });
        }
        let output = self.resample(&self.output, dt, count);
        let sample = fit_response(plan, &output).map_err(|e| LogError::Fit(e.to_string()))?;
        if sample.harmonic_ratio > MAX_HARMONIC_RATIO {
            return Err(LogError::Nonlinear {
                omega: plan.omega_rad_s,
                ratio: 100.0 * sample.harmonic_ratio,
            });
        }
        Ok(sample)
    }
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
        let sample = FlightLog::parse(&text, &Columns::default())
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
}
