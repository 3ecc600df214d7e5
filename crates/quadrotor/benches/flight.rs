//! 400 s of flight of the target on the paper's first test trajectory (the next issue's training
//! budget per robot): `cargo bench -p shareguard-quadrotor --bench flight`.

use criterion::{criterion_group, criterion_main, Criterion};
use shareguard_quadrotor::{fleet, Quadrotor, Reference3};

fn reference(seconds: f64, dt: f64) -> Reference3 {
    let n = (seconds / dt).round() as usize + 1;
    let t = |k: usize| k as f64 * dt;
    Reference3 {
        sample_period_s: dt,
        axes: [
            (0..n).map(|k| 0.25 * (1.087 * t(k)).sin()).collect(),
            (0..n).map(|k| 0.25 * (0.557 * t(k)).cos()).collect(),
            (0..n).map(|k| 0.25 * (0.849 * t(k)).sin()).collect(),
        ],
    }
}

fn flight(c: &mut Criterion) {
    let r = reference(400.0, 0.01);
    let mut group = c.benchmark_group("flight_400s");
    group.sample_size(10);
    for spec in [fleet::target(), fleet::ardrone()] {
        let name = spec.name.clone();
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut q = Quadrotor::new(spec.clone(), 1).unwrap();
                q.fly(&r).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, flight);
criterion_main!(benches);
