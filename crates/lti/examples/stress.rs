//! Stress run of `linf_norm`: 10 000 random stable systems of orders 1 to 10, each norm checked
//! against a dense-grid maximum refined by golden section.
//!
//! ```text
//! cargo run --release -p shareguard-lti --example stress [-- SEED [COUNT]]
//! ```
//!
//! Systems: poles with real parts in [−50, −0.02] (real, or pairs with ζ ∈ [0.01, 0.95]), zeros in
//! either half-plane with magnitudes in [0.02, 100] (pairs with ζ ∈ [−0.95, 0.95]), relative degree
//! 0 to min(order, 4), gains ±10^[−4, 4]. Exits with status 1 if any norm errors, panics or differs
//! from the reference by more than 1e-8 relative.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shareguard_lti::{linf_norm, log_space, Complex64, NormOptions, Polynomial, TransferFunction};

const SYSTEMS: usize = 10_000;
const GRID_POINTS: usize = 20_000;
const TOLERANCE: f64 = 1e-8;

fn log_uniform(rng: &mut ChaCha8Rng, low: f64, high: f64) -> f64 {
    low * (high / low).powf(rng.random::<f64>())
}

/// `count` roots closed under conjugation, from `real` and `pair` (the upper member) samplers.
fn roots(
    rng: &mut ChaCha8Rng,
    count: usize,
    real: fn(&mut ChaCha8Rng) -> f64,
    pair: fn(&mut ChaCha8Rng) -> Complex64,
) -> Vec<Complex64> {
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        if count - out.len() >= 2 && rng.random_bool(0.6) {
            let z = pair(rng);
            out.extend([z, z.conj()]);
        } else {
            out.push(Complex64::new(real(rng), 0.0));
        }
    }
    out
}

fn stable_real(rng: &mut ChaCha8Rng) -> f64 {
    -log_uniform(rng, 0.02, 50.0)
}

fn stable_pair(rng: &mut ChaCha8Rng) -> Complex64 {
    let sigma = log_uniform(rng, 0.02, 50.0);
    let zeta = log_uniform(rng, 0.01, 0.95);
    let wn = sigma / zeta;
    Complex64::new(-sigma, wn * (1.0 - zeta * zeta).sqrt())
}

fn any_real(rng: &mut ChaCha8Rng) -> f64 {
    let m = log_uniform(rng, 0.02, 100.0);
    if rng.random_bool(0.5) {
        m
    } else {
        -m
    }
}

fn any_pair(rng: &mut ChaCha8Rng) -> Complex64 {
    let wn = log_uniform(rng, 0.02, 100.0);
    let zeta = rng.random_range(-0.95..0.95);
    Complex64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt())
}

struct System {
    tf: TransferFunction,
    /// |p| and |Im p| of every pole and zero.
    characteristic: Vec<f64>,
}

fn random_system(rng: &mut ChaCha8Rng) -> System {
    let order = rng.random_range(1..=10usize);
    let relative = rng.random_range(0..=order.min(4));
    let poles = roots(rng, order, stable_real, stable_pair);
    let zeros = roots(rng, order - relative, any_real, any_pair);
    let gain =
        10f64.powf(rng.random_range(-4.0..4.0)) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let num = Polynomial::from_roots(&zeros).scale(gain);
    let den = Polynomial::from_roots(&poles);
    let tf =
        TransferFunction::new(num.coefficients(), den.coefficients(), 0.0).expect("proper, finite");
    let characteristic = poles
        .iter()
        .chain(&zeros)
        .flat_map(|z| [z.norm(), z.im.abs()])
        .filter(|w| *w > 0.0)
        .collect();
    System { tf, characteristic }
}

/// Golden-section maximisation of `f` on [a, b] (log ω).
fn golden_max(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (a.ln(), b.ln());
    let mut x1 = hi - ratio * (hi - lo);
    let mut x2 = lo + ratio * (hi - lo);
    let (mut f1, mut f2) = (f(x1.exp()), f(x2.exp()));
    let mut best = if f1 > f2 { (x1, f1) } else { (x2, f2) };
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
        for (x, fx) in [(x1, f1), (x2, f2)] {
            if fx > best.1 {
                best = (x, fx);
            }
        }
    }
    (best.0.exp(), best.1)
}

/// sup_ω |G(jω)|: ω = 0, ω = ∞ (|D|), a 20 000-point log grid over the pole/zero magnitudes ÷ 100
/// to × 100, and golden-section refinement of the ten largest local maxima of the grid.
/// Returns (value, ω; ∞ as f64::INFINITY).
fn reference(system: &System) -> (f64, f64) {
    let tf = &system.tf;
    let magnitude = |w: f64| tf.rational_response(w).norm();
    let low = system
        .characteristic
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        / 100.0;
    let high = system.characteristic.iter().copied().fold(0.0, f64::max) * 100.0;
    let grid = log_space(low, high, GRID_POINTS);
    let values: Vec<f64> = grid.iter().map(|&w| magnitude(w)).collect();
    let mut best = (0.0, magnitude(0.0));
    let at_infinity = tf.high_frequency_gain().expect("proper").abs();
    if at_infinity > best.1 {
        best = (f64::INFINITY, at_infinity);
    }
    for (&w, &v) in grid.iter().zip(&values) {
        if v > best.1 {
            best = (w, v);
        }
    }
    let mut maxima: Vec<usize> = (1..grid.len() - 1)
        .filter(|&i| values[i] >= values[i - 1] && values[i] >= values[i + 1])
        .collect();
    maxima.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    maxima.truncate(10);
    for i in maxima {
        let (w, v) = golden_max(&magnitude, grid[i - 1], grid[i + 1]);
        if v > best.1 {
            best = (w, v);
        }
    }
    (best.1, best.0)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args
        .next()
        .map(|s| s.parse().expect("SEED must be an unsigned integer"))
        .unwrap_or(0);
    let count: usize = args
        .next()
        .map(|s| s.parse().expect("COUNT must be an unsigned integer"))
        .unwrap_or(SYSTEMS);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);

    let started = Instant::now();
    let mut norm_time = Duration::ZERO;
    let (mut failures, mut mismatches, mut norms) = (0usize, 0usize, 0usize);
    let mut worst = (0.0f64, String::new());
    let mut by_order = [(0usize, 0usize); 11];
    for index in 0..count {
        let system = random_system(&mut rng);
        let order = system.tf.den().degree();
        by_order[order].0 += 1;
        let timer = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| {
            linf_norm(&system.tf, NormOptions::default())
        }));
        norm_time += timer.elapsed();
        let norm = match result {
            Ok(Ok(norm)) => norm,
            Ok(Err(error)) => {
                failures += 1;
                println!("system {index}: {}: error {error}", system.tf);
                continue;
            }
            Err(_) => {
                failures += 1;
                println!("system {index}: {}: panicked", system.tf);
                continue;
            }
        };
        norms += 1;
        let (value, omega) = reference(&system);
        let relative = (norm.value - value).abs() / value;
        if relative > worst.0 {
            worst = (
                relative,
                format!(
                    "system {index}: {}: linf_norm {} at {:?}, reference {value} at {omega}",
                    system.tf, norm.value, norm.peak
                ),
            );
        }
        if relative > TOLERANCE {
            mismatches += 1;
            by_order[order].1 += 1;
            if mismatches <= 20 {
                println!(
                    "mismatch, system {index}: {}: linf_norm {} at {:?}, reference {value} at {omega} (relative {relative:e})",
                    system.tf, norm.value, norm.peak
                );
            }
        }
    }
    let total = started.elapsed();
    println!("seed {seed}: {count} systems (orders 1-10), grid {GRID_POINTS} points + refinement, tolerance {TOLERANCE:e} relative");
    println!("failures (error or panic): {failures}");
    println!("mismatches: {mismatches}");
    println!("worst relative difference: {:e}", worst.0);
    if !worst.1.is_empty() {
        println!("  {}", worst.1);
    }
    let per_order: Vec<String> = (1..=10)
        .map(|n| format!("{n}:{}/{}", by_order[n].1, by_order[n].0))
        .collect();
    println!("mismatches/systems by order: {}", per_order.join(" "));
    println!(
        "total time {:.2} s; linf_norm {:.3} s in all, mean {:.1} µs per norm",
        total.as_secs_f64(),
        norm_time.as_secs_f64(),
        norm_time.as_secs_f64() * 1e6 / norms.max(1) as f64
    );
    if failures > 0 || mismatches > 0 {
        std::process::exit(1);
    }
}
