//! The trajectory-aware (spectral) bound of Theorem 1 and the energy of y_d outside the band W.
//!
//! # The signal and its spectrum
//!
//! A sampled signal y_k = y(kΔt), k = 0 … N − 1 (units of y, e.g. m; Δt in s), is taken to be its
//! **zero-order-hold interpolant** y_h(t) = y_k on [kΔt, (k + 1)Δt), zero outside [0, NΔt). That is
//! the signal [`shareguard_lti::simulate`] feeds to a system, so the simulated error is E y_h, and
//! it is the continuous signal whose norm is exactly the sampled one (the smooth trajectory y_d it
//! was sampled from differs from it by the staircase, of norm about Δt‖ẏ_d‖₂/√12, which moves
//! ‖E y‖₂ by at most ‖E‖∞ times that):
//! ‖y_h‖₂² = ∫ y_h² dt = Σ y_k² Δt (units² · s). Its Fourier transform, for every ω ∈ ℝ (rad/s),
//!
//! Y_h(jω) = sinc(ωΔt/2) · e^{−jωΔt/2} · Y_d(jω),   Y_d(jω) = Δt Σ_k y_k e^{−jωkΔt},
//!
//! (units · s, sinc(x) = sin(x)/x) is exact: there is no aliasing to account for. The energy of
//! y_h beyond the Nyquist frequency π/Δt (the staircase's, about (Δt²/12)‖ẏ‖₂² for a smooth y) is
//! simply energy outside W, and Parseval holds on the whole axis, (1/2π) ∫_ℝ |Y_h|² dω = Σ y_k² Δt.
//! Y_d alone ([`Interpolant::Samples`]) is the transform of the band-limited interpolant, with
//! (1/2π) ∫_{−π/Δt}^{π/Δt} |Y_d|² dω = Σ y_k² Δt; |Y_h| = |sinc(ωΔt/2)| |Y_d| ≤ |Y_d|.
//!
//! # The bound
//!
//! Theorem 1's setting: e = E y_h with E = G_s⁻¹G_t − 1 stable and the exact inverse, from rest
//! (zero initial conditions, y_h = 0 before t = 0). e on [0, T] is part of e on [0, ∞), so with
//! Parseval and the symmetry |Y(−jω)| = |Y(jω)|, |E(−jω)| = |E(jω)| of real signals and systems,
//!
//! ‖e_[0,T]‖₂² ≤ ‖E y_h‖₂² = (1/π) ∫_0^∞ |E(jω)|² |Y_h(jω)|² dω
//!            ≤ (1/π) ∫_W U(ω)² |Y_h|² dω + S² · (1/π) ∫_{[0,∞)∖W} |Y_h|² dω
//!
//! whenever U(ω) ≥ |E(jω)| on W = [ω_min, ω_max] and S ≥ sup_{ω ≥ 0, ω ∉ W} |E(jω)| (up to ω → ∞).
//! The last integral is the out-of-band energy ‖y_h‖₂² − (1/π) ∫_W |Y_h|² dω. Without an S the
//! out-of-band part is not covered: [`SpectralBound::combined`] is then `None` and a caller must
//! not certify from it (it refuses, or the out-of-band fraction is below its documented threshold
//! and it says so); it must never drop that part silently.
//!
//! # Computing the integrals as bounds
//!
//! The energy of Y_d between 0 and ω has a closed form. With the autocorrelation
//! r(d) = Σ_k y_k y_{k+d} (by FFT, O(N log N)),
//! |Y_d(jω)|² = Δt² (r(0) + 2 Σ_{d≥1} r(d) cos(ωdΔt)), so
//!
//! F(ω) = (1/π) ∫_0^ω |Y_d|² dω′ = (1/π) (Δt² r(0) ω + 2Δt Σ_{d≥1} (r(d)/d) sin(ωdΔt)),
//!
//! and F(π/Δt) = Σ y_k² Δt (Parseval). W is cut into uniform cells [ω_i, ω_{i+1}] (2π/(m T_y)
//! wide, T_y the support of y, m = [`SpectralOptions::cells_per_resolution`], but no fewer than
//! [`MIN_CELLS`] and no more than [`MAX_CELLS`] cells, fewer if the work cap needs it), F is
//! evaluated at their ends, and each cell's energy of Y_h is bracketed exactly, up to rounding,
//! because sinc² decreases on [0, π/Δt] (W must lie below the Nyquist frequency):
//! sinc²(ω_{i+1}Δt/2) ΔF_i ≤ (1/π) ∫_cell |Y_h|² ≤ sinc²(ω_iΔt/2) ΔF_i.
//! Since each cell's energy is exact, the cells need not resolve 2π/T_y for the energies to be
//! right: their width only sets how finely U is followed. U is taken at the cell's two ends and
//! its middle and the largest value used for the whole cell: an upper bound of U on the cell
//! whenever U has no spike narrower than half a cell, which holds
//! for a GP's μ + 3σ with length scales ≫ the cell and for any rational |E| with no pole closer to
//! the axis than a cell. So [`SpectralBound::in_band`] and the out-of-band energy are upper bounds
//! of the exact integrals (not estimates); the cells' only slack is U's variation over a cell and
//! sinc²'s, reported as [`SpectralBound::in_band_estimate`] (U and sinc² at the middles).
//!
//! # The sampled norm
//!
//! The norm √(Σ e_k² Δt) of the samples e_k = e(kΔt⁺) that a simulation or a log gives is not
//! ‖e_[0,T]‖₂ but the norm of the held samples e_◦ (e_k on [kΔt, (k+1)Δt)), and it can exceed it:
//! when E has a direct feed-through E(∞) ≠ 0, e jumps by E(∞)Δy_k at every step of y_h and the
//! samples always see the jump's far side. Measured on a long 1 rad/s sinusoid through
//! E = −0.15s/(0.3s + 1) at Δt = 0.02 s: the sampled norm 3 % above the continuous one, where
//! |E(j1)| is small. Within each step e − e_k vanishes at the step's start, so (Wirtinger)
//! ∫_step (e − e_k)² ≤ (2Δt/π)² ∫_step ė², and ė inside the steps is (s(E − E(∞))) y_h:
//!
//! √(Σ e_k² Δt) ≤ ‖e_[0,T]‖₂ + (2Δt/π) ‖s(E − E(∞)) y_h‖₂,
//!
//! the last norm bounded by the same spectral bound with U₁(ω) ≥ ω|E(jω) − E(∞)|
//! ([`sampling_margin`]). A caller comparing the bound with sampled norms adds it (or samples
//! finely enough that it is negligible, and says so).
//!
//! # Work
//!
//! (non-zero samples) × (cells + 1) phasor steps, plus an FFT of at most 2²² points for
//! N ≤ [`limits::MAX_SIGNAL_SAMPLES`]; the product is kept within [`MAX_SPECTRUM_EVALUATIONS`] by
//! using fewer cells (the bound stays a bound, U is only resolved more coarsely), and refused with
//! a typed error when even [`MIN_CELLS`] cells would exceed it, before anything is allocated.

use rayon::prelude::*;
use shareguard_lti::Complex64;

use crate::limits::{self, MAX_FREQUENCY_RAD_S, MAX_SIGNAL_SAMPLES, MIN_SAMPLE_PERIOD_S};
use crate::text::number;

/// Samples × evaluation points of one spectrum: 2·10⁶ samples on 499 cells (the most it allows)
/// took 4 s on two cores (`examples/spectral_tightness.rs`), with an FFT of 2²² points (64 MB).
pub const MAX_SPECTRUM_EVALUATIONS: usize = 1_000_000_000;

/// The fewest cells W is cut into.
pub const MIN_CELLS: usize = 64;

/// The most cells W is cut into (U resolved to 1/4096 of the band).
pub const MAX_CELLS: usize = 4096;

/// Cells per resolution 2π/T_y when not told otherwise.
pub const DEFAULT_CELLS_PER_RESOLUTION: usize = 4;

/// The smallest `cells_per_resolution` accepted.
pub const MIN_CELLS_PER_RESOLUTION: usize = 1;
/// The largest `cells_per_resolution` accepted.
pub const MAX_CELLS_PER_RESOLUTION: usize = 1024;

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

/// How finely the band is cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralOptions {
    /// m: cells per 2π/T_y rad/s (T_y the support of the signal), from 1 to 1024; the count is
    /// then kept within [`MIN_CELLS`]…[`MAX_CELLS`].
    pub cells_per_resolution: usize,
}

impl Default for SpectralOptions {
    fn default() -> Self {
        Self {
            cells_per_resolution: DEFAULT_CELLS_PER_RESOLUTION,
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
    #[error("band [{}, {}] rad/s reaches above the Nyquist frequency π/Δt = {} rad/s: sample faster or lower ω_max", number(*.low), number(*.high), number(*.nyquist))]
    AboveNyquist { low: f64, high: f64, nyquist: f64 },
    #[error("frequency {} rad/s is invalid: give finite frequencies with |ω| ≤ {MAX_FREQUENCY_RAD_S:e} rad/s", number(*.0))]
    Frequency(f64),
    #[error("cells_per_resolution {0} is out of range: give {MIN_CELLS_PER_RESOLUTION} to {MAX_CELLS_PER_RESOLUTION}")]
    CellsPerResolution(usize),
    #[error("{samples} samples × {points} frequencies = {work:.3e} evaluations exceed the limit of {MAX_SPECTRUM_EVALUATIONS:e}: shorten the signal or lengthen the sample period")]
    TooMuchWork {
        samples: usize,
        points: usize,
        work: f64,
    },
    #[error("the upper band U({} rad/s) = {} is not a finite non-negative number", number(*.omega), number(*.value))]
    Upper { omega: f64, value: f64 },
    #[error("the out-of-band upper value {} is not a finite non-negative number", number(*.0))]
    OutsideUpper(f64),
    #[error(
        "the spectrum is not a finite number: the signal's values are beyond double precision"
    )]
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

fn check_work(samples: usize, points: usize) -> Result<(), SpectralError> {
    let work = samples as f64 * points as f64;
    if work > MAX_SPECTRUM_EVALUATIONS as f64 {
        return Err(SpectralError::TooMuchWork {
            samples,
            points,
            work,
        });
    }
    Ok(())
}

/// Σ_k y_k e^{−jω (first + k) Δt}, by a phasor recurrence re-synchronised every [`RESYNC`] samples.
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
/// [`limits::MAX_SIGNAL_SAMPLES`] samples, samples × frequencies beyond
/// [`MAX_SPECTRUM_EVALUATIONS`]; a non-finite sample or frequency.
pub fn transform(
    samples: &[f64],
    sample_period: f64,
    omegas: &[f64],
    interpolant: Interpolant,
) -> Result<Vec<Complex64>, SpectralError> {
    check_signal(samples, sample_period)?;
    check_work(samples.len(), omegas.len())?;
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
    if values
        .iter()
        .any(|v| !(v.re.is_finite() && v.im.is_finite()))
    {
        return Err(SpectralError::NonFinite);
    }
    Ok(values)
}

/// In-place radix-2 FFT (length a power of two); `inverse` conjugates the twiddles (no 1/n).
fn fft(data: &mut [Complex64], inverse: bool) {
    let n = data.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            data.swap(i, j);
        }
    }
    let sign = if inverse { 1.0 } else { -1.0 };
    let mut len = 2;
    while len <= n {
        let angle = sign * 2.0 * std::f64::consts::PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (angle * k as f64).sin_cos();
                let w = Complex64::new(c, s);
                let a = data[start + k];
                let b = data[start + k + len / 2] * w;
                data[start + k] = a + b;
                data[start + k + len / 2] = a - b;
            }
        }
        len <<= 1;
    }
}

/// r(d) = Σ_k y_k y_{k+d}, d = 0 … N − 1 (by FFT, zero-padded to avoid wrap-around).
fn autocorrelation(y: &[f64]) -> Vec<f64> {
    let n = y.len();
    let size = (2 * n).next_power_of_two();
    let mut data: Vec<Complex64> = y
        .iter()
        .map(|&v| Complex64::new(v, 0.0))
        .chain(std::iter::repeat(Complex64::new(0.0, 0.0)))
        .take(size)
        .collect();
    fft(&mut data, false);
    for v in data.iter_mut() {
        *v = Complex64::new(v.norm_sqr(), 0.0);
    }
    fft(&mut data, true);
    data.iter().take(n).map(|v| v.re / size as f64).collect()
}

/// (2Δt/π) · `derivative_bound`: what a sampled norm √(Σ e_k² Δt) may exceed ‖e_[0,T]‖₂ by, given
/// `derivative_bound` ≥ ‖s(E − E(∞)) y_h‖₂ (a [`SpectralBound::combined`] with U₁(ω) ≥
/// ω|E(jω) − E(∞)|); see the module's "The sampled norm". Units of the bound.
pub fn sampling_margin(derivative_bound: f64, sample_period: f64) -> f64 {
    2.0 * sample_period / std::f64::consts::PI * derivative_bound
}

/// The energy of a signal in each cell of a band W (ω ≥ 0; the negative side is its mirror).
#[derive(Clone, Debug, PartialEq)]
pub struct BandSpectrum {
    /// ω_min, ω_max in rad/s.
    pub band: (f64, f64),
    /// Cell ends ω_0 = ω_min < … < ω_n = ω_max, rad/s (uniform).
    pub omegas: Vec<f64>,
    /// ΔF_i = (1/π) ∫_{ω_i}^{ω_{i+1}} |Y_d|² dω per cell (units² · s), ≥ 0.
    pub cell_energies: Vec<f64>,
    /// ‖y_h‖₂² = Σ y_k² Δt (units² · s).
    pub energy: f64,
    /// N Δt, s.
    pub duration_s: f64,
    pub sample_period_s: f64,
}

/// Energy of y in the band, (1/π) ∫_W |Y_h|² dω (units² · s): bounds and the midpoint value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InBand {
    /// A lower bound of the exact integral.
    pub lower: f64,
    /// sinc² at the cells' middles (not a bound).
    pub estimate: f64,
    /// An upper bound of the exact integral.
    pub upper: f64,
}

/// The fraction of ‖y_h‖₂² outside W (both signs of ω, and beyond the Nyquist frequency).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfBand {
    /// Midpoint estimate, in [0, 1].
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
    /// The same with U and sinc² at the cells' middles: what the cells' slack is measured against
    /// (not a bound).
    pub in_band_estimate: f64,
    /// The energy outside W, as a fraction of ‖y_h‖₂².
    pub out_of_band: OutOfBand,
    /// ‖y_h‖₂ = √(Σ y_k² Δt).
    pub norm: f64,
    /// (in_band² + S² · fraction_upper · ‖y_h‖₂²)^½ when an S ≥ sup_{ω∉W} |E(jω)| was given, else
    /// `None`: the out-of-band part is then not covered and nothing may be certified from it.
    pub combined: Option<f64>,
}

impl BandSpectrum {
    /// Cuts W = [`low`, `high`] (rad/s, 0 ≤ low < high ≤ π/Δt) into cells and computes each cell's
    /// energy; refused before the work (see the module's "Work").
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
        let nyquist = std::f64::consts::PI / sample_period;
        if high > nyquist {
            return Err(SpectralError::AboveNyquist { low, high, nyquist });
        }
        let m = options.cells_per_resolution;
        if !(MIN_CELLS_PER_RESOLUTION..=MAX_CELLS_PER_RESOLUTION).contains(&m) {
            return Err(SpectralError::CellsPerResolution(m));
        }
        let energy: f64 = samples.iter().map(|y| y * y).sum::<f64>() * sample_period;
        if !energy.is_finite() {
            return Err(SpectralError::NonFinite);
        }
        let duration_s = samples.len() as f64 * sample_period;
        let zero = |cells: usize| Self {
            band: (low, high),
            omegas: (0..=cells)
                .map(|i| low + (high - low) * i as f64 / cells as f64)
                .collect(),
            cell_energies: vec![0.0; cells],
            energy: 0.0,
            duration_s,
            sample_period_s: sample_period,
        };
        let (first, last) = match (
            samples.iter().position(|&y| y != 0.0),
            samples.iter().rposition(|&y| y != 0.0),
        ) {
            (Some(f), Some(l)) => (f, l),
            _ => return Ok(zero(MIN_CELLS)),
        };
        let support = &samples[first..=last];
        let support_s = support.len() as f64 * sample_period;
        let wanted = ((high - low) * m as f64 * support_s / (2.0 * std::f64::consts::PI)).ceil();
        let affordable = (MAX_SPECTRUM_EVALUATIONS / support.len()).saturating_sub(1);
        if affordable < MIN_CELLS {
            check_work(support.len(), MIN_CELLS + 1)?;
        }
        let cells = (wanted.min(MAX_CELLS as f64) as usize)
            .max(MIN_CELLS)
            .min(affordable);
        let omegas: Vec<f64> = (0..=cells)
            .map(|i| {
                if i == cells {
                    high
                } else {
                    low + (high - low) * i as f64 / cells as f64
                }
            })
            .collect();
        let r = autocorrelation(support);
        // S(ω) = Σ_{d≥1} (r(d)/d) sin(ωdΔt): the imaginary part of −Σ (r(d)/d) e^{−jωdΔt}.
        let weights: Vec<f64> = r
            .iter()
            .enumerate()
            .map(|(d, v)| if d == 0 { 0.0 } else { v / d as f64 })
            .collect();
        let pi = std::f64::consts::PI;
        let primitive: Vec<f64> = omegas
            .par_iter()
            .map(|&omega| {
                let s = -phasor_sum(&weights, 0, sample_period, omega).im;
                (sample_period * sample_period * r[0] * omega + 2.0 * sample_period * s) / pi
            })
            .collect();
        let cell_energies: Vec<f64> = primitive
            .windows(2)
            .map(|p| (p[1] - p[0]).max(0.0))
            .collect();
        if cell_energies.iter().any(|v| !v.is_finite()) {
            return Err(SpectralError::NonFinite);
        }
        Ok(Self {
            band: (low, high),
            omegas,
            cell_energies,
            energy,
            duration_s,
            sample_period_s: sample_period,
        })
    }

    /// sinc²(ωΔt/2) at ω.
    fn hold(&self, omega: f64) -> f64 {
        sinc(omega * self.sample_period_s / 2.0).powi(2)
    }

    /// The energy of y in W (both signs of ω): lower bound, estimate, upper bound.
    pub fn in_band(&self) -> InBand {
        let mut sum = InBand {
            lower: 0.0,
            estimate: 0.0,
            upper: 0.0,
        };
        for (i, de) in self.cell_energies.iter().enumerate() {
            let (a, b) = (self.omegas[i], self.omegas[i + 1]);
            sum.lower += self.hold(b) * de;
            sum.estimate += self.hold((a + b) / 2.0) * de;
            sum.upper += self.hold(a) * de;
        }
        sum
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

    /// The fraction of ‖y_h‖₂² outside the union of `intervals` (rad/s, closed): an upper bound,
    /// each cell counted inside only when it lies within one interval, at its lower energy bound.
    /// Outside W included; 0 for a zero signal.
    pub fn fraction_outside(&self, intervals: &[(f64, f64)]) -> f64 {
        if self.energy <= 0.0 {
            return 0.0;
        }
        let inside: f64 = self
            .cell_energies
            .iter()
            .enumerate()
            .filter(|&(i, _)| {
                let (a, b) = (self.omegas[i], self.omegas[i + 1]);
                intervals.iter().any(|&(low, high)| low <= a && b <= high)
            })
            .map(|(i, de)| self.hold(self.omegas[i + 1]) * de)
            .sum();
        (1.0 - inside / self.energy).clamp(0.0, 1.0)
    }

    /// The spectral bound with `upper` = U(ω) ≥ |E(jω)| on W (called at the cells' ends and
    /// middles, ω in rad/s) and, optionally, `outside` = S ≥ sup_{ω ≥ 0, ω ∉ W} |E(jω)|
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
        let at_ends = self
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
        for (i, de) in self.cell_energies.iter().enumerate() {
            let u = at_ends[i].max(at_ends[i + 1]).max(at_middles[i]);
            let (a, b) = (self.omegas[i], self.omegas[i + 1]);
            bound += u * u * self.hold(a) * de;
            estimate += at_middles[i].powi(2) * self.hold((a + b) / 2.0) * de;
        }
        let out_of_band = self.energy_outside();
        let norm = self.energy.sqrt();
        let combined =
            outside.map(|s| (bound + s * s * out_of_band.fraction_upper * self.energy).sqrt());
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
    fn autocorrelation_matches_the_direct_sum() {
        let y: Vec<f64> = (0..37).map(|k| ((k * k) as f64 * 0.37).sin()).collect();
        let r = autocorrelation(&y);
        for (d, value) in r.iter().enumerate() {
            let direct: f64 = (0..y.len() - d).map(|k| y[k] * y[k + d]).sum();
            assert!((value - direct).abs() < 1e-12, "lag {d}");
        }
    }

    #[test]
    fn work_is_refused_before_it_is_done() {
        let y = vec![1.0; 1_000_000];
        assert!(matches!(
            transform(&y, 1e-3, &[1.0; 1001], Interpolant::Samples),
            Err(SpectralError::TooMuchWork { .. })
        ));
        // A long signal on a wide band gets at most MAX_CELLS cells.
        let s =
            BandSpectrum::new(&y[..20_000], 1e-3, 0.0, 1000.0, SpectralOptions::default()).unwrap();
        assert_eq!(s.cell_energies.len(), MAX_CELLS);
        let total: f64 = s.cell_energies.iter().sum();
        assert!(total <= s.energy * (1.0 + 1e-9));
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
        assert!(matches!(
            BandSpectrum::new(&[1.0], 0.1, 0.0, 40.0, opts),
            Err(SpectralError::AboveNyquist { .. })
        ));
        assert!(BandSpectrum::new(
            &[1.0],
            0.01,
            0.0,
            1.0,
            SpectralOptions {
                cells_per_resolution: 0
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
        for e in [
            SpectralError::Empty,
            SpectralError::Band {
                low: 2.0,
                high: 1.0,
            },
        ] {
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
