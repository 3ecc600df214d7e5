//! The trajectory-aware (spectral) bound of Theorem 1 and the energy of y_d outside the band W.
//!
//! # The signal and its spectrum
//!
//! A sampled signal y_k = y(kΔt), k = 0 … N − 1 (units of y, e.g. m; Δt in s), is taken to be its
//! **zero-order-hold interpolant** y_h(t) = y_k on [kΔt, (k + 1)Δt), zero outside [0, NΔt). That is
//! the signal [`shareguard_lti::simulate`] feeds to a system, so the simulated error is E y_h, and
//! it is the continuous signal whose norm is exactly the sampled one:
//! ‖y_h‖₂² = ∫ y_h² dt = Σ y_k² Δt (units² · s). Its Fourier transform, for every ω ∈ ℝ (rad/s),
//!
//! Y_h(jω) = Δt · sinc(ωΔt/2) · e^{−jωΔt/2} · Σ_k y_k e^{−jωkΔt},   sinc(x) = sin(x)/x,
//!
//! (units · s) is exact: there is no aliasing to account for, the energy beyond the Nyquist
//! frequency π/Δt (the staircase's, about (Δt²/12)‖ẏ‖₂² for a smooth y) is simply energy outside
//! W, and Parseval holds on the whole axis, (1/2π) ∫_ℝ |Y_h|² dω = Σ y_k² Δt.
//! [`Interpolant::Samples`] gives the bare sum Y_d(jω) = Δt Σ_k y_k e^{−jωkΔt} instead: the
//! transform of the band-limited interpolant, with (1/2π) ∫_{−π/Δt}^{π/Δt} |Y_d|² dω = Σ y_k² Δt;
//! |Y_h| = |sinc(ωΔt/2)| |Y_d| ≤ |Y_d|.
//!
//! # The bound
//!
//! Theorem 1's setting: e = E y_h with E = G_s⁻¹G_t − 1 stable and the exact inverse, from rest
//! (zero initial conditions, y_h = 0 before t = 0). e on [0, T] is part of e on [0, ∞), so with
//! Parseval and the symmetry |Y(−jω)| = |Y(jω)|, |E(−jω)| = |E(jω)| of real signals and systems,
//!
//! ‖e_[0,T]‖₂² ≤ ‖E y_h‖₂² = (1/π) ∫_0^∞ |E(jω)|² |Y_h(jω)|² dω
//!            ≤ (1/π) ∫_W U(ω)² |Y_h|² dω + S² · (1/π) ∫_{ℝ₊∖W} |Y_h|² dω
//!
//! whenever U(ω) ≥ |E(jω)| on W = [ω_min, ω_max] and S ≥ sup_{ω ≥ 0, ω ∉ W} |E(jω)| (up to ω → ∞).
//! The last integral is the out-of-band energy ‖y_h‖₂² − (1/π) ∫_W |Y_h|² dω. Without an S the
//! out-of-band part is not covered: [`SpectralBound::combined`] is then `None` and a caller must
//! not certify (it refuses, or the out-of-band fraction is under its documented threshold and it
//! says so); it must never drop that part silently.
//!
//! # Making the computed integrals bounds
//!
//! |Y_h| is evaluated on a uniform grid over W with spacing h = 2π/(m T_y), T_y the length of the
//! support of y (first to last non-zero sample), m = [`SpectralOptions::points_per_resolution`].
//! Between grid points |Y_h| is bounded rigorously: Y_h is the transform of a signal supported on
//! [a, b], so for c = (a + b)/2, |d/dω (e^{jωc} Y_h)| ≤ ∫ |t − c| |y_h(t)| dt =: L, and |Y_h| is
//! L-Lipschitz. On a half cell of width h/2 next to a grid value |Y_i|,
//! ∫ (max(0, |Y_i| − Ls))² ds ≤ ∫ |Y_h|² ≤ ∫ (|Y_i| + Ls)² ds (closed forms below). U is taken at
//! the cell's two ends and its middle and the largest value used for the whole cell (an upper bound
//! of U on the cell whenever U has no spike narrower than h/2, which holds for a GP's μ + 3σ with
//! length scales ≫ h and for any rational |E| with poles farther than h from the axis). So the
//! in-band bound and the out-of-band energy are upper bounds of the exact integrals, not estimates;
//! the quadrature's own size is reported ([`SpectralBound::in_band_estimate`], the trapezoidal
//! value) so a caller can see how much slack the grid adds (about 1/m relative at a spectral peak).
//!
//! The sampled error norm √(Σ e_k² Δt) that a simulation or a log gives is a Riemann sum of
//! ‖e_[0,T]‖₂; for e varying slowly on the scale of Δt (ω_max Δt ≪ 1) the two differ by
//! O(ω_max Δt) relative at most, and far less on average.
//!
//! # Work
//!
//! Evaluating |Y_h| costs (non-zero samples) × (grid points) complex multiply-adds; both factors
//! and their product are checked against [`MAX_SPECTRUM_GRID_POINTS`] and
//! [`MAX_SPECTRUM_EVALUATIONS`] (and the samples against [`limits::MAX_SIGNAL_SAMPLES`]) before
//! anything is allocated.

use rayon::prelude::*;
use shareguard_lti::Complex64;

use crate::limits::{self, MAX_FREQUENCY_RAD_S, MAX_SIGNAL_SAMPLES, MIN_SAMPLE_PERIOD_S};
use crate::text::number;

/// Frequencies of one spectrum's grid over W (8 MB of f64 for frequencies and magnitudes).
pub const MAX_SPECTRUM_GRID_POINTS: usize = 1_000_000;

/// Samples × grid points of one spectrum (about a second of one core per 10⁸).
pub const MAX_SPECTRUM_EVALUATIONS: usize = 400_000_000;

/// Grid points per resolution 2π/T_y when not told otherwise.
pub const DEFAULT_POINTS_PER_RESOLUTION: usize = 32;

/// The smallest `points_per_resolution` accepted.
pub const MIN_POINTS_PER_RESOLUTION: usize = 2;
/// The largest `points_per_resolution` accepted.
pub const MAX_POINTS_PER_RESOLUTION: usize = 1024;

/// Samples between exact re-evaluations of the phasor e^{−jωkΔt} (the recurrence in between
/// loses about 1e-16 per step).
const RESYNC: usize = 256;

/// Which continuous signal the samples stand for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolant {
    /// Y_d(jω) = Δt Σ y_k e^{−jωkΔt} (the band-limited interpolant, periodic in ω).
    Samples,
    /// Y_h(jω) = Y_d(jω) · sinc(ωΔt/2) · e^{−jωΔt/2}, the zero-order hold (what is simulated).
    ZeroOrderHold,
}

/// How finely the band is gridded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralOptions {
    /// m: grid points per 2π/T_y rad/s (T_y the support of the signal), from 2 to 1024.
    pub points_per_resolution: usize,
}

impl Default for SpectralOptions {
    fn default() -> Self {
        Self {
            points_per_resolution: DEFAULT_POINTS_PER_RESOLUTION,
        }
    }
}

/// A spectrum, a band or an upper band that is refused, with what to change.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpectralError {
    #[error("the signal is empty: give at least one sample")]
    Empty,
    #[error("{0} samples exceed the limit of {MAX_SIGNAL_SAMPLES} per signal: shorten the signal or lengthen the sample period")]
    TooManySamples(usize),
    #[error("sample {index} is not a finite number: every sample must be finite")]
    NonFiniteSample { index: usize },
    #[error("sample period {} s is invalid: give a finite period of at least {MIN_SAMPLE_PERIOD_S:e} s", number(*.0))]
    SamplePeriod(f64),
    #[error("band [{}, {}] rad/s is invalid: give 0 ≤ ω_min < ω_max ≤ {MAX_FREQUENCY_RAD_S:e} rad/s", number(*.low), number(*.high))]
    Band { low: f64, high: f64 },
    #[error("frequency {} rad/s is invalid: give finite frequencies with |ω| ≤ {MAX_FREQUENCY_RAD_S:e} rad/s", number(*.0))]
    Frequency(f64),
    #[error("points_per_resolution {0} is out of range: give {MIN_POINTS_PER_RESOLUTION} to {MAX_POINTS_PER_RESOLUTION}")]
    PointsPerResolution(usize),
    #[error("{points:.3e} grid points over the band exceed the limit of {MAX_SPECTRUM_GRID_POINTS}: narrow the band, shorten the signal or lower points_per_resolution")]
    TooManyGridPoints { points: f64 },
    #[error("{samples} samples × {points} grid points = {work:.3e} evaluations exceed the limit of {MAX_SPECTRUM_EVALUATIONS:e}: narrow the band, shorten the signal or lengthen the sample period")]
    TooMuchWork {
        samples: usize,
        points: usize,
        work: f64,
    },
    #[error("the upper band U({} rad/s) = {} is not a finite non-negative number", number(*.omega), number(*.value))]
    Upper { omega: f64, value: f64 },
    #[error("the out-of-band upper value {} is not a finite non-negative number", number(*.0))]
    OutsideUpper(f64),
    #[error("the spectrum is not a finite number: the signal's values are beyond double precision")]
    NonFinite,
}

fn check_signal(samples: &[f64], sample_period: f64) -> Result<(), SpectralError> {
    if samples.is_empty() {
        return Err(SpectralError::Empty);
    }
    if samples.len() > MAX_SIGNAL_SAMPLES {
        return Err(SpectralError::TooManySamples(samples.len()));
    }
    if !(sample_period.is_finite() && sample_period >= MIN_SAMPLE_PERIOD_S) {
        return Err(SpectralError::SamplePeriod(sample_period));
    }
    if let Some(index) = samples.iter().position(|y| !y.is_finite()) {
        return Err(SpectralError::NonFiniteSample { index });
    }
    // Keep N·Δt inside the limits' horizon so every time below is representable.
    limits::checked_sample_count(samples.len() as f64 * sample_period, sample_period)
        .map_err(|_| SpectralError::SamplePeriod(sample_period))?;
    Ok(())
}

fn check_work(samples: usize, points: f64) -> Result<usize, SpectralError> {
    if !(points.is_finite() && points <= MAX_SPECTRUM_GRID_POINTS as f64) {
        return Err(SpectralError::TooManyGridPoints { points });
    }
    let points = points as usize;
    let work = samples as f64 * points as f64;
    if work > MAX_SPECTRUM_EVALUATIONS as f64 {
        return Err(SpectralError::TooMuchWork {
            samples,
            points,
            work,
        });
    }
    Ok(points)
}

/// Σ_{k ∈ range} y_k e^{−jω t_k}, t_k = kΔt, by a phasor recurrence re-synchronised every
/// [`RESYNC`] samples.
fn phasor_sum(samples: &[f64], first: usize, sample_period: f64, omega: f64) -> Complex64 {
    let (s, c) = (-omega * sample_period).sin_cos();
    let step = Complex64::new(c, s);
    let mut total = Complex64::new(0.0, 0.0);
    for (block, chunk) in samples.chunks(RESYNC).enumerate() {
        let k0 = first + block * RESYNC;
        let (s0, c0) = (-omega * k0 as f64 * sample_period).sin_cos();
        let mut phasor = Complex64::new(c0, s0);
        for &y in chunk {
            total += phasor * y;
            phasor *= step;
        }
    }
    total
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// The transform of `samples` (every `sample_period` s, from t = 0) at each ω of `omegas` (rad/s),
/// as [`Interpolant`] says; units of y times s. Refused before any work: more than
/// [`limits::MAX_SIGNAL_SAMPLES`] samples, more than [`MAX_SPECTRUM_GRID_POINTS`] frequencies or
/// samples × frequencies beyond [`MAX_SPECTRUM_EVALUATIONS`]; a non-finite sample or frequency.
pub fn transform(
    samples: &[f64],
    sample_period: f64,
    omegas: &[f64],
    interpolant: Interpolant,
) -> Result<Vec<Complex64>, SpectralError> {
    check_signal(samples, sample_period)?;
    check_work(samples.len(), omegas.len() as f64)?;
    if let Some(&omega) = omegas
        .iter()
        .find(|w| !(w.is_finite() && w.abs() <= MAX_FREQUENCY_RAD_S))
    {
        return Err(SpectralError::Frequency(omega));
    }
    let values: Vec<Complex64> = omegas
        .par_iter()
        .map(|&omega| {
            let sum = phasor_sum(samples, 0, sample_period, omega) * sample_period;
            match interpolant {
                Interpolant::Samples => sum,
                Interpolant::ZeroOrderHold => {
                    let half = omega * sample_period / 2.0;
                    let (s, c) = (-half).sin_cos();
                    sum * sinc(half) * Complex64::new(c, s)
                }
            }
        })
        .collect();
    if values.iter().any(|v| !(v.re.is_finite() && v.im.is_finite())) {
        return Err(SpectralError::NonFinite);
    }
    Ok(values)
}

/// |Y_h| of a signal on a uniform grid over a band W (ω ≥ 0; the negative side is its mirror), with
/// what it takes to bound the integrals between the grid points.
#[derive(Clone, Debug, PartialEq)]
pub struct BandSpectrum {
    /// ω_min, ω_max in rad/s.
    pub band: (f64, f64),
    /// Grid ω_0 = ω_min < … < ω_n = ω_max, rad/s (uniform).
    pub omegas: Vec<f64>,
    /// |Y_h(jω_i)|, units of y times s.
    pub magnitudes: Vec<f64>,
    /// L, the Lipschitz constant of |Y_h| in ω (units of y times s²).
    pub lipschitz: f64,
    /// ‖y_h‖₂² = Σ y_k² Δt (units² · s).
    pub energy: f64,
    /// N Δt, s.
    pub duration_s: f64,
    pub sample_period_s: f64,
}

/// Energy of y in the band: upper and lower bounds and the trapezoidal estimate, all of
/// (1/π) ∫_W |Y_h|² dω (units² · s).
#[derive(Clone, Copy, Debug, PartialEq)]
struct InBand {
    lower: f64,
    estimate: f64,
    upper: f64,
}

/// The fraction of ‖y_h‖₂² outside W (both signs of ω, and beyond the Nyquist frequency).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfBand {
    /// Trapezoidal estimate, in [0, 1].
    pub fraction: f64,
    /// An upper bound of the exact fraction (from the lower bound of the in-band energy): the
    /// value a soundness threshold must be compared with.
    pub fraction_upper: f64,
}

/// The spectral bound and its parts; every norm in units of y times √s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralBound {
    /// ((1/2π) ∫_{±W} U² |Y_h|² dω)^½, an upper bound of the exact integral (see the module).
    pub in_band: f64,
    /// The same by the trapezoidal rule with U at the grid points: what the grid's slack is
    /// measured against (not a bound).
    pub in_band_estimate: f64,
    /// The energy outside W, as a fraction of ‖y_h‖₂².
    pub out_of_band: OutOfBand,
    /// ‖y_h‖₂ = √(Σ y_k² Δt).
    pub norm: f64,
    /// (in_band² + S² · fraction_upper · ‖y_h‖₂²)^½ when an S ≥ sup_{ω∉W} |E(jω)| was given, else
    /// `None`: the out-of-band part is then not covered and nothing may be certified from it.
    pub combined: Option<f64>,
}

/// ∫_0^w (a + L s)² ds.
fn square_integral_up(a: f64, lipschitz: f64, w: f64) -> f64 {
    a * a * w + a * lipschitz * w * w + lipschitz * lipschitz * w * w * w / 3.0
}

/// ∫_0^w max(0, a − L s)² ds.
fn square_integral_down(a: f64, lipschitz: f64, w: f64) -> f64 {
    if lipschitz <= 0.0 {
        return a * a * w;
    }
    let w = w.min(a / lipschitz);
    a * a * w - a * lipschitz * w * w + lipschitz * lipschitz * w * w * w / 3.0
}

impl BandSpectrum {
    /// Grids W = [`low`, `high`] (rad/s, 0 ≤ low < high ≤ MAX_FREQUENCY_RAD_S) with spacing at most
    /// 2π/(m T_y) and evaluates |Y_h| there; refused before the work as [`transform`] is.
    pub fn new(
        samples: &[f64],
        sample_period: f64,
        low: f64,
        high: f64,
        options: SpectralOptions,
    ) -> Result<Self, SpectralError> {
        check_signal(samples, sample_period)?;
        if !(low.is_finite()
            && high.is_finite()
            && low >= 0.0
            && low < high
            && high <= MAX_FREQUENCY_RAD_S)
        {
            return Err(SpectralError::Band { low, high });
        }
        let m = options.points_per_resolution;
        if !(MIN_POINTS_PER_RESOLUTION..=MAX_POINTS_PER_RESOLUTION).contains(&m) {
            return Err(SpectralError::PointsPerResolution(m));
        }
        let energy: f64 = samples.iter().map(|y| y * y).sum::<f64>() * sample_period;
        if !energy.is_finite() {
            return Err(SpectralError::NonFinite);
        }
        let duration_s = samples.len() as f64 * sample_period;
        let first = samples.iter().position(|&y| y != 0.0);
        let last = samples.iter().rposition(|&y| y != 0.0);
        let (first, last) = match (first, last) {
            (Some(f), Some(l)) => (f, l),
            _ => {
                // y = 0: no energy anywhere.
                return Ok(Self {
                    band: (low, high),
                    omegas: vec![low, high],
                    magnitudes: vec![0.0, 0.0],
                    lipschitz: 0.0,
                    energy: 0.0,
                    duration_s,
                    sample_period_s: sample_period,
                });
            }
        };
        let support = &samples[first..=last];
        let start = first as f64 * sample_period;
        let end = (last + 1) as f64 * sample_period;
        let support_s = end - start;
        let centre = (start + end) / 2.0;
        // L = Σ |y_k| ∫_{t_k}^{t_k+Δt} |t − c| dt.
        let lipschitz: f64 = support
            .iter()
            .enumerate()
            .map(|(i, y)| {
                let a = (first + i) as f64 * sample_period - centre;
                let b = a + sample_period;
                let integral = if a >= 0.0 || b <= 0.0 {
                    (b * b - a * a).abs() / 2.0
                } else {
                    (a * a + b * b) / 2.0
                };
                y.abs() * integral
            })
            .sum();
        let spacing = 2.0 * std::f64::consts::PI / (m as f64 * support_s);
        let cells = ((high - low) / spacing).ceil().max(1.0);
        let cells = check_work(support.len(), cells + 1.0)? - 1;
        let omegas: Vec<f64> = (0..=cells)
            .map(|i| {
                if i == cells {
                    high
                } else {
                    low + (high - low) * i as f64 / cells as f64
                }
            })
            .collect();
        let magnitudes: Vec<f64> = omegas
            .par_iter()
            .map(|&omega| {
                let half = omega * sample_period / 2.0;
                (phasor_sum(support, first, sample_period, omega) * sample_period).norm()
                    * sinc(half).abs()
            })
            .collect();
        if !lipschitz.is_finite() || magnitudes.iter().any(|v| !v.is_finite()) {
            return Err(SpectralError::NonFinite);
        }
        Ok(Self {
            band: (low, high),
            omegas,
            magnitudes,
            lipschitz,
            energy,
            duration_s,
            sample_period_s: sample_period,
        })
    }

    /// Grid spacing h, rad/s.
    pub fn spacing(&self) -> f64 {
        self.omegas[1] - self.omegas[0]
    }

    /// Energy in W per cell: (lower, estimate, upper) of (1/π) ∫_cell |Y_h|² dω, and the cell's
    /// three U points if asked.
    fn cells(&self) -> impl Iterator<Item = (usize, InBand)> + '_ {
        let l = self.lipschitz;
        self.magnitudes.windows(2).enumerate().map(move |(i, pair)| {
            let h = self.omegas[i + 1] - self.omegas[i];
            let (a, b) = (pair[0], pair[1]);
            let pi = std::f64::consts::PI;
            let cell = InBand {
                lower: (square_integral_down(a, l, h / 2.0) + square_integral_down(b, l, h / 2.0))
                    / pi,
                estimate: (a * a + b * b) * h / 2.0 / pi,
                upper: (square_integral_up(a, l, h / 2.0) + square_integral_up(b, l, h / 2.0))
                    / pi,
            };
            (i, cell)
        })
    }

    fn in_band(&self) -> InBand {
        self.cells().fold(
            InBand {
                lower: 0.0,
                estimate: 0.0,
                upper: 0.0,
            },
            |sum, (_, c)| InBand {
                lower: sum.lower + c.lower,
                estimate: sum.estimate + c.estimate,
                upper: sum.upper + c.upper,
            },
        )
    }

    /// The fraction of ‖y_h‖₂² outside W (ω of both signs; 0 for a zero signal).
    pub fn energy_outside(&self) -> OutOfBand {
        if self.energy <= 0.0 {
            return OutOfBand {
                fraction: 0.0,
                fraction_upper: 0.0,
            };
        }
        let inside = self.in_band();
        OutOfBand {
            fraction: (1.0 - inside.estimate / self.energy).clamp(0.0, 1.0),
            fraction_upper: (1.0 - inside.lower / self.energy).clamp(0.0, 1.0),
        }
    }

    /// The spectral bound with `upper` = U(ω) ≥ |E(jω)| on W (called at the grid points and the
    /// cells' middles, ω in rad/s) and, optionally, `outside` = S ≥ sup_{ω ≥ 0, ω ∉ W} |E(jω)|
    /// (including ω → ∞). See the module for the theorem and why each part is an upper bound.
    pub fn spectral_bound(
        &self,
        upper: impl Fn(f64) -> f64 + Sync,
        outside: Option<f64>,
    ) -> Result<SpectralBound, SpectralError> {
        if let Some(s) = outside {
            if !(s.is_finite() && s >= 0.0) {
                return Err(SpectralError::OutsideUpper(s));
            }
        }
        let checked = |omega: f64| {
            let value = upper(omega);
            if value.is_finite() && value >= 0.0 {
                Ok(value)
            } else {
                Err(SpectralError::Upper { omega, value })
            }
        };
        let at_points = self
            .omegas
            .par_iter()
            .map(|&w| checked(w))
            .collect::<Result<Vec<f64>, _>>()?;
        let at_middles = self
            .omegas
            .par_windows(2)
            .map(|w| checked((w[0] + w[1]) / 2.0))
            .collect::<Result<Vec<f64>, _>>()?;
        let (mut bound, mut estimate) = (0.0, 0.0);
        for (i, cell) in self.cells() {
            let u = at_points[i].max(at_points[i + 1]).max(at_middles[i]);
            bound += u * u * cell.upper;
            let h = self.omegas[i + 1] - self.omegas[i];
            let (a, b) = (self.magnitudes[i], self.magnitudes[i + 1]);
            estimate += (at_points[i].powi(2) * a * a + at_points[i + 1].powi(2) * b * b) * h
                / 2.0
                / std::f64::consts::PI;
        }
        let out_of_band = self.energy_outside();
        let norm = self.energy.sqrt();
        let combined = outside.map(|s| {
            (bound + s * s * out_of_band.fraction_upper * self.energy).sqrt()
        });
        if !(bound.is_finite() && combined.is_none_or(f64::is_finite)) {
            return Err(SpectralError::NonFinite);
        }
        Ok(SpectralBound {
            in_band: bound.sqrt(),
            in_band_estimate: estimate.sqrt(),
            out_of_band,
            norm,
            combined,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_cell_integrals_match_quadrature() {
        let (a, l, w) = (0.7, 2.0, 0.2);
        let n = 100_000;
        let mut up = 0.0;
        let mut down = 0.0;
        for i in 0..n {
            let s = (i as f64 + 0.5) * w / n as f64;
            up += (a + l * s).powi(2) * w / n as f64;
            down += (a - l * s).max(0.0).powi(2) * w / n as f64;
        }
        assert!((square_integral_up(a, l, w) - up).abs() < 1e-9);
        assert!((square_integral_down(a, l, w) - down).abs() < 1e-9);
        assert!((square_integral_down(0.1, l, w) - 0.1f64.powi(3) / (3.0 * l)).abs() < 1e-12);
    }

    #[test]
    fn work_is_refused_before_it_is_done() {
        let y = vec![1.0; 1_000_000];
        assert!(matches!(
            BandSpectrum::new(&y, 1e-3, 0.0, 1e6, SpectralOptions::default()),
            Err(SpectralError::TooManyGridPoints { .. })
        ));
        assert!(matches!(
            BandSpectrum::new(&y, 1e-3, 0.0, 100.0, SpectralOptions::default()),
            Err(SpectralError::TooMuchWork { .. })
        ));
        assert!(matches!(
            transform(&y, 1e-3, &[1.0; 1000], Interpolant::Samples),
            Err(SpectralError::TooMuchWork { .. })
        ));
    }

    #[test]
    fn bad_inputs_are_refused() {
        let opts = SpectralOptions::default();
        assert_eq!(
            BandSpectrum::new(&[], 0.01, 0.0, 1.0, opts),
            Err(SpectralError::Empty)
        );
        assert_eq!(
            BandSpectrum::new(&[0.0, f64::NAN], 0.01, 0.0, 1.0, opts),
            Err(SpectralError::NonFiniteSample { index: 1 })
        );
        assert!(BandSpectrum::new(&[1.0], 0.0, 0.0, 1.0, opts).is_err());
        assert!(BandSpectrum::new(&[1.0], 0.01, 2.0, 1.0, opts).is_err());
        assert!(BandSpectrum::new(&[1.0], 0.01, 0.0, f64::INFINITY, opts).is_err());
        assert!(BandSpectrum::new(
            &[1.0],
            0.01,
            0.0,
            1.0,
            SpectralOptions {
                points_per_resolution: 0
            }
        )
        .is_err());
        let s = BandSpectrum::new(&[1.0, 2.0], 0.01, 0.0, 1.0, opts).unwrap();
        assert!(matches!(
            s.spectral_bound(|_| f64::NAN, None),
            Err(SpectralError::Upper { .. })
        ));
        assert!(matches!(
            s.spectral_bound(|_| -1.0, None),
            Err(SpectralError::Upper { .. })
        ));
        assert!(matches!(
            s.spectral_bound(|_| 1.0, Some(f64::INFINITY)),
            Err(SpectralError::OutsideUpper(_))
        ));
        for e in [SpectralError::Empty, SpectralError::Band { low: 2.0, high: 1.0 }] {
            assert!(!e.to_string().contains('\n'));
        }
    }

    #[test]
    fn a_zero_signal_has_no_energy_and_a_zero_bound() {
        let s = BandSpectrum::new(&[0.0; 10], 0.01, 0.0, 1.0, SpectralOptions::default()).unwrap();
        let b = s.spectral_bound(|_| 5.0, Some(5.0)).unwrap();
        assert_eq!((b.in_band, b.combined), (0.0, Some(0.0)));
        assert_eq!(s.energy_outside().fraction_upper, 0.0);
    }
}
