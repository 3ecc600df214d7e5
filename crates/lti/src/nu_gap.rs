//! Vinnicombe's ν-gap metric for SISO systems, the chordal distance, and the decomposition of
//! |E_{t,s}(jω)| into a symmetric and an asymmetric factor (Sec. IV-C of the paper).

use num_complex::Complex64;
use serde::Serialize;

use crate::band_sup::{self, BandSupremum};
use crate::{FrequencyResponse, LtiError, Polynomial, TransferFunction};

/// Chordal distance between the projections of a and b on the Riemann sphere,
/// ψ(a, b) = |a − b| / √((1 + |a|²)(1 + |b|²)), in [0, 1].
pub fn chordal_distance(a: Complex64, b: Complex64) -> f64 {
    ((a - b).norm() / ((1.0 + a.norm_sqr()).sqrt() * (1.0 + b.norm_sqr()).sqrt())).min(1.0)
}

/// The ν-gap δ_ν(G₁, G₂) and how it was decided.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NuGap {
    /// δ_ν ∈ [0, 1].
    pub value: f64,
    /// Frequency of the chordal-distance supremum (rad/s); `None` when δ_ν = 1 by the winding
    /// condition, or when the supremum is approached as ω → ∞.
    pub omega_rad_s: Option<f64>,
    /// Whether 1 + G₂(−jω)G₁(jω) ≠ 0 for all ω and wno(1 + G₂~G₁) + η(G₁) − η(G₂) = 0.
    pub winding_condition: bool,
    /// wno(1 + G₂~G₁) + η(G₁) − η(G₂) (counter-clockwise winding number plus the pole counts).
    pub winding_index: i64,
    /// Padé order used for the delays (none when both are delay-free).
    pub pade_order: Option<usize>,
}

/// δ_ν(G₁, G₂) of the rational models (delays replaced by Padé approximants of `pade_order`):
/// sup_ω ψ(G₁(jω), G₂(jω)) when the winding-number condition holds, 1 otherwise.
/// Poles on the imaginary axis are refused.
///
/// The winding number of f = 1 + G₂(−s)G₁(s) is counted from the phase of f(jω) itself (the
/// argument principle along the axis), not from the roots of its numerator: that polynomial has
/// twice the order of the systems, and for repeated poles its roots are ill-conditioned (for
/// (s+1)³⁰ against itself, root counting found a spurious right-half-plane root and δ_ν = 1).
/// Identical rational models have δ_ν = 0 exactly (f = 1 + |G|² > 0 does not wind).
pub fn nu_gap(
    g1: &TransferFunction,
    g2: &TransferFunction,
    pade_order: usize,
) -> Result<NuGap, LtiError> {
    let uses_pade = g1.delay() != 0.0 || g2.delay() != 0.0;
    let (p1, p2) = (
        g1.with_pade(pade_order)?.normalized(),
        g2.with_pade(pade_order)?.normalized(),
    );
    for system in [&p1, &p2] {
        if let Some(pole) = system.imaginary_axis_poles().first() {
            return Err(LtiError::PoleOnImaginaryAxis { pole: *pole });
        }
    }
    let pade = uses_pade.then_some(pade_order);
    if p1 == p2 {
        return Ok(NuGap {
            value: 0.0,
            omega_rad_s: Some(0.0),
            winding_condition: true,
            winding_index: 0,
            pade_order: pade,
        });
    }
    // 1 + G₂(−s) G₁(s) = [D₂(−s) D₁(s) + N₂(−s) N₁(s)] / [D₂(−s) D₁(s)].
    let den = p2.den().mirror().multiply(p1.den());
    let num = den.add(&p2.num().mirror().multiply(p1.num()));
    let not_one = |winding_index| NuGap {
        value: 1.0,
        omega_rad_s: None,
        winding_condition: false,
        winding_index,
        pade_order: pade,
    };
    if num.is_zero() || degree_drop_at_infinity(&num, &den) {
        return Ok(not_one(0));
    }
    // Counter-clockwise winding along the imaginary axis = RHP poles − RHP zeros of f.
    let Some(wno) = winding_number(&p1, &p2)? else {
        // f vanishes on the axis.
        return Ok(not_one(0));
    };
    let right = |roots: &[Complex64]| roots.iter().filter(|z| z.re > 0.0).count() as i64;
    let index = wno + right(&p1.poles()) - right(&p2.poles());
    if index != 0 {
        return Ok(not_one(index));
    }
    let supremum = chordal_supremum(&p1, &p2)?;
    let at_infinity = chordal_distance(
        Complex64::new(p1.high_frequency_gain().unwrap_or(0.0), 0.0),
        Complex64::new(p2.high_frequency_gain().unwrap_or(0.0), 0.0),
    );
    let (value, omega) = if at_infinity > supremum.value {
        (at_infinity, None)
    } else {
        (supremum.value, Some(supremum.omega_rad_s))
    };
    Ok(NuGap {
        value,
        omega_rad_s: omega,
        winding_condition: true,
        winding_index: 0,
        pade_order: pade,
    })
}

/// Points per decade of the winding number's grid, before refinement.
const WINDING_POINTS_PER_DECADE: f64 = 200.0;
/// The largest phase step between neighbouring points that is followed without refinement.
const WINDING_MAX_STEP: f64 = std::f64::consts::FRAC_PI_4;
/// Bisections of one grid interval, at most.
const WINDING_MAX_DEPTH: usize = 48;
/// |f(jω)| below this fraction of 1 + |G₁||G₂| counts as a zero of f on the axis.
const WINDING_ZERO: f64 = 1e-13;

/// wno(f) for f(jω) = 1 + conj(G₂(jω)) G₁(jω) (real coefficients): the phase change of f over
/// ω ∈ [0, ∞) divided by π (f(−jω) is the conjugate, and f(0), f(∞) are real). `None` when f
/// vanishes on the axis. The phase is followed on a logarithmic grid spanning three decades
/// beyond every pole and zero, each step bisected (on ln ω) until it turns by less than π/4.
fn winding_number(p1: &TransferFunction, p2: &TransferFunction) -> Result<Option<i64>, LtiError> {
    let f = |w: f64| {
        let (a, b) = (p1.rational_response(w), p2.rational_response(w));
        (1.0 + b.conj() * a, 1.0 + a.norm() * b.norm())
    };
    let (low, high) = characteristic_range(p1, p2);
    let count = ((high / low).log10() * WINDING_POINTS_PER_DECADE).ceil() + 1.0;
    let mut grid = vec![0.0];
    grid.extend(crate::log_space(
        low,
        high,
        count.clamp(16.0, 100_000.0) as usize,
    ));
    let at_infinity = {
        let (d1, d2) = (
            p1.high_frequency_gain().unwrap_or(0.0),
            p2.high_frequency_gain().unwrap_or(0.0),
        );
        (Complex64::new(1.0 + d1 * d2, 0.0), 1.0 + (d1 * d2).abs())
    };
    // Beyond every root the phase of f still turns while |G₁G₂| is large (a large gain): extend
    // the grid by decades until f is within 1 % of f(∞), so that the last step turns little.
    let mut top = high;
    while (f(top).0 - at_infinity.0).norm() > 0.01 * at_infinity.0.norm() && top < 1e250 {
        let points = crate::log_space(top, top * 10.0, WINDING_POINTS_PER_DECADE as usize + 1);
        grid.extend_from_slice(&points[1..]);
        top *= 10.0;
    }
    let mut values: Vec<(Complex64, f64)> = grid.iter().map(|&w| f(w)).collect();
    values.push(at_infinity);
    if values.iter().any(|&v| vanishes(v)) {
        return Ok(None);
    }
    let step = |a: Complex64, b: Complex64| (b / a).arg();
    let mut total = 0.0;
    for k in 0..values.len() - 1 {
        let (a, b) = (values[k].0, values[k + 1].0);
        if k + 1 == grid.len() {
            // From the top of the grid to ∞: f is within 1 % of f(∞) there.
            total += step(a, b);
            continue;
        }
        let turn = step(a, b);
        if turn.abs() <= WINDING_MAX_STEP {
            total += turn;
            continue;
        }
        match refine(&f, grid[k], grid[k + 1], a, b, 0) {
            Refined::Turn(turn) => total += turn,
            Refined::Zero => return Ok(None),
            Refined::Undecided(w) => {
                return Err(LtiError::WindingUndecided {
                    detail: format!("near ω = {w:.6e} rad/s"),
                })
            }
        }
    }
    let turns = total / std::f64::consts::PI;
    let rounded = turns.round();
    if (turns - rounded).abs() > 0.25 {
        return Err(LtiError::WindingUndecided {
            detail: format!("the phase changes by {turns:.3}π, not a whole multiple of π"),
        });
    }
    Ok(Some(rounded as i64))
}

/// |f| at most [`WINDING_ZERO`] of its scale, or not a number.
fn vanishes((z, scale): (Complex64, f64)) -> bool {
    let magnitude = z.norm();
    magnitude.is_nan() || magnitude <= WINDING_ZERO * scale
}

enum Refined {
    Turn(f64),
    Zero,
    Undecided(f64),
}

/// The phase change of f from `a` (at ω = lo) to `b` (at ω = hi), bisecting on ln ω (or
/// linearly from 0) until each step turns by less than [`WINDING_MAX_STEP`].
fn refine(
    f: &dyn Fn(f64) -> (Complex64, f64),
    lo: f64,
    hi: f64,
    a: Complex64,
    b: Complex64,
    depth: usize,
) -> Refined {
    let turn = (b / a).arg();
    if turn.abs() <= WINDING_MAX_STEP {
        return Refined::Turn(turn);
    }
    if depth >= WINDING_MAX_DEPTH {
        return Refined::Undecided(lo);
    }
    let mid = if lo > 0.0 { (lo * hi).sqrt() } else { 0.5 * hi };
    let value = f(mid);
    if vanishes(value) {
        return Refined::Zero;
    }
    let first = refine(f, lo, mid, a, value.0, depth + 1);
    let Refined::Turn(left) = first else {
        return first;
    };
    match refine(f, mid, hi, value.0, b, depth + 1) {
        Refined::Turn(right) => Refined::Turn(left + right),
        other => other,
    }
}

/// [10⁻³ × the slowest, 10³ × the fastest] |p| and |Im p| of the poles and zeros of both.
fn characteristic_range(g1: &TransferFunction, g2: &TransferFunction) -> (f64, f64) {
    let characteristic = characteristic_frequencies(g1, g2);
    let low = characteristic.iter().copied().fold(1.0, f64::min) * 1e-3;
    let high = characteristic.iter().copied().fold(1.0, f64::max) * 1e3;
    (low, high)
}

fn characteristic_frequencies(g1: &TransferFunction, g2: &TransferFunction) -> Vec<f64> {
    let mut characteristic: Vec<f64> = Vec::new();
    for g in [g1, g2] {
        for z in g.poles().into_iter().chain(g.zeros()) {
            characteristic.push(z.norm());
            characteristic.push(z.im.abs());
        }
    }
    characteristic.retain(|w| w.is_finite() && *w > 0.0);
    characteristic
}

/// f(∞) = 0 (the numerator of f has lower degree than its denominator): f vanishes at ω = ∞.
fn degree_drop_at_infinity(num: &Polynomial, den: &Polynomial) -> bool {
    num.degree() < den.degree()
}

/// sup_ω ψ(G₁(jω), G₂(jω)) over a grid spanning three decades beyond every pole and zero.
fn chordal_supremum(
    g1: &TransferFunction,
    g2: &TransferFunction,
) -> Result<BandSupremum, LtiError> {
    let characteristic = characteristic_frequencies(g1, g2);
    let (low, high) = characteristic_range(g1, g2);
    let distance = |w: f64| {
        Complex64::new(
            chordal_distance(g1.frequency_response(w), g2.frequency_response(w)),
            0.0,
        )
    };
    let mut result = band_sup::band_supremum(
        &distance,
        low,
        high,
        band_sup::DEFAULT_GRID_POINTS,
        &characteristic,
    )?;
    let at_zero = distance(0.0).re;
    if at_zero >= result.value {
        result.value = at_zero;
        result.omega_rad_s = 0.0;
    }
    Ok(result)
}

/// |E_{t,s}(jω)| = ψ(G_t, G_s) · Ψ with Ψ = √(1 + |G_t|²) / ψ(G_s, 0): the symmetric distance
/// and the asymmetric factor, which grows as the source (the inverted system) is less aggressive.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorDecomposition {
    pub omega_rad_s: f64,
    /// ψ(G_t(jω), G_s(jω)), symmetric in the pair.
    pub chordal_distance: f64,
    /// Ψ = √(1 + |G_t|²)/ψ(G_s, 0), the direction of transfer.
    pub asymmetric_factor: f64,
    /// |E_{t,s}(jω)| evaluated directly.
    pub error_magnitude: f64,
}

pub fn decompose_error(
    target: &TransferFunction,
    source: &TransferFunction,
    omega: f64,
) -> ErrorDecomposition {
    let (gt, gs) = (
        target.frequency_response(omega),
        source.frequency_response(omega),
    );
    let zero = Complex64::new(0.0, 0.0);
    ErrorDecomposition {
        omega_rad_s: omega,
        chordal_distance: chordal_distance(gt, gs),
        asymmetric_factor: (1.0 + gt.norm_sqr()).sqrt() / chordal_distance(gs, zero),
        error_magnitude: (gt / gs - 1.0).norm(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn first_order(tau: f64) -> TransferFunction {
        TransferFunction::new(&[1.0], &[tau, 1.0], 0.0).unwrap()
    }

    #[test]
    fn first_order_pair_nu_gap_is_the_chordal_supremum() {
        let (g1, g2) = (first_order(0.5), first_order(0.2));
        let gap = nu_gap(&g1, &g2, 3).unwrap();
        assert!(gap.winding_condition);
        let grid = crate::log_space(1e-3, 1e3, 200_001);
        let grid_max = grid
            .iter()
            .map(|&w| chordal_distance(g1.frequency_response(w), g2.frequency_response(w)))
            .fold(0.0, f64::max);
        assert_relative_eq!(gap.value, grid_max, max_relative = 1e-8);
        assert_eq!(nu_gap(&g2, &g1, 3).unwrap().value, gap.value);
        assert_eq!(nu_gap(&g1, &g1, 3).unwrap().value, 0.0);
    }

    #[test]
    fn winding_condition_fails_for_opposite_signs_of_instability() {
        // 1/(s − 1) against 1/(s + 1): a stable and an unstable plant are maximally apart.
        let stable = first_order(1.0);
        let unstable = TransferFunction::new(&[1.0], &[1.0, -1.0], 0.0).unwrap();
        let gap = nu_gap(&stable, &unstable, 3).unwrap();
        assert_eq!(gap.value, 1.0);
        assert!(!gap.winding_condition);
    }

    #[test]
    fn decomposition_reproduces_the_error_magnitude() {
        let target = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        let source = first_order(0.25);
        for w in [0.01, 0.5, 4.0, 30.0] {
            let d = decompose_error(&target, &source, w);
            assert_relative_eq!(
                d.chordal_distance * d.asymmetric_factor,
                d.error_magnitude,
                max_relative = 1e-12
            );
        }
    }
}
