//! `linf_norm` on three fixed systems of orders 2, 4 and 8, the same as `linfnorm_python.py` times
//! with python-control + slycot (AB13DD). The transfer functions are built once, outside the timed
//! closure; the timed part is the norm alone (poles, realisation, scan, Hamiltonian iterations).
//!
//! ```text
//! cargo bench -p shareguard-lti --bench hinf_norm
//! python3 crates/lti/benches/linfnorm_python.py
//! ```

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use shareguard_lti::{linf_norm, NormOptions, TransferFunction};

fn tf(num: &[f64], den: &[f64]) -> TransferFunction {
    TransferFunction::new(num, den, 0.0).expect("valid system")
}

/// (label, denominator degree, system, python-control's norm). The "order 8" system, named as in
/// `linfnorm_python.py`, has 9 states: 4 + 2 + 1 (the lead-lag) + 2.
fn systems() -> Vec<(usize, usize, TransferFunction, f64)> {
    let g2 = tf(&[16.0], &[1.0, 2.4, 16.0]);
    let g4 = g2.series(&tf(&[100.0], &[1.0, 1.0, 100.0]));
    let g8 = g4
        .series(&tf(&[2500.0], &[1.0, 5.0, 2500.0]))
        .series(&tf(&[0.1, 1.0], &[0.01, 1.0]))
        .series(&tf(&[9.0], &[1.0, 0.3, 9.0]));
    vec![
        (2, 2, g2, 1.74714139453653),
        (4, 4, g4, 2.02044847203066),
        (8, 9, g8, 18.3274838323271),
    ]
}

fn bench_linf_norm(c: &mut Criterion) {
    let options = NormOptions::default();
    let systems = systems();
    // Once, outside timing: the values python-control + slycot give (printed to 15 digits).
    for (order, degree, system, expected) in &systems {
        assert_eq!(system.den().degree(), *degree);
        let value = linf_norm(system, options).expect("norm").value;
        assert!(
            (value - expected).abs() <= 1e-9 * expected,
            "order {order}: {value} vs python-control {expected}"
        );
    }
    let mut group = c.benchmark_group("linf_norm");
    for (order, _, system, _) in &systems {
        group.bench_function(format!("order_{order}"), |b| {
            b.iter(|| linf_norm(black_box(system), black_box(options)).expect("norm"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_linf_norm);
criterion_main!(benches);
