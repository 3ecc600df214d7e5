//! The multi-frequency design: one flight carries several frequencies, chosen jointly.
//!
//! A flight holds `settle_s`, then a fit window of T seconds, with the sum of k sinusoids
//! A_i sin(ω_i t + φ_i) (Schroeder phases, A_i = A√p_i with power shares Σp_i = 1 so the summed
//! power is that of one sinusoid of amplitude A, scaled down where the sum's peak, rate or
//! acceleration would exceed those of one sinusoid of amplitude A at the flight's highest
//! frequency), faded in over half the settle time. Its cost is settle + T target seconds.
//!
//! **Windows and lines.** T is one of T_M = 2πM/ω_max rounded up to whole samples, M = M₀·2ʲ
//! (M₀ the fewest periods of ω_max filling `min_window_s`, up to `max_window_s`), and every
//! frequency is a harmonic mΔ, Δ = 2π/T, inside W with m ≥ `periods`: each holds whole periods in
//! the window, their sines and cosines (and the products a nonlinearity makes of them) are
//! orthogonal over it, the top line is ω_max (below it by less than ω_maxΔt/T, the rounding of
//! T to whole samples), and doubling a window keeps its lines. Lines of one flight are at least `spacing_resolutions`·Δ apart (1: adjacent harmonics).
//! Against arbitrary frequencies 1.5Δ apart, measured in BENCHMARKS.md (issue 13): fewer target
//! seconds at the same or better Ê*/truth.
//!
//! **The first flight** is on the shortest window with at least `max_frequencies` lines
//! ([`Estimator::first_window`]), the lines nearest `max_frequencies` targets log-uniform over
//! them. **Every later flight** is planned on its believed outcome: a candidate flight's lines
//! are "measured" at the posterior mean with the noise their exposure predicts (a fitted
//! response's standard error scales as 1/(a√T) for a line of amplitude a on a window of T s,
//! from the nearest measured sample), so the mean stays and σ falls where it flies. On each
//! window two pick lists are weighed, EI's greedy picks (α(ω) = maxₙ EIₙ(ω), each pick believed
//! so that EI falls around it) and the lines nearest the maximisers followed by EI's, with every
//! prefix of each, and each prefix with every power split of `power_splits` (equal shares, or
//! one line given [`FAVOURED_SHARES`] of the power: a line the robots answer weakly, where the
//! noise is large against E, gets the exposure it needs without a flight of its own, since a
//! fitted response's variance scales as 1/(a_i²T)): the cheapest candidate after which the
//! stopping rule is believed to hold is flown (on its window the one with the most lines); failing one, the candidate that closes most
//! of the rule's gap per target second (settle + T), the gap being each source's relative
//! excesses over the rule's bounds plus [`MISSING_GAP`] per distinct frequency it still lacks.
//! Against the first version's Σα-per-second choice with refinement flights on doubling windows
//! (BENCHMARKS.md, issue 13): fewer target seconds on all three LTI fleets at the same Ê*/truth.
//!
//! **Stop:** after at least two flights, when every source has samples at
//! [`Estimator::required_frequencies`] distinct frequencies whose reach covers W's
//! ([`Estimator::coverage_band`]: a certificate uses U only within a factor
//! [`MEASURED_REACH`] of a measured frequency), sup_W (μₙ + 3σₙ) ≤
//! (1 + `stop_tolerance`)·Ê*ₙ (no frequency of W can then raise an Ê* by more than the tolerance)
//! and 3σₙ(ω*) ≤ [`SIGMA_STOP_FACTOR`]·`stop_tolerance`·μₙ(ω*) (Ê* close to the mean) and the
//! maximum is resolved (μₙ at ω*'s measured neighbours ≥ [`RESOLVED_FRACTION`]·μₙ(ω*); while
//! not, the planner also weighs the lines midway to a neighbour that reads lower), both waived
//! where Ê*ₙ is within [`NOISE_LEVEL`] standard errors of the best sample nearest ω* and that
//! error is at most [`FIRST_ORDER_ERROR`] (E at the measurements' noise, a twin of the target: measured in
//! BENCHMARKS.md, issue 13). The
//! posterior's σ carries the uncertainty of its mean level
//! (`GaussianProcess::with_mean_uncertainty`): a fit that calls the data's variation noise then
//! keeps a σ of the data's weighted mean, not of its tiny amplitude, and cannot stop on a flat
//! posterior below its samples (measured: Ê*/truth 0.805 with a 2 s settle on the quadrotor
//! fleet before, 0.994 after).

use serde::{Deserialize, Serialize};
use shareguard_gp::{expected_improvement, GaussianProcess};

use super::{Estimator, EstimatorError};
use crate::experiment::{pair_unsettled, FrequencyResponseSample};
use crate::multisine::{AxisExcitation, MultisinePlan};
use crate::soundness::{covers, measured_support, MEASURED_REACH};

/// The stop also needs 3σ(ω*) ≤ this × `stop_tolerance` × μ(ω*): with the default tolerance
/// 2 %, Ê* within 7 % of the mean, which leaves of the +10 % that Ê* may exceed sup |E| by
/// (issue 13) the tolerance's 2 % for the rest of W and 1 % for the mean's own error. Measured
/// (BENCHMARKS.md): 2.5 needs a fourth flight on the quadrotor fleet (62.3 s).
pub const SIGMA_STOP_FACTOR: f64 = 3.5;

/// The stop waives its relative precision on σ(ω*) where Ê* is at most this many standard errors
/// of the sample nearest ω*: E is then at the measurements' noise there (a source that is the
/// target's twin), and 3σ ≤ 3.5·tol·μ would need hundreds of samples to judge a value no flight
/// tells from zero.
pub const NOISE_LEVEL: f64 = 3.0;

/// … and only where that sample's standard error is at most this: the error of
/// f = |Ĝ_s⁻¹Ĝ_t − 1| propagated to first order (`objective`) then misses its second-order terms
/// by about its square, 1 %. With noisier samples f is biased and its GP's σ no guide (measured:
/// `examples/certify.toml` at noise 1.0 would stop with Ê*/truth 0.69), so the estimate goes on
/// and, out of flights, certifies nothing.
pub const FIRST_ORDER_ERROR: f64 = 0.1;

/// The stop also needs the maximum resolved: each measured neighbour of ω* (the nearest measured
/// frequency below and above it) reads, at the posterior mean, at least this fraction of μ(ω*),
/// so that the samples are finer than the peak they bracket. Without it the posterior, its
/// length scale fitted to the whole band, interpolated a sharper resonance between samples
/// 1.5 rad/s apart 2 % low with a 3σ of 2 % (measured, BENCHMARKS.md, issue 13: minimum
/// Ê*/truth 0.9894 on the LTI fleets over 60 seeds; with it 0.9990 at the same median seconds).
pub const RESOLVED_FRACTION: f64 = 0.9;

/// The stopping gap of each distinct frequency a source still lacks: more than any relative
/// excess of its posterior, which it cannot yet judge.
pub const MISSING_GAP: f64 = 100.0;

/// A pick of a later flight counts while its α is at least this fraction of the first pick's.
pub const PICK_FRACTION: f64 = 0.1;

/// The power shares p the planner may give one line of a flight of k ≥ 2 lines, the others
/// sharing 1 − p equally (beside the equal split 1/k). Measured (BENCHMARKS.md, issue 13) against
/// {1/2}, {3/4}, {1/2, 3/4, 0.9} and {0.6, 0.8, 0.95} on the LTI fleets: the fewest target seconds
/// at the best Ê*/truth.
pub const FAVOURED_SHARES: [f64; 2] = [0.5, 0.75];

/// How Algorithm 1 experiments.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    /// One sinusoid per experiment, EI's maximiser (the paper's Algorithm 1).
    #[default]
    Paper,
    /// Several frequencies per flight, chosen jointly (this module).
    Multisine,
}

impl Design {
    /// Every design, as configurations name them.
    pub const ALL: [Design; 2] = [Design::Multisine, Design::Paper];

    /// The name configurations write ("multisine", "paper"; serde's too).
    pub fn name(self) -> &'static str {
        match self {
            Design::Paper => "paper",
            Design::Multisine => "multisine",
        }
    }

    /// The design configurations name `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.name() == name)
    }
}

/// The multi-frequency design's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FlightOptions {
    /// The most frequencies one flight carries.
    pub max_frequencies: usize,
    /// Seconds flown before the fit window.
    pub settle_s: f64,
    /// The shortest and the longest fit window, s.
    pub min_window_s: f64,
    pub max_window_s: f64,
    /// Whole periods of the lowest frequency the window holds.
    pub periods: f64,
    /// Frequencies of one flight are at least this many resolutions 2π/T apart.
    pub spacing_resolutions: f64,
    /// The stopping tolerance on sup_W (μ + 3σ) relative to Ê*.
    pub stop_tolerance: f64,
}

impl Default for FlightOptions {
    fn default() -> Self {
        Self {
            max_frequencies: 4,
            settle_s: 5.0,
            min_window_s: 4.0,
            max_window_s: 32.0,
            periods: 1.0,
            spacing_resolutions: 1.0,
            stop_tolerance: 0.02,
        }
    }
}

/// One flight of one axis: its excitation (Schroeder phases, amplitudes A√p_i with power shares
/// Σp_i = 1), settle and window (s), Δt (s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlightPlan {
    pub excitation: AxisExcitation,
    pub settle_s: f64,
    pub window_s: f64,
    pub sample_period_s: f64,
    /// Planned while only σ(ω*) or an unresolved maximum kept the estimate from stopping (its
    /// lines start at the maximisers, see the module's doc).
    #[serde(default)]
    pub refinement: bool,
}

impl FlightPlan {
    /// The flight of `frequencies` with power shares `shares` (in the same order, summing to 1) of
    /// a sinusoid of amplitude `amplitude`: A_i = A√p_i, frequencies sorted ascending.
    fn new(
        frequencies: &[f64],
        shares: &[f64],
        amplitude: f64,
        window_s: f64,
        options: &FlightOptions,
        sample_period_s: f64,
    ) -> Self {
        let mut lines: Vec<(f64, f64)> = frequencies
            .iter()
            .zip(shares)
            .map(|(&w, &p)| (w, amplitude * p.max(0.0).sqrt()))
            .collect();
        lines.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (frequencies, amplitudes) = lines.into_iter().unzip();
        Self {
            excitation: AxisExcitation::schroeder(frequencies, amplitudes),
            settle_s: options.settle_s,
            window_s,
            sample_period_s,
            refinement: false,
        }
    }

    /// The plan with its amplitudes scaled down, if needed, so that the reference asks no more
    /// of a robot than one sinusoid of amplitude `amplitude` at the plan's highest frequency ω_h:
    /// peak ≤ A, peak rate ≤ Aω_h, peak acceleration ≤ Aω_h² (upper values from
    /// [`MultisinePlan::peak_rate`] and [`MultisinePlan::peak_acceleration`]).
    fn within_one_sinusoid(mut self, amplitude: f64) -> Self {
        let plan = self.multisine();
        let highest = self.frequencies_rad_s().iter().copied().fold(0.0, f64::max);
        let limits = [
            (plan.peak(0), amplitude),
            (plan.peak_rate(0), amplitude * highest),
            (plan.peak_acceleration(0), amplitude * highest * highest),
        ];
        let scale = limits
            .iter()
            .filter_map(|(peak, limit)| peak.as_ref().ok().map(|p| limit.abs() / p))
            .filter(|s| s.is_finite())
            .fold(1.0, f64::min);
        for a in &mut self.excitation.amplitudes {
            *a *= scale;
        }
        self
    }

    pub fn frequencies_rad_s(&self) -> &[f64] {
        &self.excitation.frequencies_rad_s
    }

    /// Seconds flown: settle + window.
    pub fn duration_s(&self) -> f64 {
        self.settle_s + self.window_s
    }

    /// The one-axis flight as a [`MultisinePlan`] (its reference, checks and fit).
    pub fn multisine(&self) -> MultisinePlan {
        MultisinePlan {
            axes: vec![self.excitation.clone()],
            settle_s: self.settle_s,
            window_s: self.window_s,
            sample_period_s: self.sample_period_s,
        }
    }
}

/// One flight's measurements: per frequency of the plan (in its order) the target's and every
/// source's fitted response.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FlightObservation {
    pub plan: FlightPlan,
    pub target: Vec<FrequencyResponseSample>,
    pub sources: Vec<Vec<FrequencyResponseSample>>,
}

/// Where the estimate stands after a flight.
#[derive(Clone, Debug, PartialEq)]
enum StopState {
    Explore,
    Refine(Vec<f64>),
    Stop,
}

/// The believed outcome of a flight (see [`FlightAssessor::assess`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightAssessment {
    /// How much of the stopping rule's gap it closes (summed relative excesses).
    pub gap_closed: f64,
    /// Whether the stopping rule is believed to hold after it.
    pub stops: bool,
}

/// One source's posterior against the stopping rule; the rule holds when all three are ≤ 0.
struct Margins {
    /// sup_W(μ + 3σ) / ((1 + tol)·Ê*) − 1: how far some frequency of W could still raise Ê*.
    explored: f64,
    /// 3σ(ω*) / (F·tol·μ(ω*)) − 1, F = [`SIGMA_STOP_FACTOR`]: how far Ê* is from the mean.
    narrow: f64,
    /// Distinct frequencies still to be measured ([`Estimator::required_frequencies`]).
    missing: usize,
    /// The measured frequencies' support does not yet cover [`Estimator::coverage_band`].
    uncovered: bool,
    /// R − μ(ν)/μ(ω*) at the worse of ω*'s measured neighbours ν, R = [`RESOLVED_FRACTION`].
    unresolved: f64,
    /// Midway (in u) between ω* and each neighbour reading below R·μ(ω*), rad/s: where a line
    /// would resolve the maximum.
    toward: Vec<f64>,
}

/// Whether a margin of [`Margins`] is met (≤ 0; a NaN is not).
fn met(margin: f64) -> bool {
    margin <= 0.0
}

/// Judges flights against one estimator's posteriors as they are (its grid and current stopping
/// gap computed once, for a planner that weighs many flights).
pub struct FlightAssessor<'a> {
    estimator: &'a Estimator,
    grid: Vec<f64>,
    gap_now: f64,
}

impl FlightAssessor<'_> {
    /// What flying `plan` now is believed to give (its lines measured at the posterior mean,
    /// with the noise their exposure predicts): the share of the stopping rule's gap it closes
    /// (`Estimator::stop_gap`) and whether the rule would then hold.
    pub fn assess(&self, plan: &FlightPlan) -> FlightAssessment {
        let e = self.estimator;
        let believed = e.believed_after(plan);
        FlightAssessment {
            gap_closed: self.gap_now - e.stop_gap(&believed, &self.grid),
            stops: e.stop_state_of(&believed, &self.grid, e.flights.len() + 1) == StopState::Stop,
        }
    }
}

/// What one window offers the planner (see [`Estimator::window_choice`]).
struct WindowChoice {
    /// The candidate predicted to meet the stopping rule with the most lines.
    stopping: Option<FlightPlan>,
    /// The candidate closing most of the stopping rule's gap, with the gap it closes.
    closing: Option<(f64, FlightPlan)>,
}

/// A window and the frequencies it would carry, with their summed acquisition.
struct Candidate {
    window_s: f64,
    frequencies: Vec<f64>,
    value: f64,
}

impl Estimator {
    /// The windows a flight may have, shortest first: T_M = 2πM/ω_max for M = M₀·2ʲ, M₀ the
    /// fewest whole periods of ω_max filling `min_window_s`, up to `max_window_s` (at least one).
    /// Every frequency of a flight is a harmonic mΔ of Δ = ω_max/M = 2π/T_M, so the window holds
    /// whole periods of each and their sines and cosines are orthogonal over it.
    pub fn windows(&self) -> Vec<f64> {
        let options = &self.config.flight;
        let high = self.config.band.1;
        let dt = self.config.duration.sample_period_s;
        let period = std::f64::consts::TAU / high;
        // A whole number of samples (rounded up, so that MΔ ≤ ω_max), which the exact
        // orthogonality over the window also needs; doubling keeps both (and every harmonic a
        // harmonic).
        let shortest = (options.min_window_s / period).ceil().max(1.0);
        let mut window = (shortest * period / dt - 1e-9).ceil() * dt;
        let mut windows = vec![window];
        while 2.0 * window <= options.max_window_s * (1.0 + 1e-12) {
            window *= 2.0;
            windows.push(window);
        }
        windows
    }

    /// The harmonics mΔ (Δ = 2π/`window_s`) inside W and at least `periods`·Δ, lowest first.
    pub fn lines(&self, window_s: f64) -> Vec<f64> {
        let delta = std::f64::consts::TAU / window_s;
        self.harmonic_range(window_s)
            .map(|m| m as f64 * delta)
            .collect()
    }

    /// How many [`Estimator::lines`] a window of `window_s` has, without listing them (a wide
    /// band on a long window has tens of thousands).
    fn line_count(&self, window_s: f64) -> usize {
        let range = self.harmonic_range(window_s);
        (range.end() + 1).saturating_sub(*range.start())
    }

    /// The harmonic numbers m of [`Estimator::lines`].
    fn harmonic_range(&self, window_s: f64) -> std::ops::RangeInclusive<usize> {
        let (low, high) = self.config.band;
        let delta = std::f64::consts::TAU / window_s;
        let first = (low / delta - 1e-9)
            .ceil()
            .max(self.config.flight.periods.ceil())
            .max(1.0) as usize;
        let last = (high / delta + 1e-9).floor() as usize;
        first..=last
    }

    /// The lines of `window_s` the acquisition weighs, as GP inputs u: all of them, or, where they
    /// outnumber `grid_points` (a wide band on a long window), the one nearest each point of the
    /// posterior's grid, so that planning a flight costs what a refit does.
    fn candidate_lines(&self, window_s: f64) -> Vec<f64> {
        let t = self.config.transform;
        let lines = self.lines(window_s);
        if lines.len() <= self.config.grid_points {
            return lines.iter().map(|&w| t.forward(w)).collect();
        }
        let delta = std::f64::consts::TAU / window_s;
        let (first, last) = (lines[0], lines[lines.len() - 1]);
        let mut chosen: Vec<f64> = self
            .grid()
            .iter()
            .map(|&u| {
                let m = (t.inverse(u) / delta).round() * delta;
                m.clamp(first, last)
            })
            .collect();
        chosen.dedup();
        chosen.iter().map(|&w| t.forward(w)).collect()
    }

    /// The first flight: on [`Estimator::first_window`], `max_frequencies` of its harmonics
    /// inside W spread log-uniformly over them (each target's nearest free harmonic that flies
    /// with the others).
    pub(super) fn first_flight(&self) -> FlightPlan {
        let window = self.first_window();
        let k = self.config.flight.max_frequencies.max(1);
        let lines = self.lines(window);
        let (Some(&lowest), Some(&highest)) = (lines.first(), lines.last()) else {
            return self.flight_of(vec![self.config.band.1], window);
        };
        let mut picks: Vec<f64> = Vec::with_capacity(k);
        for i in 0..k {
            let x = if k == 1 {
                1.0
            } else {
                i as f64 / (k - 1) as f64
            };
            let target = lowest * (highest / lowest).powf(x);
            // The nearest line that flies with the picks, tried nearest first.
            let mut by_distance = lines.clone();
            by_distance.sort_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()));
            let nearest = by_distance
                .into_iter()
                .find(|&w| !picks.contains(&w) && self.flyable(&picks, w, window));
            if let Some(w) = nearest {
                picks.push(w);
            }
        }
        self.flight_of(picks, window)
    }

    /// The first flight's window (s): the shortest whose harmonics inside W number at least
    /// `max_frequencies`, else the longest.
    pub fn first_window(&self) -> f64 {
        let lines = self.config.flight.max_frequencies.max(1);
        let windows = self.windows();
        windows
            .iter()
            .copied()
            .find(|&w| self.line_count(w) >= lines)
            .unwrap_or(windows[windows.len() - 1])
    }

    /// The next flight after a refit in `state` (see the module's doc): the cheapest candidate
    /// ([`Estimator::window_choice`]) predicted to meet the stopping rule, failing one the
    /// candidate that closes most of the stopping rule's gap per target second.
    fn plan_next(&self, state: &StopState, grid: &[f64]) -> FlightPlan {
        let options = &self.config.flight;
        let mut best: Option<(f64, FlightPlan)> = None;
        let gap_now = self.stop_gap(&self.gps, grid);
        // Windows come shortest first, so the first window with a candidate predicted to stop
        // holds the cheapest.
        for window in self.windows() {
            let choice = self.window_choice(window, state, grid, gap_now);
            if let Some(plan) = choice.stopping {
                return plan;
            }
            if let Some((closed, plan)) = choice.closing {
                let score = closed / (options.settle_s + window);
                if best.as_ref().is_none_or(|(s, _)| score > *s) {
                    best = Some((score, plan));
                }
            }
        }
        match best {
            Some((_, plan)) => plan,
            None => self.best_value_flight(),
        }
    }

    /// The candidate flights of one window, judged by their believed outcomes: two pick lists,
    /// EI's greedy picks and the lines nearest the maximisers ω* (in `Refine` those still too wide
    /// or unresolved, with the frequencies midway to their unresolved neighbours; else every
    /// source's) followed by EI's, and each prefix of each with every split of [`power_splits`].
    /// Returns the one
    /// predicted to meet the stopping rule with the most lines (the same seconds, more of W
    /// seen), and the one closing most of the stopping rule's gap ([`Estimator::stop_gap`]) from
    /// `gap_now`, the current posteriors' on `grid`.
    fn window_choice(
        &self,
        window_s: f64,
        state: &StopState,
        grid: &[f64],
        gap_now: f64,
    ) -> WindowChoice {
        let refinement = matches!(state, StopState::Refine(_));
        let maximisers: Vec<f64> = match state {
            StopState::Refine(omegas) => omegas.clone(),
            _ => self
                .estimates()
                .iter()
                .flatten()
                .map(|e| e.omega_star_rad_s)
                .collect(),
        };
        let at_maximisers = self.maximiser_lines(&maximisers, window_s);
        let mut lists = vec![
            self.candidate(window_s, &[], 0.0).frequencies,
            self.candidate(window_s, &at_maximisers, 0.0).frequencies,
        ];
        let coverage = self.coverage_lines(window_s);
        if !coverage.is_empty() {
            lists.push(self.candidate(window_s, &coverage, 0.0).frequencies);
        }
        let mut choice = WindowChoice {
            stopping: None,
            closing: None,
        };
        for picks in &lists {
            for k in 1..=picks.len() {
                for shares in power_splits(k) {
                    let plan = FlightPlan {
                        refinement,
                        ..self.flight_with_shares(&picks[..k], &shares, window_s)
                    };
                    self.weigh(plan, grid, gap_now, &mut choice);
                }
            }
        }
        choice
    }

    /// Enters `plan` into `choice` ([`Estimator::window_choice`]) by its believed outcome.
    fn weigh(&self, plan: FlightPlan, grid: &[f64], gap_now: f64, choice: &mut WindowChoice) {
        let k = plan.frequencies_rad_s().len();
        let believed = self.believed_after(&plan);
        let after = self.flights.len() + 1;
        if self.stop_state_of(&believed, grid, after) == StopState::Stop
            && choice
                .stopping
                .as_ref()
                .is_none_or(|s| s.frequencies_rad_s().len() < k)
        {
            choice.stopping = Some(plan.clone());
        }
        let closed = gap_now - self.stop_gap(&believed, grid);
        if closed > 0.0 && choice.closing.as_ref().is_none_or(|(c, _)| closed > *c) {
            choice.closing = Some((closed, plan));
        }
    }

    /// The lines of a window of `window_s` a planner weighs (rad/s): its harmonics inside W, or
    /// where they outnumber `grid_points`, the one nearest each point of the posterior's grid.
    pub fn planning_lines(&self, window_s: f64) -> Vec<f64> {
        let t = self.config.transform;
        self.candidate_lines(window_s)
            .into_iter()
            .map(|u| t.inverse(u))
            .collect()
    }

    /// Whether `frequencies` fly together on one axis in a window of `window_s`
    /// ([`MultisinePlan::validate`]).
    pub fn can_fly(&self, frequencies: &[f64], window_s: f64) -> bool {
        self.plan_of(frequencies.to_vec(), window_s)
            .multisine()
            .validate()
            .is_ok()
    }

    /// A judge of flights against the current posteriors (see [`FlightAssessor`]); `None` before
    /// the first refit.
    pub fn assessor(&self) -> Option<FlightAssessor<'_>> {
        if self.gps.iter().any(Option::is_none) {
            return None;
        }
        let grid = self.grid();
        let gap_now = self.stop_gap(&self.gps, &grid);
        Some(FlightAssessor {
            estimator: self,
            grid,
            gap_now,
        })
    }

    /// The window with the largest Σα / (settle + T), the acquired improvement per target second,
    /// with its greedy picks.
    fn best_value_flight(&self) -> FlightPlan {
        let options = &self.config.flight;
        let mut best: Option<(f64, Candidate)> = None;
        for window in self.windows() {
            let candidate = self.candidate(window, &[], PICK_FRACTION);
            let score = candidate.value / (options.settle_s + window);
            if !candidate.frequencies.is_empty() && best.as_ref().is_none_or(|(s, _)| score > *s) {
                best = Some((score, candidate));
            }
        }
        match best {
            Some((_, c)) => self.flight_of(c.frequencies, c.window_s),
            None => self.first_flight(),
        }
    }

    /// The greedy picks of one window, after `initial` (lines of it, kept as they are).
    fn candidate(&self, window_s: f64, initial: &[f64], fraction: f64) -> Candidate {
        let options = &self.config.flight;
        let t = self.config.transform;
        let spacing = options.spacing_resolutions * std::f64::consts::TAU / window_s;
        let lines = self.candidate_lines(window_s);
        let mut picks: Vec<f64> = initial.to_vec();
        let mut value = 0.0;
        let mut first = f64::NAN;
        let mut believed: Vec<Option<GaussianProcess>> = self.gps.clone();
        for &w in initial {
            let u = t.forward(w);
            for (n, gp) in believed.iter_mut().enumerate() {
                if let Some(g) = gp.as_ref() {
                    *gp = believe(g, u, self.noise_floor(n)).or_else(|| gp.take());
                }
            }
        }
        for _ in initial.len()..options.max_frequencies.max(1) {
            let alpha = |u: f64| {
                (0..self.source_count)
                    .filter_map(|n| {
                        let gp = believed[n].as_ref()?;
                        let (m, v) = gp.predict(u);
                        Some(expected_improvement(
                            m,
                            v.max(0.0).sqrt(),
                            self.best_sample(n),
                        ))
                    })
                    .fold(0.0, f64::max)
            };
            let pick = lines
                .iter()
                .copied()
                .filter(|&u| {
                    let w = t.inverse(u);
                    picks
                        .iter()
                        .all(|&p| (w - p).abs() >= spacing * (1.0 - 1e-9))
                        && self.flyable(&picks, w, window_s)
                })
                .map(|u| (u, alpha(u)))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            let Some((u, a)) = pick else { break };
            if first.is_nan() {
                first = a;
            } else if a < fraction * first {
                break;
            }
            picks.push(t.inverse(u));
            value += a;
            for (n, gp) in believed.iter_mut().enumerate() {
                if let Some(g) = gp.as_ref() {
                    *gp = believe(g, u, self.noise_floor(n)).or_else(|| gp.take());
                }
            }
        }
        Candidate {
            window_s,
            frequencies: picks,
            value,
        }
    }

    /// The flight of `frequencies` on a window of `window_s`, equal power shares 1/k (not yet
    /// scaled to one sinusoid's envelope: the separability checks need only the frequencies).
    fn plan_of(&self, frequencies: Vec<f64>, window_s: f64) -> FlightPlan {
        let shares = vec![1.0 / frequencies.len().max(1) as f64; frequencies.len()];
        self.plan_with_shares(&frequencies, &shares, window_s)
    }

    /// The flight of `frequencies` with power shares `shares` (same order) on a window of
    /// `window_s`, not yet scaled to one sinusoid's envelope.
    fn plan_with_shares(&self, frequencies: &[f64], shares: &[f64], window_s: f64) -> FlightPlan {
        FlightPlan::new(
            frequencies,
            shares,
            self.config.amplitude,
            window_s,
            &self.config.flight,
            self.config.duration.sample_period_s,
        )
    }

    /// The flight of `frequencies` on a window of `window_s`, equal power shares, within one
    /// sinusoid's envelope.
    pub fn flight_of(&self, frequencies: Vec<f64>, window_s: f64) -> FlightPlan {
        self.plan_of(frequencies, window_s)
            .within_one_sinusoid(self.config.amplitude)
    }

    /// [`Estimator::flight_of`] with power shares `shares` (same order as `frequencies`).
    fn flight_with_shares(&self, frequencies: &[f64], shares: &[f64], window_s: f64) -> FlightPlan {
        self.plan_with_shares(frequencies, shares, window_s)
            .within_one_sinusoid(self.config.amplitude)
    }

    /// Whether `picks` and ω fly together in a window of `window_s`: the multisine's separation
    /// and collision rules ([`MultisinePlan::validate`]).
    fn flyable(&self, picks: &[f64], omega: f64, window_s: f64) -> bool {
        let mut frequencies = picks.to_vec();
        frequencies.push(omega);
        self.can_fly(&frequencies, window_s)
    }

    /// The largest measured f of source n (EI's incumbent).
    fn best_sample(&self, n: usize) -> f64 {
        self.samples[n]
            .iter()
            .map(|x| x.1)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The smallest noise weight of source n's samples: a believed point is as sure as the best
    /// measured one.
    fn noise_floor(&self, n: usize) -> f64 {
        self.samples[n]
            .iter()
            .map(|x| x.2 * x.2)
            .fold(f64::INFINITY, f64::min)
            .max(1e-18)
    }

    /// The multi-frequency stopping rule (see the module's doc) on the posteriors `gps` after
    /// `flights` flights, each source's Ê* taken at its posterior mean's maximiser (which a
    /// believed observation leaves where it is): `Stop` when every source meets every condition,
    /// `Refine(ω*)` the maximisers of the sources whose W is explored (the other conditions hold
    /// for every source) but whose σ(ω*) is still too wide, else `Explore`.
    fn stop_state_of(
        &self,
        gps: &[Option<GaussianProcess>],
        grid: &[f64],
        flights: usize,
    ) -> StopState {
        let mut refine = Vec::new();
        for (n, (gp, &(u_star, _))) in gps.iter().zip(&self.maxima).enumerate() {
            let Some(margins) = gp.as_ref().map(|gp| self.margins(n, gp, u_star, grid)) else {
                return StopState::Explore;
            };
            if margins.missing > 0 || margins.uncovered || !met(margins.explored) {
                return StopState::Explore;
            }
            if !met(margins.narrow) || !met(margins.unresolved) {
                refine.push(self.config.transform.inverse(u_star));
                refine.extend(margins.toward.iter().copied());
            }
        }
        match (refine.is_empty(), flights >= 2) {
            (true, true) => StopState::Stop,
            (true, false) => StopState::Explore,
            (false, _) => StopState::Refine(refine),
        }
    }

    /// How far the posteriors `gps` are from the stopping rule, summed over sources:
    /// explored⁺ + narrow⁺ + missing of [`Margins`]; zero when every source meets it.
    fn stop_gap(&self, gps: &[Option<GaussianProcess>], grid: &[f64]) -> f64 {
        gps.iter()
            .zip(&self.maxima)
            .enumerate()
            .filter_map(|(n, (gp, &(u_star, _)))| {
                let m = self.margins(n, gp.as_ref()?, u_star, grid);
                let missing = m.missing + usize::from(m.uncovered);
                let gap = m.explored.max(0.0)
                    + m.narrow.max(0.0)
                    + m.unresolved.max(0.0)
                    + MISSING_GAP * missing as f64;
                gap.is_finite().then_some(gap)
            })
            .sum()
    }

    /// Source n's posterior `gp` against the stopping rule (see [`Margins`]), Ê* at u*.
    fn margins(&self, n: usize, gp: &GaussianProcess, u_star: f64, grid: &[f64]) -> Margins {
        let tolerance = self.config.flight.stop_tolerance;
        let (mean, variance) = gp.predict(u_star);
        let sigma = variance.max(0.0).sqrt();
        let e_hat = mean + 3.0 * sigma;
        // Where Ê* itself is within NOISE_LEVEL standard errors of a sample there, no flight can
        // tell E from zero at ω*: its relative precision is not asked for, as long as those
        // errors are small enough for their first-order propagation to hold.
        let error = self.nearest_standard_error(n, u_star);
        let at_noise = error <= FIRST_ORDER_ERROR && e_hat <= NOISE_LEVEL * error;
        let highest = gp
            .predict_many(grid)
            .iter()
            .map(|&(m, v)| m + 3.0 * v.max(0.0).sqrt())
            .fold(f64::NEG_INFINITY, f64::max);
        let mut inputs = gp.inputs().to_vec();
        inputs.sort_by(f64::total_cmp);
        inputs.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1e-300));
        let t = self.config.transform;
        let measured: Vec<f64> = inputs.iter().map(|&u| t.inverse(u)).collect();
        let (low, high) = self.coverage_band();
        let uncovered = !covers(&measured_support(&measured, None), low, high);
        let (unresolved, toward) = if at_noise {
            (-1.0, Vec::new())
        } else {
            self.resolution(gp, u_star, mean, &inputs)
        };
        Margins {
            unresolved,
            toward,
            explored: highest / ((1.0 + tolerance) * e_hat) - 1.0,
            narrow: if at_noise {
                -1.0
            } else {
                3.0 * sigma / (SIGMA_STOP_FACTOR * tolerance * mean.abs()) - 1.0
            },
            missing: self.required_frequencies().saturating_sub(inputs.len()),
            uncovered,
        }
    }

    /// How far the maximum at u* (posterior mean `mean`) is from resolved on `gp`, whose distinct
    /// measured inputs are `inputs` (sorted): R − μ(ν)/μ(u*) at the worse of u*'s neighbours ν
    /// (the nearest input below and above it, beside u* itself), R = [`RESOLVED_FRACTION`], and
    /// the frequencies (rad/s) midway to each neighbour that reads below R·μ(u*). A maximiser
    /// at W's edge has one neighbour; a mean that is not positive is never resolved.
    fn resolution(
        &self,
        gp: &GaussianProcess,
        u_star: f64,
        mean: f64,
        inputs: &[f64],
    ) -> (f64, Vec<f64>) {
        if mean.is_nan() || mean <= 0.0 {
            return (f64::INFINITY, Vec::new());
        }
        let t = self.config.transform;
        let apart = 1e-9 * u_star.abs().max(1e-300);
        let below = inputs.iter().rev().find(|&&u| u < u_star - apart);
        let above = inputs.iter().find(|&&u| u > u_star + apart);
        let mut worst = f64::NEG_INFINITY;
        let mut toward = Vec::new();
        for &neighbour in below.into_iter().chain(above) {
            let margin = RESOLVED_FRACTION - gp.predict(neighbour).0 / mean;
            if margin > 0.0 {
                toward.push(t.inverse(0.5 * (neighbour + u_star)));
            }
            worst = worst.max(margin);
        }
        (worst, toward)
    }

    /// The band the measured frequencies must cover ([`measured_support`]) before the estimate
    /// may stop, rad/s: W, from the longest window's lowest line ω_L down by [`MEASURED_REACH`]
    /// where that is above ω_min (the design cannot measure lower). Ê* claims sup_W |E|, and a
    /// certificate counts y_d's energy outside that support as outside W (rule 6 of
    /// [`crate::soundness`]): measured, without it a target with a bump at 0.15 rad/s on
    /// W = [0.1, 20] stopped after three flights with no line below 0.77 rad/s, at
    /// Ê* = 0.30 for a sup of 4.
    pub fn coverage_band(&self) -> (f64, f64) {
        let (low, high) = self.config.band;
        let lowest_line = self
            .windows()
            .last()
            .map_or(low, |&window| self.lowest_line(window));
        (low.max(lowest_line / MEASURED_REACH), high)
    }

    /// The lowest of [`Estimator::lines`] of a window of `window_s`, rad/s (without listing them).
    fn lowest_line(&self, window_s: f64) -> f64 {
        *self.harmonic_range(window_s).start() as f64 * std::f64::consts::TAU / window_s
    }

    /// The window's lowest line, as a first pick, while some source's measurements do not yet
    /// cover [`Estimator::coverage_band`] and that line lies below all of that source's; else
    /// nothing.
    fn coverage_lines(&self, window_s: f64) -> Vec<f64> {
        let (low, high) = self.coverage_band();
        if self.line_count(window_s) == 0 {
            return Vec::new();
        }
        let lowest_line = self.lowest_line(window_s);
        let needed = (0..self.source_count).any(|n| {
            let measured = self.measured_frequencies(n);
            let lowest = measured.iter().copied().fold(f64::INFINITY, f64::min);
            lowest_line < lowest && !covers(&measured_support(&measured, None), low, high)
        });
        if needed {
            vec![lowest_line]
        } else {
            Vec::new()
        }
    }

    /// The smallest standard error of source n's samples at the frequency nearest u (∞ without
    /// samples): the best measurement there.
    fn nearest_standard_error(&self, n: usize, u: f64) -> f64 {
        let samples = &self.samples[n];
        let nearest = samples
            .iter()
            .map(|x| (x.0 - u).abs())
            .fold(f64::INFINITY, f64::min);
        samples
            .iter()
            .filter(|x| (x.0 - u).abs() <= nearest * (1.0 + 1e-9) + 1e-12)
            .map(|x| x.2)
            .fold(f64::INFINITY, f64::min)
    }

    /// The distinct frequencies a source's samples must hold before the estimate may stop: as
    /// many as one flight carries (`max_frequencies`), at least three (a GP's amplitude, length
    /// scale and noise are fitted to them), at most the lines of the longest window.
    fn required_frequencies(&self) -> usize {
        let windows = self.windows();
        let available = windows.last().map_or(1, |&w| self.line_count(w).max(1));
        self.config.flight.max_frequencies.max(3).min(available)
    }

    /// The lines of a window of `window_s` nearest the maximisers `omegas`, as many as fly
    /// together (at least the first's).
    fn maximiser_lines(&self, omegas: &[f64], window_s: f64) -> Vec<f64> {
        let lines = self.lines(window_s);
        let nearest = |omega: f64| {
            lines
                .iter()
                .copied()
                .min_by(|a, b| (a - omega).abs().total_cmp(&(b - omega).abs()))
                .unwrap_or(omega)
        };
        let mut picks: Vec<f64> = Vec::new();
        for &omega in omegas {
            let line = nearest(omega);
            if !picks.contains(&line) && self.flyable(&picks, line, window_s) {
                picks.push(line);
            }
        }
        if picks.is_empty() {
            if let Some(&omega) = omegas.first() {
                picks.push(nearest(omega));
            }
        }
        picks
    }

    /// The noise weight s² a line at u flown with energy `exposure` = a²T would have for source
    /// n: that of its nearest sample in u scaled by the exposures' ratio (a fitted response's
    /// standard error, and with it f's, scales as 1/(a√T)).
    fn predicted_noise_weight(&self, n: usize, u: f64, exposure: f64) -> f64 {
        let nearest = self.samples[n]
            .iter()
            .zip(&self.exposures)
            .min_by(|a, b| (a.0 .0 - u).abs().total_cmp(&(b.0 .0 - u).abs()));
        match nearest {
            Some((&(_, _, s), &measured)) if exposure > 0.0 => {
                (s * s * measured / exposure).max(1e-18)
            }
            _ => self.noise_floor(n),
        }
    }

    /// Every source's GP conditioned on the lines of `plan` at its posterior mean, each with the
    /// noise it would be measured with: the posterior the flight leaves if it measures what is
    /// believed (the mean stays, σ falls where it flies).
    fn believed_after(&self, plan: &FlightPlan) -> Vec<Option<GaussianProcess>> {
        let t = self.config.transform;
        let excitation = &plan.excitation;
        (0..self.source_count)
            .map(|n| {
                let mut gp = self.gps[n].clone()?;
                for (&omega, &amplitude) in excitation
                    .frequencies_rad_s
                    .iter()
                    .zip(&excitation.amplitudes)
                {
                    let u = t.forward(omega);
                    let exposure = amplitude * amplitude * plan.window_s;
                    gp = believe(&gp, u, self.predicted_noise_weight(n, u, exposure))?;
                }
                Some(gp)
            })
            .collect()
    }

    /// The next flight, or `None` when the estimate has stopped or is out of flights.
    pub fn suggest_flight(&self) -> Option<FlightPlan> {
        if self.flights.len() >= self.config.convergence.max_iterations || self.stopped {
            return None;
        }
        Some(
            self.next_flight_plan
                .clone()
                .unwrap_or_else(|| self.first_flight()),
        )
    }

    /// Takes one flight's fitted responses (every frequency of the plan, target and sources),
    /// refits every GP once and plans the next flight.
    pub fn observe_flight(&mut self, flight: FlightObservation) -> Result<(), EstimatorError> {
        if flight.sources.len() != self.source_count {
            return Err(EstimatorError::SourceCount {
                expected: self.source_count,
                got: flight.sources.len(),
            });
        }
        let frequencies = flight.plan.frequencies_rad_s();
        let mut new_samples = vec![Vec::new(); self.source_count];
        for (i, &planned) in frequencies.iter().enumerate() {
            let target = flight.target.get(i).ok_or(EstimatorError::Frequency {
                planned,
                got: f64::NAN,
            })?;
            let sources: Vec<FrequencyResponseSample> = flight
                .sources
                .iter()
                .map(|s| {
                    s.get(i).copied().ok_or(EstimatorError::Frequency {
                        planned,
                        got: f64::NAN,
                    })
                })
                .collect::<Result<_, _>>()?;
            for (n, sample) in self
                .checked_samples(planned, target, &sources)?
                .into_iter()
                .enumerate()
            {
                new_samples[n].push(sample);
            }
        }
        for (samples, new) in self.samples.iter_mut().zip(new_samples) {
            samples.extend(new);
        }
        let excitation = &flight.plan.excitation;
        self.exposures.extend(
            excitation
                .amplitudes
                .iter()
                .map(|a| a * a * flight.plan.window_s),
        );
        let (grid, _) = self.refit_all()?;
        self.flights.push(flight);
        let state = self.stop_state_of(&self.gps, &grid, self.flights.len());
        self.stopped = state == StopState::Stop;
        self.next_flight_plan = Some(self.plan_next(&state, &grid));
        Ok(())
    }

    /// Per flight observed (in order), the sources whose pair with the target still carries, on
    /// some line, a material bias of a transient the settle time did not outlast and the two
    /// robots do not share ([`pair_unsettled`]).
    pub fn unsettled_sources(&self) -> Vec<Vec<usize>> {
        self.flights
            .iter()
            .map(|flight| {
                (0..flight.sources.len())
                    .filter(|&n| {
                        flight
                            .target
                            .iter()
                            .zip(&flight.sources[n])
                            .any(|(t, s)| pair_unsettled(t, s))
                    })
                    .collect()
            })
            .collect()
    }
}

/// The power splits the planner weighs for a flight of k lines (each summing to 1): equal shares,
/// then for k ≥ 2 each line in turn given each share p of [`FAVOURED_SHARES`] and the others
/// (1 − p)/(k − 1).
fn power_splits(k: usize) -> Vec<Vec<f64>> {
    let mut splits = vec![vec![1.0 / k.max(1) as f64; k]];
    if k < 2 {
        return splits;
    }
    for p in FAVOURED_SHARES {
        for favoured in 0..k {
            let mut shares = vec![(1.0 - p) / (k - 1) as f64; k];
            shares[favoured] = p;
            splits.push(shares);
        }
    }
    splits
}

/// `gp` conditioned on one more point at u with the posterior mean as its value (a "believed"
/// observation with noise weight `weight`), with the same hyperparameters; `None` if that fails.
fn believe(gp: &GaussianProcess, u: f64, weight: f64) -> Option<GaussianProcess> {
    let (mean, _) = gp.predict(u);
    let mut inputs = gp.inputs().to_vec();
    let mut outputs = gp.outputs().to_vec();
    let mut weights = gp.noise_weights().to_vec();
    inputs.push(u);
    outputs.push(mean);
    weights.push(weight);
    GaussianProcess::with_noise_weights(
        gp.kernel(),
        *gp.hyperparameters(),
        gp.prior_mean(),
        &inputs,
        &outputs,
        &weights,
    )
    .ok()
    .map(|g| g.with_mean_uncertainty(gp.mean_uncertainty()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::tests::sample;
    use crate::estimator::EstimatorConfig;
    use shareguard_lti::{FrequencyResponse, TransferFunction};

    /// Tells `estimator` the exact responses of `target` and `source` at `plan`'s lines.
    fn observe_exactly(
        estimator: &mut Estimator,
        plan: FlightPlan,
        target: &TransferFunction,
        source: &TransferFunction,
    ) {
        let at = |g: &TransferFunction| {
            plan.frequencies_rad_s()
                .iter()
                .map(|&x| sample(x, g.frequency_response(x)))
                .collect()
        };
        let (target, sources) = (at(target), vec![at(source)]);
        estimator
            .observe_flight(FlightObservation {
                target,
                sources,
                plan,
            })
            .unwrap();
    }

    fn config(band: (f64, f64)) -> EstimatorConfig {
        EstimatorConfig {
            band,
            design: Design::Multisine,
            ..EstimatorConfig::default()
        }
    }

    #[test]
    fn the_first_flight_is_flyable_and_spans_the_band() {
        for band in [(0.1, 20.0), (0.3, 2.5), (1.0, 1.5), (0.05, 50.0)] {
            let estimator = Estimator::new(config(band), 2).unwrap();
            let plan = estimator.suggest_flight().unwrap();
            plan.multisine().validate().unwrap();
            let w = plan.frequencies_rad_s();
            assert!(!w.is_empty(), "{band:?}");
            assert!(
                w.iter().all(|&x| x >= band.0 && x <= band.1),
                "{band:?}: {w:?}"
            );
            assert!(plan.window_s <= FlightOptions::default().max_window_s);
        }
    }

    /// Exact responses of a first-order pair: |E| = |τ_s − τ_t|ω/|1 + jτ_tω| rises to W's top.
    #[test]
    fn flights_converge_to_the_band_supremum_in_few_flights() {
        let target = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
        let mut estimator = Estimator::new(config((0.1, 20.0)), 1).unwrap();
        let mut seconds = 0.0;
        while let Some(plan) = estimator.suggest_flight() {
            plan.multisine().validate().unwrap();
            // Whole samples in the window, every frequency a harmonic of it.
            let samples = plan.window_s / plan.sample_period_s;
            assert!(
                (samples - samples.round()).abs() < 1e-6,
                "{}",
                plan.window_s
            );
            for &w in plan.frequencies_rad_s() {
                let m = w * plan.window_s / std::f64::consts::TAU;
                assert!((m - m.round()).abs() < 1e-9, "{w} on {}", plan.window_s);
            }
            seconds += plan.duration_s();
            observe_exactly(&mut estimator, plan, &target, &source);
        }
        assert!(estimator.converged());
        let truth = shareguard_lti::ErrorSystem::new(&target, &source)
            .unwrap()
            .band_supremum(0.1, 20.0)
            .unwrap()
            .value;
        let e_hat = estimator.estimates()[0].unwrap().e_hat;
        assert!(
            (1.0..=1.05).contains(&(e_hat / truth)),
            "{e_hat} vs {truth}"
        );
        // It measured W's low end: some line within the certificates' reach of ω_min.
        let lowest = estimator
            .samples(0)
            .iter()
            .map(|s| s.0)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(estimator.coverage_band(), (0.1, 20.0));
        assert!(lowest <= 0.1 * MEASURED_REACH, "lowest line {lowest}");
        assert!(
            estimator.flights().len() <= 6,
            "{} flights",
            estimator.flights().len()
        );
        assert!(seconds < 150.0, "{seconds} s");
    }

    /// Where W starts below what the longest window can hold, the coverage asked for starts at
    /// that window's lowest line's reach, and without a line near W's low end the estimate never
    /// stops.
    #[test]
    fn the_coverage_asked_for_is_what_the_windows_can_measure() {
        let wide = Estimator::new(config((0.01, 50.0)), 1).unwrap();
        let longest = *wide.windows().last().unwrap();
        let lowest_line = wide.lines(longest)[0];
        assert_eq!(wide.coverage_band(), (lowest_line / MEASURED_REACH, 50.0));
        assert!(wide.coverage_band().0 > 0.01);
        let target = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
        let mut estimator = Estimator::new(config((0.1, 20.0)), 1).unwrap();
        let window = estimator.first_window();
        let lines = estimator.lines(window);
        assert!(lines[0] > 0.1 * MEASURED_REACH);
        // Lines in the top half of W only, flown again and again, never cover it.
        let high: Vec<f64> = lines.iter().copied().filter(|&w| w >= 10.0).collect();
        for flight in 0..8 {
            let picks: Vec<f64> = high.iter().skip(flight % 2).step_by(2).copied().collect();
            let plan = estimator.flight_of(picks, window);
            observe_exactly(&mut estimator, plan, &target, &source);
            assert!(!estimator.converged());
        }
    }

    /// Every split shares one sinusoid's power among its k lines; at ¾ : ¼ the favoured line's
    /// amplitude is √3 times the other's, whatever the order the lines are given in.
    #[test]
    fn power_splits_share_one_sinusoids_power() {
        for k in 1..=6 {
            let splits = power_splits(k);
            assert_eq!(
                splits.len(),
                if k < 2 {
                    1
                } else {
                    1 + FAVOURED_SHARES.len() * k
                }
            );
            assert!(splits[0].iter().all(|&p| p == 1.0 / k as f64));
            for shares in &splits {
                assert_eq!(shares.len(), k);
                assert!(shares.iter().all(|&p| p > 0.0), "{shares:?}");
                assert!(
                    (shares.iter().sum::<f64>() - 1.0).abs() < 1e-12,
                    "{shares:?}"
                );
            }
        }
        let estimator = Estimator::new(config((0.1, 20.0)), 1).unwrap();
        let plan = estimator.flight_with_shares(&[20.0, 1.54], &[0.75, 0.25], 4.084);
        assert_eq!(plan.frequencies_rad_s(), &[1.54, 20.0]);
        let a = &plan.excitation.amplitudes;
        assert!((a[1] / a[0] - 3f64.sqrt()).abs() < 1e-9, "{a:?}");
        assert!(a[0] * a[0] + a[1] * a[1] <= 1.0 + 1e-12);
    }

    /// Samples around a peak at 4.21 rad/s (quadrotor-like seed 16, source 4 of BENCHMARKS.md,
    /// issue 13): with its neighbours at 3.08 and 4.61 rad/s the maximum is not resolved (the
    /// lower one reads 0.68 of it) and the line to add lies between them; with samples at 3.85 and
    /// 4.23 rad/s it is.
    #[test]
    fn a_maximum_between_coarse_samples_is_not_resolved() {
        use shareguard_gp::{Hyperparameters, Kernel};
        let estimator = Estimator::new(config((0.1, 20.0)), 1).unwrap();
        let resolution = |points: &[(f64, f64)]| {
            let hyperparameters = Hyperparameters {
                amplitude: 1.91,
                length_scale: 2.7,
                noise_variance: 1e-4,
            };
            let (inputs, outputs): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
            let gp =
                GaussianProcess::new(Kernel::Matern52, hyperparameters, 0.0, &inputs, &outputs)
                    .unwrap();
            let (u_star, mean) = (300..600)
                .map(|i| {
                    let u = f64::from(i) / 100.0;
                    (u, gp.predict(u).0)
                })
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            let mut sorted = inputs.clone();
            sorted.sort_by(f64::total_cmp);
            (u_star, estimator.resolution(&gp, u_star, mean, &sorted))
        };
        let coarse = [
            (1.54, 1.2),
            (3.08, 3.47),
            (4.61, 5.11),
            (5.38, 4.51),
            (9.23, 1.9),
        ];
        let (u_star, (margin, toward)) = resolution(&coarse);
        assert!(margin > 0.0, "{margin}");
        assert!(
            !toward.is_empty() && toward.iter().all(|&w| w > 3.08 && w < u_star),
            "{toward:?} for ω* = {u_star}"
        );
        let mut fine = coarse.to_vec();
        fine.extend([(3.85, 5.085), (4.23, 5.30)]);
        let (_, (margin, toward)) = resolution(&fine);
        assert!(margin <= 0.0 && toward.is_empty(), "{margin} {toward:?}");
    }

    /// A band of 1–10⁴ rad/s on a 32 s window has about 50 000 lines; the acquisition weighs at
    /// most `grid_points` of them, all harmonics of the window.
    #[test]
    fn a_wide_band_plans_on_at_most_the_grid_points() {
        let mut config = config((1.0, 1e4));
        config.duration.sample_period_s = 2e-5;
        let estimator = Estimator::new(config.clone(), 1).unwrap();
        let window = *estimator.windows().last().unwrap();
        assert!(estimator.lines(window).len() > 10 * config.grid_points);
        let chosen = estimator.candidate_lines(window);
        assert!(!chosen.is_empty() && chosen.len() <= config.grid_points);
        for u in chosen {
            let m = config.transform.inverse(u) * window / std::f64::consts::TAU;
            assert!((m - m.round()).abs() < 1e-6, "{m}");
        }
    }

    /// Flights that keep measuring the same line never stop the estimate, however often they
    /// agree: the stop needs `max_frequencies` distinct frequencies per source.
    #[test]
    fn one_line_flown_again_and_again_never_stops() {
        let target = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
        let mut estimator = Estimator::new(config((0.1, 20.0)), 1).unwrap();
        let window = estimator.first_window();
        let line = *estimator.lines(window).last().unwrap();
        for _ in 0..6 {
            let plan = estimator.flight_of(vec![line], window);
            estimator
                .observe_flight(FlightObservation {
                    target: vec![sample(line, target.frequency_response(line))],
                    sources: vec![vec![sample(line, source.frequency_response(line))]],
                    plan,
                })
                .unwrap();
            assert!(!estimator.converged());
        }
    }

    #[test]
    fn a_flight_with_missing_samples_is_refused_unchanged() {
        let mut estimator = Estimator::new(config((0.1, 20.0)), 1).unwrap();
        let plan = estimator.suggest_flight().unwrap();
        let one = sample(
            plan.frequencies_rad_s()[0],
            shareguard_lti::Complex64::new(1.0, 0.0),
        );
        let error = estimator.observe_flight(FlightObservation {
            plan,
            target: vec![one],
            sources: vec![vec![one]],
        });
        assert!(error.is_err());
        assert_eq!(estimator.iterations(), 0);
    }
}
