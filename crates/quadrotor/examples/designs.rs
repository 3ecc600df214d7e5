//! Both designs of Algorithm 1 on the quadrotor fleet, as `reproduce` runs them (W = [0.3, 2.5]
//! rad/s, A = 0.25 m, Δt = 0.01 s): target seconds and Ê*/truth per axis and source, the truth
//! being sup_W |E_t,s| from long experiments (40 s settle, 40 s fitted) on a 0.02 rad/s grid of
//! the robots without their sensor noise (with it, the largest of the grid's noisy values reads
//! high by about their noise, 0.3 % of |E| on the Crazyflie pairs):
//! `cargo run --release -p shareguard-quadrotor --example designs [-- SEEDS]`.

use shareguard::certify::run_algorithm1;
use shareguard::estimator::{Design, Estimator, EstimatorConfig};
use shareguard::robot::Robot;
use shareguard_quadrotor::design::{run_joint_flights, FLIGHT_SETTLE_S};
use shareguard_quadrotor::identification::{
    error_supremum, long_experiment_responses, REPRODUCE_EXPERIMENT,
};
use shareguard_quadrotor::{fleet, Axis, AxisRobot, Quadrotor, RobotSpec};

const BAND: (f64, f64) = (0.3, 2.5);

fn config(design: Design, seed: u64) -> EstimatorConfig {
    let mut config = EstimatorConfig {
        band: BAND,
        amplitude: 0.25,
        duration: REPRODUCE_EXPERIMENT,
        seed,
        design,
        ..EstimatorConfig::default()
    };
    config.flight.settle_s = FLIGHT_SETTLE_S;
    if let Some(k) = std::env::var("FREQUENCIES")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        config.flight.max_frequencies = k;
    }
    if let Some(k) = std::env::var("MAX_WINDOW")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        config.flight.max_window_s = k;
    }
    if let Some(k) = std::env::var("SETTLE").ok().and_then(|v| v.parse().ok()) {
        config.flight.settle_s = k;
    }
    config
}

/// sup over a 0.02 rad/s grid of W of |E| from noise-free long experiments, per source and axis
/// (x, y, z).
fn truths(specs: &[RobotSpec]) -> Vec<[f64; 3]> {
    let grid: Vec<f64> = (0..=110).map(|k| 0.3 + 0.02 * k as f64).collect();
    let responses = |spec: &RobotSpec, seed: u64| {
        let spec = RobotSpec {
            position_noise_std_m: 0.0,
            ..spec.clone()
        };
        Axis::ALL.map(|axis| long_experiment_responses(&spec, axis, &grid, 0.25, seed).unwrap())
    };
    let target = responses(&specs[0], 1);
    specs[1..]
        .iter()
        .map(|source| {
            let source = responses(source, 2);
            std::array::from_fn(|a| error_supremum(&target[a], &source[a]))
        })
        .collect()
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let specs = fleet::fleet();
    let truth = truths(&specs);
    let n = specs.len() - 1;
    for seed in 0..seeds {
        // The paper's design, one axis at a time.
        let mut paper_seconds = 0.0;
        let mut paper: Vec<Estimator> = Vec::new();
        for axis in Axis::ALL {
            let mut target = AxisRobot::new(specs[0].clone(), axis, seed * 100).unwrap();
            let mut sources: Vec<AxisRobot> = (1..=n)
                .map(|i| AxisRobot::new(specs[i].clone(), axis, seed * 100 + i as u64).unwrap())
                .collect();
            let mut refs: Vec<&mut dyn Robot> =
                sources.iter_mut().map(|s| s as &mut dyn Robot).collect();
            let mut estimator = Estimator::new(config(Design::Paper, seed), n).unwrap();
            run_algorithm1(&mut estimator, &mut target, &mut refs, &mut |_| {}).unwrap();
            paper_seconds += target.seconds_flown();
            paper.push(estimator);
        }
        // The multi-frequency design, the three axes in one flight.
        let mut estimators: [Estimator; 3] =
            std::array::from_fn(|_| Estimator::new(config(Design::Multisine, seed), n).unwrap());
        let mut target = Quadrotor::new(specs[0].clone(), seed * 100 + 50).unwrap();
        let mut sources: Vec<Quadrotor> = (1..=n)
            .map(|i| Quadrotor::new(specs[i].clone(), seed * 100 + 50 + i as u64).unwrap())
            .collect();
        let flights =
            run_joint_flights(&mut estimators, &mut target, &mut sources, &mut |_| {}).unwrap();
        let multisine_seconds = target.seconds_flown();
        let range = |set: &[Estimator]| {
            let ratios: Vec<f64> = set
                .iter()
                .enumerate()
                .flat_map(|(a, e)| {
                    e.estimates()
                        .iter()
                        .zip(&truth)
                        .map(|(x, t)| x.unwrap().e_hat / t[a])
                        .collect::<Vec<_>>()
                })
                .collect();
            (
                ratios.iter().copied().fold(f64::INFINITY, f64::min),
                ratios.iter().copied().fold(0.0, f64::max),
            )
        };
        let (paper_range, multisine_range) = (range(&paper), range(&estimators));
        println!(
            "seed {seed}: target seconds paper {paper_seconds:.1}, multisine {multisine_seconds:.1} \
             ({flights} flights; ratio {:.3}); Ê*/truth paper {:.3}–{:.3}, multisine {:.3}–{:.3}",
            multisine_seconds / paper_seconds,
            paper_range.0,
            paper_range.1,
            multisine_range.0,
            multisine_range.1
        );
        for (a, axis) in Axis::ALL.iter().enumerate() {
            let ratios = |e: &Estimator| -> Vec<String> {
                e.estimates()
                    .iter()
                    .zip(&truth)
                    .map(|(x, t)| format!("{:.3}", x.unwrap().e_hat / t[a]))
                    .collect()
            };
            println!(
                "  {}: Ê*/truth paper {} | multisine {} (converged {})",
                axis.name(),
                ratios(&paper[a]).join(" "),
                ratios(&estimators[a]).join(" "),
                estimators[a].converged()
            );
        }
        if std::env::var("FLIGHTS").is_ok() {
            for (a, e) in estimators.iter().enumerate() {
                for n in 0..n {
                    let x = e.estimates()[n].unwrap();
                    println!(
                        "    axis {a} source {n}: ω* {:.3} μ {:.4} σ {:.5} samples {:?}",
                        x.omega_star_rad_s,
                        x.mean,
                        x.sigma,
                        e.samples(n)
                            .iter()
                            .map(|p| format!("{:.3}:{:.4}±{:.5}", p.0, p.1, p.2))
                            .collect::<Vec<_>>()
                    );
                }
                for f in e.flights() {
                    println!(
                        "    axis {a}: settle {} window {:.2} {:?}",
                        f.plan.settle_s,
                        f.plan.window_s,
                        f.plan.frequencies_rad_s()
                    );
                }
            }
        }
    }
}
