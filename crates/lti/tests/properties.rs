//! Property tests of the analysis primitives, on random systems built from random poles and zeros.
//!
//! Poles are drawn with real parts in [−20, −0.05] (lightly damped pairs down to ζ = 0.02 included),
//! zeros anywhere in a few decades (either half-plane unless the property needs minimum phase),
//! gains over six decades with either sign. Every tolerance is stated where it is used, with why.

use proptest::prelude::*;
use shareguard_lti::{
    chordal_distance, linf_norm, log_space, nu_gap, nu_gap::decompose_error, two_norm, Complex64,
    ErrorSystem, FrequencyResponse, NormOptions, Polynomial, TransferFunction,
};

/// `cases` random cases, or `PROPTEST_CASES` when set (for a longer search).
fn config(cases: u32) -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    ProptestConfig {
        cases,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Random systems
// ---------------------------------------------------------------------------------------------

/// One root slot: `pair` asks for a conjugate pair (two slots), `u`, `v` ∈ [0, 1) parametrise it,
/// `flip` picks a sign where the family allows one.
#[derive(Clone, Copy, Debug)]
struct Slot {
    pair: bool,
    u: f64,
    v: f64,
    flip: bool,
}

fn slots(count: usize) -> impl Strategy<Value = Vec<Slot>> {
    prop::collection::vec(
        (any::<bool>(), 0.0..1.0f64, 0.0..1.0f64, any::<bool>())
            .prop_map(|(pair, u, v, flip)| Slot { pair, u, v, flip }),
        count,
    )
}

fn log_uniform(low: f64, high: f64, u: f64) -> f64 {
    low * (high / low).powf(u)
}

/// Where the roots of a slot list go.
#[derive(Clone, Copy, Debug)]
enum Family {
    /// Stable poles: real parts in [−20, −0.05]; pairs with σ = ζ ω_n in that range, ζ ∈ [0.02, 0.95].
    StablePole,
    /// Zeros of either sign: |z| ∈ [0.05, 50], pairs with ζ ∈ [−0.95, 0.95].
    AnyZero,
    /// Stable poles or minimum-phase zeros for simulation: real in [−20, −0.1], pairs with
    /// ω_n ∈ [0.3, 30] and ζ ∈ [0.02, 0.9] (bounded ω_n keeps the simulation step affordable).
    SimulationRoot,
}

impl Family {
    fn real(self, s: &Slot) -> f64 {
        match self {
            Family::StablePole => -log_uniform(0.05, 20.0, s.u),
            Family::AnyZero => {
                let m = log_uniform(0.05, 50.0, s.u);
                if s.flip {
                    m
                } else {
                    -m
                }
            }
            Family::SimulationRoot => -log_uniform(0.1, 20.0, s.u),
        }
    }

    /// The upper member of a conjugate pair.
    fn pair(self, s: &Slot) -> Complex64 {
        let (wn, zeta) = match self {
            Family::StablePole => {
                let sigma = log_uniform(0.05, 20.0, s.u);
                let zeta = log_uniform(0.02, 0.95, s.v);
                (sigma / zeta, zeta)
            }
            Family::AnyZero => (log_uniform(0.05, 50.0, s.u), -0.95 + 1.9 * s.v),
            Family::SimulationRoot => (log_uniform(0.3, 30.0, s.u), log_uniform(0.02, 0.9, s.v)),
        };
        Complex64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt())
    }

    /// Exactly `slots.len()` roots, closed under conjugation.
    fn roots(self, slots: &[Slot]) -> Vec<Complex64> {
        let mut out = Vec::with_capacity(slots.len());
        let mut i = 0;
        while i < slots.len() {
            let s = &slots[i];
            if s.pair && i + 1 < slots.len() {
                let z = self.pair(s);
                out.extend([z, z.conj()]);
                i += 2;
            } else {
                out.push(Complex64::new(self.real(s), 0.0));
                i += 1;
            }
        }
        out
    }
}

/// A system as poles, zeros, gain and delay (kept for the failure report).
#[derive(Clone, Debug)]
struct Spec {
    poles: Vec<Complex64>,
    zeros: Vec<Complex64>,
    gain: f64,
    delay: f64,
}

impl Spec {
    fn tf(&self) -> TransferFunction {
        let num = Polynomial::from_roots(&self.zeros).scale(self.gain);
        let den = Polynomial::from_roots(&self.poles);
        TransferFunction::new(num.coefficients(), den.coefficients(), self.delay)
            .expect("a proper system with finite coefficients")
    }

    /// |p| and |Im p| of every pole and zero: where the response changes.
    fn characteristic_frequencies(&self) -> Vec<f64> {
        self.poles
            .iter()
            .chain(&self.zeros)
            .flat_map(|z| [z.norm(), z.im.abs()])
            .filter(|w| *w > 0.0)
            .collect()
    }

    /// The slowest decay rate min |Re p| of the poles.
    fn slowest_decay(&self) -> f64 {
        self.poles
            .iter()
            .map(|p| p.re.abs())
            .fold(f64::INFINITY, f64::min)
    }
}

fn gain() -> impl Strategy<Value = f64> {
    (any::<bool>(), -3.0..3.0f64).prop_map(|(negative, g)| {
        let k = 10f64.powf(g);
        if negative {
            -k
        } else {
            k
        }
    })
}

fn delay() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 0.0..0.05f64]
}

/// A system with `order` ∈ [1, max_order] poles of `poles` and relative degree ∈ [0, max_relative].
fn system(
    max_order: usize,
    max_relative: usize,
    poles: Family,
    zeros: Family,
    delay: BoxedStrategy<f64>,
) -> impl Strategy<Value = Spec> {
    (1..=max_order)
        .prop_flat_map(move |n| (Just(n), 0..=n.min(max_relative)))
        .prop_flat_map(move |(n, r)| (slots(n), slots(n - r), gain(), delay.clone()))
        .prop_map(move |(p, z, gain, delay)| Spec {
            poles: poles.roots(&p),
            zeros: zeros.roots(&z),
            gain,
            delay,
        })
}

fn stable_system(max_order: usize, max_relative: usize) -> impl Strategy<Value = Spec> {
    system(
        max_order,
        max_relative,
        Family::StablePole,
        Family::AnyZero,
        Just(0.0).boxed(),
    )
}

// ---------------------------------------------------------------------------------------------
// Reference supremum: dense grid plus golden-section refinement
// ---------------------------------------------------------------------------------------------

/// Golden-section maximisation of `f` over [a, b] on a logarithmic ω axis.
fn golden_max(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (a.ln(), b.ln());
    let mut x1 = hi - ratio * (hi - lo);
    let mut x2 = lo + ratio * (hi - lo);
    let (mut f1, mut f2) = (f(x1.exp()), f(x2.exp()));
    let mut best = f1.max(f2).max(f(a)).max(f(b));
    for _ in 0..90 {
        if f1 > f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - ratio * (hi - lo);
            f1 = f(x1.exp());
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + ratio * (hi - lo);
            f2 = f(x2.exp());
        }
        best = best.max(f1).max(f2);
    }
    best
}

/// sup_ω f(ω) from `f(0)`, `at_infinity`, a `points`-point log grid on [low, high], and golden-section
/// refinement of the grid's ten largest local maxima (a peak narrower than the grid spacing is
/// sampled off its top; refining several maxima guards against the sampled order of two nearly
/// equal peaks being the wrong one).
fn reference_supremum(
    f: &dyn Fn(f64) -> f64,
    at_infinity: f64,
    low: f64,
    high: f64,
    points: usize,
) -> f64 {
    let grid = log_space(low, high, points);
    let values: Vec<f64> = grid.iter().map(|&w| f(w)).collect();
    let mut maxima: Vec<usize> = (1..grid.len() - 1)
        .filter(|&i| values[i] >= values[i - 1] && values[i] >= values[i + 1])
        .collect();
    maxima.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    maxima.truncate(10);
    let mut best = f(0.0)
        .max(at_infinity)
        .max(values[0])
        .max(values[grid.len() - 1]);
    for i in maxima {
        best = best.max(golden_max(f, grid[i - 1], grid[i + 1]));
    }
    best
}

/// The grid range for a system: its pole/zero magnitudes ÷ 100 and × 100.
fn grid_range(spec: &Spec) -> (f64, f64) {
    let w = spec.characteristic_frequencies();
    let low = w.iter().copied().fold(f64::INFINITY, f64::min) / 100.0;
    let high = w.iter().copied().fold(0.0, f64::max) * 100.0;
    (low, high)
}

// ---------------------------------------------------------------------------------------------
// ‖G‖∞
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(config(256))]

    /// linf_norm is an upper bound of every |G(jω)| and equals the refined dense-grid supremum.
    #[test]
    fn linf_norm_is_the_supremum_of_the_magnitude(
        spec in stable_system(8, 3),
        samples in prop::collection::vec(0.0..1.0f64, 16),
    ) {
        let tf = spec.tf();
        let norm = linf_norm(&tf, NormOptions::default()).expect("stable proper system");
        prop_assert!(norm.stable);
        let magnitude = |w: f64| tf.rational_response(w).norm();
        let (low, high) = grid_range(&spec);

        // The returned value is the largest |G(jω)| the algorithm evaluated (the same Horner
        // evaluation as here), refined by golden section to ~1e-13 in ω; 1e-12 leaves room only
        // for rounding in evaluating G at a nearby frequency, not for a missed peak.
        for u in samples {
            let w = log_uniform(low, high, u);
            prop_assert!(
                norm.value >= magnitude(w) * (1.0 - 1e-12),
                "{tf}: ‖G‖∞ = {} < |G(j{w})| = {}", norm.value, magnitude(w)
            );
        }

        // The Hamiltonian stopping test guarantees the result within (1 + 2·1e-10) of the norm and
        // the reference is refined to rounding level, so 1e-8 relative is a factor-50 margin; a
        // missed or wrongly refined peak would be off by far more (peaks have relative width ≥ 2ζ).
        let at_infinity = tf.high_frequency_gain().unwrap().abs();
        let reference = reference_supremum(&magnitude, at_infinity, low, high, 20_000);
        prop_assert!(
            (norm.value - reference).abs() <= 1e-8 * reference,
            "{tf}: ‖G‖∞ = {} ({:?}) vs grid {reference}", norm.value, norm.peak
        );
    }
}

/// Systems on which linf_norm once stopped below the norm (found by the property above and by
/// `examples/stress.rs`): the Hamiltonian's crossing pair near a peak came out off the imaginary
/// axis and the ±0.1 % refinement around the best point could not reach the peak's top. Reference
/// values: the maximum of |N(jω)/D(jω)| for these f64 coefficients in 40-digit arithmetic (mpmath);
/// 1e-9 relative is the norm's tolerance (2e-10) with margin.
#[test]
fn linf_norm_regressions() {
    let cases: [(&str, &[f64], &[f64], f64); 3] = [
        (
            // |G| exceeds |D| = 1 by 3.9e-6 at 104 rad/s, beyond the initial scan; the result was |D|.
            "bump above |D|",
            &[1.0, -0.095, 0.0025],
            &[1.0, 7.730421813852185, 29.9608818302764],
            1.000003854240473,
        ),
        (
            // Two resonances, 0.58 and 0.64 rad/s; the higher peak (0.6215 rad/s) was missed by 5.6 %.
            "two resonances",
            &[
                -627.1696561457854,
                49274.58024816994,
                -1560617.2524604087,
                18477215.346159,
                -71300924.11051852,
                -53190913.545937404,
                536458926.6835406,
                -434494286.74457467,
                -33444111.886346485,
                1225426.2010451104,
            ],
            &[
                1.0,
                52.07609544206634,
                1387.1892265315098,
                5733.635702872402,
                7222.189208043301,
                5702.677109029947,
                4660.9840517448465,
                1507.5576949896263,
                831.5954005134479,
                70.42025433064147,
                18.509321157168213,
            ],
            23521584.365092723,
        ),
        (
            // A broad peak at 0.196 rad/s next to a fast pair at 3584 rad/s; 9e-5 low.
            "broad peak",
            &[-659.2372593554834, -52722.46258763481, -2060035.425799761],
            &[
                1.0,
                73.54995120740355,
                12847796.767514814,
                3297677.8093204154,
                880426.5298033337,
                91510.59391090243,
            ],
            24.645635623066433,
        ),
    ];
    for (name, num, den, expected) in cases {
        let tf = TransferFunction::new(num, den, 0.0).unwrap();
        let norm = linf_norm(&tf, NormOptions::default()).unwrap();
        assert!(
            (norm.value - expected).abs() <= 1e-9 * expected,
            "{name}: {} vs {expected}",
            norm.value
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Theorem 1: ‖e‖₂ ≤ ‖E‖∞ ‖y_d‖₂ in simulation
// ---------------------------------------------------------------------------------------------

/// A stable, minimum-phase target/source pair with r_t ≥ r_s and delays in [0, 0.05] s.
fn theorem1_pair() -> impl Strategy<Value = (Spec, Spec)> {
    (1..=4usize, 1..=4usize)
        .prop_flat_map(|(n_t, n_s)| (Just(n_t), Just(n_s), 0..=n_t))
        .prop_flat_map(|(n_t, n_s, r_t)| (Just(n_t), Just(n_s), Just(r_t), 0..=r_t.min(n_s)))
        .prop_flat_map(|(n_t, n_s, r_t, r_s)| {
            (
                slots(n_t),
                slots(n_t - r_t),
                slots(n_s),
                slots(n_s - r_s),
                (gain(), delay(), gain(), delay()),
            )
        })
        .prop_map(|(pt, zt, ps, zs, (kt, dt, ks, ds))| {
            let f = Family::SimulationRoot;
            let target = Spec {
                poles: f.roots(&pt),
                zeros: f.roots(&zt),
                gain: kt,
                delay: dt,
            };
            let source = Spec {
                poles: f.roots(&ps),
                zeros: f.roots(&zs),
                gain: ks,
                delay: ds,
            };
            (target, source)
        })
}

/// A finite-energy desired output y_d(t) that starts and ends at rest (value and slope zero).
#[derive(Clone, Debug)]
enum Input {
    /// Σ aᵢ sin(ωᵢ t + φᵢ) · sin²(π t / T) on [0, T]; with `at_peak` the first component is moved
    /// to the frequency of ‖E‖∞ (when it is within the input band), which makes the bound nearly tight.
    WindowedSines {
        length: f64,
        components: Vec<(f64, f64, f64)>,
        at_peak: bool,
    },
    /// a · exp(−(t − t₀)²/(2w²)), or its derivative shape, with t₀ = 7w (exp(−24.5) ≈ 2e-11 at t = 0).
    Pulse {
        amplitude: f64,
        width: f64,
        derivative: bool,
    },
}

/// Highest input frequency (rad/s); with Δt = 5e-4 s, ω Δt ≤ 0.01.
const INPUT_BAND: f64 = 20.0;

impl Input {
    fn duration(&self) -> f64 {
        match self {
            Input::WindowedSines { length, .. } => *length,
            Input::Pulse { width, .. } => 14.0 * width,
        }
    }

    fn value(&self, t: f64, peak: Option<f64>) -> f64 {
        match self {
            Input::WindowedSines {
                length,
                components,
                at_peak,
            } => {
                if t >= *length {
                    return 0.0;
                }
                let window = (std::f64::consts::PI * t / length).sin().powi(2);
                let sum: f64 = components
                    .iter()
                    .enumerate()
                    .map(|(i, &(a, u, phase))| {
                        let w = match (i, at_peak, peak) {
                            (0, true, Some(p)) => p,
                            _ => log_uniform(0.05, INPUT_BAND, u),
                        };
                        a * (w * t + phase).sin()
                    })
                    .sum();
                window * sum
            }
            Input::Pulse {
                amplitude,
                width,
                derivative,
            } => {
                let x = (t - 7.0 * width) / width;
                let shape = if *derivative { -x } else { 1.0 };
                amplitude * shape * (-0.5 * x * x).exp()
            }
        }
    }
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        3 => (
            2.0..10.0f64,
            prop::collection::vec((-1.0..1.0f64, 0.0..1.0f64, 0.0..std::f64::consts::TAU), 1..=4),
            any::<bool>(),
        )
            .prop_map(|(length, components, at_peak)| Input::WindowedSines {
                length,
                components,
                at_peak,
            }),
        1 => (0.1..10.0f64, 0.05..1.0f64, any::<bool>()).prop_map(|(amplitude, width, derivative)| {
            Input::Pulse { amplitude, width, derivative }
        }),
    ]
}

proptest! {
    #![proptest_config(config(128))]

    /// ‖e‖₂ ≤ ‖E‖∞ ‖y_d‖₂ for e = E y_d simulated with the exact delays.
    ///
    /// Comparator: the simulation applies the net delay exactly (shifting the sampled output), so the
    /// bound is the exact-delay supremum sup_ω |R(jω) e^{−jωτ} − 1|, not the L∞ norm of a Padé model
    /// (which differs from it wherever the approximant's phase is wrong, above ~1/τ). It is taken on
    /// [1e-4, 1e4] rad/s, together with ω = 0: |E(jω)|² is even and smooth in ω, so [0, 1e-4] adds
    /// nothing beyond ω = 0 at these pole magnitudes (≥ 0.1), and the input has no energy above
    /// 1e4 rad/s (its band is ≤ 20 rad/s; the narrowest pulse, w = 0.05 s, has spectrum e^{−(ωw)²/2}).
    /// A band supremum can only be below the full one, which makes the check stricter, not looser.
    #[test]
    fn theorem1_bound_holds_in_simulation((target_spec, source_spec) in theorem1_pair(), input in input()) {
        let (target, source) = (target_spec.tf(), source_spec.tf());
        let e = ErrorSystem::new(&target, &source).unwrap();
        let check = e.theorem1();
        prop_assert!(check.applies, "{:?}", check.reasons);
        let band = e.band_supremum(1e-4, 1e4).unwrap();
        let e_norm = band.value.max(e.magnitude(0.0));
        let peak = (band.omega_rad_s <= INPUT_BAND).then_some(band.omega_rad_s);

        // Δt = 5e-4 s: ω Δt ≤ 0.01 over the input band and ≤ 0.015 for the fastest root (30 rad/s).
        // The horizon covers the input and then 8 time constants of the slowest mode of R = G_s⁻¹G_t
        // (poles: the target's poles and the source's zeros), capped at 30 s. A truncated record only
        // lowers ‖e‖₂, so the cap never makes the check unsound.
        let dt = 5e-4;
        let slowest = target_spec.slowest_decay().min(source_spec.slowest_decay_of_zeros());
        let horizon = input.duration() + (8.0 / slowest).min(30.0);
        let samples = (horizon / dt).ceil() as usize;
        let y_d: Vec<f64> = (0..samples).map(|k| input.value(k as f64 * dt, peak)).collect();
        let error = e.simulate_error(&y_d, dt).unwrap();

        let e_2 = two_norm(&error, dt);
        let y_2 = two_norm(&y_d, dt);
        let slope: Vec<f64> = y_d.windows(2).map(|p| (p[1] - p[0]) / dt).collect();
        let y_dot_2 = two_norm(&slope, dt);

        // Discretisation allowance. The simulation holds y_d constant over each step (zero-order
        // hold); to first order that is a half-step delay, e^{−jωΔt/2}, whose effect through
        // R = 1 + E is at most ‖R‖∞ (Δt/2) ‖ẏ_d‖₂ ≤ (1 + ‖E‖∞)(Δt/2)‖ẏ_d‖₂. The remaining terms
        // (linear interpolation of the delay, Riemann sums of smooth signals that start and end at
        // rest) are O(Δt²); the factor 2 covers them. Relative 1e-9 covers the band supremum's
        // refinement (golden section to ~1e-12) and rounding in the sums.
        let allowance = (1.0 + e_norm) * dt * y_dot_2;
        let bound = e_norm * y_2 * (1.0 + 1e-9) + allowance;
        prop_assert!(
            e_2 <= bound,
            "target {target}, source {source}: ‖e‖₂ = {e_2} > ‖E‖∞ ‖y_d‖₂ = {} (+ {allowance})",
            e_norm * y_2
        );
    }
}

impl Spec {
    /// The slowest decay rate of the zeros (poles of the inverse); ∞ without zeros.
    fn slowest_decay_of_zeros(&self) -> f64 {
        self.zeros
            .iter()
            .map(|z| z.re.abs())
            .fold(f64::INFINITY, f64::min)
    }
}

// ---------------------------------------------------------------------------------------------
// ν-gap and the error decomposition
// ---------------------------------------------------------------------------------------------

/// Systems for the ν-gap: stable, or (one in five) with their first pole (pair) mirrored into the
/// right half-plane, so that the winding condition both holds and fails; delays in [0, 0.05] s.
fn nu_system() -> impl Strategy<Value = Spec> {
    (
        system(6, 2, Family::StablePole, Family::AnyZero, delay().boxed()),
        prop::bool::weighted(0.2),
    )
        .prop_map(|(mut spec, unstable)| {
            if unstable {
                let first = spec.poles[0];
                for p in spec.poles.iter_mut() {
                    if p.re == first.re && p.im.abs() == first.im.abs() {
                        p.re = -p.re;
                    }
                }
            }
            spec
        })
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn nu_gap_is_a_symmetric_distance_above_the_chordal_distance(
        a in nu_system(),
        b in nu_system(),
        samples in prop::collection::vec(0.0..1.0f64, 16),
    ) {
        let (g1, g2) = (a.tf(), b.tf());
        let forward = nu_gap(&g1, &g2, 3).unwrap();
        let backward = nu_gap(&g2, &g1, 3).unwrap();
        // ψ(a, b) = ψ(b, a) exactly in floating point and the grid is built from the same sorted
        // frequencies, so only rounding in the refinement may differ: 1e-12 absolute on [0, 1].
        prop_assert!(
            (forward.value - backward.value).abs() <= 1e-12,
            "{g1} vs {g2}: {forward:?} / {backward:?}"
        );
        prop_assert_eq!(forward.winding_condition, backward.winding_condition);
        prop_assert!((0.0..=1.0).contains(&forward.value));
        // δ_ν(G, G): every chordal distance is exactly 0; 1e-12 allows rounding only.
        for g in [&g1, &g2] {
            let same = nu_gap(g, g, 3).unwrap();
            prop_assert!(same.winding_condition && same.value <= 1e-12, "{g}: {same:?}");
        }
        // When the winding condition holds, δ_ν = sup_ω ψ(P₁(jω), P₂(jω)) for the Padé models P
        // that nu_gap analyses (the exact delays would not be bounded by it). The supremum is a
        // refined grid maximum over three decades beyond every root; 1e-9 absolute is far below
        // what a missed peak would cost.
        if forward.winding_condition {
            let (p1, p2) = (g1.with_pade(3).unwrap(), g2.with_pade(3).unwrap());
            let (low, high) = {
                let (l1, h1) = grid_range(&a);
                let (l2, h2) = grid_range(&b);
                (l1.min(l2), h1.max(h2))
            };
            for u in samples {
                let w = log_uniform(low, high, u);
                let psi = chordal_distance(p1.frequency_response(w), p2.frequency_response(w));
                prop_assert!(
                    forward.value >= psi - 1e-9,
                    "{g1} vs {g2}: δ_ν = {} < ψ(j{w}) = {psi}", forward.value
                );
            }
        }
    }

    /// |E(jω)| = ψ(G_t, G_s) · Ψ at every ω, delays included.
    #[test]
    fn error_decomposition_is_exact(
        target in system(6, 3, Family::StablePole, Family::AnyZero, delay().boxed()),
        source in system(6, 3, Family::StablePole, Family::AnyZero, delay().boxed()),
        samples in prop::collection::vec(0.0..1.0f64, 16),
    ) {
        let (gt, gs) = (target.tf(), source.tf());
        for u in samples {
            let w = log_uniform(1e-3, 1e4, u);
            let d = decompose_error(&gt, &gs, w);
            // ψ Ψ = |G_t − G_s| / |G_s| algebraically; both sides round at ~1e-16 of |G_t|/|G_s|, so
            // the relative difference is ~1e-16 / |E|. 1e-9 holds unless |E(jω)| < ~1e-7, which
            // random unrelated systems do not reach.
            prop_assert!(
                (d.chordal_distance * d.asymmetric_factor - d.error_magnitude).abs()
                    <= 1e-9 * d.error_magnitude,
                "{gt} / {gs} at {w}: {d:?}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Polynomials
// ---------------------------------------------------------------------------------------------

/// Well-separated roots: factors (a real root or a conjugate pair) on a magnitude ladder growing by a
/// factor 1.5–4 per factor from [0.01, 1], pairs at 10°–80° from the real axis, either half-plane;
/// degree 1 to 10, magnitudes spanning up to five decades.
fn separated_roots() -> impl Strategy<Value = Vec<Complex64>> {
    (
        -2.0..0.0f64,
        prop::collection::vec(
            (any::<bool>(), 1.5..4.0f64, 10.0..80.0f64, any::<bool>()),
            1..=6,
        ),
    )
        .prop_map(|(start, factors)| {
            let mut roots = Vec::new();
            let mut m = 10f64.powf(start);
            for (pair, step, angle, right) in factors {
                if roots.len() >= 10 {
                    break;
                }
                let sign = if right { 1.0 } else { -1.0 };
                if pair && roots.len() <= 8 {
                    let z = Complex64::from_polar(m, angle.to_radians());
                    roots.extend([
                        Complex64::new(sign * z.re, z.im),
                        Complex64::new(sign * z.re, -z.im),
                    ]);
                } else {
                    roots.push(Complex64::new(sign * m, 0.0));
                }
                m *= step;
            }
            roots
        })
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn roots_are_recovered(roots in separated_roots(), scale in gain()) {
        let p = Polynomial::from_roots(&roots).scale(scale);
        let found = p.roots();
        prop_assert_eq!(found.len(), roots.len());
        let c = p.coefficients();
        let n = p.degree();
        let mut unused: Vec<Complex64> = found.clone();
        for r in &roots {
            // Relative condition number of the root: κ = Σ|c_k||r|^k / (|r| |p'(r)|). A backward
            // stable method (balanced companion eigenvalues, then Newton polishing on p) gives a
            // relative forward error of order ε κ; 100 ε κ leaves a margin for the n-term sums,
            // plus 1e-14 for roots whose κ is ~1.
            let magnitude_sum: f64 =
                c.iter().enumerate().map(|(i, ci)| ci.abs() * r.norm().powi((n - i) as i32)).sum();
            let kappa = magnitude_sum / (r.norm() * p.derivative().evaluate(*r).norm());
            let tolerance = 1e-14 + 100.0 * f64::EPSILON * kappa;
            let (index, error) = unused
                .iter()
                .enumerate()
                .map(|(i, z)| (i, (z - r).norm() / r.norm()))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap();
            prop_assert!(
                error <= tolerance,
                "root {r} of {:?}: nearest {} at relative {error:e} (κ = {kappa:e})",
                c, unused[index]
            );
            unused.remove(index);
        }
    }

    #[test]
    fn imaginary_axis_evaluation_matches_horner(
        roots in separated_roots(),
        scale in gain(),
        samples in prop::collection::vec(-4.0..4.0f64, 16),
    ) {
        let p = Polynomial::from_roots(&roots).scale(scale);
        let n = p.degree();
        for e in samples {
            let w = 10f64.powf(e);
            let horner = p.evaluate(Complex64::new(0.0, w));
            let chains = p.evaluate_imaginary_axis(w);
            // Both are Horner-type recurrences whose error is bounded by ~2n ε Σ|c_k| ω^k (the
            // evaluation's condition scale, not |p(jω)|, which may be far smaller near a root).
            let scale_sum: f64 = p
                .coefficients()
                .iter()
                .enumerate()
                .map(|(i, ci)| ci.abs() * w.powi((n - i) as i32))
                .sum();
            prop_assert!(
                (horner - chains).norm() <= 4.0 * (n as f64 + 1.0) * f64::EPSILON * scale_sum,
                "{:?} at j{w}: {horner} vs {chains}", p.coefficients()
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Hostile input (issue 11): no panic, no infinity or NaN as a value
// ---------------------------------------------------------------------------------------------

/// The winding index by root counting (the method nu_gap used before issue 11), for systems whose
/// roots are well conditioned: RHP poles − RHP zeros of f = 1 + G₂(−s)G₁(s), plus η(P₁) − η(P₂);
/// `None` when a root of f is on the imaginary axis (to 1e-6 relative).
fn winding_index_by_roots(p1: &TransferFunction, p2: &TransferFunction) -> Option<i64> {
    let den = p2.den().mirror().multiply(p1.den());
    let num = den.add(&p2.num().mirror().multiply(p1.num()));
    let roots = num.roots();
    if roots
        .iter()
        .any(|z| z.re.abs() <= 1e-6 * z.norm().max(1e-6))
    {
        return None;
    }
    let right = |r: &[Complex64]| r.iter().filter(|z| z.re > 0.0).count() as i64;
    Some(right(&den.roots()) - right(&roots) + right(&p1.poles()) - right(&p2.poles()))
}

proptest! {
    #![proptest_config(config(64))]

    /// The winding condition decided from the phase of f(jω) agrees with root counting wherever
    /// root counting is reliable (random systems of order ≤ 6 with separated roots).
    #[test]
    fn winding_by_phase_agrees_with_root_counting(a in nu_system(), b in nu_system()) {
        let (g1, g2) = (a.tf(), b.tf());
        let gap = nu_gap(&g1, &g2, 3).unwrap();
        let (p1, p2) = (g1.with_pade(3).unwrap(), g2.with_pade(3).unwrap());
        if let Some(index) = winding_index_by_roots(&p1, &p2) {
            prop_assert_eq!(gap.winding_condition, index == 0, "{} vs {}: {:?}, roots say {}", g1, g2, gap, index);
        }
    }

    /// G against k·G: f = 1 + k|G(jω)|² > 0 never winds, so the condition holds for every order
    /// up to the degree cap, however clustered the poles; δ_ν = sup ψ(G, kG) ≤ |1 − k|/(1 + k)·…
    #[test]
    fn scaled_copies_of_high_order_systems_satisfy_the_winding_condition(
        order in 1usize..=40,
        pole in 0.1..10.0f64,
        k in 0.5..2.0f64,
    ) {
        let den = Polynomial::from_roots(&vec![Complex64::new(-pole, 0.0); order]);
        let g = TransferFunction::new(&[den.constant_term()], den.coefficients(), 0.0).unwrap();
        let scaled = TransferFunction::new(&[k * den.constant_term()], den.coefficients(), 0.0).unwrap();
        let same = nu_gap(&g, &g, 3).unwrap();
        prop_assert!(same.winding_condition && same.value == 0.0, "{:?}", same);
        let gap = nu_gap(&g, &scaled, 3).unwrap();
        prop_assert!(gap.winding_condition, "order {}: {:?}", order, gap);
        // |G| runs over (0, 1]: sup_x |1 − k| x / √((1 + x²)(1 + k²x²)) on (0, 1].
        let expected = (1..=100_000)
            .map(|i| {
                let x = i as f64 / 100_000.0;
                (1.0 - k).abs() * x / ((1.0 + x * x) * (1.0 + k * k * x * x)).sqrt()
            })
            .fold(0.0, f64::max);
        prop_assert!((gap.value - expected).abs() <= 1e-6, "order {}: {} vs {}", order, gap.value, expected);
    }

    /// For any valid band (1e-6 ≤ low < high ≤ 1e9 rad/s) and any system whose coefficients span
    /// up to 1e±150, the band supremum never panics: a finite value, or a typed error.
    #[test]
    fn band_supremum_is_finite_or_a_typed_error(
        num in prop::collection::vec(prop_oneof![Just(0.0), -150.0..150.0f64], 1..6),
        den in prop::collection::vec(-150.0..150.0f64, 1..8),
        signs in prop::collection::vec(any::<bool>(), 8),
        delay in prop_oneof![Just(0.0), 1e-3..10.0f64],
        low in -6.0..9.0f64,
        width in 1e-6..15.0f64,
    ) {
        let coefficient = |e: f64, i: usize| {
            let c = if e == 0.0 { 0.0 } else { 10f64.powf(e) };
            if signs[i % signs.len()] { -c } else { c }
        };
        let num: Vec<f64> = num.iter().enumerate().map(|(i, &e)| coefficient(e, i)).collect();
        let den: Vec<f64> = den.iter().enumerate().map(|(i, &e)| coefficient(e, i + 3)).collect();
        let (low, high) = (10f64.powf(low), 10f64.powf((low + width).min(9.0)));
        prop_assume!(low < high);
        if let Ok(g) = TransferFunction::new(&num, &den, delay) {
            match shareguard_lti::band_supremum(&g, low, high, 4000, &[]) {
                Ok(b) => prop_assert!(b.value.is_finite() && b.value >= 0.0, "{:?}", b),
                Err(e) => prop_assert!(!e.to_string().is_empty()),
            }
            if let Ok(source) = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0) {
                if let Ok(e) = ErrorSystem::new(&g, &source) {
                    if let Ok(b) = e.band_supremum(low, high) {
                        prop_assert!(b.value.is_finite(), "{:?}", b);
                    }
                    if let Ok(n) = e.linf_norm(3, NormOptions::default()) {
                        prop_assert!(n.value.is_finite(), "{:?}", n);
                    }
                }
            }
        }
    }
}

/// (s+1)^m against itself: δ_ν = 0 with the winding condition, for every order up to the cap
/// (issue 11, item 19: root counting found a spurious right-half-plane root and said 1).
#[test]
fn identical_high_order_systems_are_at_nu_gap_zero() {
    for m in [10, 20, 30, 40] {
        let den = Polynomial::from_roots(&vec![Complex64::new(-1.0, 0.0); m]);
        let g = TransferFunction::new(&[1.0], den.coefficients(), 0.05).unwrap();
        let h = TransferFunction::new(&[1.0], den.coefficients(), 0.05).unwrap();
        let gap = nu_gap(&g, &h, 3).unwrap();
        assert!(
            gap.winding_condition && gap.value == 0.0,
            "m = {m}: {gap:?}"
        );
        // Their poles are computed to about ε^(1/m) only, and say so.
        assert!(g.pole_accuracy() > 1e-3, "m = {m}: {}", g.pole_accuracy());
    }
    let simple = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.0).unwrap();
    assert!(simple.pole_accuracy() < 1e-12, "{}", simple.pole_accuracy());
}
