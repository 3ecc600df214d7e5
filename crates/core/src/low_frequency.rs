//! The frequency response near DC from one hold experiment, and the upper value U_low of
//! |E(jω)| = |G_t(jω)/G_s(jω) − 1| on [0, ω_max] that makes the low end of the band W honest.
//!
//! # The experiment
//!
//! The reference is 0 (hover) for `hold_s`, rises along the C² smoothstep w(u) = 10u³ − 15u⁴ + 6u⁵
//! (as [`crate::trajectory::Onset`]) over `ramp_s` to the amplitude A, and stays there until
//! `duration_s`. It is sampled at t_k = kΔt, k = 0 … N with N = round(duration_s/Δt), T = NΔt, and
//! flown under a zero-order hold (as `LtiRobot` and `shareguard_lti::simulate` do).
//!
//! # The estimate
//!
//! For an LTI G from rest, Ẏ(jω) = G(jω) U̇(jω), where Ẋ(jω) = ∫ ẋ e^{−jωt} dt. Once the output
//! has settled by T (ẏ ≈ 0 beyond T), integration by parts over [0, T] gives
//! Ẏ(jω) = y(T) e^{−jωT} − y(0) + jω ∫₀ᵀ y e^{−jωt} dt, so Ĝ(jω) = Ẏ(jω)/U̇(jω) for every ω
//! at once; at ω = 0 it is the DC gain (y(T) − y(0))/A. Concretely, with y measured from its rest
//! level b (the mean of the samples with t_k ≤ hold_s) and y(T) replaced by ȳ, the mean of the
//! settled window (the last [`SETTLED_FRACTION`] of the time after the ramp):
//!
//! Ẏ(jω) = γ (ȳ − b) + jωΔt Σ_k c_k (y_k − b) e^{−jωt_k},  γ = e^{−jωT}(1 − ω²Δt²/12),
//!
//! the trapezoid rule (c_0 = c_N = ½, else 1) with its Euler–Maclaurin end correction for a
//! signal at rest at both ends (the factor 1 − ω²Δt²/12). U̇ is the transform of the held
//! staircase, exact: U̇(jω) = Σ_{k=1}^{N} (r_k − r_{k−1}) e^{−jωt_k}. A robot that interpolates
//! its reference instead of holding it sees it about Δt/2 earlier; flown the same way, target and
//! source share the factor, and it cancels in G_t/G_s.
//!
//! Without noise the error left is the trapezoid rule's: on an output of relative degree 1 (ẏ
//! jumps by h₁Δr_k at each sample, h₁ = lim_{s→∞} sG(s)) it is ωΔt²|h₁|/12 in |Ĝ − G|, otherwise
//! O(Δt⁴); measured on 60 random systems of order 2–4 at Δt = 0.01 s on [0, 2] rad/s: at most
//! 1.5e-4 (relative degree 1, as predicted), 4.3e-7 otherwise (tests/low_frequency.rs).
//!
//! # Noise
//!
//! The output carries white noise of standard deviation σ, estimated from the residual of a least
//! squares parabola over the settled window (M samples, M − 3 degrees of freedom). Ẏ is linear in
//! the samples, Ẏ = Σ a_k y_k, so the standard error (the root mean square of |Ĝ − G| from noise)
//! is exactly σ (Σ|a_k|²)^½ / |U̇(jω)| (measured against the scatter of 400 flights: within 3.3 %),
//! with
//! Σ|a_k|² = ω²Δt² Σc_k² + |γ|²/M + 2Re(P_E γ̄)/M + |β|²/M₀ − 2Re(P_S β̄)/M₀,
//! β = γ + jωΔt Σ c_k e^{−jωt_k} (the weight of b), P_W = jωΔt Σ_{k∈W} c_k e^{−jωt_k} over the
//! settled window E and the rest window S of M₀ samples. To leading order this is
//! σ (1/M + 1/M₀ + ω²ΔtT)^½ / |U̇(jω)|: the integral's noise grows with ω and the record length.
//!
//! # Settledness and the usable range
//!
//! The settled window must not move: the fitted parabola's linear change across the window and its
//! bend must each be within [`DRIFT_SIGMAS`] of their standard errors plus [`DRIFT_FLOOR`]·|A|;
//! otherwise the flight is refused ("hold longer"), unless the drift is read as a decaying tail
//! (below, "Slow tails"; the tail's evidence then replaces the bend check).
//!
//! Up to the staircase, U̇(jω) = A e^{−jω·hold} F(ωT_r) with F(ν) = ∫₀¹ 30u²(1−u)² e^{−jνu} du; a
//! fit is given only where |F(ωT_r)| ≥ [`USABLE_FRACTION`], i.e. ω ≤ ν½/T_r (ν½ = [`usable_nu`]
//! = 5.98 rad, measured), so that noise is amplified at most twofold over its DC level.
//!
//! The check sees a transient only if it changes across the window: a tail much slower than the
//! window passes it and biases ȳ. Measured on a Crazyflie-like pair (second order, 1.2 and
//! 2 rad/s) with σ = 1 mm on A = 0.25 m, before the two remedies below: with the window the last
//! quarter, holds of 1–3 s after a 10 s ramp passed the check, yet |Ê − E| exceeded 3σ_E in
//! 25–100 % of flights. The window is now the last half (those flights are then mostly refused:
//! 88–90 % at 3–5 s), and the offset the window cannot exclude, a =
//! [`SettleCheck::offset_allowance`], enters each fit as a systematic bias bound a/|U̇(jω)|
//! ([`LowFrequencyResponse::settle_bias`]), added to the bound; no accepted flight then had
//! |Ê − E| > 3σ_E + b_E (tests/low_frequency.rs). It is valid for tails no slower than the
//! window; a slower tail is the plan's responsibility: hold longer.
//!
//! # Slow tails
//!
//! Assumption: after the ramp the output is y(∞) + c e^{−t/τ} + noise, one real decaying mode.
//! Faster modes left at the ramp's end inflate the earliest drifts and so lower the measured
//! ratio, the unsafe direction; the largest ratio over the pairs and the rule for unmeasured
//! pairs below are what guards against it, measured, not proven. When the
//! settled window drifts beyond what the noise explains, the whole time after the ramp (the last
//! [`TAIL_WINDOW_FRACTION`] of it) is cut into K = [`TAIL_SEGMENTS`] segments of n samples; each
//! has its least squares change dᵢ (standard error σ_d from σ̂) and mean mᵢ. Shifting an
//! exponential by a segment multiplies it by ρ = e^{−L_seg/τ}, so dᵢ₊₁/dᵢ = ρ and the means'
//! changes form the geometric series m_{i+1} − mᵢ = ρ(mᵢ − m_{i−1}): the part still to come after
//! the last segment is y(∞) − m_K = (m_K − m_{K−1}) ρ/(1 − ρ). The ratio is measured on the first
//! pair and on each later pair whose first drift is beyond DRIFT_SIGMAS·σ_d (first-order error
//! σ_ρ = σ_d(1 + ρ̂²)^½/|dᵢ|); the flight is refused (typed, "hold longer") unless |d₁| >
//! DRIFT_SIGMAS·σ_d and every measured ρ̂ + BOUND_SIGMAS·σ_ρ lies in [0, [`TAIL_RATIO_LIMIT`]) —
//! a drift that does not slow down (a ramp that continues) or turns back (an oscillation) is
//! refused. The remainder is extrapolated with ρ⁺, the largest measured upper value, or
//! TAIL_RATIO_LIMIT itself when the last pair's drifts are lost in the noise:
//! r = (|m_K − m_{K−1}| + BOUND_SIGMAS·σ(2/n)^½) ρ⁺/(1 − ρ⁺) + |ȳ − m_K| + BOUND_SIGMAS·σ|1/n − 1/M|^½
//! ([`TailEstimate::remainder`]). ȳ is not corrected: the whole remainder enters
//! [`SettleCheck::offset_allowance`] (the larger of r and the window's allowance), hence
//! `settle_bias`; a flight whose r exceeds [`TAIL_FRACTION`]·|A| is refused. A window whose drift
//! the noise explains is accepted as before, with the limitation above.
//!
//! Measured (tests/low_frequency.rs, fast part second order ω_n 1–3 rad/s, slow pole 1–3 % of the
//! gain, A = 0.25 m, σ = 0.5 mm, ω_max = 0.3 rad/s): with a 10 s hold, τ 5–7 s, 21 of 60 pairs
//! accepted, U_low ≥ |E| on 1.0000 of the dense-grid points of the accepted pairs; r ≥ |y(∞) − ȳ|
//! on 11 of 11 tail flights (τ 5–10 s), at least 5.7 times it. With the measured pairs' ratio
//! alone, r < |y(∞) − ȳ| on 3 of 11 (the fast part has not followed the ramp's final jerk
//! 60A/T_r³ exactly, and that transient decays in the first segment), hence ρ⁺ =
//! TAIL_RATIO_LIMIT where the later drifts are unmeasured. Evidence grows with the hold: at σ = 0.5 mm, τ = 10 s was accepted for
//! 0 of 10 pairs at 15 s, 8 of 10 at 30 s; τ = 20 s 4 of 10 at 30 s; τ = 30 s 0 of 10 at 30 s.

use shareguard_lti::Complex64;

use crate::limits::{
    checked_sample_count, LimitError, MAX_GRID_POINTS, MAX_SIGNAL_SAMPLES, MIN_FREQUENCY_RAD_S,
};

/// |U̇(jω)|/|U̇(0)| at the edge of the usable range.
pub const USABLE_FRACTION: f64 = 0.5;
/// The settled window is this fraction of the time after the ramp, at the end of the flight.
pub const SETTLED_FRACTION: f64 = 0.5;
/// Samples the settled window needs at least (for a line fit and a noise estimate).
pub const MIN_WINDOW_SAMPLES: usize = 20;
/// Drift and bend across the settled window allowed, in standard errors.
pub const DRIFT_SIGMAS: f64 = 4.0;
/// Drift allowed whatever the noise, as a fraction of |A| (a noiseless log still rounds).
pub const DRIFT_FLOOR: f64 = 1e-6;
/// Hold before the ramp of [`HoldPlan::new`], s.
pub const DEFAULT_HOLD_S: f64 = 1.0;
/// Standard errors added to |Ê| in the bound.
pub const BOUND_SIGMAS: f64 = 3.0;
/// Grid points × samples of one fit (each point is one pass over the samples).
pub const MAX_HOLD_EVALUATIONS: usize = 200_000_000;
/// A drifting window is accepted as a decaying tail only if the half-to-half ratio ρ of its
/// drift is below this value at BOUND_SIGMAS standard errors (ρ = e^{−L/(2τ)}: 0.9 is τ ≈ 4.7 L).
pub const TAIL_RATIO_LIMIT: f64 = 0.9;
/// The tail's evidence is read from this last fraction of the time after the ramp, at least the
/// settled window (module doc, "Slow tails").
pub const TAIL_WINDOW_FRACTION: f64 = 1.0;
/// K, the segments of the tail window whose drifts are compared.
pub const TAIL_SEGMENTS: usize = 3;
/// The largest extrapolated remainder |y(∞) − ȳ| accepted, as a fraction of |A|.
pub const TAIL_FRACTION: f64 = 0.02;

/// One hold experiment. Units: metres (or the axis' unit), seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldPlan {
    /// A, the final value of the reference.
    pub amplitude: f64,
    /// Time at rest before the ramp, s.
    pub hold_s: f64,
    /// T_r, the duration of the smoothstep ramp, s.
    pub ramp_s: f64,
    /// T, the whole flight, s (rounded to a whole number of samples).
    pub duration_s: f64,
    /// Δt of the reference and the logged output, s.
    pub sample_period_s: f64,
}

/// Why a plan, a log or a pair of fits was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum HoldError {
    #[error("hold plan field `{field}` = {value} is invalid: {reason}")]
    Plan {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error(transparent)]
    Limit(#[from] LimitError),
    #[error("the output has {got} samples; the plan has {expected} (t_k = kΔt, k = 0 … N)")]
    OutputLength { expected: usize, got: usize },
    #[error("output sample {index} is not finite")]
    NonFiniteOutput { index: usize },
    #[error("{points} grid points: give 2 to {MAX_GRID_POINTS}")]
    GridPoints { points: usize },
    #[error("{points} grid points × {samples} samples exceed {MAX_HOLD_EVALUATIONS} evaluations: use fewer points or a longer sample period")]
    Evaluations { points: usize, samples: usize },
    #[error("ω_max = {omega_max} rad/s is beyond the plan's usable range {usable} rad/s (where |U̇(jω)| falls below {USABLE_FRACTION} of its DC value): shorten the ramp or lower ω_max")]
    BeyondUsableRange { omega_max: f64, usable: f64 },
    #[error("the output still {what} by {change} over the last {window_s} s (noise explains {limit}): hold longer")]
    NotSettled {
        what: &'static str,
        change: f64,
        limit: f64,
        window_s: f64,
    },
    #[error("the output still drifts by {drift} over the last {window_s} s and its decay is not evident (drift ratio of consecutive segments after the ramp {ratio}, upper value {ratio_upper} must be in [0, {TAIL_RATIO_LIMIT})): hold longer")]
    TailNotDecaying {
        drift: f64,
        ratio: f64,
        ratio_upper: f64,
        window_s: f64,
    },
    #[error("the output's tail still to come, up to {remainder}, exceeds {TAIL_FRACTION}·|A| = {limit}: hold longer")]
    TailTooLarge { remainder: f64, limit: f64 },
    #[error("target and source responses are on different frequency grids")]
    GridMismatch,
    #[error("|Ĝ_s| at ω = {omega} rad/s is within {BOUND_SIGMAS} standard errors of zero: the ratio is not determined")]
    SourceIndistinct { omega: f64 },
}

impl HoldError {
    /// True for the refusals that a longer hold can cure: [`HoldError::NotSettled`],
    /// [`HoldError::TailNotDecaying`] and [`HoldError::TailTooLarge`].
    pub fn asks_to_hold_longer(&self) -> bool {
        matches!(
            self,
            Self::NotSettled { .. } | Self::TailNotDecaying { .. } | Self::TailTooLarge { .. }
        )
    }
}

/// The decaying tail read from the time after the ramp when the settled window drifts (module
/// doc, "Slow tails"): the segments' drifts, their ratio, and the remainder extrapolated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TailEstimate {
    /// d₁ … d_K: each segment's least squares linear change across it.
    pub drifts: [f64; TAIL_SEGMENTS],
    /// σ_d, the standard error of each dᵢ (σ̂ over the segment's line fit).
    pub drift_error: f64,
    /// m_K − m_{K−1}, the change between the last two segments' means.
    pub last_mean_change: f64,
    /// σ̂ (2/n)^½, its standard error (n samples per segment).
    pub mean_change_error: f64,
    /// ρ̂ = dᵢ₊₁/dᵢ of the pair with the largest upper value (pairs after the first only where
    /// |dᵢ| > DRIFT_SIGMAS·σ_d).
    pub ratio: f64,
    /// σ_ρ = σ_d (1 + ρ̂²)^½ / |dᵢ|, first-order.
    pub ratio_error: f64,
    /// ρ̂ + BOUND_SIGMAS·σ_ρ.
    pub ratio_upper: f64,
    /// ρ⁺, the ratio the remainder is extrapolated with: max(ρ_upper, 0) when every pair was
    /// measured, else TAIL_RATIO_LIMIT.
    pub extrapolation_ratio: f64,
    /// Some measured pair's ratio is below 0 at BOUND_SIGMAS standard errors: the drift turned
    /// back (an oscillation), refused whatever the other pairs show.
    pub reverses: bool,
    /// (|m_K − m_{K−1}| + BOUND_SIGMAS·σ_Δm) ρ⁺/(1 − ρ⁺) + |ȳ − m_K| + BOUND_SIGMAS·σ̂|1/n − 1/M|^½,
    /// the most |y(∞) − ȳ| can be for a single decaying exponential tail.
    pub remainder: f64,
}

/// The evidence that the flight settled, and the noise it shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleCheck {
    /// Start of the settled window, s.
    pub window_start_s: f64,
    /// M, samples in the settled window.
    pub window_samples: usize,
    /// b, the rest level: mean of the samples with t_k ≤ hold_s.
    pub initial_value: f64,
    /// ȳ, the mean over the settled window.
    pub final_value: f64,
    /// σ̂, the residual standard deviation about the window's fitted parabola.
    pub noise_std: f64,
    /// The fitted parabola's linear change across the window (2c₁).
    pub drift: f64,
    /// The drift allowed: DRIFT_SIGMAS standard errors plus DRIFT_FLOOR·|A|.
    pub drift_limit: f64,
    /// Its quadratic rise from the window's centre to its ends (c₂): an oscillation caught at a
    /// turning point looks flat to a line.
    pub bend: f64,
    /// The bend allowed, as for the drift.
    pub bend_limit: f64,
    /// a, the largest offset |y(∞) − ȳ| the window cannot exclude: |drift| + BOUND_SIGMAS·σ_drift
    /// for a tail no slower than the window (for a tail c·e^{−t/τ} with τ ≤ L, the window's
    /// length, |ȳ − y(∞)| = (τ/L)·|change across the window| ≤ that change); for a drifting
    /// window, the larger of that and the tail's extrapolated remainder.
    pub offset_allowance: f64,
    /// The decaying tail, when the drift was beyond what the noise explains (else `None`).
    pub tail: Option<TailEstimate>,
}

/// Ĝ(jω) on a uniform grid of [0, ω_max], with its standard errors (rms of |Ĝ − G| from noise).
#[derive(Clone, Debug, PartialEq)]
pub struct LowFrequencyResponse {
    /// rad/s, from 0.
    pub omegas: Vec<f64>,
    pub response: Vec<Complex64>,
    pub standard_error: Vec<f64>,
    /// a/|U̇(jω)|: the most the unsettled remainder can bias Ĝ (for ωτ ≪ 1), see
    /// [`SettleCheck::offset_allowance`].
    pub settle_bias: Vec<f64>,
    pub settled: SettleCheck,
}

/// ν at which |F(ν)| = [`USABLE_FRACTION`] first, F(ν) = ∫₀¹ 30u²(1−u)² e^{−jνu} du.
pub fn usable_nu() -> f64 {
    let mut low = 0.0;
    let mut high = 0.05;
    while ramp_spectrum(high).norm() >= USABLE_FRACTION && high < 100.0 {
        low = high;
        high += 0.05;
    }
    for _ in 0..60 {
        let middle = 0.5 * (low + high);
        if ramp_spectrum(middle).norm() >= USABLE_FRACTION {
            low = middle;
        } else {
            high = middle;
        }
    }
    low
}

/// F(ν) = ∫₀¹ 30u²(1−u)² e^{−jνu} du: the Taylor series on the moments below ν = 4, beyond it
/// integration by parts, F = Σ_m (p⁽ᵐ⁾(0) − p⁽ᵐ⁾(1)e^{−jν})/(jν)^{m+1}.
pub fn ramp_spectrum(nu: f64) -> Complex64 {
    if nu.abs() < 4.0 {
        let mut sum = Complex64::new(0.0, 0.0);
        let mut power = Complex64::new(1.0, 0.0);
        for n in 0..40 {
            let m = n as f64;
            let moment = 30.0 * (1.0 / (m + 3.0) - 2.0 / (m + 4.0) + 1.0 / (m + 5.0));
            sum += power * moment;
            power *= Complex64::new(0.0, -nu) / (m + 1.0);
        }
        return sum;
    }
    let e = Complex64::from_polar(1.0, -nu);
    let jn = Complex64::new(0.0, nu);
    (1.0 - e) * 60.0 / jn.powi(3) - (1.0 + e) * 360.0 / jn.powi(4) + (1.0 - e) * 720.0 / jn.powi(5)
}

impl HoldPlan {
    /// The default plan: [`DEFAULT_HOLD_S`] at rest, the longest ramp whose usable range still
    /// reaches `omega_max` (T_r = ν½/ω_max), then `settle_s` at A. The trade-off: a shorter ramp
    /// widens the usable range but asks more of the robot (peak rate 1.875 A/T_r, peak
    /// acceleration 5.77 A/T_r²). At the edge ω_max itself |U̇| is half its DC value, so the
    /// noise there is doubled: a plan for 2ω_max and a fit up to ω_max halve it (measured on a
    /// Crazyflie-like pair, σ = 1 mm, A = 0.25 m: 3σ_E at 0.3 rad/s 6.2e-3 with a 20 s ramp,
    /// 3.2e-3 with a 10 s one, whose tail then needs a hold of 8 s instead of 5 s).
    pub fn new(
        amplitude: f64,
        settle_s: f64,
        omega_max: f64,
        sample_period_s: f64,
    ) -> Result<Self, HoldError> {
        positive("settle_s", settle_s)?;
        if !(omega_max.is_finite() && omega_max >= MIN_FREQUENCY_RAD_S) {
            return Err(HoldError::Plan {
                field: "omega_max",
                value: omega_max,
                reason: "give a finite frequency of at least 1e-6 rad/s",
            });
        }
        let ramp_s = usable_nu() / omega_max;
        let plan = Self {
            amplitude,
            hold_s: DEFAULT_HOLD_S,
            ramp_s,
            duration_s: DEFAULT_HOLD_S + ramp_s + settle_s,
            sample_period_s,
        };
        plan.sample_count()?;
        Ok(plan)
    }

    /// N + 1, the number of samples t_k = kΔt, k = 0 … N, after validating every field.
    pub fn sample_count(&self) -> Result<usize, HoldError> {
        if !(self.amplitude.is_finite() && self.amplitude != 0.0) {
            return Err(HoldError::Plan {
                field: "amplitude",
                value: self.amplitude,
                reason: "give a finite, non-zero amplitude",
            });
        }
        if !(self.hold_s.is_finite() && self.hold_s >= 0.0) {
            return Err(HoldError::Plan {
                field: "hold_s",
                value: self.hold_s,
                reason: "give a finite, non-negative hold",
            });
        }
        positive("ramp_s", self.ramp_s)?;
        checked_sample_count(self.duration_s, self.sample_period_s)?;
        let intervals = (self.duration_s / self.sample_period_s).round() as usize;
        if intervals + 1 > MAX_SIGNAL_SAMPLES {
            return Err(LimitError::Samples((intervals + 1) as f64).into());
        }
        if self.hold_s + self.ramp_s >= self.duration_s {
            return Err(HoldError::Plan {
                field: "duration_s",
                value: self.duration_s,
                reason: "the flight must last longer than the hold and the ramp",
            });
        }
        let after_ramp = self.end_s(intervals) - self.hold_s - self.ramp_s;
        let window = SETTLED_FRACTION * after_ramp / self.sample_period_s;
        if window < MIN_WINDOW_SAMPLES as f64 {
            return Err(HoldError::Plan {
                field: "duration_s",
                value: self.duration_s,
                reason:
                    "the settled window (the last half after the ramp) needs at least 20 samples",
            });
        }
        Ok(intervals + 1)
    }

    /// t_k = kΔt, s.
    pub fn time(&self) -> Result<Vec<f64>, HoldError> {
        let count = self.sample_count()?;
        Ok((0..count)
            .map(|k| k as f64 * self.sample_period_s)
            .collect())
    }

    /// r_k = A w((t_k − hold)/T_r), the smoothstep clamped to [0, 1].
    pub fn reference(&self) -> Result<Vec<f64>, HoldError> {
        let count = self.sample_count()?;
        Ok((0..count).map(|k| self.reference_at(k)).collect())
    }

    /// The usable range, rad/s: |F(ωT_r)| ≥ [`USABLE_FRACTION`] for ω ≤ ν½/T_r.
    pub fn usable_up_to(&self) -> f64 {
        usable_nu() / self.ramp_s
    }

    fn reference_at(&self, k: usize) -> f64 {
        let t = k as f64 * self.sample_period_s;
        let u = ((t - self.hold_s) / self.ramp_s).clamp(0.0, 1.0);
        self.amplitude * u * u * u * (10.0 + u * (6.0 * u - 15.0))
    }

    fn end_s(&self, intervals: usize) -> f64 {
        intervals as f64 * self.sample_period_s
    }

    /// First index of the settled window.
    fn window_start(&self, intervals: usize) -> usize {
        self.last_fraction_start(intervals, SETTLED_FRACTION)
    }

    /// First index of the last `fraction` of the time after the ramp.
    fn last_fraction_start(&self, intervals: usize, fraction: f64) -> usize {
        let end = self.end_s(intervals);
        let start = end - fraction * (end - self.hold_s - self.ramp_s);
        (start / self.sample_period_s).ceil() as usize
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), HoldError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(HoldError::Plan {
            field,
            value,
            reason: "give a finite, positive number of seconds",
        })
    }
}

/// Ĝ(jω) = Ẏ(jω)/U̇(jω) on `points` equally spaced frequencies of [0, `omega_max`], from the
/// `output` logged at the plan's samples (see the module's doc for the formulas). Refused: a bad
/// plan, an output of the wrong length or not finite, fewer than 2 or more than MAX_GRID_POINTS
/// points, more than MAX_HOLD_EVALUATIONS points × samples, ω_max beyond the usable range, and an
/// output that has not settled.
pub fn fit_hold(
    plan: &HoldPlan,
    output: &[f64],
    omega_max: f64,
    points: usize,
) -> Result<LowFrequencyResponse, HoldError> {
    fit(plan, output, omega_max, points, None)
}

/// [`fit_hold`] for a flight that may not have settled, under a stated assumption instead of the
/// settle check's evidence: the output is within `remainder_fraction`·|A| of its final value at the
/// end of the flight. Its `settle_bias` is then that remainder (or the window's own allowance, if
/// larger) over |U̇|. Meant for the denominator of [`LowFrequencyBound::from_difference`], where
/// a relative error of |Ĝ_s| moves |E| by the same relative amount only; every other check of
/// [`fit_hold`] applies.
pub fn fit_hold_assuming(
    plan: &HoldPlan,
    output: &[f64],
    omega_max: f64,
    points: usize,
    remainder_fraction: f64,
) -> Result<LowFrequencyResponse, HoldError> {
    if !(remainder_fraction.is_finite() && (0.0..1.0).contains(&remainder_fraction)) {
        return Err(HoldError::Plan {
            field: "remainder_fraction",
            value: remainder_fraction,
            reason: "give a fraction in [0, 1)",
        });
    }
    fit(plan, output, omega_max, points, Some(remainder_fraction))
}

fn fit(
    plan: &HoldPlan,
    output: &[f64],
    omega_max: f64,
    points: usize,
    assumed_remainder: Option<f64>,
) -> Result<LowFrequencyResponse, HoldError> {
    let samples = plan.sample_count()?;
    if output.len() != samples {
        return Err(HoldError::OutputLength {
            expected: samples,
            got: output.len(),
        });
    }
    if let Some(index) = output.iter().position(|y| !y.is_finite()) {
        return Err(HoldError::NonFiniteOutput { index });
    }
    if !(2..=MAX_GRID_POINTS).contains(&points) {
        return Err(HoldError::GridPoints { points });
    }
    if points.saturating_mul(samples) > MAX_HOLD_EVALUATIONS {
        return Err(HoldError::Evaluations { points, samples });
    }
    let usable = plan.usable_up_to();
    if !(omega_max.is_finite() && omega_max > 0.0 && omega_max <= usable) {
        return Err(HoldError::BeyondUsableRange { omega_max, usable });
    }
    let intervals = samples - 1;
    let settled = match (settle_check(plan, output, intervals), assumed_remainder) {
        (Err(e), Some(fraction)) if e.asks_to_hold_longer() => {
            assumed_settle(plan, output, intervals, fraction)
        }
        (checked, _) => checked?,
    };
    let reference = plan.reference()?;
    let windows = Windows {
        rest: 0..rest_samples(plan, intervals),
        settled: plan.window_start(intervals)..samples,
    };
    let mut omegas = Vec::with_capacity(points);
    let mut response = Vec::with_capacity(points);
    let mut standard_error = Vec::with_capacity(points);
    let mut settle_bias = Vec::with_capacity(points);
    for i in 0..points {
        let omega = omega_max * i as f64 / (points - 1) as f64;
        let input = held_input_transform(&reference, plan.sample_period_s, omega);
        let estimate = output_transform(output, plan.sample_period_s, omega, &settled, &windows);
        omegas.push(omega);
        response.push(estimate.value / input);
        standard_error.push(settled.noise_std * estimate.noise_gain / input.norm());
        settle_bias.push(settled.offset_allowance / input.norm());
    }
    Ok(LowFrequencyResponse {
        omegas,
        response,
        standard_error,
        settle_bias,
        settled,
    })
}

/// Samples with t_k ≤ hold_s (at least the first): the rest window.
fn rest_samples(plan: &HoldPlan, intervals: usize) -> usize {
    ((plan.hold_s / plan.sample_period_s).floor() as usize + 1).min(intervals)
}

/// The rest window S and the settled window E, as sample index ranges.
struct Windows {
    rest: std::ops::Range<usize>,
    settled: std::ops::Range<usize>,
}

/// Ẏ(jω) and (Σ|a_k|²)^½, the factor from the noise σ to its standard error.
struct OutputTransform {
    value: Complex64,
    noise_gain: f64,
}

/// The quadratic fit over the settled window: its noise, its drift and bend, and the rest level;
/// refuses a drift or bend beyond what the noise explains.
fn settle_check(
    plan: &HoldPlan,
    output: &[f64],
    intervals: usize,
) -> Result<SettleCheck, HoldError> {
    let start = plan.window_start(intervals);
    let window = &output[start..];
    let fit = WindowFit::new(window);
    let floor = DRIFT_FLOOR * plan.amplitude.abs();
    let drift_limit = DRIFT_SIGMAS * fit.drift_error + floor;
    let bend_limit = DRIFT_SIGMAS * fit.bend_error + floor;
    let window_s = (window.len() - 1) as f64 * plan.sample_period_s;
    let tail = if fit.drift.abs() > drift_limit {
        let tail_start = plan.last_fraction_start(intervals, TAIL_WINDOW_FRACTION);
        let tail = TailEstimate::new(&output[tail_start..], &fit);
        check_tail(&tail, &fit, plan.amplitude, drift_limit, window_s)?;
        Some(tail)
    } else {
        None
    };
    // A decaying tail bends by (d₂ − d₁)/2: its evidence replaces the bend check.
    if tail.is_none() && fit.bend.abs() > bend_limit {
        return Err(HoldError::NotSettled {
            what: "bends",
            change: fit.bend,
            limit: bend_limit,
            window_s,
        });
    }
    let window_allowance = fit.drift.abs() + BOUND_SIGMAS * fit.drift_error;
    let offset_allowance = tail.map_or(window_allowance, |t| t.remainder.max(window_allowance));
    let rest = rest_samples(plan, intervals);
    Ok(SettleCheck {
        window_start_s: start as f64 * plan.sample_period_s,
        window_samples: window.len(),
        initial_value: output[..rest].iter().sum::<f64>() / rest as f64,
        final_value: fit.mean,
        noise_std: fit.noise_std,
        drift: fit.drift,
        drift_limit,
        bend: fit.bend,
        bend_limit,
        offset_allowance,
        tail,
    })
}

/// The settled window's figures when the settle check is replaced by the assumption that the
/// output is within `fraction`·|A| of its final value at the end.
fn assumed_settle(plan: &HoldPlan, output: &[f64], intervals: usize, fraction: f64) -> SettleCheck {
    let start = plan.window_start(intervals);
    let fit = WindowFit::new(&output[start..]);
    let floor = DRIFT_FLOOR * plan.amplitude.abs();
    let window_allowance = fit.drift.abs() + BOUND_SIGMAS * fit.drift_error;
    let rest = rest_samples(plan, intervals);
    SettleCheck {
        window_start_s: start as f64 * plan.sample_period_s,
        window_samples: output.len() - start,
        initial_value: output[..rest].iter().sum::<f64>() / rest as f64,
        final_value: fit.mean,
        noise_std: fit.noise_std,
        drift: fit.drift,
        drift_limit: DRIFT_SIGMAS * fit.drift_error + floor,
        bend: fit.bend,
        bend_limit: DRIFT_SIGMAS * fit.bend_error + floor,
        offset_allowance: window_allowance.max(fraction * plan.amplitude.abs()),
        tail: None,
    }
}

/// Refuses a tail whose first segment's drift is within DRIFT_SIGMAS standard errors of 0 (no
/// evidence to extrapolate from), one of whose measured ratios has an upper value
/// ρ̂ + BOUND_SIGMAS·σ_ρ outside [0, TAIL_RATIO_LIMIT) (a drift that does not slow down, or one
/// that turns back: an oscillation past a turning point), or whose remainder exceeds
/// TAIL_FRACTION·|A|.
fn check_tail(
    tail: &TailEstimate,
    fit: &WindowFit,
    amplitude: f64,
    drift_limit: f64,
    window_s: f64,
) -> Result<(), HoldError> {
    let evident = tail.drifts[0].abs() > DRIFT_SIGMAS * tail.drift_error
        && !tail.reverses
        && (0.0..TAIL_RATIO_LIMIT).contains(&tail.ratio_upper);
    if !evident {
        if tail.drifts[0].abs() <= DRIFT_SIGMAS * tail.drift_error {
            return Err(HoldError::NotSettled {
                what: "drifts",
                change: fit.drift,
                limit: drift_limit,
                window_s,
            });
        }
        return Err(HoldError::TailNotDecaying {
            drift: fit.drift,
            ratio: tail.ratio,
            ratio_upper: tail.ratio_upper,
            window_s,
        });
    }
    let limit = TAIL_FRACTION * amplitude.abs();
    if tail.remainder > limit {
        return Err(HoldError::TailTooLarge {
            remainder: tail.remainder,
            limit,
        });
    }
    Ok(())
}

impl TailEstimate {
    /// From the tail window's [`TAIL_SEGMENTS`] consecutive segments of n samples each (the
    /// first samples left over in none), the noise σ̂ and the mean ȳ of the settled window, the
    /// window's last M samples.
    fn new(window: &[f64], fit: &WindowFit) -> Self {
        let length = window.len() / TAIL_SEGMENTS;
        let offset = window.len() - TAIL_SEGMENTS * length;
        let lines: Vec<SegmentLine> = (0..TAIL_SEGMENTS)
            .map(|i| SegmentLine::new(&window[offset + i * length..offset + (i + 1) * length]))
            .collect();
        let sigma = fit.noise_std;
        let drift_error = sigma * lines[0].error_per_sigma;
        let significant = |line: &SegmentLine| line.change.abs() > DRIFT_SIGMAS * drift_error;
        let (mut ratio, mut ratio_error, mut ratio_upper) = (f64::NAN, f64::NAN, f64::NEG_INFINITY);
        let (mut pairs, mut reverses) = (0, false);
        for (i, pair) in lines.windows(2).enumerate() {
            if i > 0 && !significant(&pair[0]) {
                break;
            }
            pairs += 1;
            let pair_ratio = pair[1].change / pair[0].change;
            let pair_error =
                drift_error * (1.0 + pair_ratio * pair_ratio).sqrt() / pair[0].change.abs();
            let upper = pair_ratio + BOUND_SIGMAS * pair_error;
            reverses |= upper < 0.0;
            if upper.is_nan() || upper > ratio_upper {
                (ratio, ratio_error, ratio_upper) = (pair_ratio, pair_error, upper);
            }
        }
        let (last, before) = (&lines[TAIL_SEGMENTS - 1], &lines[TAIL_SEGMENTS - 2]);
        let last_mean_change = last.mean - before.mean;
        let mean_change_error = sigma * (2.0 / length as f64).sqrt();
        // Where the later drifts are lost in the noise, the ratio is not measured there: the
        // largest one accepted stands in for it.
        let extrapolation = if pairs == TAIL_SEGMENTS - 1 {
            ratio_upper.clamp(0.0, TAIL_RATIO_LIMIT)
        } else {
            TAIL_RATIO_LIMIT
        };
        // ȳ and m_K are means over nested sets of the last M and n samples.
        let settled_offset_error = sigma * (1.0 / length as f64 - 1.0 / fit.count).abs().sqrt();
        let remainder = (last_mean_change.abs() + BOUND_SIGMAS * mean_change_error) * extrapolation
            / (1.0 - extrapolation)
            + (fit.mean - last.mean).abs()
            + BOUND_SIGMAS * settled_offset_error;
        let mut drifts = [0.0; TAIL_SEGMENTS];
        for (drift, line) in drifts.iter_mut().zip(&lines) {
            *drift = line.change;
        }
        Self {
            drifts,
            drift_error,
            last_mean_change,
            mean_change_error,
            ratio,
            ratio_error,
            ratio_upper,
            extrapolation_ratio: extrapolation,
            reverses,
            remainder,
        }
    }
}

/// A least squares line over one segment of the tail window, x from −1 to 1.
struct SegmentLine {
    mean: f64,
    /// 2c₁, the change across the segment.
    change: f64,
    /// The change's standard error over σ: 2/(Σx²)^½.
    error_per_sigma: f64,
}

impl SegmentLine {
    fn new(samples: &[f64]) -> Self {
        let count = samples.len() as f64;
        let centre = 0.5 * (count - 1.0);
        let mean = samples.iter().sum::<f64>() / count;
        let (mut xy, mut xx) = (0.0, 0.0);
        for (k, y) in samples.iter().enumerate() {
            let x = (k as f64 - centre) / centre;
            xy += x * (y - mean);
            xx += x * x;
        }
        Self {
            mean,
            change: 2.0 * xy / xx,
            error_per_sigma: 2.0 / xx.sqrt(),
        }
    }
}

/// y ≈ ȳ + c₁x + c₂(x² − ⟨x²⟩) on the window, x from −1 to 1: three orthogonal terms on the
/// symmetric grid, so each coefficient's standard error is σ̂/‖term‖.
struct WindowFit {
    mean: f64,
    /// 2c₁, the line's change across the window.
    drift: f64,
    drift_error: f64,
    /// c₂, the parabola's rise from the centre to the ends.
    bend: f64,
    bend_error: f64,
    noise_std: f64,
    /// M, the window's samples.
    count: f64,
}

impl WindowFit {
    fn new(window: &[f64]) -> Self {
        // The line part is the segment's line (the quadratic term is orthogonal to both).
        let line = SegmentLine::new(window);
        let count = window.len() as f64;
        let centre = 0.5 * (count - 1.0);
        let x = |k: usize| (k as f64 - centre) / centre;
        let mean_square = (0..window.len()).map(|k| x(k).powi(2)).sum::<f64>() / count;
        let q = |k: usize| x(k).powi(2) - mean_square;
        let (mut qy, mut qq) = (0.0, 0.0);
        for (k, y) in window.iter().enumerate() {
            qy += q(k) * (y - line.mean);
            qq += q(k).powi(2);
        }
        let (c1, c2) = (0.5 * line.change, qy / qq);
        let residual: f64 = window
            .iter()
            .enumerate()
            .map(|(k, y)| (y - line.mean - c1 * x(k) - c2 * q(k)).powi(2))
            .sum();
        let noise_std = (residual / (count - 3.0)).sqrt();
        Self {
            mean: line.mean,
            drift: line.change,
            drift_error: line.error_per_sigma * noise_std,
            bend: c2,
            bend_error: noise_std / qq.sqrt(),
            noise_std,
            count,
        }
    }
}

/// e^{−jωt_k} for k = 0, 1, …: a rotation by e^{−jωΔt} per step, recomputed exactly every 256
/// steps so that rounding does not accumulate.
fn phasors(omega: f64, sample_period: f64) -> impl Iterator<Item = Complex64> {
    let step = Complex64::from_polar(1.0, -omega * sample_period);
    let mut current = Complex64::new(1.0, 0.0);
    (0usize..).map(move |k| {
        if k % 256 == 0 {
            current = Complex64::from_polar(1.0, -omega * sample_period * k as f64);
        }
        let value = current;
        current *= step;
        value
    })
}

/// U̇(jω) = Σ_{k=1}^{N} (r_k − r_{k−1}) e^{−jωt_k}: the held staircase's jumps.
fn held_input_transform(reference: &[f64], sample_period: f64, omega: f64) -> Complex64 {
    reference
        .windows(2)
        .zip(phasors(omega, sample_period).skip(1))
        .map(|(pair, phasor)| phasor * (pair[1] - pair[0]))
        .sum()
}

/// Ẏ(jω) = γ(ȳ − b) + jωΔt Σ c_k (y_k − b) e^{−jωt_k} and its noise gain (module doc).
fn output_transform(
    output: &[f64],
    sample_period: f64,
    omega: f64,
    settled: &SettleCheck,
    windows: &Windows,
) -> OutputTransform {
    let last = output.len() - 1;
    let trapezoid = |k: usize| if k == 0 || k == last { 0.5 } else { 1.0 };
    let rest = settled.initial_value;
    let mut weighted = Complex64::new(0.0, 0.0);
    let mut phasor_sum = Complex64::new(0.0, 0.0);
    let mut in_rest = Complex64::new(0.0, 0.0);
    let mut in_settled = Complex64::new(0.0, 0.0);
    for (k, (y, phasor)) in output.iter().zip(phasors(omega, sample_period)).enumerate() {
        let term = phasor * trapezoid(k);
        weighted += term * (y - rest);
        phasor_sum += term;
        if windows.rest.contains(&k) {
            in_rest += term;
        } else if windows.settled.contains(&k) {
            in_settled += term;
        }
    }
    let end = last as f64 * sample_period;
    let j_omega_dt = Complex64::new(0.0, omega * sample_period);
    let gamma =
        Complex64::from_polar(1.0, -omega * end) * (1.0 - (omega * sample_period).powi(2) / 12.0);
    let value = gamma * (settled.final_value - rest) + j_omega_dt * weighted;
    let beta = gamma + j_omega_dt * phasor_sum;
    let rest_count = windows.rest.len() as f64;
    let settled_count = windows.settled.len() as f64;
    let trapezoid_squares = last as f64 - 0.5;
    let variance = (omega * sample_period).powi(2) * trapezoid_squares
        + gamma.norm_sqr() / settled_count
        + 2.0 * (j_omega_dt * in_settled * gamma.conj()).re / settled_count
        + beta.norm_sqr() / rest_count
        - 2.0 * (j_omega_dt * in_rest * beta.conj()).re / rest_count;
    OutputTransform {
        value,
        noise_gain: variance.max(0.0).sqrt(),
    }
}

/// U_low, an upper value of |E(jω)| = |G_t/G_s − 1| on [0, ω_max] from two hold fits on one grid:
/// at grid point i, uᵢ = |Ĝ_t/Ĝ_s − 1| + BOUND_SIGMAS·σ_E + b_E with the first-order propagation
/// σ_E² = σ_t²/|Ĝ_s|² + |Ĝ_t|²σ_s²/|Ĝ_s|⁴ of the two (independent) standard errors and, likewise,
/// b_E = b_t/|Ĝ_s| + |Ĝ_t| b_s/|Ĝ_s|² of the two settle biases.
/// Between ωᵢ and ωᵢ₊₁ the envelope is max(uᵢ, uᵢ₊₁) + allowanceᵢ, the slope allowance
/// allowanceᵢ = ¼ max(|Δ²uᵢ|, |Δ²uᵢ₊₁|) (Δ²uᵢ = uᵢ₊₁ − 2uᵢ + uᵢ₋₁, taken at the nearest interior
/// point at the ends): twice h²/8 |u''|, the most a C² function rises above its larger endpoint,
/// with u'' estimated from the grid. Outside [0, ω_max] there is no evidence: infinity.
#[derive(Clone, Debug, PartialEq)]
pub struct LowFrequencyBound {
    /// rad/s, from 0.
    pub omegas: Vec<f64>,
    pub upper: Vec<f64>,
    /// One per interval [ωᵢ, ωᵢ₊₁].
    pub allowance: Vec<f64>,
}

impl LowFrequencyBound {
    /// The bound from the target's and the source's fits on the same grid; refused when the
    /// grids differ or |Ĝ_s| is within BOUND_SIGMAS standard errors of 0.
    pub fn new(
        target: &LowFrequencyResponse,
        source: &LowFrequencyResponse,
    ) -> Result<Self, HoldError> {
        if target.omegas != source.omegas || target.omegas.len() < 2 {
            return Err(HoldError::GridMismatch);
        }
        let mut upper = Vec::with_capacity(target.omegas.len());
        for (i, &omega) in target.omegas.iter().enumerate() {
            let (gt, gs) = (target.response[i], source.response[i]);
            let (st, ss) = (target.standard_error[i], source.standard_error[i]);
            let source_gain = gs.norm();
            let (bt, bs) = (target.settle_bias[i], source.settle_bias[i]);
            if source_gain <= BOUND_SIGMAS * ss + bs || source_gain.is_nan() {
                return Err(HoldError::SourceIndistinct { omega });
            }
            let sigma = (st.powi(2) / source_gain.powi(2)
                + gt.norm_sqr() * ss.powi(2) / source_gain.powi(4))
            .sqrt();
            let bias = bt / source_gain + gt.norm() * bs / source_gain.powi(2);
            upper.push((gt / gs - 1.0).norm() + BOUND_SIGMAS * sigma + bias);
        }
        let allowance = slope_allowances(&upper);
        Ok(Self {
            omegas: target.omegas.clone(),
            upper,
            allowance,
        })
    }

    /// The bound from the fit of the difference of two flights of the same plan, Δ̂ ≈ G_t − G_s
    /// (the target's output minus the source's), and the source's own fit:
    /// |E| = |Δ|/|G_s| ≤ (|Δ̂| + 3σ_Δ + b_Δ)/(|Ĝ_s| − 3σ_s − b_s) per grid point. Robots of one
    /// family share their slow modes, which cancel in Δ: its fit can settle where neither
    /// robot's does, and the source's fit may then come from [`fit_hold_assuming`]. Refused when
    /// the grids differ or the denominator is not positive.
    pub fn from_difference(
        difference: &LowFrequencyResponse,
        source: &LowFrequencyResponse,
    ) -> Result<Self, HoldError> {
        if difference.omegas != source.omegas || source.omegas.len() < 2 {
            return Err(HoldError::GridMismatch);
        }
        let mut upper = Vec::with_capacity(source.omegas.len());
        for (i, &omega) in source.omegas.iter().enumerate() {
            let numerator = difference.response[i].norm()
                + BOUND_SIGMAS * difference.standard_error[i]
                + difference.settle_bias[i];
            let denominator = source.response[i].norm()
                - BOUND_SIGMAS * source.standard_error[i]
                - source.settle_bias[i];
            if denominator.is_nan() || denominator <= 0.0 {
                return Err(HoldError::SourceIndistinct { omega });
            }
            upper.push(numerator / denominator);
        }
        let allowance = slope_allowances(&upper);
        Ok(Self {
            omegas: source.omegas.clone(),
            upper,
            allowance,
        })
    }

    /// The envelope at ω, rad/s: infinity outside the grid's span (or for a NaN).
    pub fn upper_at(&self, omega: f64) -> f64 {
        let last = self.omegas.len() - 1;
        if !(omega >= self.omegas[0] && omega <= self.omegas[last]) {
            return f64::INFINITY;
        }
        let interval = self
            .omegas
            .partition_point(|&grid| grid <= omega)
            .saturating_sub(1)
            .min(last - 1);
        self.upper[interval].max(self.upper[interval + 1]) + self.allowance[interval]
    }

    /// The envelope's largest value over [0, ω_max].
    pub fn supremum(&self) -> f64 {
        self.upper
            .windows(2)
            .zip(&self.allowance)
            .map(|(pair, allowance)| pair[0].max(pair[1]) + allowance)
            .fold(0.0, f64::max)
    }
}

/// ¼ max(|Δ²uᵢ|, |Δ²uᵢ₊₁|) per interval; with two points, |u₁ − u₀|.
fn slope_allowances(upper: &[f64]) -> Vec<f64> {
    if upper.len() < 3 {
        return vec![(upper[1] - upper[0]).abs()];
    }
    let second: Vec<f64> = upper
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    let at = |i: usize| second[i.clamp(1, second.len()) - 1];
    (0..upper.len() - 1)
        .map(|i| 0.25 * at(i).max(at(i + 1)))
        .collect()
}
