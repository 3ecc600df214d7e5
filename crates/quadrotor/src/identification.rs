//! Measuring the fleet: per-axis sinusoid experiments (fitted by `shareguard::experiment`), their
//! harmonic content (how linear y_r → y_a is), low-order LTI fits with delay, bandwidths, and the
//! band suprema of |E_{t,s}| = |G_t/G_s − 1| between fitted models.
//!
//! The fit is G(s) = (b₁s + b₀)/(s³ + a₂s² + a₁s + a₀) · e^{−sτ}, or one order higher in both
//! (kept only if its error is a tenth lower): for each τ on a 1 ms grid in
//! [0, 0.25] s the rational part is fitted to Ĝ(jω)e^{jωτ} by Sanathanan–Koerner iterations
//! (linear least squares of N − ĤD weighted by 1/(|D_prev| |Ĥ|), i.e. relative error), and the τ
//! with the smallest relative residual whose model is stable and minimum phase wins.

use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::Serialize;
use shareguard::experiment::{
    fit_response, DurationPolicy, ExperimentPlan, FrequencyResponseSample,
};
use shareguard_lti::{
    log_space, Complex64, ErrorSystem, FrequencyResponse, Polynomial, TransferFunction,
};

use crate::fleet::RobotSpec;
use crate::simulation::{Axis, FlightError, Quadrotor, Reference3};

/// The long experiments that stand for the truth of |E| on the fleet: 40 s of settle (the Parrots'
/// slowest tail has τ ≈ 25 s), 40 s fitted, at 0.01 s (measured at 2.5 rad/s on t vs s3: within
/// 1.6e-4 of 200 s of settle and 100 s fitted).
pub const LONG_EXPERIMENT: DurationPolicy = DurationPolicy {
    min_settle_s: 40.0,
    settle_periods: 0.0,
    periods: 1.0,
    min_window_s: 40.0,
    sample_period_s: 0.01,
};

/// `reproduce`'s experiments of the paper's design: half a period (at least 2 s) to settle, one
/// period fitted (at least 4 s), at 0.01 s.
pub const REPRODUCE_EXPERIMENT: DurationPolicy = DurationPolicy {
    min_settle_s: 2.0,
    settle_periods: 0.5,
    periods: 1.0,
    min_window_s: 4.0,
    sample_period_s: 0.01,
};

/// How the experiments last: settle 8 s, then whole periods filling at least 10 s, Δt = 0.01 s.
pub fn experiment_policy() -> DurationPolicy {
    DurationPolicy {
        min_settle_s: 8.0,
        settle_periods: 0.0,
        periods: 1.0,
        min_window_s: 10.0,
        sample_period_s: 0.01,
    }
}

/// One experiment's outcome: the fitted sample, or why the robot refused or failed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Measurement {
    Sample(FrequencyResponseSample),
    Refused(String),
}

/// A robot axis' measured frequency response.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisResponse {
    pub robot: String,
    pub axis: Axis,
    pub amplitude_m: f64,
    pub measurements: Vec<Measurement>,
}

impl AxisResponse {
    pub fn samples(&self) -> impl Iterator<Item = &FrequencyResponseSample> {
        self.measurements.iter().filter_map(|m| match m {
            Measurement::Sample(s) => Some(s),
            Measurement::Refused(_) => None,
        })
    }

    /// The largest harmonic ratio over samples with ω in [low, high].
    pub fn max_harmonic_ratio(&self, low: f64, high: f64) -> f64 {
        self.samples()
            .filter(|s| s.omega_rad_s >= low && s.omega_rad_s <= high)
            .map(|s| s.harmonic_ratio)
            .fold(0.0, f64::max)
    }
}

/// A seed per experiment from the run's seed and the experiment's indices (SplitMix64 steps), so
/// results do not depend on the order or threads that run them.
pub fn derive_seed(seed: u64, indices: &[u64]) -> u64 {
    let mut z = seed;
    for &i in indices {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15).wrapping_add(i);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

/// `spec`'s responses Ĝ(jω) on `axis` at every frequency of `grid` (rad/s) from
/// [`LONG_EXPERIMENT`] flights of amplitude `amplitude`, each seeded from `seed` and its index.
pub fn long_experiment_responses(
    spec: &RobotSpec,
    axis: Axis,
    grid: &[f64],
    amplitude: f64,
    seed: u64,
) -> Result<Vec<Complex64>, FlightError> {
    grid.par_iter()
        .enumerate()
        .map(|(i, &omega)| {
            let plan = LONG_EXPERIMENT.plan(omega, amplitude);
            measure_point(spec, axis, &plan, derive_seed(seed, &[i as u64]))
                .map(|sample| sample.response())
        })
        .collect()
}

/// max over the grid of |Ĝ_t/Ĝ_s − 1| from two robots' [`long_experiment_responses`] on the same
/// grid: the long-experiment supremum of |E_t,s| that the fleet's estimates are compared with.
pub fn error_supremum(target: &[Complex64], source: &[Complex64]) -> f64 {
    target
        .iter()
        .zip(source)
        .map(|(t, s)| (t / s - 1.0).norm())
        .fold(0.0, f64::max)
}

/// Flies one sinusoid A sin(ωt) on `axis` (the others hold 0) and fits it.
pub fn measure_point(
    spec: &RobotSpec,
    axis: Axis,
    plan: &ExperimentPlan,
    seed: u64,
) -> Result<FrequencyResponseSample, FlightError> {
    let mut q = Quadrotor::new(spec.clone(), seed)?;
    let r = Reference3::single_axis(axis, plan.reference(), plan.sample_period_s, [0.0; 3]);
    let flight = q.fly(&r)?;
    fit_response(plan, &flight.output[axis.index()]).map_err(|e| FlightError::InvalidReference {
        robot: spec.name.clone(),
        message: e.to_string(),
    })
}

/// Every robot × axis × ω, in parallel; each experiment starts from hover with its own seed.
pub fn measure_fleet(
    specs: &[RobotSpec],
    omegas: &[f64],
    amplitude_m: f64,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> Vec<AxisResponse> {
    let policy = experiment_policy();
    let jobs: Vec<(usize, usize, usize)> = (0..specs.len())
        .flat_map(|r| (0..3).flat_map(move |a| (0..omegas.len()).map(move |w| (r, a, w))))
        .collect();
    let results: Vec<Measurement> = jobs
        .par_iter()
        .map(|&(r, a, w)| {
            let plan = policy.plan(omegas[w], amplitude_m);
            let seed = derive_seed(seed, &[r as u64, a as u64, w as u64]);
            let m = match measure_point(&specs[r], Axis::ALL[a], &plan, seed) {
                Ok(s) => Measurement::Sample(s),
                Err(e) => Measurement::Refused(e.to_string()),
            };
            progress();
            m
        })
        .collect();
    let mut out = Vec::new();
    for (r, spec) in specs.iter().enumerate() {
        for (a, axis) in Axis::ALL.into_iter().enumerate() {
            let base = (r * 3 + a) * omegas.len();
            out.push(AxisResponse {
                robot: spec.name.clone(),
                axis,
                amplitude_m,
                measurements: results[base..base + omegas.len()].to_vec(),
            });
        }
    }
    out
}

/// Frequencies for a measurement: `count` log-spaced in [low, high], rad/s.
pub fn frequencies(low: f64, high: f64, count: usize) -> Vec<f64> {
    log_space(low, high, count.max(2))
}

/// A fitted per-axis model and how well it fits.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisModel {
    pub model: TransferFunction,
    /// max over samples of |G(jω) − Ĝ(jω)|/|Ĝ(jω)|.
    pub max_relative_error: f64,
    /// The −3 dB bandwidth of the model: the lowest ω with |G(jω)| < |G(0)|/√2, rad/s (searched
    /// up to 100 rad/s; `None` beyond).
    pub bandwidth_rad_s: Option<f64>,
}

/// Why a fit failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IdentificationError {
    #[error("{0} samples: the fit needs at least 4")]
    TooFewSamples(usize),
    #[error("no stable, minimum-phase model fits the samples")]
    NoModel,
}

fn poly_at(coefficients: &[f64], s: Complex64) -> Complex64 {
    coefficients
        .iter()
        .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * s + c)
}

/// Sanathanan–Koerner fit of N/D (deg N = `m`, D monic of degree `n`) to h(jωₖ); returns (num, den).
fn sk_fit(omegas: &[f64], h: &[Complex64], m: usize, n: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut den = vec![0.0; n + 1];
    den[0] = 1.0;
    let unknowns = m + 1 + n;
    let mut best = None;
    for _ in 0..30 {
        let rows = 2 * omegas.len();
        let mut a = DMatrix::zeros(rows, unknowns);
        let mut b = DVector::zeros(rows);
        for (k, (&w, &hk)) in omegas.iter().zip(h).enumerate() {
            let s = Complex64::new(0.0, w);
            let weight = 1.0 / (poly_at(&den, s).norm() * hk.norm()).max(1e-300);
            // N(s) − h (D(s) − sⁿ) = h sⁿ, unknowns b_m … b_0, a_{n−1} … a_0.
            let mut columns = Vec::with_capacity(unknowns);
            columns.extend((0..=m).rev().map(|p| s.powu(p as u32)));
            columns.extend((0..n).rev().map(|p| -hk * s.powu(p as u32)));
            let rhs = hk * s.powu(n as u32);
            for (j, c) in columns.iter().enumerate() {
                a[(2 * k, j)] = weight * c.re;
                a[(2 * k + 1, j)] = weight * c.im;
            }
            b[2 * k] = weight * rhs.re;
            b[2 * k + 1] = weight * rhs.im;
        }
        let x = a.svd(true, true).solve(&b, 1e-14).ok()?;
        let mut next = vec![1.0];
        next.extend(x.iter().skip(m + 1));
        let change = next
            .iter()
            .zip(&den)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        den = next;
        best = Some((x.iter().take(m + 1).copied().collect(), den.clone()));
        if change < 1e-10 * den.iter().map(|c| c.abs()).fold(1.0, f64::max) {
            break;
        }
    }
    best
}

/// The model with its right-half-plane poles and zeros reflected into the left half plane, which
/// keeps |G(jω)| at every ω (|jω − r| = |jω + r̄|); the caller re-evaluates the fit with its phase.
/// (The Crazyflie's position integrator gives a near-cancelling pole-zero pair close to 0 that the
/// linear fit may place on either side of the axis.)
fn reflected(num: &[f64], den: &[f64], tau: f64) -> Option<TransferFunction> {
    let model = TransferFunction::new(num, den, tau).ok()?;
    let mirror = |roots: Vec<Complex64>| -> Vec<Complex64> {
        roots
            .into_iter()
            .map(|r| Complex64::new(-r.re.abs(), r.im))
            .collect()
    };
    let zeros = Polynomial::from_roots(&mirror(model.zeros()));
    let poles = Polynomial::from_roots(&mirror(model.poles()));
    let gain = model.num().leading() / model.den().leading();
    let scaled: Vec<f64> = zeros.coefficients().iter().map(|c| c * gain).collect();
    TransferFunction::new(&scaled, poles.coefficients(), tau).ok()
}

fn bandwidth(model: &TransferFunction) -> Option<f64> {
    let dc = model.frequency_response(0.0).norm();
    let grid = log_space(1e-3, 100.0, 2000);
    let k = grid
        .iter()
        .position(|&w| model.frequency_response(w).norm() < dc / std::f64::consts::SQRT_2)?;
    if k == 0 {
        return Some(grid[0]);
    }
    let (mut lo, mut hi) = (grid[k - 1], grid[k]);
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if model.frequency_response(mid).norm() < dc / std::f64::consts::SQRT_2 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// (deg N, deg D) tried, lowest first.
const ORDERS: [(usize, usize); 2] = [(1, 3), (2, 4)];

/// Fits the model above to the measured samples.
pub fn fit_axis_model(
    samples: &[FrequencyResponseSample],
) -> Result<AxisModel, IdentificationError> {
    if samples.len() < 4 {
        return Err(IdentificationError::TooFewSamples(samples.len()));
    }
    let omegas: Vec<f64> = samples.iter().map(|s| s.omega_rad_s).collect();
    let measured: Vec<Complex64> = samples.iter().map(|s| s.response()).collect();
    let mut best: Option<(f64, TransferFunction)> = None;
    for k in 0..=250 {
        let tau = k as f64 * 1e-3;
        let h: Vec<Complex64> = omegas
            .iter()
            .zip(&measured)
            .map(|(&w, &g)| g * Complex64::new(0.0, w * tau).exp())
            .collect();
        for (m, n) in ORDERS {
            if samples.len() < m + n + 1 {
                continue;
            }
            let Some((num, den)) = sk_fit(&omegas, &h, m, n) else {
                continue;
            };
            let Some(model) = reflected(&num, &den, tau) else {
                continue;
            };
            if !model.is_stable() || !model.is_minimum_phase() {
                continue;
            }
            let error = omegas
                .iter()
                .zip(&measured)
                .map(|(&w, &g)| (model.frequency_response(w) - g).norm() / g.norm())
                .fold(0.0, f64::max);
            // The higher order must earn its place: a tenth lower error.
            let penalised = if n > ORDERS[0].1 { 1.1 * error } else { error };
            if best.as_ref().is_none_or(|(e, _)| penalised < *e) {
                best = Some((penalised, model));
            }
        }
    }
    let (_, model) = best.ok_or(IdentificationError::NoModel)?;
    let max_relative_error = omegas
        .iter()
        .zip(&measured)
        .map(|(&w, &g)| (model.frequency_response(w) - g).norm() / g.norm())
        .fold(0.0, f64::max);
    Ok(AxisModel {
        bandwidth_rad_s: bandwidth(&model),
        model,
        max_relative_error,
    })
}

/// |E_{t,s}| over a band, from the fitted models and directly from the measured samples.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BandSupremumEstimate {
    pub source: String,
    pub axis: Axis,
    /// sup_{ω∈band} |G_t/G_s − 1| of the fitted models (exact delays).
    pub fitted: f64,
    pub fitted_omega_rad_s: f64,
    /// max over the measured ω in the band of |Ĝ_t/Ĝ_s − 1|.
    pub measured: f64,
}

/// The band supremum for one source axis against the target's.
pub fn band_supremum(
    target: (&AxisResponse, &AxisModel),
    source: (&AxisResponse, &AxisModel),
    low: f64,
    high: f64,
) -> Result<BandSupremumEstimate, shareguard_lti::LtiError> {
    let e = ErrorSystem::new(&target.1.model, &source.1.model)?;
    let sup = e.band_supremum(low, high)?;
    let mut measured: f64 = 0.0;
    for (t, s) in target.0.samples().zip(source.0.samples()) {
        if t.omega_rad_s == s.omega_rad_s && t.omega_rad_s >= low && t.omega_rad_s <= high {
            measured = measured.max((t.response() / s.response() - 1.0).norm());
        }
    }
    Ok(BandSupremumEstimate {
        source: source.0.robot.clone(),
        axis: source.0.axis,
        fitted: sup.value,
        fitted_omega_rad_s: sup.omega_rad_s,
        measured,
    })
}
