//! Sinusoid experiments on a baseline system: the plan, and the fit of its steady-state response.
//!
//! A reference r(t) = A sin(ωt) is flown for a settle time plus whole periods; after the settle
//! time the output is regressed on [sin ωt, cos ωt, 1] by linear least squares:
//! y ≈ a sin ωt + b cos ωt + c, so that G(jω) = (a + j b)/A.

use serde::{Deserialize, Serialize};
use shareguard_lti::Complex64;

/// One sinusoid experiment. Units: rad/s, metres (or the axis' unit), seconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExperimentPlan {
    pub omega_rad_s: f64,
    /// A, the amplitude of the reference.
    pub amplitude: f64,
    /// Time given to transients before the fit window, s.
    pub settle_s: f64,
    /// Whole periods 2π/ω in the fit window.
    pub periods: f64,
    /// Δt of the reference and the logged output, s.
    pub sample_period_s: f64,
}

/// How long experiments last: a settle time of `settle_periods` periods 2π/ω, but at least
/// `min_settle_s` (it must outlast the baseline's transients), then `periods` whole periods, or more
/// to fill `min_window_s`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DurationPolicy {
    pub min_settle_s: f64,
    /// Settle time in units of 1/ω (so low frequencies settle longer).
    pub settle_periods: f64,
    /// Whole periods in the fit window…
    pub periods: f64,
    /// … raised until the window lasts at least this long, s (more data where periods are short).
    pub min_window_s: f64,
    pub sample_period_s: f64,
}

impl Default for DurationPolicy {
    fn default() -> Self {
        Self {
            min_settle_s: 5.0,
            settle_periods: 1.0,
            periods: 3.0,
            min_window_s: 5.0,
            sample_period_s: 0.01,
        }
    }
}

impl DurationPolicy {
    /// The plan at ω for a reference amplitude.
    pub fn plan(&self, omega: f64, amplitude: f64) -> ExperimentPlan {
        let period = 2.0 * std::f64::consts::PI / omega;
        ExperimentPlan {
            omega_rad_s: omega,
            amplitude,
            settle_s: (self.settle_periods * period).max(self.min_settle_s),
            periods: self.periods.max((self.min_window_s / period).ceil()),
            sample_period_s: self.sample_period_s,
        }
    }
}

impl ExperimentPlan {
    /// Settle time plus the fit window, s.
    pub fn duration_s(&self) -> f64 {
        self.settle_s + self.periods * 2.0 * std::f64::consts::PI / self.omega_rad_s
    }

    /// Number of samples, t_k = kΔt for k = 0 … n − 1.
    pub fn sample_count(&self) -> usize {
        (self.duration_s() / self.sample_period_s).ceil() as usize + 1
    }

    /// The sampled reference A sin(ω t_k).
    pub fn reference(&self) -> Vec<f64> {
        (0..self.sample_count())
            .map(|k| self.reference_at(k as f64 * self.sample_period_s))
            .collect()
    }

    /// The reference at any time t (s): A sin(ωt) from t = 0, the robot at rest (0) before.
    pub fn reference_at(&self, t: f64) -> f64 {
        if t < 0.0 {
            0.0
        } else {
            self.amplitude * (self.omega_rad_s * t).sin()
        }
    }
}

/// The frequency response measured by one experiment.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrequencyResponseSample {
    pub omega_rad_s: f64,
    /// Ĝ(jω) as [re, im].
    pub response: [f64; 2],
    /// √E|Ĝ − G|², from the residual of the fit.
    pub standard_error: f64,
    /// √(Σ_{h=2,3} |residual harmonic h|²) / |fundamental|: near 0 for a linear response.
    pub harmonic_ratio: f64,
    /// Samples in the fit window.
    pub fitted_samples: usize,
    /// The fit's residual at the free lines around ω, where a multi-frequency fit has them (see
    /// [`LocalResidual`]); `None` for a single sinusoid's fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local: Option<LocalResidual>,
}

impl FrequencyResponseSample {
    pub fn response(&self) -> Complex64 {
        Complex64::new(self.response[0], self.response[1])
    }

    /// The squared bias a transient still leaves in Ĝ, from its earlier windows
    /// ([`EarlyFits`], [`transient_bias`] against white noise); zero without them.
    pub fn transient_bias(&self) -> f64 {
        let Some((local, early)) = self.early_fits() else {
            return 0.0;
        };
        let moved = |i: usize| early.response(i) - self.response();
        transient_bias(
            moved(1),
            moved(0),
            local.white_standard_error.powi(2),
            early.shift_fraction,
        )
    }

    /// Whether that bias is material: above [`MATERIAL_BIAS`] of the white-noise variance (a
    /// transient the settle time did not bring below the noise).
    pub fn unsettled(&self) -> bool {
        self.early_fits().is_some_and(|(local, _)| {
            self.transient_bias() > MATERIAL_BIAS * local.white_standard_error.powi(2)
        })
    }

    fn early_fits(&self) -> Option<(&LocalResidual, &EarlyFits)> {
        let local = self.local.as_ref()?;
        Some((local, local.early.as_ref()?))
    }

    /// The same measurement against a reference `factor` times the one it was fitted against:
    /// Ĝ/factor, every error and local residual scaled alike.
    pub fn rescaled(mut self, factor: Complex64) -> Self {
        let g = self.response() / factor;
        self.response = [g.re, g.im];
        self.standard_error /= factor.norm();
        if let Some(local) = self.local.as_mut() {
            local.white_standard_error /= factor.norm();
            for line in local.responses.iter_mut() {
                let d = Complex64::new(line[0], line[1]) / factor;
                *line = [d.re, d.im];
            }
            if let Some(early) = local.early.as_mut() {
                for fit in early.responses.iter_mut() {
                    let g = Complex64::new(fit[0], fit[1]) / factor;
                    *fit = [g.re, g.im];
                }
            }
        }
        self
    }
}

/// Lines of a multi-frequency fit's window around each fitted frequency whose residual is kept
/// (see [`LocalResidual`]).
pub const LOCAL_LINES: usize = 4;

/// The residual of a multi-frequency fit at the [`LOCAL_LINES`] lines 2πj/T nearest a fitted
/// frequency ω that the flight does not excite, each expressed as a response: D_j = c_j/(A e^{jφ})
/// with c_j the residual's sinusoid at line j and A e^{jφ} the reference's line at ω. Under white
/// noise E|D_j|² equals E|Ĝ − G|²; a transient not yet settled, distortion products or another
/// axis' coupling raise the D_j near the lines they bias (Pintelon and Schoukens' local estimate
/// from a single period). Two robots that flew the same plan have the same lines, so the error of
/// a combination Ĝ_t − R·Ĝ_s can be judged from D_t,j − R·D_s,j, in which what the robots share
/// cancels ([`paired_standard_error`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalResidual {
    /// √E|Ĝ − G|² under white noise: σ̂ through the regression, in Ĝ's units.
    pub white_standard_error: f64,
    /// The lines' frequencies, rad/s; the first `count` are used.
    pub omegas_rad_s: [f64; LOCAL_LINES],
    /// D_j as [re, im], in Ĝ's units.
    pub responses: [[f64; 2]; LOCAL_LINES],
    pub count: usize,
    /// The same line fitted on earlier windows of the same length ([`EarlyFits`]); `None` where
    /// the settle time leaves no room for them (and in logs stored before they were kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub early: Option<EarlyFits>,
}

/// The windows of [`EarlyFits`] start this far into the settle time s: at its fraction 1 − 2h
/// (the fade-in's end, s/2) and 1 − h, for h = s/4.
pub const EARLY_STARTS: [f64; 2] = [0.5, 0.75];

/// A fitted line's response on windows of the fit's own length T (whole periods, so the lines
/// stay orthogonal) that start earlier, inside the settle time: at t₂ = s − 2h and t₁ = s − h
/// ([`EARLY_STARTS`]), after the fade-in, so the reference is the same multisine. What moves a
/// line's fit between them is the transient the settle was meant to outlast.
///
/// **The bias they estimate.** A transient decaying as e^{−λt} (one mode, λ complex with Re λ > 0)
/// adds to the line's fit from a window starting at t the bias B(t) = B(s)·e^{−(λ + jω)(t − s)}:
/// the window's projection of e^{−λt} on e^{jωt} scales with the start exactly, as the window's
/// length is fixed. So with z = e^{(λ + jω)h}, the measured differences from the fit at s are
/// D₁ = B(s)(z − 1) and D₂ = B(s)(z² − 1): z = D₂/D₁ − 1 and B(s) = D₁²/(D₂ − 2D₁), exact for
/// one mode without noise ([`transient_bias`]). Under white noise of variance σ² per fitted
/// response, D₂ has variance 2(2h/T)σ² (the windows share all but 2h seconds).
///
/// **Their use.** A fit whose earlier windows show a bias above its white noise's standard error
/// is called unsettled (`multisine::AxisFit::unsettled`, [`FrequencyResponseSample::unsettled`]):
/// its refusals name the settle time and the study's ingest report shows it; `certify` notes the
/// pairs where it stays in Ĝ_t − R·Ĝ_s ([`pair_unsettled`]). It is an estimate, not a bound (on
/// a sharp resonance's line it reads low, as two conjugate modes are not one). The fitted
/// response's standard error does not count the bias: on `reproduce`'s robots at their 3 s
/// settle, counting it (in Ĝ_t − R·Ĝ_s, what the pair shares cancelled) costs every seed a fourth
/// flight (62.3 s against 39.2–47.2 s) for Ê* that are within +0.2 … +6.5 % of the long
/// experiments without it (BENCHMARKS.md, issue 13, session 7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EarlyFits {
    /// Ĝ from t₂ and from t₁, as [re, im], in Ĝ's units.
    pub responses: [[f64; 2]; 2],
    /// 2h/T, the share of the window that the earliest start moves.
    pub shift_fraction: f64,
}

impl EarlyFits {
    /// Ĝ from t₂ (`i` = 0) or t₁ (1).
    fn response(&self, i: usize) -> Complex64 {
        Complex64::new(self.responses[i][0], self.responses[i][1])
    }
}

/// Whether a transient the two robots do not share leaves a material bias in Ĝ_t − R·Ĝ_s
/// (R = Ĝ_t/Ĝ_s, the numerator of Ĝ_s⁻¹Ĝ_t − 1): the squared bias of [`pair_transient`] above
/// [`MATERIAL_BIAS`] of the pair's white-noise variance. False unless both fits kept earlier
/// windows over one shift.
pub fn pair_unsettled(target: &FrequencyResponseSample, source: &FrequencyResponseSample) -> bool {
    pair_transient(target, source)
        .is_some_and(|(transient, white)| transient.squared_bias() > MATERIAL_BIAS * white)
}

/// The [`transient`] of Ĝ_t − R·Ĝ_s (R = Ĝ_t/Ĝ_s) from the two fits' earlier windows, and the
/// pair's white-noise variance σ_t² + |R|²σ_s²; `None` unless both kept earlier windows over one
/// shift.
fn pair_transient(
    target: &FrequencyResponseSample,
    source: &FrequencyResponseSample,
) -> Option<(Transient, f64)> {
    let ((t_local, t), (s_local, s)) = (target.early_fits()?, source.early_fits()?);
    if (t.shift_fraction - s.shift_fraction).abs() > 1e-9 {
        return None;
    }
    let ratio = target.response() / source.response();
    let moved = |i: usize| {
        (t.response(i) - target.response()) - ratio * (s.response(i) - source.response())
    };
    let white = t_local.white_standard_error.powi(2)
        + ratio.norm_sqr() * s_local.white_standard_error.powi(2);
    Some((
        transient(moved(1), moved(0), white, t.shift_fraction),
        white,
    ))
}

/// The pair's sample of f = |Ĝ_s⁻¹Ĝ_t − 1| with the bias of a transient the settle time did not
/// outlast taken out, where the fits' earlier windows see one: with one decaying mode, the
/// pair's bias B in Ĝ_t − R·Ĝ_s (R = Ĝ_t/Ĝ_s) gives G_t/G_s ≈ R − B/Ĝ_s, so
/// f_c = |R − B/Ĝ_s − 1|; with a change no decaying mode explains, f + |D₂|/|Ĝ_s| (its whole
/// size, the worst direction). `None` where no transient is seen or either fit kept no earlier
/// windows.
pub fn pair_objective_without_transient(
    target: &FrequencyResponseSample,
    source: &FrequencyResponseSample,
) -> Option<f64> {
    let (transient, _) = pair_transient(target, source)?;
    let gs = source.response();
    let ratio = target.response() / gs;
    match transient {
        Transient::Unseen => None,
        Transient::Decaying(bias) => Some((ratio - bias / gs - 1.0).norm()),
        Transient::Unexplained(seen) => Some((ratio - 1.0).norm() + seen.sqrt() / gs.norm()),
    }
}

/// A transient's bias in f counts as too large to correct from this fraction of f on (beyond the
/// sample's own three standard errors): the one decaying mode of [`EarlyFits`] then no longer
/// describes it well enough to count the sample at its corrected value (measured: on a ζ = 0.05
/// resonance sampled 5 s after its start, biases of 35 % of f, corrected to within 1 % of |E| at
/// one line and in the wrong direction at its neighbour). 10 %: the precision issue 13 asks of Ê*.
pub const GROSS_TRANSIENT_FRACTION: f64 = 0.1;

/// Whether the transient a pair's fits' earlier windows see biases f = |Ĝ_s⁻¹Ĝ_t − 1| by more
/// than [`GROSS_TRANSIENT_FRACTION`]·f + 3σ_f (|B|/|Ĝ_s| for one decaying mode, |D₂|/|Ĝ_s| for a
/// change none explains; σ_f the pair's white-noise standard error in f).
pub fn pair_transient_gross(
    target: &FrequencyResponseSample,
    source: &FrequencyResponseSample,
) -> bool {
    let Some((transient, white)) = pair_transient(target, source) else {
        return false;
    };
    let gs = source.response().norm();
    let f = (target.response() / source.response() - 1.0).norm();
    let size = transient.squared_bias().sqrt() / gs;
    size > GROSS_TRANSIENT_FRACTION * f + 3.0 * white.sqrt() / gs
}

/// A transient's squared bias counts as material against a fit's white-noise variance from this
/// share on (the bias as large as the noise's standard error): below it the fit is settled. Not
/// against the fit's own standard error, which the transient's leakage into the free lines
/// raises.
pub const MATERIAL_BIAS: f64 = 1.0;

/// A transient is taken as seen when |D₂|² exceeds its white-noise variance this many times
/// (|D₂|²/var is exponential with mean 1 under white noise: a false alarm on e⁻⁹ ≈ 10⁻⁴ of
/// lines, three standard deviations of |D₂|).
pub const TRANSIENT_SIGNIFICANCE: f64 = 9.0;

/// What the earlier windows of a fit say of its transient: [`transient`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transient {
    /// D₂ within [`TRANSIENT_SIGNIFICANCE`] of white noise: none seen.
    Unseen,
    /// One decaying mode explains the differences (|z| > 1): B(s) = D₁²/(D₂ − 2D₁), the bias it
    /// leaves at the window, in the fit's units (the response is Ĝ − B(s)).
    Decaying(Complex64),
    /// A change no decaying mode explains (|z| ≤ 1), of squared size |D₂|².
    Unexplained(f64),
}

impl Transient {
    /// |B(s)|², or |D₂|² where no decaying mode explains the change.
    pub fn squared_bias(self) -> f64 {
        match self {
            Self::Unseen => 0.0,
            Self::Decaying(bias) => bias.norm_sqr(),
            Self::Unexplained(seen) => seen,
        }
    }
}

/// The transient of a fit whose earlier windows differ from it by `near` (D₁, from t₁) and `far`
/// (D₂, from t₂) (see [`EarlyFits`]); `variance` the fitted response's white-noise variance and
/// `shift_fraction` 2h/T. Unseen when D₂ is within [`TRANSIENT_SIGNIFICANCE`] of white noise
/// (the local content is no yardstick here: a transient's leakage raises it).
pub fn transient(near: Complex64, far: Complex64, variance: f64, shift_fraction: f64) -> Transient {
    let noise = 2.0 * shift_fraction * variance;
    let seen = far.norm_sqr();
    if seen.is_nan() || seen <= TRANSIENT_SIGNIFICANCE * noise {
        return Transient::Unseen;
    }
    let z = far / near - 1.0;
    let bias = near * near / (far - 2.0 * near);
    if z.norm() > 1.0 && bias.norm_sqr().is_finite() {
        Transient::Decaying(bias)
    } else {
        Transient::Unexplained(seen)
    }
}

/// |B(s)|² of [`transient`]: zero when unseen, |D₂|² (the whole change seen) when no decaying
/// transient explains the differences.
pub fn transient_bias(near: Complex64, far: Complex64, variance: f64, shift_fraction: f64) -> f64 {
    transient(near, far, variance, shift_fraction).squared_bias()
}

impl LocalResidual {
    /// The mean of |D_t,j − ratio·D_s,j|² over the lines (E|Ĝ_t − ratio·Ĝ_s − (G_t − ratio·G_s)|²
    /// as the lines estimate it) and its white-noise value, or `None` unless both fits kept the
    /// same lines.
    fn paired_variances(&self, source: &Self, ratio: Complex64) -> Option<(f64, f64)> {
        let count = self.count.min(LOCAL_LINES);
        let same_lines = count > 0
            && count == source.count
            && self.omegas_rad_s[..count]
                .iter()
                .zip(&source.omegas_rad_s[..count])
                .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs().max(1.0));
        if !same_lines {
            return None;
        }
        let local = self.responses[..count]
            .iter()
            .zip(&source.responses[..count])
            .map(|(t, s)| {
                (Complex64::new(t[0], t[1]) - ratio * Complex64::new(s[0], s[1])).norm_sqr()
            })
            .sum::<f64>()
            / count as f64;
        let white = self.white_standard_error.powi(2)
            + ratio.norm_sqr() * source.white_standard_error.powi(2);
        Some((local, white))
    }
}

/// The local content replaces the white-noise variance of a fitted response when it exceeds it
/// by this factor: the 99th percentile of χ²₈/8, the ratio's law under white noise with
/// [`LOCAL_LINES`] = 4 lines (8 coefficients), so white noise alone trips it on 1 % of lines.
pub const LOCAL_SIGNIFICANCE: f64 = 2.51;

/// √E|Ĝ_t − R·Ĝ_s − (G_t − R·G_s)|² for R = `ratio`, the error of the numerator of
/// Ĝ_s⁻¹Ĝ_t − 1 = (Ĝ_t − Ĝ_s)/Ĝ_s at R = Ĝ_t/Ĝ_s. Where both samples keep the same local lines
/// (two robots that flew one plan), it is judged from the pair's own residual combination
/// D_t,j − R·D_s,j: the larger of its mean square and white noise when it exceeds white noise by
/// [`LOCAL_SIGNIFICANCE`], white noise otherwise; so a transient or distortion product the two
/// robots share, which cancels in the ratio, does not count against it, and one they do not
/// share does. Otherwise √(σ_t² + |R|²σ_s²) from each sample's own standard error.
pub fn paired_standard_error(
    target: &FrequencyResponseSample,
    source: &FrequencyResponseSample,
    ratio: Complex64,
) -> f64 {
    let paired = target
        .local
        .as_ref()
        .zip(source.local.as_ref())
        .and_then(|(t, s)| t.paired_variances(s, ratio));
    match paired {
        Some((local, white)) if local > LOCAL_SIGNIFICANCE * white => local.sqrt(),
        Some((_, white)) => white.sqrt(),
        None => (target.standard_error.powi(2) + ratio.norm_sqr() * source.standard_error.powi(2))
            .sqrt(),
    }
}

/// Why a log could not be fitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("{got} samples after the {settle_s} s settle time; the fit needs at least {needed} (fly {periods} whole periods)")]
    TooShort {
        got: usize,
        needed: usize,
        settle_s: f64,
        periods: f64,
    },
    #[error("output sample {index} is not finite")]
    NonFinite { index: usize },
    #[error("the output is not proportional to the reference: no sinusoid at ω = {omega} rad/s")]
    Degenerate { omega: f64 },
}

/// Least squares of y on the columns of `columns` (each a regressor sampled like y): returns the
/// coefficients and the residual, solving the normal equations by Cholesky.
fn least_squares(
    columns: &[Vec<f64>],
    y: &[f64],
) -> Option<(Vec<f64>, Vec<f64>, nalgebra::DMatrix<f64>)> {
    let p = columns.len();
    let gram = nalgebra::DMatrix::from_fn(p, p, |i, j| {
        columns[i].iter().zip(&columns[j]).map(|(a, b)| a * b).sum()
    });
    let rhs =
        nalgebra::DVector::from_fn(p, |i, _| columns[i].iter().zip(y).map(|(a, b)| a * b).sum());
    let cholesky = gram.cholesky()?;
    let coefficients = cholesky.solve(&rhs);
    let residual: Vec<f64> = (0..y.len())
        .map(|k| y[k] - (0..p).map(|i| coefficients[i] * columns[i][k]).sum::<f64>())
        .collect();
    Some((
        coefficients.iter().copied().collect(),
        residual,
        cholesky.inverse(),
    ))
}

/// Fits Ĝ(jω) from the output logged while flying `plan` (sampled at the plan's Δt from t = 0).
pub fn fit_response(
    plan: &ExperimentPlan,
    output: &[f64],
) -> Result<FrequencyResponseSample, FitError> {
    if let Some(index) = output.iter().position(|y| !y.is_finite()) {
        return Err(FitError::NonFinite { index });
    }
    let dt = plan.sample_period_s;
    let w = plan.omega_rad_s;
    let first = (plan.settle_s / dt).ceil() as usize;
    let window: Vec<usize> = (first..output.len()).collect();
    let per_period = (2.0 * std::f64::consts::PI / w / dt).max(1.0);
    let needed = ((plan.periods * per_period).floor() as usize).max(8);
    if window.len() < needed {
        return Err(FitError::TooShort {
            got: window.len(),
            needed,
            settle_s: plan.settle_s,
            periods: plan.periods,
        });
    }
    let t: Vec<f64> = window.iter().map(|&k| k as f64 * dt).collect();
    let y: Vec<f64> = window.iter().map(|&k| output[k]).collect();
    let Some((c, residual, inverse)) = fit_sinusoid(w, dt, first, &y) else {
        return Err(FitError::Degenerate { omega: w });
    };
    let n = y.len() as f64;
    let rss: f64 = residual.iter().map(|r| r * r).sum();
    let residual_variance = rss / (n - 3.0).max(1.0);
    let variance_ab = residual_variance * (inverse[(0, 0)] + inverse[(1, 1)]);
    let a = plan.amplitude;
    let fundamental = c[0].hypot(c[1]);
    // Harmonic content of the residual at 2ω and 3ω.
    let mut harmonic = 0.0;
    for h in [2.0, 3.0] {
        let s: Vec<f64> = t.iter().map(|t| (h * w * t).sin()).collect();
        let co: Vec<f64> = t.iter().map(|t| (h * w * t).cos()).collect();
        if let Some((hc, _, _)) = least_squares(&[s, co], &residual) {
            harmonic += hc[0] * hc[0] + hc[1] * hc[1];
        }
    }
    let standard_error = variance_ab.sqrt() / a.abs();
    Ok(FrequencyResponseSample {
        omega_rad_s: w,
        response: [c[0] / a, c[1] / a],
        standard_error,
        harmonic_ratio: if fundamental > 0.0 {
            harmonic.sqrt() / fundamental
        } else {
            f64::INFINITY
        },
        fitted_samples: y.len(),
        local: single_sine_early_fits(plan, output, first, y.len()).map(|early| LocalResidual {
            white_standard_error: standard_error,
            omegas_rad_s: [0.0; LOCAL_LINES],
            responses: [[0.0; 2]; LOCAL_LINES],
            count: 0,
            early: Some(early),
        }),
    })
}

/// Least squares of `y` (samples k = `first` …, Δt = `dt`) on sin ωt, cos ωt and a constant.
fn fit_sinusoid(
    w: f64,
    dt: f64,
    first: usize,
    y: &[f64],
) -> Option<(Vec<f64>, Vec<f64>, nalgebra::DMatrix<f64>)> {
    let t: Vec<f64> = (first..first + y.len()).map(|k| k as f64 * dt).collect();
    let sin: Vec<f64> = t.iter().map(|t| (w * t).sin()).collect();
    let cos: Vec<f64> = t.iter().map(|t| (w * t).cos()).collect();
    least_squares(&[sin, cos, vec![1.0; t.len()]], y)
}

/// The single sinusoid's [`EarlyFits`]: the same fit on windows of the same `length` samples
/// starting at [`EARLY_STARTS`] of the settle time (the reference is the same sinusoid from
/// t = 0, so they see the same steady state and more of the start's transient); `None` where the
/// settle time holds no distinct earlier starts before the window's `first` sample.
fn single_sine_early_fits(
    plan: &ExperimentPlan,
    output: &[f64],
    first: usize,
    length: usize,
) -> Option<EarlyFits> {
    let dt = plan.sample_period_s;
    let starts: Vec<usize> = EARLY_STARTS
        .iter()
        .map(|fraction| (fraction * plan.settle_s / dt).ceil() as usize)
        .collect();
    if !(starts[0] < starts[1] && starts[1] < first && length > 0) {
        return None;
    }
    let mut responses = [[0.0; 2]; 2];
    for (response, &start) in responses.iter_mut().zip(&starts) {
        let (c, _, _) = fit_sinusoid(plan.omega_rad_s, dt, start, &output[start..start + length])?;
        *response = [c[0] / plan.amplitude, c[1] / plan.amplitude];
    }
    Some(EarlyFits {
        responses,
        shift_fraction: (first - starts[0]) as f64 / length as f64,
    })
}

/// One frequency of [`fit_logged`]: Ĝ(jω) = Y(ω)/R(ω) with its standard error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoggedResponse {
    pub omega_rad_s: f64,
    /// Ĝ(jω) as [re, im].
    pub response: [f64; 2],
    /// √E|Ĝ − G|², from the output's fit residual (the reference taken as exact).
    pub standard_error: f64,
    /// |R(ω)|, the reference's amplitude at ω.
    pub reference_amplitude: f64,
}

/// Why a log's responses could not be fitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LoggedFitError {
    #[error("{what}: {got} samples; time, reference and output need one each, at least {needed}")]
    Length {
        what: &'static str,
        got: usize,
        needed: usize,
    },
    #[error("{what}[{index}] is not finite")]
    NonFinite { what: &'static str, index: usize },
    #[error("frequency {omega} rad/s: give finite frequencies > 0")]
    Frequency { omega: f64 },
    #[error("{frequencies} frequencies over {samples} samples is beyond the fit's work limit ({limit:e} regressor products): fit fewer frequencies or a shorter log")]
    Work {
        frequencies: usize,
        samples: usize,
        limit: f64,
    },
    #[error("the frequencies cannot be told apart in a log of {seconds} s (or two are equal): space them by more than 2π/T")]
    Unresolved { seconds: f64 },
    #[error("the reference has no content at ω = {omega} rad/s (|R| = {amplitude}): the response there cannot be measured")]
    NoReference { omega: f64, amplitude: f64 },
}

/// The most regressor products (columns² × samples) one [`fit_logged`] may compute.
pub const MAX_LOGGED_FIT_WORK: f64 = 4e9;

/// Ĝ(jω_i) from a log of any excitation: the reference r and the output y (sampled at `time`, s,
/// any spacing) are each regressed by least squares on [sin ω_i t, cos ω_i t]_i and a constant,
/// r ≈ Σ a_i sin ω_i t + b_i cos ω_i t + c, so that R_i = a_i + j b_i (likewise Y_i) and
/// Ĝ(jω_i) = Y_i/R_i. The standard error is √(σ²_y [(XᵀX)⁻¹_aa + (XᵀX)⁻¹_bb]) / |R_i|, σ²_y the
/// output's residual variance. Transients and content at other frequencies count as noise: fit a
/// log after the system has settled.
pub fn fit_logged(
    time: &[f64],
    reference: &[f64],
    output: &[f64],
    frequencies: &[f64],
) -> Result<Vec<LoggedResponse>, LoggedFitError> {
    let columns = 2 * frequencies.len() + 1;
    let needed = columns + 1;
    for (what, values) in [("time", time), ("reference", reference), ("output", output)] {
        if values.len() != time.len() || values.len() < needed {
            return Err(LoggedFitError::Length {
                what,
                got: values.len(),
                needed: needed.max(time.len()),
            });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(LoggedFitError::NonFinite { what, index });
        }
    }
    if let Some(&omega) = frequencies.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        return Err(LoggedFitError::Frequency { omega });
    }
    let work = (columns * columns) as f64 * time.len() as f64;
    if work > MAX_LOGGED_FIT_WORK {
        return Err(LoggedFitError::Work {
            frequencies: frequencies.len(),
            samples: time.len(),
            limit: MAX_LOGGED_FIT_WORK,
        });
    }
    let mut regressors = Vec::with_capacity(columns);
    for &omega in frequencies {
        regressors.push(time.iter().map(|t| (omega * t).sin()).collect::<Vec<f64>>());
        regressors.push(time.iter().map(|t| (omega * t).cos()).collect());
    }
    regressors.push(vec![1.0; time.len()]);
    let seconds = time[time.len() - 1] - time[0];
    let unresolved = || LoggedFitError::Unresolved { seconds };
    let (r, reference_residual, _) =
        least_squares(&regressors, reference).ok_or_else(unresolved)?;
    let (y, residual, inverse) = least_squares(&regressors, output).ok_or_else(unresolved)?;
    let variance = |residual: &[f64]| {
        residual.iter().map(|e| e * e).sum::<f64>() / (time.len() - columns).max(1) as f64
    };
    let (residual_variance, reference_variance) =
        (variance(&residual), variance(&reference_residual));
    frequencies
        .iter()
        .enumerate()
        .map(|(i, &omega)| {
            let reference = Complex64::new(r[2 * i], r[2 * i + 1]);
            let amplitude = reference.norm();
            let spread = inverse[(2 * i, 2 * i)] + inverse[(2 * i + 1, 2 * i + 1)];
            // R_i within ten of its own standard errors of 0 (content at other frequencies or
            // noise in the reference): the ratio would be that content's, not the system's.
            if !(amplitude > 10.0 * (reference_variance * spread).sqrt() && amplitude > 0.0) {
                return Err(LoggedFitError::NoReference { omega, amplitude });
            }
            let response = Complex64::new(y[2 * i], y[2 * i + 1]) / reference;
            let variance = residual_variance * spread;
            Ok(LoggedResponse {
                omega_rad_s: omega,
                response: [response.re, response.im],
                standard_error: variance.max(0.0).sqrt() / amplitude,
                reference_amplitude: amplitude,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use shareguard_lti::{sinusoid_response, FrequencyResponse, TransferFunction};

    /// A sample with local lines whose responses and white error are drawn from `values`, and
    /// early fits that differ from `response` by a transient decaying twofold per shift h.
    fn with_local(values: &[f64; 12], response: [f64; 2]) -> FrequencyResponseSample {
        let g = Complex64::new(response[0], response[1]);
        let bias = Complex64::new(values[9], values[10]);
        let (near, far) = (g + bias, g + 3.0 * bias);
        let mut local = LocalResidual {
            white_standard_error: values[0].abs() + 1e-4,
            omegas_rad_s: [3.0, 4.0, 5.0, 6.0],
            responses: [[0.0; 2]; LOCAL_LINES],
            count: LOCAL_LINES,
            early: Some(EarlyFits {
                responses: [[far.re, far.im], [near.re, near.im]],
                shift_fraction: 0.3,
            }),
        };
        for (j, line) in local.responses.iter_mut().enumerate() {
            *line = [values[2 * j + 1], values[2 * j + 2]];
        }
        FrequencyResponseSample {
            omega_rad_s: 2.0,
            response,
            standard_error: 1e-3,
            harmonic_ratio: 0.0,
            fitted_samples: 500,
            local: Some(local),
        }
    }

    proptest::proptest! {
        /// Both robots' logs re-expressed against one reference rescaled by any factor (the study's
        /// `against_flown`) leave Ĝ_s⁻¹Ĝ_t − 1 and its standard error as they were: the pair's
        /// error is invariant, so the reference a log is measured against cannot move a verdict.
        #[test]
        fn a_common_rescale_leaves_the_pair_and_its_error(
            values in proptest::array::uniform12(-1e-2f64..1e-2),
            target in proptest::array::uniform2(0.2f64..2.0),
            source in proptest::array::uniform2(0.2f64..2.0),
            scale in 0.5f64..2.0,
            phase in -3.0f64..3.0,
        ) {
            let factor = Complex64::from_polar(scale, phase);
            let mut other = values;
            other.rotate_left(3);
            let (t, s) = (with_local(&values, target), with_local(&other, source));
            let ratio = t.response() / s.response();
            let before = (ratio, paired_standard_error(&t, &s, ratio) / s.response().norm());
            let (t2, s2) = (t.rescaled(factor), s.rescaled(factor));
            let ratio2 = t2.response() / s2.response();
            let after = (ratio2, paired_standard_error(&t2, &s2, ratio2) / s2.response().norm());
            proptest::prop_assert!((before.0 - after.0).norm() <= 1e-12 * before.0.norm());
            proptest::prop_assert!((before.1 - after.1).abs() <= 1e-12 * before.1);
        }
    }

    proptest::proptest! {
        /// One decaying mode seen from the two earlier windows (D₁ = B(z − 1), D₂ = B(z² − 1),
        /// z = e^{(λ + jω)h} for any decay and rotation) gives back the bias B at the window
        /// exactly: the bound is sharp.
        #[test]
        fn one_decaying_mode_gives_back_its_bias_exactly(
            bias in (1e-4f64..1.0, -3.2f64..3.2),
            decay in 0.02f64..4.0,
            rotation in -3.2f64..3.2,
        ) {
            let b = Complex64::from_polar(bias.0, bias.1);
            let z = Complex64::new(decay, rotation).exp();
            let (near, far) = (b * (z - 1.0), b * (z * z - 1.0));
            let found = transient_bias(near, far, 1e-30, 0.3);
            proptest::prop_assert!(
                (found - b.norm_sqr()).abs() <= 1e-8 * b.norm_sqr(),
                "{found:e} against {:e}", b.norm_sqr()
            );
        }
    }

    /// A change within three standard deviations of what white noise moves the earliest window
    /// by, 2·(2h/T)·σ², is not a transient; just beyond, it is.
    #[test]
    fn a_change_within_the_noise_is_not_a_transient() {
        let (white, fraction): (f64, f64) = (1e-4, 0.25);
        let noise = (2.0 * fraction * white).sqrt();
        let near = Complex64::new(0.3 * noise, 0.0);
        let within = Complex64::new(2.99 * noise, 0.0);
        assert_eq!(transient_bias(near, within, white, fraction), 0.0);
        let beyond = Complex64::new(3.01 * noise, 0.0);
        assert!(transient_bias(near, beyond, white, fraction) > 0.0);
    }

    /// Differences that do not shrink towards the window (|z| ≤ 1: no decaying transient makes
    /// them) count in full: the whole change seen from the earliest window.
    #[test]
    fn differences_no_decay_explains_count_whole() {
        let far = Complex64::new(0.01, 0.02);
        for near in [far, far * 1.5, far / 1.8, far * Complex64::new(0.6, 0.8)] {
            assert_eq!(
                transient_bias(near, far, 1e-12, 0.2),
                far.norm_sqr(),
                "{near}"
            );
        }
    }

    /// The early fits are kept through the store's JSON, and a sample stored before they were
    /// kept reads back without them.
    #[test]
    fn early_fits_round_trip_and_old_samples_read_without_them() {
        let sample = with_local(&[1e-3; 12], [0.5, -0.2]);
        let text = serde_json::to_string(&sample).unwrap();
        let back: FrequencyResponseSample = serde_json::from_str(&text).unwrap();
        assert_eq!(back, sample);
        let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
        value["local"].as_object_mut().unwrap().remove("early");
        let old: FrequencyResponseSample = serde_json::from_value(value).unwrap();
        assert_eq!(old.local.unwrap().early, None);
    }

    #[test]
    fn noise_free_fit_is_exact_across_the_band() {
        let g = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        // The transient decays as e^{−1.2 t}: 15 s of settling leaves it below 1e-7.
        let policy = DurationPolicy {
            min_settle_s: 15.0,
            ..DurationPolicy::default()
        };
        for omega in shareguard_lti::log_space(0.1, 20.0, 15) {
            let plan = policy.plan(omega, 0.7);
            let y = sinusoid_response(
                &g,
                plan.amplitude,
                omega,
                plan.sample_period_s,
                plan.sample_count(),
            )
            .unwrap();
            let sample = fit_response(&plan, &y).unwrap();
            let truth = g.frequency_response(omega);
            let error = (sample.response() - truth).norm() / truth.norm();
            assert!(error < 1e-6, "ω={omega}: relative error {error:e}");
            assert!(sample.harmonic_ratio < 1e-5, "{}", sample.harmonic_ratio);
        }
    }

    /// With white noise on the output, |Ĝ − G|²/se² is (nearly) χ²₂/2, so
    /// P(|Ĝ − G| ≤ k·se) = 1 − e^{−k²}: 63.2 % at k = 1, 98.2 % at k = 2.
    #[test]
    fn standard_error_covers_the_truth_at_the_expected_rate() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let g = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
        let policy = DurationPolicy::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
        let noise = Normal::new(0.0, 0.05).unwrap();
        let trials = 400;
        let (mut within_one, mut within_two) = (0, 0);
        for trial in 0..trials {
            let omega = 0.5 + 10.0 * trial as f64 / trials as f64;
            let plan = policy.plan(omega, 1.0);
            let clean =
                sinusoid_response(&g, 1.0, omega, plan.sample_period_s, plan.sample_count())
                    .unwrap();
            let noisy: Vec<f64> = clean.iter().map(|y| y + noise.sample(&mut rng)).collect();
            let sample = fit_response(&plan, &noisy).unwrap();
            let error = (sample.response() - g.frequency_response(omega)).norm();
            within_one += usize::from(error <= sample.standard_error);
            within_two += usize::from(error <= 2.0 * sample.standard_error);
        }
        let (one, two) = (
            within_one as f64 / trials as f64,
            within_two as f64 / trials as f64,
        );
        // Binomial standard deviation at n = 400: 2.4 % at p = 0.632, 0.7 % at p = 0.982.
        assert!((0.56..=0.71).contains(&one), "within 1 se: {one}");
        assert!((0.95..=1.0).contains(&two), "within 2 se: {two}");
    }

    #[test]
    fn short_logs_and_nan_are_refused() {
        let plan = DurationPolicy::default().plan(1.0, 1.0);
        let y = vec![0.0; 10];
        assert!(matches!(
            fit_response(&plan, &y),
            Err(FitError::TooShort { .. })
        ));
        let mut y = vec![0.0; plan.sample_count()];
        y[3] = f64::NAN;
        assert!(matches!(
            fit_response(&plan, &y),
            Err(FitError::NonFinite { index: 3 })
        ));
    }

    #[test]
    fn a_clipped_response_shows_harmonics() {
        let plan = DurationPolicy::default().plan(2.0, 1.0);
        let y: Vec<f64> = plan
            .reference()
            .iter()
            .map(|r| r.clamp(-0.6, 0.6))
            .collect();
        let sample = fit_response(&plan, &y).unwrap();
        assert!(sample.harmonic_ratio > 0.05, "{}", sample.harmonic_ratio);
    }

    #[test]
    fn a_logged_multisine_is_fitted_at_every_line() {
        let g = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        let dt = 0.01;
        let lines = [0.5, 1.3, 4.0];
        let t: Vec<f64> = (0..6000).map(|k| k as f64 * dt).collect();
        let mut y = vec![0.0; t.len()];
        let mut r = vec![0.0; t.len()];
        for (i, &w) in lines.iter().enumerate() {
            let a = 0.3 + 0.1 * i as f64;
            let response = sinusoid_response(&g, a, w, dt, t.len()).unwrap();
            for k in 0..t.len() {
                r[k] += a * (w * t[k]).sin();
                y[k] += response[k];
            }
        }
        // After 20 s the transient (e^{−1.2 t}) is below 1e-10.
        let settled = 2000;
        let fit = fit_logged(&t[settled..], &r[settled..], &y[settled..], &lines).unwrap();
        for (sample, &w) in fit.iter().zip(&lines) {
            let truth = g.frequency_response(w);
            let error = (Complex64::new(sample.response[0], sample.response[1]) - truth).norm();
            assert!(error < 1e-6 * truth.norm(), "ω = {w}: {error:e}");
        }
        let unexcited = fit_logged(&t[settled..], &r[settled..], &y[settled..], &[2.0]);
        assert!(matches!(
            unexcited.unwrap_err(),
            LoggedFitError::NoReference { .. }
        ));
    }
}
