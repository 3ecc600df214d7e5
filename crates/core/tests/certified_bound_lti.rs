//! Acceptance: `certify` on LTI robots with trajectories. Over random stable minimum-phase pairs
//! (G_t, G_s), Algorithm 1 is run on simulated robots with measurement noise (the robots' models
//! never reach the estimator), and for random multisines inside W started from hover (Theorem 1's
//! zero initial conditions) the certified bound of `soundness::certify` for the exact inverse,
//! min(Ê*‖y_d‖₂, (B² + S²f‖y_d‖₂²)^½) with B from y_d's spectrum against U = μ + 3σ and
//! S = max(Ê*, max U), is compared with the simulated exact-inverse error e = E y_h.
//!
//! Norms: ‖e‖₂ is the continuous one, ‖e_[0,T]‖₂ of e = E y_h (y_h the zero-order hold of the
//! samples), simulated at Δt/16 on the held input as in `spectral_bound.rs`; the sampled
//! √(Σ e_k² Δt) at Δt is reported beside it.
//!
//! Figures: `cargo test -p shareguard --test certified_bound_lti -- --nocapture`.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shareguard::certify::run_algorithm1;
use shareguard::estimator::{Estimator, EstimatorConfig};
use shareguard::robot::{LtiRobot, Robot};
use shareguard::soundness::{
    certify, signal_spectrum, AxisEstimate, AxisEvidence, BoundKind, Evidence, Verdict,
    MAX_ENERGY_OUTSIDE_BAND,
};
use shareguard::trajectory::{Onset, SumOfSinusoids};
use shareguard_lti::{simulate, two_norm, ErrorSystem, FrequencyResponse, TransferFunction};

#[path = "common/systems.rs"]
mod systems;
use systems::{first_order, second_order};

/// Sample period of the trajectories and of Algorithm 1's experiments, s.
const DT: f64 = 0.01;
/// Standard deviation of every robot's measurement noise (`examples/certify.toml`'s), m.
const NOISE_STD: f64 = 0.01;
const PAIRS: usize = 200;
const TRAJECTORIES_PER_PAIR: usize = 5;
/// No simulated error may exceed its certified bound by more than this factor.
const LARGEST_EXCESS: f64 = 1.1;

/// A random pair with r_t ≥ r_s (a first-order target gets a first-order source).
fn random_pair(rng: &mut ChaCha8Rng) -> (TransferFunction, TransferFunction) {
    let target_order = rng.random_range(1..=2);
    let target = if target_order == 1 {
        first_order(rng)
    } else {
        second_order(rng)
    };
    let source = if target_order == 1 || rng.random_bool(0.5) {
        first_order(rng)
    } else {
        second_order(rng)
    };
    (target, source)
}

/// Algorithm 1 on W with noisy LTI robots, to its end (converged or at its iteration limit).
fn run_estimator(
    target: &TransferFunction,
    source: &TransferFunction,
    band: (f64, f64),
    seed: u64,
) -> Estimator {
    let config = EstimatorConfig {
        band,
        seed,
        ..EstimatorConfig::default()
    };
    let mut target_robot = LtiRobot::new("t", target.clone(), NOISE_STD, 2 * seed).unwrap();
    let mut source_robot = LtiRobot::new("s", source.clone(), NOISE_STD, 2 * seed + 1).unwrap();
    let mut sources: Vec<&mut dyn Robot> = vec![&mut source_robot];
    let mut estimator = Estimator::new(config, 1).unwrap();
    run_algorithm1(&mut estimator, &mut target_robot, &mut sources, &mut |_| {}).unwrap();
    estimator
}

/// A random sum of 1 to 4 sinusoids with frequencies in the middle 70 % of W, 20 to 60 s long,
/// started from hover.
fn random_trajectory(rng: &mut ChaCha8Rng, band: (f64, f64)) -> SumOfSinusoids {
    let (low, high) = band;
    let edge = 0.15 * (high - low);
    let terms: Vec<String> = (0..rng.random_range(1..=4))
        .map(|_| {
            format!(
                "{:.4}*sin({:.4}*t + {:.4})",
                rng.random_range(0.02..0.3),
                rng.random_range(low + edge..high - edge),
                rng.random_range(0.0..std::f64::consts::TAU)
            )
        })
        .collect();
    SumOfSinusoids::parse(&terms.join(" + "), rng.random_range(20.0..60.0))
        .unwrap()
        .with_onset(Onset::FROM_HOVER)
}

/// The exact-inverse error e = E y three ways: (‖E y_d‖₂ of the smooth trajectory, simulated at
/// Δt/16 from its own samples; ‖E y_h‖₂ of the reference as the robots fly it, held every Δt
/// (each sample repeated 16 times, simulated at Δt/16); √(Σ e_k² Δt) sampled at Δt).
fn error_norms(e: &ErrorSystem, trajectory: &SumOfSinusoids, y: &[f64]) -> (f64, f64, f64) {
    let fine_dt = DT / 16.0;
    let smooth_samples = trajectory.sample(fine_dt).unwrap();
    let smooth = two_norm(
        &e.simulate_error(&smooth_samples, fine_dt).unwrap(),
        fine_dt,
    );
    let fine: Vec<f64> = y.iter().flat_map(|&v| [v; 16]).collect();
    let held = two_norm(&e.simulate_error(&fine, fine_dt).unwrap(), fine_dt);
    let sampled = two_norm(&e.simulate_error(y, DT).unwrap(), DT);
    (smooth, held, sampled)
}

/// ‖e_t,b‖₂ = ‖G_t y_d − y_d‖₂ (sampled), the target's error without a module.
fn baseline_error(target: &TransferFunction, y: &[f64]) -> f64 {
    let flown = simulate(target, y, DT).unwrap();
    let error: Vec<f64> = flown.iter().zip(y).map(|(a, d)| a - d).collect();
    two_norm(&error, DT)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Counts of one class of cases: how many, and on how many the bound held.
#[derive(Default, Clone, Copy)]
struct Count {
    cases: usize,
    held: usize,
}

impl Count {
    fn add(&mut self, held: bool) {
        self.cases += 1;
        self.held += usize::from(held);
    }

    fn at_least(&self, percent: usize) -> bool {
        self.held * 100 >= self.cases * percent
    }
}

impl std::fmt::Display for Count {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.held, self.cases)
    }
}

/// What the cases gave.
#[derive(Default)]
struct Tally {
    /// Every certified case (converged, y_d inside W): ‖E y_d‖₂ of the smooth trajectory.
    all: Count,
    /// The same for the reference held every Δt as the LTI robots fly it (its staircase meets
    /// |E| far beyond W).
    held: Count,
    worst_held_excess: f64,
    /// The same, sampled norm √(Σ e_k² Δt) at Δt.
    sampled: Count,
    /// Cases whose in-band premise holds: U ≥ |E| on W (on a grid).
    envelope_covered: Count,
    /// The same cases against the bound with the true out-of-band gain,
    /// S' = max(S, sup_{ω∉W} |E|): the spectral bound's theorem, which must hold on all.
    true_gain: Count,
    /// Cases whose S is below sup_{ω∉W} |E| (the out-of-band premise taken on trust fails).
    gain_outside_exceeded: usize,
    outside_band: usize,
    not_converged: usize,
    /// Cases whose estimate has a sample a transient made read low (rule 7: Ê* and U count it
    /// without the transient).
    read_low: usize,
    /// Cases refused for a transient too large to correct (rule 7).
    transient_gross: usize,
    spectral_kind: usize,
    tightness: Vec<f64>,
    sampled_tightness: Vec<f64>,
    paper_tightness: Vec<f64>,
    worst_excess: f64,
    worst_sampled_excess: f64,
}

/// Points of W on which U ≥ |E| is checked.
const ENVELOPE_CHECK_POINTS: usize = 400;

/// The two premises the certified bound takes on trust, checked with the true E (which `certify`
/// never sees): the smallest U(ω)/|E(jω)| on a grid of W, and sup_{ω∉W} |E(jω)| (up to 10⁷ rad/s
/// and the limit at ∞).
#[derive(Clone, Copy)]
struct Premises {
    envelope_ratio: f64,
    gain_outside: f64,
}

impl Premises {
    fn of(e: &ErrorSystem, estimator: &Estimator) -> Self {
        let (low, high) = estimator.config().band;
        let envelope_ratio = (0..=ENVELOPE_CHECK_POINTS)
            .map(|i| low + (high - low) * i as f64 / ENVELOPE_CHECK_POINTS as f64)
            .map(|w| estimator.upper_band(0, w).unwrap() / e.magnitude(w))
            .fold(f64::INFINITY, f64::min);
        let gain_outside = e
            .band_supremum(high, 1e7)
            .unwrap()
            .value
            .max(e.band_supremum(0.0, low).unwrap().value)
            .max(e.magnitude(1e9));
        Self {
            envelope_ratio,
            gain_outside,
        }
    }
}

/// One trajectory on one estimated pair: the certificate from its evidence, checked against the
/// bound recomputed by hand and against the simulated error.
fn one_case(
    tally: &mut Tally,
    estimator: &Estimator,
    e: &ErrorSystem,
    target: &TransferFunction,
    trajectory: &SumOfSinusoids,
    premises: Premises,
    label: &str,
) {
    let band = estimator.config().band;
    let mut estimate = estimator.estimates()[0].unwrap();
    estimate.e_hat = estimator.certified_e_hat(0).unwrap();
    let y = trajectory.sample(DT).unwrap();
    let upper = |w: f64| estimator.upper_band(0, w.abs()).unwrap();
    let spectrum = signal_spectrum(
        "x",
        &y,
        DT,
        band,
        upper,
        Some(&estimator.measured_support(0, None)),
    )
    .unwrap();
    let evidence = Evidence {
        axes: vec![AxisEvidence {
            axis: "x".into(),
            desired_norm: two_norm(&y, DT),
            has_content: true,
            estimate: Some(AxisEstimate {
                e_hat: estimate.e_hat,
                omega_star_rad_s: estimate.omega_star_rad_s,
                converged: estimator.converged(),
                read_low_rad_s: estimator.read_low(0),
                transient_gross_rad_s: estimator.transient_gross(0),
            }),
            band,
            module: None,
            spectrum: Some(spectrum),
        }],
        baseline_error: Some(baseline_error(target, &y)),
    };
    let certificate = certify(&evidence).unwrap();
    let paper = estimate.e_hat * spectrum.norm;
    let spectral = shareguard::bound::spectral_term(
        spectrum.in_band_bound,
        estimate.e_hat.max(spectrum.upper_supremum),
        spectrum.energy_outside,
        spectrum.norm,
    );
    assert_eq!(certificate.paper_bound, paper, "{label}");
    assert_eq!(certificate.bound, paper.min(spectral), "{label}");
    let kind = if spectral < paper {
        BoundKind::Spectral
    } else {
        BoundKind::Paper
    };
    assert_eq!(certificate.kind, kind, "{label}");
    tally.read_low += usize::from(!estimator.read_low(0).is_empty());
    let gross = !estimator.transient_gross(0).is_empty();
    if spectrum.energy_outside > MAX_ENERGY_OUTSIDE_BAND || !estimator.converged() || gross {
        assert_eq!(certificate.verdict, Verdict::NotCertified, "{label}");
        if spectrum.energy_outside > MAX_ENERGY_OUTSIDE_BAND {
            tally.outside_band += 1;
        } else if !estimator.converged() {
            tally.not_converged += 1;
        } else {
            tally.transient_gross += 1;
        }
        return;
    }
    assert_ne!(certificate.verdict, Verdict::NotCertified, "{label}");
    tally.spectral_kind += usize::from(kind == BoundKind::Spectral);
    let (actual, held, sampled) = error_norms(e, trajectory, &y);
    let bound = certificate.bound;
    tally.held.add(held <= bound);
    tally.worst_held_excess = tally.worst_held_excess.max(held / bound);
    let gain = estimate.e_hat.max(spectrum.upper_supremum);
    tally.all.add(actual <= bound);
    tally.sampled.add(sampled <= bound);
    tally.gain_outside_exceeded += usize::from(premises.gain_outside > gain);
    if premises.envelope_ratio >= 1.0 {
        tally.envelope_covered.add(actual <= bound);
        let true_gain = shareguard::bound::spectral_term(
            spectrum.in_band_bound,
            gain.max(premises.gain_outside),
            spectrum.energy_outside,
            spectrum.norm,
        );
        tally.true_gain.add(actual <= true_gain);
    }
    if actual > bound {
        eprintln!(
            "{label}: ‖e‖₂ {actual:.4e} above the certified bound {bound:.4e} ({kind:?}; \
             min U/|E| on W {:.3}, S {gain:.3} vs sup_(ω∉W) |E| {:.3}; {})",
            premises.envelope_ratio, premises.gain_outside, trajectory.expression
        );
    }
    tally.worst_excess = tally.worst_excess.max(actual / bound);
    tally.worst_sampled_excess = tally.worst_sampled_excess.max(sampled / bound);
    tally.tightness.push(actual / bound);
    tally.sampled_tightness.push(sampled / bound);
    tally.paper_tightness.push(actual / paper);
}

/// The acceptance test of the certified bound for the exact inverse (seed 1301): it is above
/// ‖E y_d‖₂ on 977 of 977 certified cases, and above the error of the reference held every Δt as
/// the LTI robots fly it on 975 of 977 (the staircase meets |E| up to 38 far beyond W); on 10 of
/// them (two pairs) a sample read low by a transient counts without it (rule 7). Its two
/// premises, taken on trust by `certify`, are checked with the true E: where U ≥ |E| on W, the
/// bound with the true out-of-band gain holds on every case (the theorem). Before U took the
/// sample envelope (`Estimator::upper_band`), μ + 3σ alone fell below |E| between distant samples
/// and the bound held on 965 of 977.
#[test]
fn the_certified_bound_covers_the_exact_inverse_error_on_lti_robots() {
    let start = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(1301);
    let mut tally = Tally::default();
    let mut unconverged_pairs = 0;
    for pair in 0..PAIRS {
        let (target, source) = random_pair(&mut rng);
        let e = ErrorSystem::new(&target, &source).unwrap();
        assert!(e.theorem1().applies);
        let band = (rng.random_range(0.3..0.6), rng.random_range(2.0..5.0));
        let estimator = run_estimator(&target, &source, band, 1000 + pair as u64);
        unconverged_pairs += usize::from(!estimator.converged());
        let premises = Premises::of(&e, &estimator);
        for k in 0..TRAJECTORIES_PER_PAIR {
            let trajectory = random_trajectory(&mut rng, band);
            let label = format!("pair {pair}, trajectory {k}");
            one_case(
                &mut tally,
                &estimator,
                &e,
                &target,
                &trajectory,
                premises,
                &label,
            );
        }
    }
    report(&mut tally, unconverged_pairs, start);
    let cases = PAIRS * TRAJECTORIES_PER_PAIR;
    assert!(
        tally.all.cases * 10 >= cases * 8,
        "only {} counted",
        tally.all
    );
    assert_eq!(
        tally.true_gain.held, tally.true_gain.cases,
        "U ≥ |E| on W, yet the bound with the true out-of-band gain failed"
    );
    assert!(tally.all.at_least(99), "held on {} only", tally.all);
    assert!(
        tally.held.at_least(99),
        "held every Δt: {} only",
        tally.held
    );
    let worst = tally.worst_excess;
    assert!(worst <= LARGEST_EXCESS, "‖e‖₂/bound up to {worst}");
}

/// Prints the figures (visible with --nocapture) and checks the certified bound is tighter than
/// the paper's in the median.
fn report(tally: &mut Tally, unconverged_pairs: usize, start: Instant) {
    let t_median = median(&mut tally.tightness);
    let s_median = median(&mut tally.sampled_tightness);
    let p_median = median(&mut tally.paper_tightness);
    println!(
        "certified bound (exact inverse), {PAIRS} pairs × {TRAJECTORIES_PER_PAIR} trajectories: \
         {unconverged_pairs} pairs not converged ({} trajectories skipped), {} trajectories with more than {} % of \
         ‖y_d‖₂² outside W skipped, {} with a sample read low by a transient, {} refused for one too large to correct"
        ,
        tally.not_converged,
        tally.outside_band,
        100.0 * MAX_ENERGY_OUTSIDE_BAND,
        tally.read_low,
        tally.transient_gross,
    );
    println!(
        "‖E y_d‖₂ ≤ bound on {} (where U ≥ |E| on W: {}, and with S' = max(S, sup_(ω∉W)|E|) \
         there: {}; S < sup_(ω∉W)|E| on {}); held every Δt: {} (largest ‖e‖₂/bound {:.4}); sampled √(Σe_k²Δt) at Δt = {DT} s ≤ bound on {}; kind spectral on {}/{}",
        tally.all,
        tally.envelope_covered,
        tally.true_gain,
        tally.gain_outside_exceeded,
        tally.held,
        tally.worst_held_excess,
        tally.sampled,
        tally.spectral_kind,
        tally.all.cases
    );
    println!(
        "median ‖e‖₂/bound {t_median:.3} (sampled {s_median:.3}); median ‖e‖₂/(Ê*‖y_d‖₂) {p_median:.3}; \
         largest ‖e‖₂/bound {:.4} (sampled {:.4}); {:.1} s",
        tally.worst_excess,
        tally.worst_sampled_excess,
        start.elapsed().as_secs_f64()
    );
    assert!(
        t_median >= p_median,
        "the certified bound is looser than Ê*‖y_d‖₂"
    );
}
