//! The L∞ norm sup_ω |G(jω)| of a proper rational SISO system with no pole on the imaginary axis
//! (the H∞ norm when the system is stable), by the Bruinsma–Steinbuch (1990) iteration on the
//! imaginary-axis eigenvalues of a Hamiltonian matrix.
//!
//! For γ > |D|, γ = |G(jω)| exactly when jω is an eigenvalue of
//! H(γ) = [[A − B R⁻¹ D C, −γ B R⁻¹ Bᵀ], [γ Cᵀ R⁻¹ C, −Aᵀ + Cᵀ D R⁻¹ Bᵀ]], R = D² − γ².
//! The lower bound γ_lb is always a value |G(jω)| actually evaluated, so the result never
//! overestimates the norm; it stops when H((1 + 2ε) γ_lb) has no imaginary-axis eigenvalue.
//!
//! The eigenvalue test is not trusted alone: a pair of crossings close together (γ just below a
//! peak) is an ill-conditioned, nearly double eigenvalue, and an unstructured eigensolver may return
//! it off the axis, ending the iteration below the norm (seen by 1e-7 to 6 % on random systems of
//! order 5–10, and just above |D|). So the start is the scan's largest local maxima, each climbed to
//! its top, and the final point is climbed to the top of its peak: an early end then costs nothing
//! unless the highest peak was neither found by the scan nor by the Hamiltonian.

use nalgebra::DMatrix;
use serde::Serialize;

use num_complex::Complex64;

use crate::transfer_function::on_imaginary_axis;
use crate::{eigen, FrequencyResponse, LtiError, StateSpace, TransferFunction};

/// Options of the norm computation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormOptions {
    /// Relative tolerance ε: the result is within a factor (1 + 2ε) of the norm.
    pub relative_tolerance: f64,
    /// Iteration limit of the Hamiltonian loop (it converges quadratically, in a handful).
    pub max_iterations: usize,
}

impl Default for NormOptions {
    fn default() -> Self {
        Self {
            relative_tolerance: 1e-10,
            max_iterations: 60,
        }
    }
}

/// Where the supremum is attained.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", content = "omega_rad_s", rename_all = "snake_case")]
pub enum PeakFrequency {
    /// At ω = 0.
    Zero,
    /// At a finite ω > 0, in rad/s.
    Finite(f64),
    /// Approached as ω → ∞ (the value is |D|).
    Infinite,
}

impl PeakFrequency {
    /// The peak frequency in rad/s, `None` for ∞.
    pub fn omega_rad_s(&self) -> Option<f64> {
        match *self {
            Self::Zero => Some(0.0),
            Self::Finite(w) => Some(w),
            Self::Infinite => None,
        }
    }
}

impl std::fmt::Display for PeakFrequency {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Zero => write!(f, "0 rad/s"),
            Self::Finite(w) => write!(f, "{w:.6} rad/s"),
            Self::Infinite => write!(f, "∞"),
        }
    }
}

/// The L∞ norm of a rational system.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LinfNorm {
    /// sup_ω |G(jω)|.
    pub value: f64,
    /// Where it is attained.
    pub peak: PeakFrequency,
    /// Whether every pole lies in the open left half-plane (then this is the H∞ norm).
    pub stable: bool,
    /// Hamiltonian eigenvalue problems solved.
    pub iterations: usize,
}

/// L∞ norm of a proper rational transfer function (delay zero: Padé-approximate it first).
pub fn linf_norm(tf: &TransferFunction, options: NormOptions) -> Result<LinfNorm, LtiError> {
    if tf.delay() != 0.0 {
        return Err(LtiError::DelayNotRational { delay: tf.delay() });
    }
    if !tf.is_proper() {
        return Err(LtiError::Improper {
            numerator_degree: tf.num().degree(),
            denominator_degree: tf.den().degree(),
        });
    }
    if !(tf.num().is_finite() && tf.den().is_finite()) {
        return Err(LtiError::NonFiniteResult {
            what: "a coefficient of the rational model".into(),
        });
    }
    // Poles and zeros are computed once: each is an eigenvalue problem.
    let poles = tf.poles();
    if poles.iter().any(|p| !p.re.is_finite() || !p.im.is_finite()) {
        return Err(LtiError::EigenvalueFailure { size: poles.len() });
    }
    if let Some(pole) = poles.iter().find(|p| on_imaginary_axis(**p)) {
        return Err(LtiError::PoleOnImaginaryAxis { pole: *pole });
    }
    let zeros = tf.zeros();
    let stable = poles.iter().all(|p| p.re < 0.0);
    let d = tf.high_frequency_gain().unwrap_or(f64::NAN);
    if !d.is_finite() {
        return Err(non_finite_norm());
    }
    let magnitude = |w: f64| tf.rational_response(w).norm();

    if tf.is_zero() || tf.den().degree() == 0 {
        return Ok(LinfNorm {
            value: d.abs(),
            peak: PeakFrequency::Zero,
            stable,
            iterations: 0,
        });
    }

    // Initial lower bound: ω = 0, ω = ∞, and a coarse logarithmic scan (with the pole
    // frequencies) spanning a decade beyond every pole and zero. Starting near the peak keeps γ
    // away from |D|, where R = D² − γ² vanishes and the Hamiltonian is ill-conditioned.
    // Candidates that are not numbers (a removable 0/0) are never offered: `offer` ignores NaN.
    let mut best = Candidate {
        value: 0.0,
        peak: PeakFrequency::Zero,
    };
    best.offer(magnitude(0.0), PeakFrequency::Zero);
    best.offer(d.abs(), PeakFrequency::Infinite);
    let mut scan = scan_frequencies(&poles, &zeros);
    scan.sort_by(f64::total_cmp);
    let scan_values: Vec<f64> = scan.iter().map(|&w| magnitude(w)).collect();
    for (&w, &value) in scan.iter().zip(&scan_values) {
        best.offer(value, PeakFrequency::Finite(w));
    }
    // Climb the largest local maxima of the scan to their tops (a peak narrower than the scan
    // spacing, or beyond its ends, is sampled far below its top).
    let mut maxima: Vec<usize> = (0..scan.len())
        .filter(|&i| {
            (i == 0 || scan_values[i] >= scan_values[i - 1])
                && (i + 1 == scan.len() || scan_values[i] >= scan_values[i + 1])
        })
        .collect();
    maxima.sort_by(|&a, &b| scan_values[b].total_cmp(&scan_values[a]));
    for &i in maxima.iter().take(REFINED_SCAN_MAXIMA) {
        let (w, value) = climb_to_local_maximum(&magnitude, scan[i]);
        best.offer(value, PeakFrequency::Finite(w));
    }

    if !best.value.is_finite() {
        return Err(non_finite_norm());
    }
    let ss = StateSpace::from_roots(tf, &poles, &zeros);
    let epsilon = options.relative_tolerance.max(1e-15);
    let mut iterations = 0;
    while iterations < options.max_iterations && best.value > 0.0 {
        iterations += 1;
        let gamma = (1.0 + 2.0 * epsilon) * best.value;
        let crossings = imaginary_eigenvalues(&hamiltonian(&ss, gamma));
        if crossings.is_empty() {
            break;
        }
        let before = best.value;
        for pair in crossings.windows(2) {
            let mid = 0.5 * (pair[0] + pair[1]);
            best.offer(magnitude(mid), PeakFrequency::Finite(mid));
        }
        if crossings.len() == 1 {
            // A lone crossing: the excess lies between it and 0 or ∞; probe both sides.
            best.offer(
                magnitude(0.5 * crossings[0]),
                PeakFrequency::Finite(0.5 * crossings[0]),
            );
            best.offer(
                magnitude(2.0 * crossings[0]),
                PeakFrequency::Finite(2.0 * crossings[0]),
            );
        }
        if best.value <= before * (1.0 + epsilon) {
            break;
        }
    }

    if let PeakFrequency::Finite(w) = best.peak {
        let (w_refined, value) = climb_to_local_maximum(&magnitude, w);
        best.offer(value, PeakFrequency::Finite(w_refined));
    }
    if !best.value.is_finite() {
        return Err(non_finite_norm());
    }
    Ok(LinfNorm {
        value: best.value,
        peak: best.peak,
        stable,
        iterations,
    })
}

fn non_finite_norm() -> LtiError {
    LtiError::NonFiniteResult {
        what: "sup |G(jω)|".into(),
    }
}

/// Points per decade of the initial scan.
const SCAN_POINTS_PER_DECADE: f64 = 24.0;

/// Local maxima of the initial scan climbed to their tops before the Hamiltonian iteration.
const REFINED_SCAN_MAXIMA: usize = 3;

/// How far (in ln ω) a climb may travel from its start: four decades.
const MAX_CLIMB: f64 = 4.0 * std::f64::consts::LN_10;

/// The frequencies of the initial scan: every pole's |p| and |Im p|, and a logarithmic grid from a
/// decade below the slowest to a decade above the fastest pole or zero.
fn scan_frequencies(poles: &[Complex64], zeros: &[Complex64]) -> Vec<f64> {
    let mut characteristic: Vec<f64> = poles
        .iter()
        .chain(zeros)
        .flat_map(|z| [z.norm(), z.im.abs()])
        .filter(|w| w.is_finite() && *w > 0.0)
        .collect();
    if characteristic.is_empty() {
        return Vec::new();
    }
    let low = characteristic.iter().copied().fold(f64::INFINITY, f64::min) / 10.0;
    let high = characteristic.iter().copied().fold(0.0, f64::max) * 10.0;
    let (low, high) = (low.max(f64::MIN_POSITIVE), high.min(f64::MAX));
    let count = ((high / low).log10() * SCAN_POINTS_PER_DECADE).ceil() + 1.0;
    characteristic.extend(crate::log_space(
        low,
        high,
        count.clamp(2.0, 2000.0) as usize,
    ));
    characteristic
}

/// The top of the peak of `f` on which `omega` (> 0) lies; returns (ω, value), never a value below
/// f(omega). Uphill steps on ln ω, doubling from 1e-4, until the value stops rising (or the climb
/// has covered [`MAX_CLIMB`]); then golden-section search on the last bracket.
pub(crate) fn climb_to_local_maximum(f: &dyn Fn(f64) -> f64, omega: f64) -> (f64, f64) {
    let start = omega.ln();
    let mut best = (omega, f(omega));
    let mut step = 1e-4;
    let (left, right) = (f((start - step).exp()), f((start + step).exp()));
    // f64::max ignores a NaN side; a NaN start climbs nowhere.
    let higher = left.max(right);
    let (low, high) = if higher.is_nan() || best.1.is_nan() || higher <= best.1 {
        (start - step, start + step)
    } else {
        let direction = if right > left || left.is_nan() {
            1.0
        } else {
            -1.0
        };
        let (mut previous, mut current) = (start, start + direction * step);
        best = (current.exp(), higher);
        loop {
            step *= 2.0;
            let next = current + direction * step;
            let value = f(next.exp());
            let rising = value > best.1;
            if rising {
                best = (next.exp(), value);
            }
            if !rising || (next - start).abs() > MAX_CLIMB {
                break if direction > 0.0 {
                    (previous, next)
                } else {
                    (next, previous)
                };
            }
            previous = current;
            current = next;
        }
    };
    let (w, value) = golden_section_max(f, low.exp(), high.exp(), 1e-13);
    if value > best.1 {
        (w, value)
    } else {
        best
    }
}

/// Golden-section maximisation of `f` on [a, b] (on ln ω) to a relative width `tolerance`.
pub(crate) fn golden_section_max(
    f: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    tolerance: f64,
) -> (f64, f64) {
    let (x, value) = golden_section_maximum(
        &|x: f64| f(x.exp()),
        a.max(f64::MIN_POSITIVE).ln(),
        b.ln(),
        tolerance,
    );
    (x.exp(), value)
}

/// Golden-section search for the maximum of `f` on [lo, hi] until the bracket is narrower than
/// `width` (at most 200 steps); returns the best point evaluated and its value.
pub fn golden_section_maximum(
    f: &dyn Fn(f64) -> f64,
    mut lo: f64,
    mut hi: f64,
    width: f64,
) -> (f64, f64) {
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - ratio * (hi - lo);
    let mut x2 = lo + ratio * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    let mut best = if f1 > f2 { (x1, f1) } else { (x2, f2) };
    for _ in 0..200 {
        if (hi - lo).abs() <= width {
            break;
        }
        if f1 > f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - ratio * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + ratio * (hi - lo);
            f2 = f(x2);
        }
        for (x, fx) in [(x1, f1), (x2, f2)] {
            if fx > best.1 {
                best = (x, fx);
            }
        }
    }
    best
}

struct Candidate {
    value: f64,
    peak: PeakFrequency,
}

impl Candidate {
    fn offer(&mut self, value: f64, peak: PeakFrequency) {
        if value > self.value {
            self.value = value;
            self.peak = peak;
        }
    }
}

/// H(γ) for the realisation; γ > |D| is required (R = D² − γ² < 0).
fn hamiltonian(ss: &StateSpace, gamma: f64) -> DMatrix<f64> {
    let n = ss.order();
    let r = ss.d * ss.d - gamma * gamma;
    let (a, b, c, d) = (&ss.a, &ss.b, &ss.c, ss.d);
    let ct = c.transpose();
    let bt = b.transpose();
    let top_left = a - (b * &ct) * (d / r);
    let top_right = (b * &bt) * (-gamma / r);
    let bottom_left = (c * &ct) * (gamma / r);
    let bottom_right = -a.transpose() + (c * &bt) * (d / r);
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&top_left);
    h.view_mut((0, n), (n, n)).copy_from(&top_right);
    h.view_mut((n, 0), (n, n)).copy_from(&bottom_left);
    h.view_mut((n, n), (n, n)).copy_from(&bottom_right);
    h
}

/// Sorted positive frequencies ω of the eigenvalues of H lying on the imaginary axis.
/// The tolerance is generous: a spurious crossing costs one evaluation, a missed one a wrong norm.
fn imaginary_eigenvalues(h: &DMatrix<f64>) -> Vec<f64> {
    let scale = h.amax().max(1e-300);
    let mut omegas: Vec<f64> = eigen::eigenvalues(h)
        .into_iter()
        .filter(|z| z.im >= 0.0 && z.re.abs() <= 1e-8 * z.norm().max(1e-6 * scale))
        .map(|z| z.im)
        .collect();
    omegas.sort_by(f64::total_cmp);
    omegas
}

/// Dense-grid maximum of |G(jω)| on `grid` (a reference for tests and checks).
pub fn grid_maximum(system: &dyn FrequencyResponse, grid: &[f64]) -> (f64, f64) {
    grid.iter()
        .map(|&w| (w, system.magnitude(w)))
        .fold(
            (0.0, f64::NEG_INFINITY),
            |acc, x| if x.1 > acc.1 { x } else { acc },
        )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn norm(num: &[f64], den: &[f64]) -> LinfNorm {
        linf_norm(
            &TransferFunction::new(num, den, 0.0).unwrap(),
            NormOptions::default(),
        )
        .unwrap()
    }

    #[test]
    fn resonant_second_order() {
        // 16/(s² + 0.4 s + 16): ζ = 0.05, peak 1/(2ζ√(1−ζ²)) at ω = 4√(1 − 2ζ²).
        let zeta: f64 = 0.05;
        let result = norm(&[16.0], &[1.0, 0.4, 16.0]);
        assert_relative_eq!(
            result.value,
            1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt()),
            max_relative = 1e-12
        );
        let w = result.peak.omega_rad_s().unwrap();
        assert_relative_eq!(
            w,
            4.0 * (1.0 - 2.0 * zeta * zeta).sqrt(),
            max_relative = 1e-6
        );
        assert!(result.stable);
    }

    #[test]
    fn peaks_at_zero_and_infinity() {
        let low_pass = norm(&[3.0], &[0.5, 1.0]);
        assert_relative_eq!(low_pass.value, 3.0, max_relative = 1e-14);
        assert_eq!(low_pass.peak, PeakFrequency::Zero);
        let high = norm(&[2.0, 1.0], &[1.0, 1.0]);
        assert_relative_eq!(high.value, 2.0, max_relative = 1e-14);
        assert_eq!(high.peak, PeakFrequency::Infinite);
    }

    #[test]
    fn unstable_but_axis_free_and_axis_poles() {
        let unstable = norm(&[1.0], &[1.0, -1.0]);
        assert_relative_eq!(unstable.value, 1.0, max_relative = 1e-14);
        assert!(!unstable.stable);
        let oscillator = TransferFunction::new(&[1.0], &[1.0, 0.0, 4.0], 0.0).unwrap();
        assert!(matches!(
            linf_norm(&oscillator, NormOptions::default()),
            Err(LtiError::PoleOnImaginaryAxis { .. })
        ));
    }

    #[test]
    fn hamiltonian_has_imaginary_eigenvalue_at_a_level_crossing() {
        let tf = TransferFunction::new(&[1.0, 2.0], &[1.0, 0.3, 9.0, 1.0], 0.0).unwrap();
        let ss = StateSpace::from_transfer_function(&tf).unwrap();
        let w0 = 1.7;
        let gamma = tf.rational_response(w0).norm();
        let crossings = imaginary_eigenvalues(&hamiltonian(&ss, gamma));
        assert!(
            crossings.iter().any(|w| (w - w0).abs() < 1e-8),
            "{crossings:?}"
        );
    }
}
