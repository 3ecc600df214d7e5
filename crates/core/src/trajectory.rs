//! Desired trajectories: finite sums of sinusoids on [0, T], written as people write them,
//! `0.25*sin(1.087*t) + 0.1*cos(0.5*t + 0.3)` (amplitudes in metres, ω in rad/s, phases in rad).

use serde::Serialize;

use crate::limits::{
    LimitError, MAX_FREQUENCY_RAD_S, MAX_SIGNAL_SAMPLES, MAX_SIGNAL_SECONDS,
    MAX_TRAJECTORY_EVALUATIONS, MAX_TRAJECTORY_TERMS, MIN_SAMPLE_PERIOD_S,
};
use crate::settings::number;

/// The largest |aᵢ| of a term (m for a position): beyond it no robot flies, and sums of up to
/// [`MAX_TRAJECTORY_TERMS`] such terms, their squares and their simulated responses stay finite.
pub const MAX_TRAJECTORY_AMPLITUDE: f64 = 1e6;

/// The largest |φᵢ| of a term, rad (beyond it sin(ωt + φ) has lost its digits).
pub const MAX_TRAJECTORY_PHASE: f64 = 1e6;

/// a·sin(ω t + φ); a cosine is stored with φ + π/2, a constant with ω = 0, φ = π/2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SinusoidTerm {
    pub amplitude: f64,
    pub omega_rad_s: f64,
    pub phase_rad: f64,
}

impl SinusoidTerm {
    pub fn value(&self, t: f64) -> f64 {
        self.amplitude * (self.omega_rad_s * t + self.phase_rad).sin()
    }
}

/// A start from rest: y_d(t) is multiplied by w(t) = s((t − t_hold)/T_ramp), where
/// s(u) = 10u³ − 15u⁴ + 6u⁵ on [0, 1] (0 before, 1 after): w, w′ and w″ are continuous, so a
/// trajectory that starts moving (a sine's velocity, a cosine's offset) leaves hover with
/// continuous position, velocity and acceleration, and every system starts from zero initial
/// conditions, as Theorem 1 assumes ((A3): y_d non-zero on a finite horizon only).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Onset {
    /// Seconds at rest before the ramp, s.
    pub hold_s: f64,
    /// Seconds of the ramp, s; 0 (with no hold) is no onset at all.
    pub ramp_s: f64,
}

impl Onset {
    /// y_d as written, from t = 0.
    pub const NONE: Onset = Onset {
        hold_s: 0.0,
        ramp_s: 0.0,
    };

    /// The flights' default: 1 s in hover (longer than the inverse modules' 0.5 s preview, so
    /// that the reference they anticipate with starts inside the flight), then a 6 s ramp. A
    /// T-second ramp spreads each sinusoid over about ±2π/T rad/s, and a slow robot's inverse
    /// amplifies the upper side: measured on the Parrots' modules, paper-5, with T = 3 s the
    /// reference peaked at 4.2 m/s² during the ramp (2.6 m/s² with T = 6 s), and reduced
    /// modules went beyond the AR.Drone's 5.6 m/s² envelope.
    pub const FROM_HOVER: Onset = Onset {
        hold_s: 1.0,
        ramp_s: 6.0,
    };

    /// An onset of `hold_s` then `ramp_s` seconds, or an error naming the bad value.
    pub fn new(hold_s: f64, ramp_s: f64) -> Result<Self, TrajectoryError> {
        for value in [hold_s, ramp_s] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(TrajectoryError::Onset(value));
            }
        }
        Ok(Self { hold_s, ramp_s })
    }

    /// w(t) ∈ [0, 1].
    pub fn weight(&self, t: f64) -> f64 {
        if t < self.hold_s {
            return 0.0;
        }
        if self.ramp_s <= 0.0 {
            return 1.0;
        }
        let u = ((t - self.hold_s) / self.ramp_s).min(1.0);
        u * u * u * (10.0 + u * (6.0 * u - 15.0))
    }

    /// Seconds before y_d is as written.
    pub fn seconds(&self) -> f64 {
        self.hold_s + self.ramp_s
    }
}

/// y_d(t) = w(t) Σ aᵢ sin(ωᵢ t + φᵢ) for t ∈ [0, T], zero afterwards (so ‖y_d‖₂ is finite, (A3));
/// w is the [`Onset`] (1 without one).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SumOfSinusoids {
    pub terms: Vec<SinusoidTerm>,
    /// T in seconds.
    pub duration_s: f64,
    /// The expression it was parsed from, for reports.
    pub expression: String,
    pub onset: Onset,
}

/// A trajectory that could not be read or sampled; `position` is the 1-based character column.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    #[error("column {position}: {message} (expected terms like `0.25*sin(1.087*t)` or `0.1*cos(2*t + 0.3)` joined by + or -)")]
    Syntax { position: usize, message: String },
    #[error("column {position}: {what} {} is out of range: give |{what}| ≤ {limit:e}", number(*.value))]
    OutOfRange {
        position: usize,
        what: &'static str,
        value: f64,
        limit: f64,
    },
    #[error("more than {MAX_TRAJECTORY_TERMS} terms (the limit of one expression): split the trajectory or drop small terms")]
    TooManyTerms,
    #[error("duration {} s is invalid: give a finite duration in (0, {MAX_SIGNAL_SECONDS}] s", number(*.0))]
    Duration(f64),
    #[error(
        "sample period {} s is invalid: give a finite period of at least {MIN_SAMPLE_PERIOD_S:e} s, shorter than the duration", number(*.0)
    )]
    SamplePeriod(f64),
    #[error("{samples:.3e} samples ({} s every {} s) exceed the limit of {MAX_SIGNAL_SAMPLES} per signal: shorten the trajectory or lengthen the sample period", number(*.duration_s), number(*.sample_period_s))]
    Samples {
        samples: f64,
        duration_s: f64,
        sample_period_s: f64,
    },
    #[error("{terms} terms × {samples} samples = {evaluations:.3e} evaluations exceed the limit of {MAX_TRAJECTORY_EVALUATIONS:e}: use fewer terms, a shorter trajectory or a longer sample period")]
    Evaluations {
        terms: usize,
        samples: usize,
        evaluations: f64,
    },
    #[error("onset {0} s is invalid: give finite, non-negative hold and ramp times")]
    Onset(f64),
}

/// ⌈T/Δt⌉ samples of a trajectory of `duration_s` at `sample_period`, or why that sampling is
/// refused before any allocation: Δt ≥ MIN_SAMPLE_PERIOD_S and below T, at most
/// MAX_SIGNAL_SAMPLES samples.
pub(crate) fn uniform_sample_count(
    duration_s: f64,
    sample_period: f64,
) -> Result<usize, TrajectoryError> {
    if !(sample_period.is_finite()
        && sample_period >= MIN_SAMPLE_PERIOD_S
        && sample_period < duration_s)
    {
        return Err(TrajectoryError::SamplePeriod(sample_period));
    }
    crate::limits::checked_sample_count(duration_s, sample_period).map_err(|e| match e {
        LimitError::Duration(d) => TrajectoryError::Duration(d),
        LimitError::SamplePeriod(p) => TrajectoryError::SamplePeriod(p),
        LimitError::Samples(samples) => TrajectoryError::Samples {
            samples,
            duration_s,
            sample_period_s: sample_period,
        },
    })?;
    Ok((duration_s / sample_period - 1e-9).ceil() as usize)
}

impl SumOfSinusoids {
    /// Parses `expression` (terms `[a*]sin(w*t [± φ])`, `[a*]cos(...)` or constants, joined by
    /// `+`/`-`) for a trajectory of `duration_s` seconds. Refused: a duration outside
    /// (0, MAX_SIGNAL_SECONDS], more than MAX_TRAJECTORY_TERMS terms, |a| > MAX_TRAJECTORY_AMPLITUDE,
    /// |ω| > MAX_FREQUENCY_RAD_S, |φ| > MAX_TRAJECTORY_PHASE.
    pub fn parse(expression: &str, duration_s: f64) -> Result<Self, TrajectoryError> {
        if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= MAX_SIGNAL_SECONDS) {
            return Err(TrajectoryError::Duration(duration_s));
        }
        let terms = Parser::new(expression).expression()?;
        Ok(Self {
            terms,
            duration_s,
            expression: expression.trim().to_string(),
            onset: Onset::NONE,
        })
    }

    /// The same trajectory started with `onset`.
    pub fn with_onset(self, onset: Onset) -> Self {
        Self { onset, ..self }
    }

    /// y_d(t), zero outside [0, T].
    pub fn value(&self, t: f64) -> f64 {
        if !(0.0..self.duration_s).contains(&t) {
            return 0.0;
        }
        self.onset.weight(t) * self.terms.iter().map(|term| term.value(t)).sum::<f64>()
    }

    /// The number of samples [`SumOfSinusoids::sample`] gives at `sample_period`, or why that
    /// sampling is refused (before any allocation): Δt ≥ MIN_SAMPLE_PERIOD_S and below T, at most
    /// MAX_SIGNAL_SAMPLES samples and MAX_TRAJECTORY_EVALUATIONS term evaluations.
    pub fn sample_count(&self, sample_period: f64) -> Result<usize, TrajectoryError> {
        let count = uniform_sample_count(self.duration_s, sample_period)?;
        let evaluations = count as f64 * self.terms.len() as f64;
        if evaluations > MAX_TRAJECTORY_EVALUATIONS as f64 {
            return Err(TrajectoryError::Evaluations {
                terms: self.terms.len(),
                samples: count,
                evaluations,
            });
        }
        Ok(count)
    }

    /// Samples y_d(kΔt) for k = 0 … ⌈T/Δt⌉ − 1 (see [`SumOfSinusoids::sample_count`] for the limits).
    pub fn sample(&self, sample_period: f64) -> Result<Vec<f64>, TrajectoryError> {
        let count = self.sample_count(sample_period)?;
        Ok((0..count)
            .map(|k| self.value(k as f64 * sample_period))
            .collect())
    }

    /// The largest ω among the terms (rad/s).
    pub fn max_frequency(&self) -> f64 {
        self.terms
            .iter()
            .map(|t| t.omega_rad_s.abs())
            .fold(0.0, f64::max)
    }
}

/// A desired trajectory on one axis, however it was given: the one type every consumer of y_d
/// takes (sampling, ‖y_d‖₂, its spectrum and hence its energy outside W, baseline flights,
/// certificates). Its frequency content is always read from its samples, for both kinds.
#[derive(Clone, Debug, PartialEq)]
pub enum Trajectory {
    /// A sum of sinusoids written as an expression.
    Expression(SumOfSinusoids),
    /// Samples read from a file ([`crate::sampled_trajectory`]).
    Sampled(crate::sampled_trajectory::SampledTrajectory),
}

impl From<SumOfSinusoids> for Trajectory {
    fn from(expression: SumOfSinusoids) -> Self {
        Trajectory::Expression(expression)
    }
}

impl From<crate::sampled_trajectory::SampledTrajectory> for Trajectory {
    fn from(sampled: crate::sampled_trajectory::SampledTrajectory) -> Self {
        Trajectory::Sampled(sampled)
    }
}

impl Trajectory {
    /// How reports name it: the expression as written, or the file it was read from.
    pub fn name(&self) -> &str {
        match self {
            Trajectory::Expression(y) => &y.expression,
            Trajectory::Sampled(y) => &y.source,
        }
    }

    /// T in seconds (y_d is zero from T on).
    pub fn duration_s(&self) -> f64 {
        match self {
            Trajectory::Expression(y) => y.duration_s,
            Trajectory::Sampled(y) => y.duration_s(),
        }
    }

    /// The same trajectory started with `onset`.
    pub fn with_onset(self, onset: Onset) -> Self {
        match self {
            Trajectory::Expression(y) => Trajectory::Expression(y.with_onset(onset)),
            Trajectory::Sampled(y) => Trajectory::Sampled(y.with_onset(onset)),
        }
    }

    /// y_d(t) in metres, zero outside [0, T).
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Trajectory::Expression(y) => y.value(t),
            Trajectory::Sampled(y) => y.value(t),
        }
    }

    /// The number of samples [`Trajectory::sample`] gives at `sample_period` (s), or why that
    /// sampling is refused, before any allocation.
    pub fn sample_count(&self, sample_period: f64) -> Result<usize, TrajectoryError> {
        match self {
            Trajectory::Expression(y) => y.sample_count(sample_period),
            Trajectory::Sampled(y) => y.sample_count(sample_period),
        }
    }

    /// y_d(kΔt) for k = 0 … ⌈T/Δt⌉ − 1, m.
    pub fn sample(&self, sample_period: f64) -> Result<Vec<f64>, TrajectoryError> {
        match self {
            Trajectory::Expression(y) => y.sample(sample_period),
            Trajectory::Sampled(y) => y.sample(sample_period),
        }
    }

    /// Whether y_d can be non-zero at all: an expression with a term, samples not all zero.
    pub fn has_content(&self) -> bool {
        match self {
            Trajectory::Expression(y) => !y.terms.is_empty(),
            Trajectory::Sampled(y) => y.values().iter().any(|v| *v != 0.0),
        }
    }
}

struct Parser {
    chars: Vec<char>,
    index: usize,
}

impl Parser {
    fn new(source: &str) -> Self {
        Self {
            chars: source.chars().collect(),
            index: 0,
        }
    }

    fn error<T>(&self, message: impl Into<String>) -> Result<T, TrajectoryError> {
        Err(TrajectoryError::Syntax {
            position: self.index + 1,
            message: message.into(),
        })
    }

    fn skip_spaces(&mut self) {
        while self.index < self.chars.len() && self.chars[self.index].is_whitespace() {
            self.index += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.skip_spaces();
        self.chars.get(self.index).copied()
    }

    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(c) {
            self.index += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: char) -> Result<(), TrajectoryError> {
        if self.eat(c) {
            Ok(())
        } else {
            match self.peek() {
                Some(found) => self.error(format!(
                    "expected `{c}`, found `{}`",
                    crate::text::quote(&found.to_string())
                )),
                None => self.error(format!("expected `{c}`, found the end")),
            }
        }
    }

    fn number(&mut self) -> Option<f64> {
        self.skip_spaces();
        let start = self.index;
        let mut end = start;
        let digits = |c: char| c.is_ascii_digit() || c == '.';
        while end < self.chars.len() && digits(self.chars[end]) {
            end += 1;
        }
        if end == start {
            return None;
        }
        // Exponent: e.g. 1e-3, 2.5E+2.
        if end < self.chars.len() && matches!(self.chars[end], 'e' | 'E') {
            let mut k = end + 1;
            if k < self.chars.len() && matches!(self.chars[k], '+' | '-') {
                k += 1;
            }
            if k < self.chars.len() && self.chars[k].is_ascii_digit() {
                while k < self.chars.len() && self.chars[k].is_ascii_digit() {
                    k += 1;
                }
                end = k;
            }
        }
        let text: String = self.chars[start..end].iter().collect();
        let value = text.parse::<f64>().ok()?;
        self.index = end;
        Some(value)
    }

    fn word(&mut self) -> String {
        self.skip_spaces();
        let start = self.index;
        while self.index < self.chars.len() && self.chars[self.index].is_ascii_alphabetic() {
            self.index += 1;
        }
        self.chars[start..self.index].iter().collect()
    }

    fn expression(&mut self) -> Result<Vec<SinusoidTerm>, TrajectoryError> {
        let mut terms = Vec::new();
        let mut sign = if self.eat('-') {
            -1.0
        } else {
            self.eat('+');
            1.0
        };
        loop {
            if terms.len() == MAX_TRAJECTORY_TERMS {
                return Err(TrajectoryError::TooManyTerms);
            }
            terms.push(self.term(sign)?);
            match self.peek() {
                None => break,
                Some('+') => {
                    self.index += 1;
                    sign = 1.0;
                }
                Some('-') => {
                    self.index += 1;
                    sign = -1.0;
                }
                Some(c) => return self.error(format!("unexpected `{c}`")),
            }
        }
        Ok(terms)
    }

    /// Every number of a term finite and within its limit; `start` is the term's first column.
    fn check_term(&self, term: &SinusoidTerm, start: usize) -> Result<(), TrajectoryError> {
        let checks = [
            ("amplitude", term.amplitude, MAX_TRAJECTORY_AMPLITUDE),
            ("ω", term.omega_rad_s, MAX_FREQUENCY_RAD_S),
            ("phase", term.phase_rad, MAX_TRAJECTORY_PHASE),
        ];
        for (what, value, limit) in checks {
            if !(value.is_finite() && value.abs() <= limit) {
                return Err(TrajectoryError::OutOfRange {
                    position: start + 1,
                    what,
                    value,
                    limit,
                });
            }
        }
        Ok(())
    }

    /// `[a [*]] (sin|cos) ( [w [*]] t [± φ] )` or a constant `a`.
    fn term(&mut self, sign: f64) -> Result<SinusoidTerm, TrajectoryError> {
        self.skip_spaces();
        let term_start = self.index;
        let amplitude = self.number();
        let has_amplitude = amplitude.is_some();
        if has_amplitude {
            self.eat('*');
        }
        let start = self.index;
        let function = self.word();
        let amplitude = sign * amplitude.unwrap_or(1.0);
        let phase_offset = match function.as_str() {
            "sin" => 0.0,
            "cos" => std::f64::consts::FRAC_PI_2,
            "" if has_amplitude => {
                let term = SinusoidTerm {
                    amplitude,
                    omega_rad_s: 0.0,
                    phase_rad: std::f64::consts::FRAC_PI_2,
                };
                self.check_term(&term, term_start)?;
                return Ok(term);
            }
            "" => return self.error("expected a term"),
            other => {
                self.index = start;
                return self.error(format!(
                    "unknown function `{}`: use sin or cos",
                    crate::text::quote(other)
                ));
            }
        };
        self.expect('(')?;
        let omega = self.number();
        if omega.is_some() {
            self.eat('*');
        }
        if self.word() != "t" {
            return self.error("expected the time variable `t`, as in sin(2*t)");
        }
        let mut phase = 0.0;
        if let Some(c @ ('+' | '-')) = self.peek() {
            self.index += 1;
            let Some(value) = self.number() else {
                return self.error("expected a phase in radians after the sign");
            };
            phase = if c == '-' { -value } else { value };
        }
        self.expect(')')?;
        let term = SinusoidTerm {
            amplitude,
            omega_rad_s: omega.unwrap_or(1.0),
            phase_rad: phase + phase_offset,
        };
        self.check_term(&term, term_start)?;
        Ok(term)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn parses_the_paper_form() {
        let y =
            SumOfSinusoids::parse("0.25*sin(1.087*t) + 0.1 cos(0.5*t - 0.3) - 0.05", 10.0).unwrap();
        assert_eq!(y.terms.len(), 3);
        let t: f64 = 2.0;
        let expected = 0.25 * (1.087 * t).sin() + 0.1 * (0.5 * t - 0.3).cos() - 0.05;
        assert_relative_eq!(y.value(t), expected, max_relative = 1e-14);
        assert_eq!(y.value(10.0), 0.0);
        assert_eq!(y.max_frequency(), 1.087);
        let unit = SumOfSinusoids::parse("sin(t)", 1.0).unwrap();
        assert_eq!(unit.terms[0].amplitude, 1.0);
        assert_eq!(unit.terms[0].omega_rad_s, 1.0);
    }

    #[test]
    fn samples_cover_the_duration() {
        let y = SumOfSinusoids::parse("sin(2*t)", 1.0).unwrap();
        let samples = y.sample(0.01).unwrap();
        assert_eq!(samples.len(), 100);
        assert_relative_eq!(samples[50], (1.0f64).sin(), max_relative = 1e-14);
        assert!(y.sample(0.0).is_err());
    }

    #[test]
    fn errors_name_the_column() {
        let err = SumOfSinusoids::parse("0.25*sine(t)", 1.0).unwrap_err();
        assert!(
            matches!(err, TrajectoryError::Syntax { position: 6, .. }),
            "{err}"
        );
        let err = SumOfSinusoids::parse("sin(2*x)", 1.0).unwrap_err();
        assert!(err.to_string().contains("`t`"));
        assert!(SumOfSinusoids::parse("sin(2*t", 1.0).is_err());
        assert!(SumOfSinusoids::parse("sin(2*t) +", 1.0).is_err());
        assert!(SumOfSinusoids::parse("sin(t)", f64::NAN).is_err());
    }

    #[test]
    fn the_onset_starts_from_rest_and_then_leaves_y_d_as_written() {
        let raw = SumOfSinusoids::parse("0.25*cos(1.5*t)", 10.0).unwrap();
        let y = raw.clone().with_onset(Onset::FROM_HOVER);
        assert_eq!(y.value(0.0), 0.0);
        assert_eq!(y.value(0.999), 0.0);
        for t in [7.0, 8.5, 9.9] {
            assert_eq!(y.value(t), raw.value(t));
        }
        // Halfway up the ramp, s(½) = ½.
        assert_relative_eq!(y.value(4.0), 0.5 * raw.value(4.0), max_relative = 1e-12);
        assert_eq!(Onset::NONE.weight(0.0), 1.0);
        assert!(Onset::new(1.0, -1.0).is_err() && Onset::new(f64::NAN, 1.0).is_err());
    }

    #[test]
    fn work_beyond_the_limits_is_refused_before_sampling() {
        // Issue 11, items 2, 4 and 9: durations, sample periods and term counts.
        assert_eq!(
            SumOfSinusoids::parse("sin(t)", 1e9),
            Err(TrajectoryError::Duration(1e9))
        );
        assert!(SumOfSinusoids::parse("sin(t)", MAX_SIGNAL_SECONDS).is_ok());
        let y = SumOfSinusoids::parse("sin(t)", 10.0).unwrap();
        assert_eq!(y.sample(1e-12), Err(TrajectoryError::SamplePeriod(1e-12)));
        let long = SumOfSinusoids::parse("sin(t)", 3000.0).unwrap();
        assert!(matches!(
            long.sample(1e-3),
            Err(TrajectoryError::Samples { .. })
        ));
        let many = vec!["0.001*sin(2*t)"; MAX_TRAJECTORY_TERMS + 1].join(" + ");
        assert_eq!(
            SumOfSinusoids::parse(&many, 10.0),
            Err(TrajectoryError::TooManyTerms)
        );
        let most = vec!["0.001*sin(2*t)"; MAX_TRAJECTORY_TERMS].join(" + ");
        let most = SumOfSinusoids::parse(&most, 2000.0).unwrap();
        assert_eq!(most.sample_count(0.01), Ok(200_000));
        assert!(matches!(
            most.sample_count(0.005),
            Err(TrajectoryError::Evaluations { terms: 1000, .. })
        ));
    }

    #[test]
    fn numbers_beyond_their_range_name_the_column() {
        // Issue 11, items 18 and 22: amplitudes whose sums or squares overflow.
        let err = SumOfSinusoids::parse("sin(t) + 1e200*sin(t)", 1.0).unwrap_err();
        assert!(
            matches!(
                err,
                TrajectoryError::OutOfRange {
                    position: 10,
                    what: "amplitude",
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("1e6"), "{err}");
        assert!(SumOfSinusoids::parse("1e308*sin(t)+1e308*sin(t)", 1.0).is_err());
        assert!(SumOfSinusoids::parse("1e400", 1.0).is_err());
        assert!(SumOfSinusoids::parse("sin(1e10*t)", 1.0).is_err());
        assert!(SumOfSinusoids::parse("sin(t + 1e300)", 1.0).is_err());
        assert!(SumOfSinusoids::parse("-1e6*cos(1e9*t - 3)", 1.0).is_ok());
    }

    proptest::proptest! {
        /// Whatever the numbers, a parsed trajectory samples to finite values or refuses with a
        /// typed error, and never allocates beyond MAX_SIGNAL_SAMPLES.
        #[test]
        fn parsed_trajectories_sample_finitely_or_refuse(
            a in proptest::num::f64::ANY,
            w in proptest::num::f64::ANY,
            duration in proptest::num::f64::ANY,
            dt in proptest::num::f64::ANY,
        ) {
            let text = format!("{a:e}*sin({:e}*t) - {a:e}", w.abs());
            if let Ok(y) = SumOfSinusoids::parse(&text, duration) {
                if let Ok(samples) = y.sample(dt) {
                    proptest::prop_assert!(samples.len() <= MAX_SIGNAL_SAMPLES);
                    proptest::prop_assert!(samples.iter().all(|v| v.is_finite()));
                }
            }
        }
    }

    proptest::proptest! {
        /// w is a C² step: in [0, 1], non-decreasing, and its first and second differences vanish
        /// at both ends of the ramp (no jump in velocity or acceleration when leaving hover).
        #[test]
        fn the_onset_is_a_twice_continuous_step(hold in 0.0..3.0f64, ramp in 0.5..6.0f64, u in 0.0..1.0f64) {
            let onset = Onset::new(hold, ramp).unwrap();
            let w = |t: f64| onset.weight(t);
            let t = hold + u * ramp;
            let h = 1e-3 * ramp;
            proptest::prop_assert!((0.0..=1.0).contains(&w(t)));
            proptest::prop_assert!(w(t + h) >= w(t));
            for end in [hold, hold + ramp] {
                let slope = (w(end + h) - w(end - h)) / (2.0 * h);
                let curvature = (w(end + h) - 2.0 * w(end) + w(end - h)) / (h * h);
                // s′ = 30u²(1−u)², s″ = 60u(1−u)(1−2u): O(h²) and O(h) next to the ends.
                proptest::prop_assert!(slope.abs() * ramp < 1e-4, "slope {slope}");
                proptest::prop_assert!(curvature.abs() * ramp * ramp < 0.1, "curvature {curvature}");
            }
            proptest::prop_assert_eq!(w(hold + ramp + h), 1.0);
        }
    }
}
