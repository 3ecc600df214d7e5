//! `bound::module_bound` checked by simulation, as `residual_bound.rs` checks `residual_bound`.
//!
//! A random stable minimum-phase pair (G_t, G_s) with r_t ≥ r_s, E = G_s⁻¹G_t − 1, and an
//! imperfect module M = G_s⁻¹(1 + Δ) with a random stable Δ. On its own robot the module gives
//! z = G_s M y_d = (1 + Δ) y_d and e_s,s = z − y_d = Δ y_d; on the target
//! e_t,s = G_t M y_d − y_d = R(1 + Δ) y_d − y_d, R = G_s⁻¹G_t. Each is simulated as one transfer
//! function on the held y_d ([`shareguard_lti::simulate`], Δt = 1 ms), so the norms are sampled ones
//! at a fine Δt. The output term is the spectral bound of z against U = |E(jω)| (exact) on
//! W = [0, 50] rad/s with S = sup_ω |E(jω)| outside it.
//!
//! Figures: `cargo test -p shareguard --test module_bound -- --nocapture`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shareguard::bound::{module_bound, residual_bound, spectral_term};
use shareguard::soundness::{
    band_spectrum, certify, spectrum_against, AxisEstimate, AxisEvidence, BoundKind, Evidence,
    ModuleEvidence, ModuleOrigin, SignalSpectrum,
};
use shareguard::trajectory::{Onset, SumOfSinusoids};
use shareguard_lti::{simulate, two_norm, ErrorSystem, FrequencyResponse, TransferFunction};

#[path = "common/systems.rs"]
mod systems;
use systems::first_order;

const DT: f64 = 1e-3;
/// The band U = |E| covers, rad/s (the trajectories' frequencies lie below 6 rad/s).
const BAND: (f64, f64) = (0.0, 50.0);
const CASES: usize = 60;
/// Relative slack for the sampled norms at Δt = 1 ms (the bound is on the continuous ones; see
/// `shareguard::spectral`, "The sampled norm").
const SAMPLED_SLACK: f64 = 1e-3;

/// ω_n²(z s + 1)/(s² + 2ζω_n s + ω_n²): stable, minimum phase; z = 0 on a quarter of the draws
/// (relative degree 2).
fn second_order(rng: &mut ChaCha8Rng) -> TransferFunction {
    let wn: f64 = rng.random_range(1.5..15.0);
    let zeta: f64 = rng.random_range(0.3..1.0);
    let zero: f64 = if rng.random_bool(0.25) {
        0.0
    } else {
        rng.random_range(0.01..0.3)
    };
    TransferFunction::new(
        &[zero * wn * wn, wn * wn],
        &[1.0, 2.0 * zeta * wn, wn * wn],
        0.0,
    )
    .unwrap()
}

/// A random pair with r_t ≥ r_s.
fn random_pair(rng: &mut ChaCha8Rng) -> (TransferFunction, TransferFunction) {
    loop {
        let target = if rng.random_bool(0.5) {
            first_order(rng)
        } else {
            second_order(rng)
        };
        let source = if rng.random_bool(0.5) {
            first_order(rng)
        } else {
            second_order(rng)
        };
        if target.relative_degree() >= source.relative_degree() {
            return (target, source);
        }
    }
}

/// A random stable Δ: d/(c s + 1) or d ω²/(s² + 2ζω s + ω²), |d| ≤ 0.3.
fn random_delta(rng: &mut ChaCha8Rng) -> TransferFunction {
    let d: f64 = rng.random_range(-0.3..0.3);
    if rng.random_bool(0.5) {
        TransferFunction::new(&[d], &[rng.random_range(0.01..2.0), 1.0], 0.0).unwrap()
    } else {
        let w: f64 = rng.random_range(0.5..20.0);
        let zeta: f64 = rng.random_range(0.3..1.0);
        TransferFunction::new(&[d * w * w], &[1.0, 2.0 * zeta * w, w * w], 0.0).unwrap()
    }
}

/// 1 + Δ.
fn one_plus(delta: &TransferFunction) -> TransferFunction {
    let minus = TransferFunction::new(
        &delta
            .num()
            .coefficients()
            .iter()
            .map(|c| -c)
            .collect::<Vec<_>>(),
        delta.den().coefficients(),
        0.0,
    )
    .unwrap();
    TransferFunction::gain(1.0).difference(&minus).unwrap()
}

/// 1 to 3 sinusoids between 0.2 and 6 rad/s, 20 s long, started from hover.
fn random_desired(rng: &mut ChaCha8Rng) -> Vec<f64> {
    let terms: Vec<String> = (0..rng.random_range(1..=3))
        .map(|_| {
            format!(
                "{:.4}*sin({:.4}*t + {:.4})",
                rng.random_range(0.05..0.3),
                rng.random_range(0.2..6.0),
                rng.random_range(0.0..std::f64::consts::TAU)
            )
        })
        .collect();
    SumOfSinusoids::parse(&terms.join(" + "), 20.0)
        .unwrap()
        .with_onset(Onset::FROM_HOVER)
        .sample(DT)
        .unwrap()
}

/// sup_{ω ≥ 0} |E(jω)| (up to 10⁷ rad/s and the limit at ∞).
fn supremum(e: &ErrorSystem) -> f64 {
    e.band_supremum(0.0, 1e7)
        .unwrap()
        .value
        .max(e.magnitude(1e9))
}

/// `system` driven by y (held), minus `minus` (y itself for an error).
fn difference_of(system: &TransferFunction, y: &[f64], minus: &[f64]) -> Vec<f64> {
    simulate(system, y, DT)
        .unwrap()
        .iter()
        .zip(minus)
        .map(|(a, b)| a - b)
        .collect()
}

/// One simulated module on one pair: the signals and norms the bounds need.
struct Flight {
    e: ErrorSystem,
    /// S = sup_ω |E(jω)|.
    gain: f64,
    desired: Vec<f64>,
    /// z = (1 + Δ) y_d.
    output: Vec<f64>,
    /// ‖e_t,s‖₂ (sampled).
    target_error: f64,
    /// R(1 + Δ), the module on the target.
    module_on_target: TransferFunction,
}

impl Flight {
    fn new(
        target: &TransferFunction,
        source: &TransferFunction,
        delta: &TransferFunction,
        desired: Vec<f64>,
    ) -> Self {
        let e = ErrorSystem::new(target, source).unwrap();
        let module_on_source = one_plus(delta);
        let module_on_target = e.ratio().series(&module_on_source).normalized();
        let output = simulate(&module_on_source, &desired, DT).unwrap();
        let target_error = two_norm(&difference_of(&module_on_target, &desired, &desired), DT);
        Self {
            gain: supremum(&e),
            e,
            desired,
            output,
            target_error,
            module_on_target,
        }
    }

    /// ‖e_t,s‖₂ of the continuous error: y_d held exactly (each sample repeated 16 times) and
    /// simulated at Δt/16, so that the sampled norm's step bias is 16 times smaller.
    fn continuous_target_error(&self) -> f64 {
        let fine: Vec<f64> = self.desired.iter().flat_map(|&v| [v; 16]).collect();
        let output = simulate(&self.module_on_target, &fine, DT / 16.0).unwrap();
        two_norm(&difference_of_signals(&output, &fine), DT / 16.0)
    }

    /// x's spectrum against U = |E| (x = z or ẑ), the spectral bound of ‖E x‖₂ with S = sup |E|,
    /// and the grid's slack (upper − lower)/‖x‖₂² of x's in-band energy.
    fn analyse(&self, signal: &[f64]) -> Analysis {
        let spectrum = band_spectrum("x", signal, DT, BAND).unwrap();
        let inside = spectrum.in_band();
        let against = spectrum_against("x", &spectrum, |w| self.e.magnitude(w), None).unwrap();
        Analysis {
            spectrum: against,
            output_term: spectral_term(
                against.in_band_bound,
                self.gain,
                against.energy_outside,
                against.norm,
            ),
            grid_slack: ((inside.upper - inside.lower) / spectrum.energy).max(0.0),
        }
    }

    /// ‖x − y_d‖₂.
    fn residual(&self, signal: &[f64]) -> f64 {
        let error: Vec<f64> = signal
            .iter()
            .zip(&self.desired)
            .map(|(a, b)| a - b)
            .collect();
        two_norm(&error, DT)
    }

    /// `certify` on this flight's module evidence with Ê* = S: its module bound.
    fn certified_module_bound(&self, evidence: ModuleEvidence) -> (BoundKind, f64) {
        let desired_norm = two_norm(&self.desired, DT);
        let c = certify(&Evidence {
            axes: vec![AxisEvidence {
                axis: "x".into(),
                desired_norm,
                has_content: true,
                estimate: Some(AxisEstimate {
                    e_hat: self.gain,
                    omega_star_rad_s: 10.0,
                    converged: true,
                    read_low_rad_s: Vec::new(),
                    transient_gross_rad_s: Vec::new(),
                }),
                band: BAND,
                module: Some(evidence),
                spectrum: None,
            }],
            baseline_error: None,
        })
        .unwrap();
        (c.kind, c.bounds["module"])
    }
}

/// What the spectrum of z (or ẑ) gives.
struct Analysis {
    spectrum: SignalSpectrum,
    /// The spectral bound of ‖E x‖₂.
    output_term: f64,
    grid_slack: f64,
}

/// A case of the random loop: pair, Δ and y_d.
fn random_flight(rng: &mut ChaCha8Rng) -> (Flight, TransferFunction) {
    let (target, source) = random_pair(rng);
    let delta = random_delta(rng);
    let desired = random_desired(rng);
    (Flight::new(&target, &source, &delta, desired), source)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// δ = 0 (z measured): ‖e_t,s‖₂ ≤ module_bound(‖E z‖ bound, ‖e_s,s‖₂, 0, S), and the module bound is
/// never above `residual_bound` with E* = S beyond the grid's slack.
#[test]
fn the_module_bound_covers_a_measured_module() {
    let mut rng = ChaCha8Rng::seed_from_u64(1401);
    let (mut tightness, mut against_residual) = (vec![], vec![]);
    let mut worst: f64 = 0.0;
    for case in 0..CASES {
        let (flight, _) = random_flight(&mut rng);
        let residual = flight.residual(&flight.output);
        let analysis = flight.analyse(&flight.output);
        let bound = module_bound(analysis.output_term, residual, 0.0, flight.gain);
        let actual = flight.target_error;
        assert!(
            actual <= bound * (1.0 + SAMPLED_SLACK),
            "case {case}: ‖e_t,s‖₂ {actual} above the module bound {bound}"
        );
        let desired_norm = two_norm(&flight.desired, DT);
        let paper_with_residual = residual_bound(&[flight.gain], &[desired_norm], &[residual]);
        let slack = analysis.grid_slack;
        assert!(
            bound <= paper_with_residual * (1.0 + slack).sqrt() * (1.0 + 1e-12),
            "case {case}: module {bound} above residual {paper_with_residual} (slack {slack})"
        );
        let (kind, certified) = flight.certified_module_bound(ModuleEvidence {
            origin: ModuleOrigin::Measured,
            residual,
            model_error: 0.0,
            output: Some(analysis.spectrum),
        });
        assert_eq!(certified, bound, "case {case}");
        assert!(matches!(kind, BoundKind::Module | BoundKind::Residual));
        worst = worst.max(actual / bound);
        tightness.push(actual / bound);
        against_residual.push(bound / paper_with_residual);
    }
    println!(
        "module bound, δ = 0, {CASES} cases: median ‖e_t,s‖₂/bound {:.3} (largest {worst:.4}); \
         median module/residual bound {:.3}",
        median(&mut tightness),
        median(&mut against_residual)
    );
}

/// A model of G_s with its denominator's lower coefficients off by up to ±10 %: Ĝ_s G_s⁻¹ =
/// D_s/D̂_s (the numerators cancel), stable (the coefficients stay positive).
fn model_ratio(source: &TransferFunction, rng: &mut ChaCha8Rng) -> TransferFunction {
    let den = source.den().coefficients();
    let perturbed: Vec<f64> = den
        .iter()
        .enumerate()
        .map(|(i, c)| {
            if i == 0 {
                *c
            } else {
                c * (1.0 + rng.random_range(-0.1..0.1))
            }
        })
        .collect();
    TransferFunction::new(den, &perturbed, 0.0).unwrap()
}

/// δ > 0 (z predicted): ẑ = Ĝ_s M y_d from a model Ĝ_s ≠ G_s, δ = ‖z − ẑ‖₂; then
/// ‖e_t,s‖₂ ≤ module_bound(‖E ẑ‖ bound, ‖ẑ − y_d‖₂, δ, S).
#[test]
fn the_module_bound_covers_a_predicted_module() {
    let mut rng = ChaCha8Rng::seed_from_u64(1402);
    let (mut tightness, mut model_errors) = (vec![], vec![]);
    let mut worst: f64 = 0.0;
    for case in 0..CASES {
        let (target, source) = random_pair(&mut rng);
        let delta = random_delta(&mut rng);
        let flight = Flight::new(&target, &source, &delta, random_desired(&mut rng));
        let predicted_system = model_ratio(&source, &mut rng).series(&one_plus(&delta));
        let predicted = simulate(&predicted_system, &flight.desired, DT).unwrap();
        let model_error = two_norm(&difference_of_signals(&flight.output, &predicted), DT);
        let residual = flight.residual(&predicted);
        let analysis = flight.analyse(&predicted);
        let bound = module_bound(analysis.output_term, residual, model_error, flight.gain);
        let actual = flight.target_error;
        assert!(
            actual <= bound * (1.0 + SAMPLED_SLACK),
            "case {case}: ‖e_t,s‖₂ {actual} above the predicted module bound {bound} (δ {model_error})"
        );
        let (kind, certified) = flight.certified_module_bound(ModuleEvidence {
            origin: ModuleOrigin::Predicted,
            residual,
            model_error,
            output: Some(analysis.spectrum),
        });
        assert_eq!(certified, bound, "case {case}");
        assert!(matches!(kind, BoundKind::Module | BoundKind::Residual));
        worst = worst.max(actual / bound);
        tightness.push(actual / bound);
        model_errors.push(model_error / flight.residual(&flight.output).max(1e-300));
    }
    println!(
        "module bound, δ > 0 (model denominators ±10 %), {CASES} cases: median ‖e_t,s‖₂/bound {:.3} \
         (largest {worst:.4}); median δ/‖e_s,s‖₂ {:.3}",
        median(&mut tightness),
        median(&mut model_errors)
    );
}

fn difference_of_signals(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

/// Sharp when E z and e_s,s are aligned: G_t = 1/(s + 1), G_s = 1/(5s + 1), so E = 4s/(s + 1),
/// E(j20) = (1600 + 80j)/401 (phase 2.9°), and Δ = 0.2 (real and positive everywhere); on a long
/// 20 rad/s sinusoid e_t,s ≈ (E(1 + Δ) + Δ) y_d and the triangle inequality is nearly attained.
#[test]
fn the_module_bound_is_attained_when_e_and_delta_align() {
    let target = TransferFunction::new(&[1.0], &[1.0, 1.0], 0.0).unwrap();
    let source = TransferFunction::new(&[1.0], &[5.0, 1.0], 0.0).unwrap();
    let delta = TransferFunction::gain(0.2);
    let desired = SumOfSinusoids::parse("0.2*sin(20*t)", 60.0)
        .unwrap()
        .with_onset(Onset::FROM_HOVER)
        .sample(DT)
        .unwrap();
    let flight = Flight::new(&target, &source, &delta, desired);
    let residual = flight.residual(&flight.output);
    let analysis = flight.analyse(&flight.output);
    let bound = module_bound(analysis.output_term, residual, 0.0, flight.gain);
    let actual = flight.continuous_target_error();
    println!(
        "aligned module at 20 rad/s: continuous ‖e_t,s‖₂/bound {:.5} (sampled {:.5}; S {:.3}, |E(j20)| {:.4})",
        actual / bound,
        flight.target_error / bound,
        flight.gain,
        flight.e.magnitude(20.0)
    );
    assert!(
        actual <= bound * (1.0 + SAMPLED_SLACK),
        "{actual} > {bound}"
    );
    assert!(actual >= 0.95 * bound, "{actual} ≪ {bound}");
}
