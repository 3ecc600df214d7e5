//! Identification of a linear discrete model of a baseline loop y_r → y from sampled flight data,
//! with an honest measure of its prediction error on held-out data.
//!
//! **Model.** With q⁻¹ the one-sample delay, na = `order` and nb = `order + 1`,
//!
//! y_k = −Σ_{i=1..na} a_i y_{k−i} + Σ_{j=0..nb−1} b_j u_{k−delay−j},
//!
//! i.e. G(q) = q^{−delay} B(q⁻¹)/A(q⁻¹), A = 1 + a₁q⁻¹ + … + a_na q^{−na}. One numerator coefficient
//! more than the order lets a zero-order-held continuous system of order na with a fractional
//! delay be represented exactly. [`DiscreteModel::simulate`] runs this recursion on the model's
//! own past outputs (an output-error prediction), from rest.
//!
//! **Method.** Each segment is split into a training head and a held-out tail (the last
//! `validation_fraction` of it).
//! 1. Least-squares ARX for every (order, delay) in 1..=`max_order` × 0..=`max_delay` on the
//!    training rows k ≥ `max_delay + max_order` of every segment (no assumption on the data before
//!    a segment starts). One QR factorisation of the full regressor
//!    [y_{k−1} … y_{k−max_order}, u_k … u_{k−max_delay−max_order}, y_k] (blocked, in parallel) gives a
//!    triangular R with the same Gram matrix; each candidate's problem is then a QR of the few
//!    columns of R it uses, so the ill-conditioning of finely sampled slow dynamics costs the digits
//!    of a QR, not of the normal equations. A regressor column (nearly) in the span of the previous
//!    ones gets the coefficient zero. The same is done a second time on u and y both low-passed
//!    by one filter L(q) (y = G u holds for Lu, Ly too), which damps the weight |A|² the ARX
//!    criterion puts on the noise above the excitation band; both sets of candidates go on.
//! 2. A candidate is kept only if every root of A(z) = z^na + a₁z^{na−1} + … lies strictly inside
//!    the unit circle and its simulated output is finite.
//! 3. The selection error is max(training, held-out) simulation error: the held-out tails alone
//!    would miss the start-up transient of a spurious slow mode, which a new input started from
//!    rest shows and the training heads (simulated from rest) show too. For each order, the
//!    [`REFINED_PER_ORDER`] delays with the smallest selection errors are refined by up to
//!    [`REFINEMENT_ITERATIONS`] Steiglitz–McBride iterations (u and y filtered by 1/Â, ARX
//!    refitted), each accepted only while it lowers the training simulation error.
//! 4. Among every kept model (ARX and refined): the lowest order whose selection error is within
//!    [`PARSIMONY`] of the best (or below [`EXACT_FIT`]), then the smallest selection error of
//!    that order.
//!
//! **Errors reported.** Every segment is simulated from rest over its whole length (the caller
//! gives segments that start at rest, or from a steady hover with the hover subtracted, so u and y
//! vanish before k = 0); ε = ‖y − ŷ‖₂ / ‖u‖₂ is summed over the held-out tails of all segments
//! (`validation_error`) and over the training heads (`training_error`). For a new input u of a
//! similar spectrum, δ = ε‖u‖₂ is the caller's estimate of ‖y − ŷ‖₂. Both norms use the same Δt, so
//! ε does not depend on it. It is an estimate, not a bound: it averages the model error over the
//! training spectrum, and an input concentrated where the model is worst sees more.
//!
//! **Measured** (`cargo test --release -p shareguard --test identification -- --nocapture`): on
//! 50 random stable continuous loops of order 2–4 with delay 0–0.1 s, noise 0.2–5 % of the output,
//! 4 × 30 s of tapered multisines, the error on a new multisine over ε was at most 1.29 against the
//! noisy output (median 0.89) and at most 0.29 against the noise-free output (median 0.04); for
//! systems inside the model class ε was 0.999–1.011 times the held-out noise floor. On the fleet's
//! training data (400 s per robot, 40 000 samples per axis, default options) one identification
//! took 0.19–0.33 s in release on a shared 2-core machine; on a 30 s sinusoid (1.5 rad/s, 0.3 m)
//! the error over ε was 0.39–0.81 on every axis but x and y of s3 and s5 (1.27–1.88; 1.22–1.81
//! against the noise-free flight).

use nalgebra::DMatrix;
use rayon::prelude::*;
use shareguard_lti::Polynomial;

use crate::limits::{MAX_SIGNAL_SAMPLES, MIN_SAMPLE_PERIOD_S};

/// The largest `max_order` accepted.
pub const MAX_ORDER: usize = 12;
/// The largest `max_delay` accepted, samples.
pub const MAX_DELAY_SAMPLES: usize = 1_000;
/// Cap on 2 × samples × (regressor columns² + candidates × (2·max_order + 1)), about the
/// floating-point operations of one identification (the fleet's 40 000 samples per axis with the
/// default options are 4.9·10⁸ of it, identified in 0.19–0.33 s).
pub const MAX_IDENTIFICATION_WORK: f64 = 5e10;
/// Steiglitz–McBride iterations per refined candidate, at most.
pub const REFINEMENT_ITERATIONS: usize = 8;
/// Candidates of each order refined by Steiglitz–McBride (the best by selection error).
pub const REFINED_PER_ORDER: usize = 3;
/// The ARX prefilter's cutoff over the training inputs' rms frequency (see step 1 of the method).
pub const PREFILTER_BANDWIDTH_FACTOR: f64 = 3.0;
/// Largest prefilter cutoff ω_cΔt, rad/sample: beyond it the data are not prefiltered.
pub const PREFILTER_MAX_CUTOFF: f64 = 1.0;
/// Relative slack of the held-out error within which a lower order is preferred.
pub const PARSIMONY: f64 = 0.01;
/// Held-out errors below this count as an exact fit (rounding only) in the choice of order.
pub const EXACT_FIT: f64 = 1e-10;
/// A column of a candidate's regressor whose component orthogonal to the previous ones is below
/// this fraction of its norm makes the candidate rank-deficient.
const RANK_TOLERANCE: f64 = 1e-11;
/// Rows per block of the blocked QR factorisation.
const BLOCK_ROWS: usize = 2_048;

/// One segment of input/output data (same length, sampled every sample_period_s from rest or from
/// a steady hover: the caller subtracts the hover position).
#[derive(Clone, Copy, Debug)]
pub struct Segment<'a> {
    pub input: &'a [f64],
    pub output: &'a [f64],
}

/// The search space of [`identify`].
#[derive(Clone, Debug, PartialEq)]
pub struct IdentificationOptions {
    /// Largest order na tried, 1..=[`MAX_ORDER`].
    pub max_order: usize,
    /// Largest delay tried, samples, 0..=[`MAX_DELAY_SAMPLES`].
    pub max_delay: usize,
    /// The last fraction of each segment held out for validation, in (0, 0.9].
    pub validation_fraction: f64,
}

impl Default for IdentificationOptions {
    fn default() -> Self {
        Self {
            max_order: 6,
            max_delay: 40,
            validation_fraction: 0.2,
        }
    }
}

/// y_k = −Σ_{i=1..na} a_i y_{k−i} + Σ_{j=0..nb−1} b_j u_{k−delay−j}, with a = [a₁ … a_na] and
/// b = [b₀ … b_{nb−1}]; samples every `sample_period_s` seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteModel {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub delay: usize,
    pub sample_period_s: f64,
}

impl DiscreteModel {
    /// Simulated output from rest (u and y zero before k = 0): the model's output-error prediction.
    /// An unstable model's output may grow to ±∞; it never panics.
    pub fn simulate(&self, input: &[f64]) -> Vec<f64> {
        let mut output = Vec::with_capacity(input.len());
        for k in 0..input.len() {
            let mut value = 0.0;
            for (j, &b) in self.b.iter().enumerate() {
                if let Some(index) = k.checked_sub(self.delay + j) {
                    value += b * input[index];
                }
            }
            for (i, &a) in self.a.iter().enumerate() {
                if let Some(index) = k.checked_sub(i + 1) {
                    value -= a * output[index];
                }
            }
            output.push(value);
        }
        output
    }

    /// Poles: the roots of z^na + a₁z^{na−1} + … + a_na.
    pub fn poles(&self) -> Vec<shareguard_lti::Complex64> {
        let mut coefficients = Vec::with_capacity(self.a.len() + 1);
        coefficients.push(1.0);
        coefficients.extend_from_slice(&self.a);
        Polynomial::new(&coefficients).roots()
    }

    /// Every coefficient finite and every pole strictly inside the unit circle.
    pub fn is_stable(&self) -> bool {
        self.a.iter().chain(&self.b).all(|c| c.is_finite())
            && self.poles().iter().all(|p| p.norm() < 1.0)
    }

    /// The steady-state gain B(1)/A(1), or `None` when A(1) = 0.
    pub fn dc_gain(&self) -> Option<f64> {
        let denominator = 1.0 + self.a.iter().sum::<f64>();
        (denominator != 0.0).then(|| self.b.iter().sum::<f64>() / denominator)
    }
}

/// The identified model and its simulation errors.
#[derive(Clone, Debug, PartialEq)]
pub struct Identified {
    pub model: DiscreteModel,
    /// ε = ‖y − ŷ‖₂ / ‖u‖₂ over the held-out tails, ŷ simulated from rest over each whole segment.
    pub validation_error: f64,
    /// The same over the training heads.
    pub training_error: f64,
    /// na.
    pub order: usize,
}

/// Why [`identify`] refused or failed; each message says what to change.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IdentificationError {
    #[error("no segments: give at least one segment of input/output data")]
    NoSegments,
    #[error("segment {segment}: input has {input} samples but output has {output}: they must be the same length")]
    LengthMismatch {
        segment: usize,
        input: usize,
        output: usize,
    },
    #[error("segment {segment}: {signal} sample {index} is not finite")]
    NonFinite {
        segment: usize,
        signal: &'static str,
        index: usize,
    },
    #[error("sample period {0} s is not finite or below {MIN_SAMPLE_PERIOD_S} s")]
    SamplePeriod(f64),
    #[error("option {name} = {value} is outside {range}")]
    Option {
        name: &'static str,
        value: f64,
        range: &'static str,
    },
    #[error("{samples} samples in all exceed the limit of {MAX_SIGNAL_SAMPLES}")]
    TooManySamples { samples: usize },
    #[error("the search would cost about {work:.3e} operations, above {MAX_IDENTIFICATION_WORK:.0e}: lower max_order, max_delay or the data")]
    TooMuchWork { work: f64 },
    #[error("too short: {rows} training rows (samples past the first max_delay + max_order of each segment's training part) for {needed} needed")]
    TooShort { rows: usize, needed: usize },
    #[error("the input is zero over the {part} part: nothing to identify or to measure the error against")]
    ZeroInput { part: &'static str },
    #[error("no candidate model is stable (or none has a full-rank regressor): check the data, or widen max_order/max_delay")]
    NoStableModel,
}

/// Identifies y_r → y from `segments` (see the module doc for the method and the errors).
pub fn identify(
    segments: &[Segment],
    sample_period_s: f64,
    options: &IdentificationOptions,
) -> Result<Identified, IdentificationError> {
    let split = validate(segments, sample_period_s, options)?;
    let data = Data {
        segments,
        split: &split,
        sample_period_s,
        first_row: options.max_delay + options.max_order,
    };
    let mut fitted = data.arx_candidates(segments, options);
    if let Some(filtered) = data.low_passed() {
        let filtered: Vec<Segment> = filtered
            .iter()
            .map(|(input, output)| Segment { input, output })
            .collect();
        fitted.extend(data.arx_candidates(&filtered, options));
    }
    let refined: Vec<Scored> = best_per_order(&fitted)
        .into_par_iter()
        .filter_map(|start| data.refine(start))
        .collect();
    choose(fitted.into_iter().chain(refined).collect()).ok_or(IdentificationError::NoStableModel)
}

/// Checks the input and the work, and returns each segment's training length.
fn validate(
    segments: &[Segment],
    sample_period_s: f64,
    options: &IdentificationOptions,
) -> Result<Vec<usize>, IdentificationError> {
    if segments.is_empty() {
        return Err(IdentificationError::NoSegments);
    }
    if !(sample_period_s.is_finite() && sample_period_s >= MIN_SAMPLE_PERIOD_S) {
        return Err(IdentificationError::SamplePeriod(sample_period_s));
    }
    if !(1..=MAX_ORDER).contains(&options.max_order) {
        return Err(IdentificationError::Option {
            name: "max_order",
            value: options.max_order as f64,
            range: "1..=12",
        });
    }
    if options.max_delay > MAX_DELAY_SAMPLES {
        return Err(IdentificationError::Option {
            name: "max_delay",
            value: options.max_delay as f64,
            range: "0..=1000 samples",
        });
    }
    let fraction = options.validation_fraction;
    if !(fraction > 0.0 && fraction <= 0.9) {
        return Err(IdentificationError::Option {
            name: "validation_fraction",
            value: fraction,
            range: "(0, 0.9]",
        });
    }
    let mut samples = 0usize;
    for (index, segment) in segments.iter().enumerate() {
        if segment.input.len() != segment.output.len() {
            return Err(IdentificationError::LengthMismatch {
                segment: index,
                input: segment.input.len(),
                output: segment.output.len(),
            });
        }
        samples = samples.saturating_add(segment.input.len());
        if samples > MAX_SIGNAL_SAMPLES {
            return Err(IdentificationError::TooManySamples { samples });
        }
    }
    check_work(samples, options)?;
    for (index, segment) in segments.iter().enumerate() {
        check_finite(index, "input", segment.input)?;
        check_finite(index, "output", segment.output)?;
    }
    let split: Vec<usize> = segments
        .iter()
        .map(|s| s.input.len() - (s.input.len() as f64 * fraction).ceil() as usize)
        .collect();
    check_rows(segments, &split, options)?;
    Ok(split)
}

fn check_work(samples: usize, options: &IdentificationOptions) -> Result<(), IdentificationError> {
    let columns = (2 * options.max_order + options.max_delay + 2) as f64;
    let candidates = (options.max_order * (options.max_delay + 1)) as f64;
    let per_candidate = (2 * options.max_order + 1) as f64;
    // Two ARX passes (the data and the low-passed data).
    let work = 2.0 * samples as f64 * (columns * columns + candidates * per_candidate);
    if work > MAX_IDENTIFICATION_WORK {
        return Err(IdentificationError::TooMuchWork { work });
    }
    Ok(())
}

fn check_finite(
    segment: usize,
    signal: &'static str,
    values: &[f64],
) -> Result<(), IdentificationError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(IdentificationError::NonFinite {
            segment,
            signal,
            index,
        }),
        None => Ok(()),
    }
}

/// Enough training rows for the largest regressor, and input energy in both parts.
fn check_rows(
    segments: &[Segment],
    split: &[usize],
    options: &IdentificationOptions,
) -> Result<(), IdentificationError> {
    let first_row = options.max_delay + options.max_order;
    let rows: usize = split.iter().map(|&n| n.saturating_sub(first_row)).sum();
    let needed = 4 * (2 * options.max_order + 2);
    if rows < needed {
        return Err(IdentificationError::TooShort { rows, needed });
    }
    let (mut training, mut held_out) = (0.0, 0.0);
    for (segment, &n) in segments.iter().zip(split) {
        training += segment.input[..n].iter().map(|u| u * u).sum::<f64>();
        held_out += segment.input[n..].iter().map(|u| u * u).sum::<f64>();
    }
    if training == 0.0 {
        return Err(IdentificationError::ZeroInput { part: "training" });
    }
    if held_out == 0.0 {
        return Err(IdentificationError::ZeroInput { part: "held-out" });
    }
    Ok(())
}

/// A kept candidate and its errors.
#[derive(Clone, Debug)]
struct Scored {
    model: DiscreteModel,
    training_error: f64,
    validation_error: f64,
}

impl Scored {
    /// max(training, held-out) simulation error: the held-out tails alone miss the start-up
    /// transient of a spurious slow mode, which the training heads (simulated from rest) show.
    fn selection_error(&self) -> f64 {
        self.training_error.max(self.validation_error)
    }
}

/// The validated data: segments, each one's training length, and the first regression row.
struct Data<'a> {
    segments: &'a [Segment<'a>],
    split: &'a [usize],
    sample_period_s: f64,
    first_row: usize,
}

impl Data<'_> {
    /// The training rows of every segment, as (segment, rows).
    fn row_ranges(&self) -> Vec<(usize, std::ops::Range<usize>)> {
        self.split
            .iter()
            .enumerate()
            .filter(|(_, &n)| n > self.first_row)
            .map(|(index, &n)| (index, self.first_row..n))
            .collect()
    }

    /// θ = [−a₁ … −a_na, b₀ … b_na] as a model.
    fn model(&self, order: usize, delay: usize, theta: &[f64]) -> DiscreteModel {
        DiscreteModel {
            a: theta[..order].iter().map(|t| -t).collect(),
            b: theta[order..].to_vec(),
            delay,
            sample_period_s: self.sample_period_s,
        }
    }

    /// Every stable ARX candidate fitted on `signals` (the data or a filtered copy), scored on
    /// the data.
    fn arx_candidates(&self, signals: &[Segment], options: &IdentificationOptions) -> Vec<Scored> {
        let factor = full_regressor_factor(self, signals, options.max_order, options.max_delay);
        let candidates: Vec<(usize, usize)> = (1..=options.max_order)
            .flat_map(|order| (0..=options.max_delay).map(move |delay| (order, delay)))
            .collect();
        candidates
            .par_iter()
            .filter_map(|&(order, delay)| {
                let columns = candidate_columns(options.max_order, order, delay, factor.ncols());
                let theta = solve_columns(&factor, &columns)?;
                self.score(self.model(order, delay, &theta))
            })
            .collect()
    }

    /// u and y through the same low-pass L(q) (two first-order stages of unit gain, pole
    /// e^{−ω_c Δt}, ω_c = [`PREFILTER_BANDWIDTH_FACTOR`] × the training inputs' rms frequency
    /// ‖Δu‖/(‖u‖Δt)), from rest: y = G u still holds for Lu, Ly, while the ARX criterion's
    /// weight |A|² on the noise above the band is damped. `None` when ω_c Δt is beyond
    /// [`PREFILTER_MAX_CUTOFF`] (nothing to damp).
    fn low_passed(&self) -> Option<Vec<(Vec<f64>, Vec<f64>)>> {
        let (mut differences, mut energy) = (0.0, 0.0);
        for (segment, &n) in self.segments.iter().zip(self.split) {
            let u = &segment.input[..n];
            differences += u.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>();
            energy += u.iter().map(|v| v * v).sum::<f64>();
        }
        let cutoff = PREFILTER_BANDWIDTH_FACTOR * (differences / energy).sqrt();
        if !(cutoff.is_finite() && cutoff <= PREFILTER_MAX_CUTOFF) {
            return None;
        }
        let pole = (-cutoff).exp();
        let low_pass = |x: &[f64]| low_pass_twice(x, pole);
        Some(
            self.segments
                .iter()
                .map(|s| (low_pass(s.input), low_pass(s.output)))
                .collect(),
        )
    }

    /// The model with its simulation errors, or `None` if unstable or not finite.
    fn score(&self, model: DiscreteModel) -> Option<Scored> {
        if !model.is_stable() {
            return None;
        }
        let mut sums = [0.0f64; 4];
        for (segment, &n) in self.segments.iter().zip(self.split) {
            let simulated = model.simulate(segment.input);
            for (k, (&y, &s)) in segment.output.iter().zip(&simulated).enumerate() {
                let part = usize::from(k >= n);
                sums[part] += (y - s) * (y - s);
                sums[2 + part] += segment.input[k] * segment.input[k];
            }
        }
        let training_error = (sums[0] / sums[2]).sqrt();
        let validation_error = (sums[1] / sums[3]).sqrt();
        (training_error.is_finite() && validation_error.is_finite()).then_some(Scored {
            model,
            training_error,
            validation_error,
        })
    }

    /// Steiglitz–McBride from `start`: refit on u/Â, y/Â while the training error falls.
    fn refine(&self, start: Scored) -> Option<Scored> {
        let order = start.model.a.len();
        let delay = start.model.delay;
        let mut best = start;
        let mut improved = false;
        for _ in 0..REFINEMENT_ITERATIONS {
            let filtered: Vec<(Vec<f64>, Vec<f64>)> = self
                .segments
                .iter()
                .zip(self.split)
                .map(|(s, &n)| {
                    (
                        inverse_filter(&best.model.a, &s.input[..n]),
                        inverse_filter(&best.model.a, &s.output[..n]),
                    )
                })
                .collect();
            let columns = 2 * order + 2;
            let factor = stacked_factor(&self.row_ranges(), columns, |segment, k, row| {
                let (u, y) = &filtered[segment];
                let (output_lags, rest) = row.split_at_mut(order);
                for (i, slot) in output_lags.iter_mut().enumerate() {
                    *slot = y[k - 1 - i];
                }
                for (j, slot) in rest[..=order].iter_mut().enumerate() {
                    *slot = u[k - delay - j];
                }
                row[columns - 1] = y[k];
            });
            let all: Vec<usize> = (0..columns).collect();
            let Some(candidate) = solve_columns(&factor, &all)
                .and_then(|theta| self.score(self.model(order, delay, &theta)))
            else {
                break;
            };
            if candidate.training_error >= best.training_error {
                break;
            }
            best = candidate;
            improved = true;
        }
        improved.then_some(best)
    }
}

/// x through (1 − p)/(1 − p q⁻¹) twice, from rest.
fn low_pass_twice(x: &[f64], pole: f64) -> Vec<f64> {
    let mut out = x.to_vec();
    for _ in 0..2 {
        let mut state = 0.0;
        for value in out.iter_mut() {
            state = pole * state + (1.0 - pole) * *value;
            *value = state;
        }
    }
    out
}

/// x/A from rest: x_f,k = x_k − Σ a_i x_f,k−i.
fn inverse_filter(a: &[f64], x: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(x.len());
    for (k, &value) in x.iter().enumerate() {
        let mut v = value;
        for (i, &ai) in a.iter().enumerate() {
            if let Some(index) = k.checked_sub(i + 1) {
                v -= ai * out[index];
            }
        }
        out.push(v);
    }
    out
}

/// R of the full regressor [y_{k−1} … y_{k−N}, u_k … u_{k−D−N}, y_k] over the training rows.
fn full_regressor_factor(
    data: &Data,
    signals: &[Segment],
    max_order: usize,
    max_delay: usize,
) -> DMatrix<f64> {
    let input_lags = max_delay + max_order + 1;
    let columns = max_order + input_lags + 1;
    stacked_factor(&data.row_ranges(), columns, |segment, k, row| {
        let s = &signals[segment];
        let (output_lags, rest) = row.split_at_mut(max_order);
        for (i, slot) in output_lags.iter_mut().enumerate() {
            *slot = s.output[k - 1 - i];
        }
        for (j, slot) in rest[..input_lags].iter_mut().enumerate() {
            *slot = s.input[k - j];
        }
        row[columns - 1] = s.output[k];
    })
}

/// The columns of the full regressor that the candidate (order, delay) uses, target last.
fn candidate_columns(max_order: usize, order: usize, delay: usize, total: usize) -> Vec<usize> {
    (0..order)
        .chain((0..=order).map(|j| max_order + delay + j))
        .chain(std::iter::once(total - 1))
        .collect()
}

/// A matrix R (upper triangular) with RᵀR = ΦᵀΦ, Φ the rows `fill_row` writes for every
/// (segment, k) in `ranges`: QR of blocks of rows in parallel, then of the stacked factors.
fn stacked_factor<F>(
    ranges: &[(usize, std::ops::Range<usize>)],
    columns: usize,
    fill_row: F,
) -> DMatrix<f64>
where
    F: Fn(usize, usize, &mut [f64]) + Sync,
{
    let blocks: Vec<(usize, std::ops::Range<usize>)> = ranges
        .iter()
        .flat_map(|(segment, range)| {
            range
                .clone()
                .step_by(BLOCK_ROWS)
                .map(move |start| (*segment, start..(start + BLOCK_ROWS).min(range.end)))
        })
        .collect();
    let factors: Vec<DMatrix<f64>> = blocks
        .par_iter()
        .map(|(segment, range)| {
            let mut matrix = DMatrix::zeros(range.len(), columns);
            let mut row = vec![0.0; columns];
            for (r, k) in range.clone().enumerate() {
                fill_row(*segment, k, &mut row);
                for (c, &value) in row.iter().enumerate() {
                    matrix[(r, c)] = value;
                }
            }
            triangular(matrix)
        })
        .collect();
    // A fixed, sequential combination: the result does not depend on the thread schedule.
    factors
        .into_iter()
        .reduce(|upper, lower| {
            let mut stacked = DMatrix::zeros(upper.nrows() + lower.nrows(), columns);
            stacked.rows_mut(0, upper.nrows()).copy_from(&upper);
            stacked
                .rows_mut(upper.nrows(), lower.nrows())
                .copy_from(&lower);
            triangular(stacked)
        })
        .unwrap_or_else(|| DMatrix::zeros(0, columns))
}

/// The R factor of a QR factorisation (a matrix with no more rows than columns is its own factor
/// up to an orthogonal transformation, and is returned as it is).
fn triangular(matrix: DMatrix<f64>) -> DMatrix<f64> {
    if matrix.nrows() <= matrix.ncols() {
        matrix
    } else {
        matrix.qr().r()
    }
}

/// Least squares of the last of `columns` of R on the others. A column (nearly) in the span of
/// the previous ones gets the coefficient zero (a basic solution); `None` if not finite.
fn solve_columns(factor: &DMatrix<f64>, columns: &[usize]) -> Option<Vec<f64>> {
    let unknowns = columns.len() - 1;
    if factor.nrows() < columns.len() {
        return None;
    }
    let selected = factor.select_columns(columns);
    let norms: Vec<f64> = (0..unknowns).map(|c| selected.column(c).norm()).collect();
    let r = selected.qr().r();
    let mut theta = vec![0.0; unknowns];
    for i in (0..unknowns).rev() {
        let pivot = r[(i, i)];
        if pivot.abs() <= RANK_TOLERANCE * norms[i] || pivot.is_nan() {
            continue;
        }
        let mut value = r[(i, unknowns)];
        for (j, &t) in theta.iter().enumerate().skip(i + 1) {
            value -= r[(i, j)] * t;
        }
        theta[i] = value / pivot;
    }
    theta.iter().all(|t| t.is_finite()).then_some(theta)
}

/// For each order, the [`REFINED_PER_ORDER`] candidates with the smallest selection errors.
fn best_per_order(scored: &[Scored]) -> Vec<Scored> {
    let mut sorted: Vec<&Scored> = scored.iter().collect();
    sorted.sort_by(|x, y| x.selection_error().total_cmp(&y.selection_error()));
    let mut taken: Vec<usize> = Vec::new();
    let mut best = Vec::new();
    for candidate in sorted {
        let order = candidate.model.a.len();
        if order >= taken.len() {
            taken.resize(order + 1, 0);
        }
        if taken[order] < REFINED_PER_ORDER {
            taken[order] += 1;
            best.push(candidate.clone());
        }
    }
    best
}

/// The lowest order within [`PARSIMONY`] of the best selection error, then that order's best.
fn choose(scored: Vec<Scored>) -> Option<Identified> {
    let best = scored
        .iter()
        .map(Scored::selection_error)
        .fold(f64::INFINITY, f64::min);
    let threshold = (best * (1.0 + PARSIMONY)).max(EXACT_FIT);
    let order = scored
        .iter()
        .filter(|s| s.selection_error() <= threshold)
        .map(|s| s.model.a.len())
        .min()?;
    let chosen = scored
        .into_iter()
        .filter(|s| s.model.a.len() == order && s.selection_error() <= threshold)
        .min_by(|x, y| x.selection_error().total_cmp(&y.selection_error()))?;
    Some(Identified {
        order,
        validation_error: chosen.validation_error,
        training_error: chosen.training_error,
        model: chosen.model,
    })
}
