//! Multisine experiments: several axes and several frequencies in one flight, fitted jointly.
//!
//! Axis a flies r_a(t) = Σ_i A_{a,i} sin(ω_{a,i} t + φ_{a,i}), sampled at t_k = kΔt for
//! k = 0 … n − 1 over the settle time plus the fit window. After the settle time every logged
//! output y_a is regressed by linear least squares on the same design: [sin ω t, cos ω t] for
//! **every** frequency of the flight (all axes), a constant and, by default, a linear drift.
//! For a frequency ω_i of axis a itself, y ≈ a_i sin ω_i t + b_i cos ω_i t gives
//! Ĝ(jω_i) = (a_i + j b_i) e^{−jφ_i} / A_i, which is `experiment::fit_response`'s
//! G = (a + jb)/A when φ_i = 0. The other axes' frequencies give the cross-axis responses.
//!
//! Separability (checked by [`MultisinePlan::validate`]), with the resolution Δω = 2π/T of the
//! window T = `window_s` (a sinusoid shifted by Δω turns by one whole period over the window):
//! - every frequency lies in [Δω, π/Δt − Δω/2]: at least one period in the window (apart from
//!   the constant) and its mirror image about the Nyquist frequency at least Δω away;
//! - every two frequencies of the flight, on the same or different axes, are at least Δω apart;
//! - no frequency is within Δω of 2ω_j, 3ω_j, ω_j + ω_l or |ω_j − ω_l| for two others j ≠ l of
//!   **its own axis**, each folded into [0, π/Δt] as sampling aliases it: there the harmonics and
//!   second-order intermodulation products of a mild nonlinearity of that axis land and would
//!   bias the fit. Products of other axes' frequencies reach an axis only through a nonlinear
//!   coupling between axes (second order again, in the linear regime near hover); they are not
//!   excluded, so three axes fit in one flight (measured: with the products of every axis
//!   excluded, at most 4 frequencies in all fit W = [0.3, 2.5] rad/s with a 20 s window).
//!   Third-order products such as 2ω_j ± ω_l are not checked. "Apart" allows 1e-9 of Δω for
//!   rounding, so that the lines ω = 2πk/T, k = 1, 2, …, are separable.
//!
//! A product a resolution or more from ω_i still leaks into its fit over a finite window (a
//! sinusoid at distance d projects onto ω_i by about |sinc(dT/2)|) unless both lie on the lines
//! 2πk/T and window/Δt is an integer: then every sinusoid of the flight and every product is
//! orthogonal to the others over the window (the DFT's orthogonality), and the lines are the
//! design to prefer.
//!
//! The drift term is optional and off by default ([`MultisineFitOptions::drift`]): the design is
//! then fit_response's constant plus sinusoids. A linear term (t − t_mid)/(T/2) absorbs the
//! first-order part of a slow trend (a baseline mode not quite settled in a short flight), which
//! would otherwise leak into the lowest frequencies; but a ramp is not orthogonal to the lines
//! 2πk/T, so it carries the products of a nonlinearity onto the fundamentals. Measured in
//! `tests/multisine.rs`: with a 4 s-time-constant mode after a 4 s settle the largest relative
//! error is 1.98e-3 with the drift and 4.19e-3 without; under y + 0.3y² on the lines it is
//! 3.42e-3 with the drift and 1.3e-9 without.
//!
//! **The settle's transient.** Every line is fitted again on two windows of the same length
//! that start at half and three quarters of the settle time, after the fade-in
//! (`experiment::EarlyFits`); one decaying mode makes what they differ by geometric, and the
//! bias it still leaves at the window follows (`experiment::transient_bias`). An axis where
//! that bias exceeds a line's standard error is [`AxisFit::unsettled`], and its refusals name
//! the settle time.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::experiment::{EarlyFits, FrequencyResponseSample, LocalResidual, EARLY_STARTS};
pub use crate::experiment::{LOCAL_LINES, LOCAL_SIGNIFICANCE};
use crate::limits::{self, LimitError};
use crate::text::number;

/// Axes one flight may excite.
pub const MAX_AXES: usize = 6;

/// Frequencies one axis may carry.
pub const MAX_FREQUENCIES_PER_AXIS: usize = 32;

/// Multiply-adds one fit may take: fitted samples × (3(p² + axes·p) + 4·checks), p the
/// regressors of the shared design (fitted on the window and on its two earlier windows,
/// `EarlyFits`) and checks the residual sinusoids fitted for harmonics and intermodulation;
/// checked with the plan, before anything is flown or allocated.
pub const MAX_FIT_WORK: f64 = 2e9;

/// One axis' excitation: Σ_i A_i sin(ω_i t + φ_i). Units: rad/s, the axis' unit, rad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisExcitation {
    pub frequencies_rad_s: Vec<f64>,
    pub amplitudes: Vec<f64>,
    pub phases_rad: Vec<f64>,
}

impl AxisExcitation {
    /// The excitation with Schroeder's low-crest-factor phases ([`schroeder_phases`]).
    pub fn schroeder(frequencies_rad_s: Vec<f64>, amplitudes: Vec<f64>) -> Self {
        let phases_rad = schroeder_phases(&amplitudes);
        Self {
            frequencies_rad_s,
            amplitudes,
            phases_rad,
        }
    }

    /// The m-th time derivative d^m r/dt^m at t: Σ_i A_i ω_i^m sin(ω_i t + φ_i + mπ/2).
    pub fn derivative(&self, order: u32, t: f64) -> f64 {
        let shift = f64::from(order) * PI / 2.0;
        self.terms()
            .map(|(w, a, p)| a * w.powi(order as i32) * (w * t + p + shift).sin())
            .sum()
    }

    /// √(Σ A_i²/2): the RMS of the sum over a long window (distinct frequencies).
    pub fn rms(&self) -> f64 {
        (self.amplitudes.iter().map(|a| a * a).sum::<f64>() / 2.0).sqrt()
    }

    fn terms(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        self.frequencies_rad_s
            .iter()
            .zip(&self.amplitudes)
            .zip(&self.phases_rad)
            .map(|((&w, &a), &p)| (w, a, p))
    }
}

/// Schroeder's phases for powers p_l = A_l²/Σ A²: φ_k = −2π Σ_{l<k} (k − l) p_l (k, l counted
/// from 1), i.e. −πk(k − 1)/F for F equal amplitudes. Derived for harmonic frequencies k·ω₀, they
/// keep the crest factor low for any increasing set in practice; measure it with
/// [`MultisinePlan::crest_factor`].
pub fn schroeder_phases(amplitudes: &[f64]) -> Vec<f64> {
    let total: f64 = amplitudes.iter().map(|a| a * a).sum();
    if !(total.is_finite() && total > 0.0) {
        return vec![0.0; amplitudes.len()];
    }
    (0..amplitudes.len())
        .map(|k| {
            let sum: f64 = (0..k)
                .map(|l| (k - l) as f64 * amplitudes[l] * amplitudes[l] / total)
                .sum();
            (-2.0 * PI * sum).rem_euclid(2.0 * PI)
        })
        .collect()
}

/// One multisine flight. Units: seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MultisinePlan {
    /// One per axis flown (e.g. x, y, z), in the order of the logged outputs.
    pub axes: Vec<AxisExcitation>,
    /// Time given to transients before the fit window, s.
    pub settle_s: f64,
    /// Length T of the fit window, s: it sets the resolution 2π/T.
    pub window_s: f64,
    /// Δt of the references and the logged outputs, s.
    pub sample_period_s: f64,
}

/// One frequency of a flight, for messages.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrequencyRef {
    pub axis: usize,
    pub index: usize,
    pub omega_rad_s: f64,
}

impl std::fmt::Display for FrequencyRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} rad/s (axis {}, frequency {})",
            number(self.omega_rad_s),
            self.axis,
            self.index
        )
    }
}

/// Where a harmonic or second-order intermodulation product of the flight lands.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Product {
    Harmonic { order: u32, of: FrequencyRef },
    Sum(FrequencyRef, FrequencyRef),
    Difference(FrequencyRef, FrequencyRef),
}

impl Product {
    /// The product's frequency before folding, rad/s.
    pub fn omega_rad_s(&self) -> f64 {
        match self {
            Self::Harmonic { order, of } => f64::from(*order) * of.omega_rad_s,
            Self::Sum(a, b) => a.omega_rad_s + b.omega_rad_s,
            Self::Difference(a, b) => (a.omega_rad_s - b.omega_rad_s).abs(),
        }
    }
}

impl std::fmt::Display for Product {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Harmonic { order, of } => write!(f, "{order}× {of}"),
            Self::Sum(a, b) => write!(f, "{a} + {b}"),
            Self::Difference(a, b) => write!(f, "|{a} − {b}|"),
        }
    }
}

/// Why a multisine plan is refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("a multisine flight needs 1 to {MAX_AXES} axes, not {0}")]
    AxisCount(usize),
    #[error(
        "axis {axis} has {count} frequencies; each axis needs 1 to {MAX_FREQUENCIES_PER_AXIS}"
    )]
    FrequencyCount { axis: usize, count: usize },
    #[error("axis {axis} has {frequencies} frequencies, {amplitudes} amplitudes and {phases} phases: they must match")]
    LengthMismatch {
        axis: usize,
        frequencies: usize,
        amplitudes: usize,
        phases: usize,
    },
    #[error("settle time {} s must be finite and ≥ 0", number(*.0))]
    Settle(f64),
    #[error("fit window {} s must be finite and > 0", number(*.0))]
    Window(f64),
    #[error(transparent)]
    Limit(#[from] LimitError),
    #[error("frequency {index} of axis {axis} is {} rad/s: it must be finite and > 0", number(*omega))]
    Frequency {
        axis: usize,
        index: usize,
        omega: f64,
    },
    #[error("{frequency} is outside [{}, {}] rad/s: at least one period 2π/window_s in the window, and a resolution 2π/window_s from its image about the Nyquist frequency π/Δt", number(*lowest), number(*highest))]
    OutOfBand {
        frequency: FrequencyRef,
        lowest: f64,
        highest: f64,
    },
    #[error("amplitude {index} of axis {axis} is {}: it must be finite and ≠ 0", number(*amplitude))]
    Amplitude {
        axis: usize,
        index: usize,
        amplitude: f64,
    },
    #[error("phase {index} of axis {axis} is {}: it must be finite", number(*phase))]
    Phase {
        axis: usize,
        index: usize,
        phase: f64,
    },
    #[error("{first} and {second} are {} rad/s apart, closer than the resolution 2π/window_s = {} rad/s: lengthen the window or move one", number(*separation), number(*resolution))]
    TooClose {
        first: FrequencyRef,
        second: FrequencyRef,
        separation: f64,
        resolution: f64,
    },
    #[error("{frequency} is {} rad/s from {product} (at {} rad/s once sampled), closer than the resolution 2π/window_s = {} rad/s: harmonics and intermodulation would bias its fit", number(*distance), number(*folded), number(*resolution))]
    Collision {
        frequency: FrequencyRef,
        product: Product,
        folded: f64,
        distance: f64,
        resolution: f64,
    },
    #[error("the fit would take {} multiply-adds, above the limit of {}: fewer samples or frequencies", number(*work), number(MAX_FIT_WORK))]
    FitTooLarge { work: f64 },
    #[error("axis {axis} is not in a flight of {axes} axes")]
    NoSuchAxis { axis: usize, axes: usize },
}

impl MultisinePlan {
    /// The resolution 2π/T of the fit window, rad/s.
    pub fn resolution_rad_s(&self) -> f64 {
        2.0 * PI / self.window_s
    }

    /// Settle time plus the fit window, s.
    pub fn duration_s(&self) -> f64 {
        self.settle_s + self.window_s
    }

    /// The fade-in f of the references as flown, s: half the settle time.
    pub fn fade(&self) -> f64 {
        0.5 * self.settle_s
    }

    /// The reference of `axis` faded in over [`Self::fade`], as flown.
    pub fn flown_reference(&self, axis: usize) -> Result<Vec<f64>, PlanError> {
        self.faded_reference(axis, self.fade())
    }

    /// Every axis' reference as flown ([`Self::flown_reference`]), zeros where an axis carries
    /// nothing, sampled every Δt from t = 0.
    pub fn flown_references(&self) -> Result<Vec<Vec<f64>>, PlanError> {
        let count = self.sample_count()?;
        self.axes
            .iter()
            .map(|excitation| {
                if excitation.frequencies_rad_s.is_empty() {
                    return Ok(vec![0.0; count]);
                }
                MultisinePlan {
                    axes: vec![excitation.clone()],
                    ..self.clone()
                }
                .flown_reference(0)
            })
            .collect()
    }

    /// Samples t_k = kΔt, k = 0 … n − 1, of the flight: n = k₀ + N with k₀ = ⌈settle/Δt⌉ the
    /// first sample of the fit window and N = ⌈window/Δt⌉ its samples (both rounded down when
    /// within 1e-12 relative of an integer), or the limit it breaks. When window/Δt is an integer
    /// N, frequencies on the lines 2πk/window_s are exactly orthogonal over the window, and so are
    /// their harmonics and intermodulation products.
    pub fn sample_count(&self) -> Result<usize, PlanError> {
        if !(self.settle_s.is_finite() && self.settle_s >= 0.0) {
            return Err(PlanError::Settle(self.settle_s));
        }
        if !(self.window_s.is_finite() && self.window_s > 0.0) {
            return Err(PlanError::Window(self.window_s));
        }
        limits::checked_sample_count(self.duration_s(), self.sample_period_s)?;
        let total = self.first_fitted() + steps(self.window_s / self.sample_period_s);
        if total > limits::MAX_SIGNAL_SAMPLES {
            return Err(LimitError::Samples(total as f64).into());
        }
        Ok(total)
    }

    /// The first sample of the fit window, k₀ = ⌈settle/Δt⌉.
    fn first_fitted(&self) -> usize {
        steps(self.settle_s / self.sample_period_s)
    }

    /// Every frequency of the flight, axis by axis.
    pub fn frequencies(&self) -> Vec<FrequencyRef> {
        self.axes
            .iter()
            .enumerate()
            .flat_map(|(axis, excitation)| {
                excitation
                    .frequencies_rad_s
                    .iter()
                    .enumerate()
                    .map(move |(index, &omega_rad_s)| FrequencyRef {
                        axis,
                        index,
                        omega_rad_s,
                    })
            })
            .collect()
    }

    /// Checks every rule of the module doc, the sample limits and [`MAX_FIT_WORK`].
    pub fn validate(&self) -> Result<(), PlanError> {
        if self.axes.is_empty() || self.axes.len() > MAX_AXES {
            return Err(PlanError::AxisCount(self.axes.len()));
        }
        let samples = self.sample_count()?;
        for (axis, excitation) in self.axes.iter().enumerate() {
            check_axis(axis, excitation)?;
        }
        let frequencies = self.frequencies();
        let resolution = self.resolution_rad_s();
        let (lowest, highest) = (resolution, PI / self.sample_period_s - resolution / 2.0);
        let band = lowest * RESOLUTION_TOLERANCE..=highest;
        if let Some(&frequency) = frequencies.iter().find(|f| !band.contains(&f.omega_rad_s)) {
            return Err(PlanError::OutOfBand {
                frequency,
                lowest,
                highest,
            });
        }
        let work = self.fit_work(samples.saturating_sub(self.first_fitted()));
        if work > MAX_FIT_WORK {
            return Err(PlanError::FitTooLarge { work });
        }
        check_separation(&frequencies, resolution)?;
        check_collisions(&frequencies, resolution, self.sample_period_s)
    }

    /// Multiply-adds of the fit on `fitted` samples (see [`MAX_FIT_WORK`]).
    fn fit_work(&self, fitted: usize) -> f64 {
        let regressors = design_size(self, true) as f64;
        let checks: usize = self
            .axes
            .iter()
            .map(|a| check_frequencies(&a.frequencies_rad_s).len())
            .sum();
        let fits = 1.0 + EARLY_STARTS.len() as f64;
        fitted as f64
            * (fits * (regressors * regressors + self.axes.len() as f64 * regressors)
                + 4.0 * checks as f64)
    }

    fn excitation(&self, axis: usize) -> Result<&AxisExcitation, PlanError> {
        self.validate()?;
        self.axes.get(axis).ok_or(PlanError::NoSuchAxis {
            axis,
            axes: self.axes.len(),
        })
    }

    /// The sampled reference r_a(t_k) of `axis` over the whole flight.
    pub fn reference(&self, axis: usize) -> Result<Vec<f64>, PlanError> {
        self.sampled_derivative(axis, 0)
    }

    fn sampled_derivative(&self, axis: usize, order: u32) -> Result<Vec<f64>, PlanError> {
        let excitation = self.excitation(axis)?;
        let dt = self.sample_period_s;
        Ok((0..self.sample_count()?)
            .map(|k| excitation.derivative(order, k as f64 * dt))
            .collect())
    }

    /// [`Self::reference`] faded in over the first `fade_s` seconds by the C² smoothstep
    /// 10u³ − 15u⁴ + 6u⁵ (u = t/fade_s), so that a robot at rest is not asked to jump to
    /// Σ A_i sin φ_i at t = 0; `fade_s` must lie in [0, settle_s], so the fit window sees the
    /// multisine itself.
    pub fn faded_reference(&self, axis: usize, fade_s: f64) -> Result<Vec<f64>, PlanError> {
        if !(fade_s.is_finite() && (0.0..=self.settle_s).contains(&fade_s)) {
            return Err(PlanError::Settle(fade_s));
        }
        let mut reference = self.reference(axis)?;
        for (k, r) in reference.iter_mut().enumerate() {
            *r *= fade_weight(k as f64 * self.sample_period_s, fade_s);
        }
        Ok(reference)
    }

    /// The faded reference of `axis` at any time t (s): 0 before the flight, r_a(t) times the
    /// fade of [`Self::faded_reference`] after it (the plan as a function, for aligning a log).
    pub fn faded_value(&self, axis: usize, fade_s: f64, t: f64) -> f64 {
        match self.axes.get(axis) {
            Some(excitation) if t >= 0.0 => excitation.derivative(0, t) * fade_weight(t, fade_s),
            _ => 0.0,
        }
    }

    /// max_k |r(t_k)|: the peak of the reference as flown (held between samples).
    pub fn peak(&self, axis: usize) -> Result<f64, PlanError> {
        Ok(max_abs(&self.reference(axis)?))
    }

    /// An upper value of max |ṙ(t)| over the flight: the analytic ṙ's largest |value| at the
    /// samples plus Δt²/8·Σ A_i ω_i³ (between samples a maximum exceeds its nearest sample by at
    /// most (Δt/2)²/2 · max |r⁽³⁾|).
    pub fn peak_rate(&self, axis: usize) -> Result<f64, PlanError> {
        self.peak_derivative(axis, 1)
    }

    /// An upper value of max |r̈(t)| over the flight, as [`Self::peak_rate`] with Δt²/8·Σ A_i ω_i⁴.
    pub fn peak_acceleration(&self, axis: usize) -> Result<f64, PlanError> {
        self.peak_derivative(axis, 2)
    }

    fn peak_derivative(&self, axis: usize, order: u32) -> Result<f64, PlanError> {
        let sampled = max_abs(&self.sampled_derivative(axis, order)?);
        let excitation = self.excitation(axis)?;
        let curvature: f64 = excitation
            .terms()
            .map(|(w, a, _)| a.abs() * w.powi(order as i32 + 2))
            .sum();
        Ok(sampled + self.sample_period_s.powi(2) / 8.0 * curvature)
    }

    /// peak / RMS of the axis' reference: √2 for one sinusoid; Schroeder phases keep it low.
    pub fn crest_factor(&self, axis: usize) -> Result<f64, PlanError> {
        Ok(self.peak(axis)? / self.excitation(axis)?.rms())
    }
}

/// The C² smoothstep 10u³ − 15u⁴ + 6u⁵ of u = t/`fade_s` (1 from `fade_s` on, and for no fade).
fn fade_weight(t: f64, fade_s: f64) -> f64 {
    if fade_s <= 0.0 {
        return 1.0;
    }
    let u = (t / fade_s).clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// ⌈x⌉ for x ≥ 0, rounded down when x is within 1e-12 relative of an integer.
fn steps(x: f64) -> usize {
    (x * (1.0 - 1e-12)).ceil().max(0.0) as usize
}

fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn check_axis(axis: usize, excitation: &AxisExcitation) -> Result<(), PlanError> {
    let count = excitation.frequencies_rad_s.len();
    if excitation.amplitudes.len() != count || excitation.phases_rad.len() != count {
        return Err(PlanError::LengthMismatch {
            axis,
            frequencies: count,
            amplitudes: excitation.amplitudes.len(),
            phases: excitation.phases_rad.len(),
        });
    }
    if count == 0 || count > MAX_FREQUENCIES_PER_AXIS {
        return Err(PlanError::FrequencyCount { axis, count });
    }
    for (index, (omega, amplitude, phase)) in excitation.terms().enumerate() {
        if !(omega.is_finite() && omega > 0.0) {
            return Err(PlanError::Frequency { axis, index, omega });
        }
        if !(amplitude.is_finite() && amplitude != 0.0) {
            return Err(PlanError::Amplitude {
                axis,
                index,
                amplitude,
            });
        }
        if !phase.is_finite() {
            return Err(PlanError::Phase { axis, index, phase });
        }
    }
    Ok(())
}

/// Distances are compared with the resolution less 1e-9 of it, so that lines k·2π/window_s one
/// apart pass despite rounding.
const RESOLUTION_TOLERANCE: f64 = 1.0 - 1e-9;

fn check_separation(frequencies: &[FrequencyRef], resolution: f64) -> Result<(), PlanError> {
    for (i, first) in frequencies.iter().enumerate() {
        for second in &frequencies[i + 1..] {
            let separation = (first.omega_rad_s - second.omega_rad_s).abs();
            if separation < resolution * RESOLUTION_TOLERANCE {
                return Err(PlanError::TooClose {
                    first: *first,
                    second: *second,
                    separation,
                    resolution,
                });
            }
        }
    }
    Ok(())
}

/// ω folded into [0, π/Δt] as sampling at Δt aliases it.
fn fold(omega: f64, sample_period_s: f64) -> f64 {
    let sampling = 2.0 * PI / sample_period_s;
    let r = omega.rem_euclid(sampling);
    r.min(sampling - r)
}

fn check_collisions(
    frequencies: &[FrequencyRef],
    resolution: f64,
    sample_period_s: f64,
) -> Result<(), PlanError> {
    let mut products = Vec::new();
    for (j, first) in frequencies.iter().enumerate() {
        for order in [2, 3] {
            products.push((j, j, Product::Harmonic { order, of: *first }));
        }
        for (l, second) in frequencies.iter().enumerate().skip(j + 1) {
            products.push((j, l, Product::Sum(*first, *second)));
            products.push((j, l, Product::Difference(*second, *first)));
        }
    }
    for (j, l, product) in products {
        // The products of one axis' own frequencies land in that axis' output; across axes they
        // need a nonlinear coupling between the axes, second order in the linear regime, and the
        // linear coupling is fitted and reported per frequency (`cross_axis`).
        if frequencies[j].axis != frequencies[l].axis {
            continue;
        }
        let folded = fold(product.omega_rad_s(), sample_period_s);
        for (k, frequency) in frequencies.iter().enumerate() {
            let distance = (frequency.omega_rad_s - folded).abs();
            if k != j
                && k != l
                && frequency.axis == frequencies[j].axis
                && distance < resolution * RESOLUTION_TOLERANCE
            {
                return Err(PlanError::Collision {
                    frequency: *frequency,
                    product,
                    folded,
                    distance,
                    resolution,
                });
            }
        }
    }
    Ok(())
}

/// Frequencies fitted to an axis' residual: 2ω_i and 3ω_i for each of its frequencies (indices
/// into the returned list: 2i and 2i + 1), then ω_i + ω_j and |ω_i − ω_j| for each pair i < j.
fn check_frequencies(own: &[f64]) -> Vec<f64> {
    let mut checks: Vec<f64> = own.iter().flat_map(|w| [2.0 * w, 3.0 * w]).collect();
    for (i, a) in own.iter().enumerate() {
        for b in &own[i + 1..] {
            checks.push(a + b);
            checks.push((a - b).abs());
        }
    }
    checks
}

/// Regressors of the shared design: 2 per frequency of the flight, the constant, the drift.
fn design_size(plan: &MultisinePlan, drift: bool) -> usize {
    2 * plan
        .axes
        .iter()
        .map(|a| a.frequencies_rad_s.len())
        .sum::<usize>()
        + 1
        + usize::from(drift)
}

/// Options of [`fit_multisine_with`]; the default has no drift term.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MultisineFitOptions {
    /// Regress on a linear drift (t − t_mid)/(T/2) besides the constant (see the module doc).
    pub drift: bool,
}

/// The response of one axis' output to another axis' excitation at one of its frequencies:
/// (a + jb) e^{−jφ}/A with A, φ that frequency's amplitude and phase on `from_axis`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrossAxisResponse {
    pub from_axis: usize,
    pub omega_rad_s: f64,
    /// [re, im].
    pub response: [f64; 2],
    /// √E|Ĝ − G|², as for the axis' own frequencies.
    pub standard_error: f64,
}

/// The fit of one axis' output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisFit {
    /// One per frequency of the axis, in the plan's order; `harmonic_ratio` is
    /// √(|h₂|² + |h₃|²)/|c_i| with h₂, h₃ the residual's sinusoids at 2ω_i, 3ω_i and c_i the
    /// output's at ω_i.
    pub samples: Vec<FrequencyResponseSample>,
    /// √(Σ_{i<j} |c_{ω_i+ω_j}|² + |c_{|ω_i−ω_j|}|²)/√(Σ_i |c_i|²): the residual's sinusoids at the
    /// axis' own sum and difference frequencies against its fundamentals; 0 with one frequency.
    pub intermodulation_ratio: f64,
    /// √(Σ_{k other axes} |c_k|²)/√(Σ_i |c_i|²): the output's sinusoids at the other axes'
    /// frequencies against its own; 0 in a flight of one axis.
    pub cross_axis_ratio: f64,
    /// The responses at the other axes' frequencies, axis by axis.
    pub cross_axis: Vec<CrossAxisResponse>,
    /// σ̂ = √(RSS/(n − p)), the residual's standard deviation.
    pub residual_std: f64,
    /// Whether some own line's fit moves with the window's start beyond noise, with a bias left
    /// at the window above its standard error (`FrequencyResponseSample::unsettled`): a
    /// transient the settle time did not outlast.
    #[serde(default)]
    pub unsettled: bool,
}

/// The fit of a whole flight, axes in the plan's order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MultisineFit {
    pub axes: Vec<AxisFit>,
    /// Samples in the fit window (t_k ≥ settle), shared by every axis.
    pub fitted_samples: usize,
    /// Regressors p of the shared design.
    pub regressors: usize,
}

/// Why a flight's logs could not be fitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MultisineFitError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("{got} logged outputs for a flight of {expected} axes")]
    AxisCount { expected: usize, got: usize },
    #[error("the output of axis {axis} has {got} samples; the plan flies {needed}")]
    TooShort {
        axis: usize,
        got: usize,
        needed: usize,
    },
    #[error("the fit window holds {got} samples for {regressors} regressors: lengthen it")]
    WindowTooShort { got: usize, regressors: usize },
    #[error("output sample {index} of axis {axis} is not finite")]
    NonFinite { axis: usize, index: usize },
    #[error("the regression is degenerate: regressor {regressor} is within {} of the span of the others", number(*fraction))]
    Degenerate { regressor: usize, fraction: f64 },
}

/// [`fit_multisine_with`] with the default options (no drift term).
pub fn fit_multisine(
    plan: &MultisinePlan,
    outputs: &[Vec<f64>],
) -> Result<MultisineFit, MultisineFitError> {
    fit_multisine_with(plan, outputs, MultisineFitOptions::default())
}

/// Fits every axis of a flight from its logged outputs (one per axis, in the plan's order, each
/// sampled at the plan's Δt from t = 0 for at least [`MultisinePlan::sample_count`] samples;
/// later samples, after the reference ended, are not used).
pub fn fit_multisine_with(
    plan: &MultisinePlan,
    outputs: &[Vec<f64>],
    options: MultisineFitOptions,
) -> Result<MultisineFit, MultisineFitError> {
    plan.validate()?;
    let count = plan.sample_count()?;
    check_outputs(plan, outputs, count)?;
    let design = Design::new(plan, options.drift, count);
    if design.times.len() < design.size() + 8 {
        return Err(MultisineFitError::WindowTooShort {
            got: design.times.len(),
            regressors: design.size(),
        });
    }
    let solver = design.solver()?;
    let early = EarlyDesigns::new(plan, &design, options.drift)?;
    let early_coefficients: Option<Vec<Vec<Vec<f64>>>> = early.as_ref().map(|e| {
        outputs
            .iter()
            .map(|output| e.coefficients(output))
            .collect()
    });
    let fits = Fits {
        plan,
        design: &design,
        solver: &solver,
        early: early.as_ref().zip(early_coefficients.as_ref()),
    };
    let axes = outputs
        .iter()
        .enumerate()
        .map(|(axis, output)| fit_axis(&fits, axis, &output[design.first..count]))
        .collect();
    Ok(MultisineFit {
        axes,
        fitted_samples: design.times.len(),
        regressors: design.size(),
    })
}

fn check_outputs(
    plan: &MultisinePlan,
    outputs: &[Vec<f64>],
    count: usize,
) -> Result<(), MultisineFitError> {
    if outputs.len() != plan.axes.len() {
        return Err(MultisineFitError::AxisCount {
            expected: plan.axes.len(),
            got: outputs.len(),
        });
    }
    for (axis, output) in outputs.iter().enumerate() {
        if output.len() < count {
            return Err(MultisineFitError::TooShort {
                axis,
                got: output.len(),
                needed: count,
            });
        }
        if let Some(index) = output[..count].iter().position(|y| !y.is_finite()) {
            return Err(MultisineFitError::NonFinite { axis, index });
        }
    }
    Ok(())
}

/// The shared regression design over the fit window, evaluated sample by sample (never stored).
struct Design {
    omegas: Vec<f64>,
    times: Vec<f64>,
    first: usize,
    drift: bool,
    middle: f64,
    half_span: f64,
}

/// The Cholesky factor of XᵀX and (XᵀX)⁻¹.
struct Solver {
    cholesky: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    inverse: nalgebra::DMatrix<f64>,
}

impl Design {
    fn new(plan: &MultisinePlan, drift: bool, count: usize) -> Self {
        Self::window(plan, drift, plan.first_fitted().min(count), count)
    }

    /// The design on samples `first..end`.
    fn window(plan: &MultisinePlan, drift: bool, first: usize, end: usize) -> Self {
        let times: Vec<f64> = (first..end)
            .map(|k| k as f64 * plan.sample_period_s)
            .collect();
        let (start, end) = (
            times.first().copied().unwrap_or(0.0),
            times.last().copied().unwrap_or(0.0),
        );
        Self {
            omegas: plan.frequencies().iter().map(|f| f.omega_rad_s).collect(),
            times,
            first,
            drift,
            middle: (start + end) / 2.0,
            half_span: ((end - start) / 2.0).max(f64::MIN_POSITIVE),
        }
    }

    fn size(&self) -> usize {
        2 * self.omegas.len() + 1 + usize::from(self.drift)
    }

    /// The regressors at t: sin ω t, cos ω t per frequency, 1, then the drift.
    fn row(&self, t: f64, row: &mut [f64]) {
        for (i, w) in self.omegas.iter().enumerate() {
            let (s, c) = (w * t).sin_cos();
            row[2 * i] = s;
            row[2 * i + 1] = c;
        }
        let constant = 2 * self.omegas.len();
        row[constant] = 1.0;
        if self.drift {
            row[constant + 1] = (t - self.middle) / self.half_span;
        }
    }

    fn solver(&self) -> Result<Solver, MultisineFitError> {
        let p = self.size();
        let mut gram = nalgebra::DMatrix::<f64>::zeros(p, p);
        let mut row = vec![0.0; p];
        for &t in &self.times {
            self.row(t, &mut row);
            for i in 0..p {
                for j in i..p {
                    gram[(i, j)] += row[i] * row[j];
                }
            }
        }
        for i in 0..p {
            for j in 0..i {
                gram[(i, j)] = gram[(j, i)];
            }
        }
        let diagonal: Vec<f64> = (0..p).map(|i| gram[(i, i)]).collect();
        let cholesky = gram.cholesky().ok_or(MultisineFitError::Degenerate {
            regressor: 0,
            fraction: 0.0,
        })?;
        // L_ii²/G_ii is the part of column i's energy outside the span of the columns before it.
        let l = cholesky.l_dirty();
        if let Some((regressor, fraction)) = (0..p)
            .map(|i| (i, l[(i, i)] * l[(i, i)] / diagonal[i]))
            .find(|&(_, fraction)| fraction.is_nan() || fraction <= DEGENERATE_FRACTION)
        {
            return Err(MultisineFitError::Degenerate {
                regressor,
                fraction,
            });
        }
        let inverse = cholesky.inverse();
        Ok(Solver { cholesky, inverse })
    }
}

/// The fit's design on the windows of [`EarlyFits`]: as many samples as the fit's own window,
/// starting at each of [`EARLY_STARTS`] of the settle time.
struct EarlyDesigns {
    designs: Vec<(Design, Solver)>,
    /// 2h/T of [`EarlyFits`].
    shift_fraction: f64,
}

impl EarlyDesigns {
    /// `None` when the settle time holds no distinct earlier starts (a settle under a few samples).
    fn new(
        plan: &MultisinePlan,
        design: &Design,
        drift: bool,
    ) -> Result<Option<Self>, MultisineFitError> {
        let length = design.times.len();
        let starts: Vec<usize> = EARLY_STARTS
            .iter()
            .map(|fraction| steps(fraction * plan.settle_s / plan.sample_period_s))
            .collect();
        let distinct = starts.windows(2).all(|w| w[0] < w[1])
            && starts.last().is_some_and(|&last| last < design.first);
        if !distinct || length == 0 {
            return Ok(None);
        }
        let designs = starts
            .iter()
            .map(|&first| {
                let early = Design::window(plan, drift, first, first + length);
                let solver = early.solver()?;
                Ok((early, solver))
            })
            .collect::<Result<Vec<_>, MultisineFitError>>()?;
        Ok(Some(Self {
            designs,
            shift_fraction: (design.first - starts[0]) as f64 / length as f64,
        }))
    }

    /// One output's coefficients on each early window.
    fn coefficients(&self, output: &[f64]) -> Vec<Vec<f64>> {
        self.designs
            .iter()
            .map(|(design, solver)| {
                let end = design.first + design.times.len();
                regress(design, solver, &output[design.first..end]).0
            })
            .collect()
    }
}

/// What each axis' fit reads: the plan, the window's design and solver, and the early windows'
/// designs with every output's coefficients on them (per axis, per early window).
struct Fits<'a> {
    plan: &'a MultisinePlan,
    design: &'a Design,
    solver: &'a Solver,
    early: Option<(&'a EarlyDesigns, &'a Vec<Vec<Vec<f64>>>)>,
}

/// A regressor with less than this fraction of its energy outside the others' span is refused.
const DEGENERATE_FRACTION: f64 = 1e-9;

/// Least squares of y on the design: coefficients, residual and σ̂².
fn regress(design: &Design, solver: &Solver, y: &[f64]) -> (Vec<f64>, Vec<f64>, f64) {
    let p = design.size();
    let mut row = vec![0.0; p];
    let mut rhs = nalgebra::DVector::<f64>::zeros(p);
    for (&t, &v) in design.times.iter().zip(y) {
        design.row(t, &mut row);
        for i in 0..p {
            rhs[i] += row[i] * v;
        }
    }
    let coefficients = solver.cholesky.solve(&rhs);
    let residual: Vec<f64> = design
        .times
        .iter()
        .zip(y)
        .map(|(&t, &v)| {
            design.row(t, &mut row);
            v - row
                .iter()
                .zip(coefficients.iter())
                .map(|(x, c)| x * c)
                .sum::<f64>()
        })
        .collect();
    let rss: f64 = residual.iter().map(|r| r * r).sum();
    let variance = rss / (y.len() as f64 - p as f64).max(1.0);
    (coefficients.iter().copied().collect(), residual, variance)
}

/// c = a + jb of the sinusoid a sin ωt + b cos ωt fitted alone to the residual (0 if its 2×2
/// regression is singular).
fn residual_sinusoid(times: &[f64], residual: &[f64], omega: f64) -> nalgebra::Complex<f64> {
    let (mut ss, mut sc, mut cc, mut rs, mut rc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&t, &r) in times.iter().zip(residual) {
        let (s, c) = (omega * t).sin_cos();
        ss += s * s;
        sc += s * c;
        cc += c * c;
        rs += r * s;
        rc += r * c;
    }
    let determinant = ss * cc - sc * sc;
    if determinant.is_nan() || determinant <= 1e-12 * ss.max(cc).powi(2) {
        return nalgebra::Complex::new(0.0, 0.0);
    }
    nalgebra::Complex::new(
        (cc * rs - sc * rc) / determinant,
        (ss * rc - sc * rs) / determinant,
    )
}

/// |c|² of [`residual_sinusoid`].
fn residual_content(times: &[f64], residual: &[f64], omega: f64) -> f64 {
    residual_sinusoid(times, residual, omega).norm_sqr()
}

/// One fitted line of an axis' output: the response to the reference's line `f` (column
/// `column` of the shared design), its standard error and what backs it.
struct LineFit {
    response: [f64; 2],
    standard_error: f64,
    local: Option<LocalResidual>,
}

/// The line of column `column` (frequency `f`) from the axis' coefficients `c`, its residual
/// variance σ̂² and its free lines `lines`: Ĝ = c/(A e^{jφ}); the variance is the local content
/// where it exceeds white noise [`LOCAL_SIGNIFICANCE`]-fold, else white noise; with its fits on
/// the earlier windows ([`EarlyFits`]).
fn line_fit(
    fits: &Fits,
    axis: usize,
    c: &[f64],
    variance: f64,
    lines: &[(f64, nalgebra::Complex<f64>)],
    (column, f): (usize, &FrequencyRef),
) -> LineFit {
    let excitation = &fits.plan.axes[f.axis];
    let (amplitude, phase) = (
        excitation.amplitudes[f.index],
        excitation.phases_rad[f.index],
    );
    let rotation = nalgebra::Complex::from_polar(1.0 / amplitude, -phase);
    let at = |coefficients: &[f64]| {
        nalgebra::Complex::new(coefficients[2 * column], coefficients[2 * column + 1]) * rotation
    };
    let g = at(c);
    let white = variance
        * (fits.solver.inverse[(2 * column, 2 * column)]
            + fits.solver.inverse[(2 * column + 1, 2 * column + 1)]);
    let content = lines.iter().map(|(_, c)| c.norm_sqr()).sum::<f64>() / lines.len().max(1) as f64;
    let colored = content > LOCAL_SIGNIFICANCE * white;
    let white_standard_error = white.sqrt() / amplitude.abs();
    let noise = if colored { content } else { white } / amplitude.powi(2);
    let early = fits.early.map(|(designs, coefficients)| {
        let (far, near) = (at(&coefficients[axis][0]), at(&coefficients[axis][1]));
        EarlyFits {
            responses: [[far.re, far.im], [near.re, near.im]],
            shift_fraction: designs.shift_fraction,
        }
    });
    let mut local = LocalResidual {
        white_standard_error,
        omegas_rad_s: [0.0; LOCAL_LINES],
        responses: [[0.0; 2]; LOCAL_LINES],
        count: lines.len().min(LOCAL_LINES),
        early,
    };
    for (j, (omega, c)) in lines.iter().take(LOCAL_LINES).enumerate() {
        let d = c * rotation;
        local.omegas_rad_s[j] = *omega;
        local.responses[j] = [d.re, d.im];
    }
    LineFit {
        response: [g.re, g.im],
        standard_error: noise.sqrt(),
        local: (local.count > 0).then_some(local),
    }
}

fn fit_axis(fits: &Fits, axis: usize, y: &[f64]) -> AxisFit {
    let (plan, design) = (fits.plan, fits.design);
    let (c, residual, variance) = regress(design, fits.solver, y);
    let frequencies = plan.frequencies();
    let local = local_residuals(plan, design, &residual);
    let amplitude_sq = |column: usize| c[2 * column].powi(2) + c[2 * column + 1].powi(2);
    let own = &plan.axes[axis].frequencies_rad_s;
    let checks = check_frequencies(own);
    let check_content: Vec<f64> = checks
        .iter()
        .map(|&w| residual_content(&design.times, &residual, w))
        .collect();
    let (mut samples, mut cross_axis) = (Vec::new(), Vec::new());
    let (mut own_energy, mut cross_energy) = (0.0, 0.0);
    let mut unsettled = false;
    for (column, f) in frequencies.iter().enumerate() {
        let line = line_fit(fits, axis, &c, variance, &local[column], (column, f));
        if f.axis == axis {
            let fundamental = amplitude_sq(column);
            own_energy += fundamental;
            let harmonic = check_content[2 * f.index] + check_content[2 * f.index + 1];
            let sample = FrequencyResponseSample {
                omega_rad_s: f.omega_rad_s,
                response: line.response,
                standard_error: line.standard_error,
                harmonic_ratio: ratio(harmonic, fundamental),
                fitted_samples: y.len(),
                local: line.local,
            };
            unsettled |= sample.unsettled();
            samples.push(sample);
        } else {
            cross_energy += amplitude_sq(column);
            cross_axis.push(CrossAxisResponse {
                from_axis: f.axis,
                omega_rad_s: f.omega_rad_s,
                response: line.response,
                standard_error: line.standard_error,
            });
        }
    }
    let intermodulation: f64 = check_content[2 * own.len()..].iter().sum();
    AxisFit {
        samples,
        intermodulation_ratio: ratio(intermodulation, own_energy),
        cross_axis_ratio: ratio(cross_energy, own_energy),
        cross_axis,
        residual_std: variance.sqrt(),
        unsettled,
    }
}

/// Per frequency of the flight (in [`MultisinePlan::frequencies`]' order): the residual's
/// sinusoids c_j at the [`LOCAL_LINES`] lines ω_j = 2πj/T nearest it that the flight does not
/// excite (below the Nyquist frequency), as (ω_j, c_j). Under white noise of variance σ² each
/// E|c_j|² is about 4σ²/n, the variance of a fitted coefficient pair; a transient not yet settled
/// or distortion leaking over the window raises the lines near the ones it biases, so a fitted
/// response's variance is taken as the larger of the two (Pintelon and Schoukens' local noise
/// estimate, from a single period; see [`LocalResidual`]).
fn local_residuals(
    plan: &MultisinePlan,
    design: &Design,
    residual: &[f64],
) -> Vec<Vec<(f64, nalgebra::Complex<f64>)>> {
    let delta = plan.resolution_rad_s();
    let highest = PI / plan.sample_period_s - delta;
    let excited = |omega: f64| {
        design
            .omegas
            .iter()
            .any(|w| (w - omega).abs() < 0.5 * delta)
    };
    let last = (highest / delta).floor().max(0.0) as i64;
    design
        .omegas
        .iter()
        .map(|&omega| {
            let centre = (omega / delta).round() as i64;
            nearest_free_lines(centre, last, &|j| excited(j as f64 * delta))
                .iter()
                .map(|&j| {
                    let line = j as f64 * delta;
                    (line, residual_sinusoid(&design.times, residual, line))
                })
                .collect()
        })
        .collect()
}

/// The [`LOCAL_LINES`] indices j ∈ [1, last] nearest `centre` with `excited(j)` false, the lower
/// first at equal distance; the search goes outward from `centre`, so it looks at no more than
/// those lines and the excited ones among them, however many lines the window has.
fn nearest_free_lines(centre: i64, last: i64, excited: &dyn Fn(i64) -> bool) -> Vec<i64> {
    let mut chosen = Vec::with_capacity(LOCAL_LINES);
    let reach = (centre - 1).max(last - centre).max(0);
    for distance in 1..=reach {
        for j in [centre - distance, centre + distance] {
            if chosen.len() < LOCAL_LINES && (1..=last).contains(&j) && !excited(j) {
                chosen.push(j);
            }
        }
        if chosen.len() == LOCAL_LINES {
            break;
        }
    }
    chosen
}

/// The largest content at 2ω and 3ω of a frequency (against its fundamental), at the sums and
/// differences of an axis' frequencies, and at the other axes' frequencies (both against the
/// axis' fundamentals) accepted as the response of a linear robot whose axes are decoupled: the
/// single-sine fit's harmonic limit, for all three.
pub const MAX_CONTENT_RATIO: f64 = 0.05;
/// Content counts against [`MAX_CONTENT_RATIO`] only beyond this many standard deviations of what
/// the noise alone puts there (4σ̂²/N per sinusoid fitted to the residual), so that a frequency the
/// robot barely passes is not refused for its noise.
pub const CONTENT_SIGMAS: f64 = 3.0;

/// Why a fitted flight is not the response of a linear, decoupled robot.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ResponseCheckError {
    #[error("axis {axis} at {omega} rad/s: its content at 2ω and 3ω is {percent:.3} % of the fundamental (at most 5 %): {}", advice(*unsettled, "the response is not linear (clipped, saturated or rate-limited); lower the amplitude"))]
    Harmonic {
        axis: usize,
        omega: f64,
        percent: f64,
        unsettled: bool,
    },
    #[error("axis {axis}: its content at the sums and differences of its frequencies is {percent:.3} % of its fundamentals (at most 5 %): {}", advice(*unsettled, "the response is not linear; lower the amplitude or fly fewer frequencies at once"))]
    Intermodulation {
        axis: usize,
        percent: f64,
        unsettled: bool,
    },
    #[error("axis {axis}: its content at the other axes' frequencies is {percent:.3} % of its own (at most 5 %): {}", advice(*unsettled, "the axes are coupled; fly them in separate flights"))]
    CrossAxis {
        axis: usize,
        percent: f64,
        unsettled: bool,
    },
}

/// What a refused flight's message advises: `otherwise`, and where the fit also moved with its
/// window's start ([`AxisFit::unsettled`]) the settle time, as a transient leaks into every line.
fn advice(unsettled: bool, otherwise: &str) -> String {
    if unsettled {
        format!("{otherwise}; but the fit also moves with the window's start, so a transient the settle time did not outlast may have put it there: lengthen the settle time (`min_settle`) first")
    } else {
        otherwise.to_string()
    }
}

impl MultisineFit {
    /// Refuses a flight whose fit shows a nonlinear or coupled response (each content ratio above
    /// [`MAX_CONTENT_RATIO`] and beyond [`CONTENT_SIGMAS`] of the noise's share), axis by axis.
    pub fn check_linear(&self, plan: &MultisinePlan) -> Result<(), ResponseCheckError> {
        let n = self.fitted_samples.max(1) as f64;
        for (axis, (fit, excitation)) in self.axes.iter().zip(&plan.axes).enumerate() {
            let noise = 4.0 * fit.residual_std.powi(2) / n;
            let fundamental = |i: usize| {
                let s = &fit.samples[i];
                (s.response[0].powi(2) + s.response[1].powi(2)) * excitation.amplitudes[i].powi(2)
            };
            let excess = |ratio: f64, energy: f64, sinusoids: usize| {
                ratio > MAX_CONTENT_RATIO
                    && ratio * ratio * energy > CONTENT_SIGMAS.powi(2) * sinusoids as f64 * noise
            };
            let own: f64 = (0..fit.samples.len()).map(fundamental).sum();
            for (i, sample) in fit.samples.iter().enumerate() {
                if excess(sample.harmonic_ratio, fundamental(i), 2) {
                    return Err(ResponseCheckError::Harmonic {
                        axis,
                        omega: sample.omega_rad_s,
                        percent: 100.0 * sample.harmonic_ratio,
                        unsettled: fit.unsettled,
                    });
                }
            }
            let k = fit.samples.len();
            if excess(fit.intermodulation_ratio, own, k * k.saturating_sub(1)) {
                return Err(ResponseCheckError::Intermodulation {
                    axis,
                    percent: 100.0 * fit.intermodulation_ratio,
                    unsettled: fit.unsettled,
                });
            }
            if excess(fit.cross_axis_ratio, own, fit.cross_axis.len()) {
                return Err(ResponseCheckError::CrossAxis {
                    axis,
                    percent: 100.0 * fit.cross_axis_ratio,
                    unsettled: fit.unsettled,
                });
            }
        }
        Ok(())
    }
}

/// √(part/whole) of two energies; ∞ when the whole vanishes, as in `fit_response`.
fn ratio(part: f64, whole: f64) -> f64 {
    if whole > 0.0 {
        (part / whole).sqrt()
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nearest unexcited lines, lower first at equal distance, within [1, last]; on a window
    /// of 10⁹ lines the search still looks at a handful.
    #[test]
    fn the_nearest_free_lines_go_outward_from_the_line() {
        let excited = |j: i64| (3..=5).contains(&j);
        assert_eq!(nearest_free_lines(4, 10, &excited), vec![2, 6, 1, 7]);
        assert_eq!(nearest_free_lines(5, 6, &excited), vec![6, 2, 1]);
        assert_eq!(nearest_free_lines(1, 1, &|_| false), Vec::<i64>::new());
        let looked = std::cell::Cell::new(0);
        let counting = |j: i64| {
            looked.set(looked.get() + 1);
            j == 500_000_000
        };
        assert_eq!(
            nearest_free_lines(500_000_000, 1_000_000_000, &counting),
            vec![499_999_999, 500_000_001, 499_999_998, 500_000_002]
        );
        assert!(looked.get() <= 4, "{}", looked.get());
    }
}
