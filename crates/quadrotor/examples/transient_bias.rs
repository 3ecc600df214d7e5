//! Bias of |E| at one line from a joint flight against settle time (noise-free robots).
use shareguard::experiment::DurationPolicy;
use shareguard::multisine::{
    fit_multisine_with, AxisExcitation, MultisineFitOptions, MultisinePlan,
};
use shareguard_quadrotor::identification::measure_point;
use shareguard_quadrotor::simulation::{Quadrotor, Reference3};
use shareguard_quadrotor::{fleet, Axis};

fn main() {
    let specs: Vec<_> = fleet::fleet()
        .into_iter()
        .map(|mut s| {
            s.position_noise_std_m = 0.0;
            s
        })
        .collect();
    let top = 2.498284416373593;
    let window = 10.06;
    let axes_sets: [(&str, Vec<Vec<f64>>); 2] = [
        (
            "joint",
            vec![
                vec![1.2491422081867964],
                vec![top, 0.6245711040933982],
                vec![1.8737133122801946],
            ],
        ),
        (
            "y only",
            vec![vec![], vec![top, 0.6245711040933982], vec![]],
        ),
    ];
    for source in 1..specs.len() {
        let long = DurationPolicy {
            min_settle_s: 40.0,
            settle_periods: 0.0,
            periods: 40.0,
            min_window_s: 0.0,
            sample_period_s: 0.01,
        };
        let g = |i: usize| {
            measure_point(&specs[i], Axis::Y, &long.plan(top, 0.25), 1)
                .unwrap()
                .response()
        };
        let truth = (g(0) / g(source) - 1.0).norm();
        for (name, sets) in &axes_sets {
            for drift in [false, true] {
                let row: Vec<String> = [2.0, 3.0, 4.0, 6.0, 10.0]
                    .iter()
                    .map(|&settle| {
                        let excitations: Vec<AxisExcitation> = sets
                            .iter()
                            .map(|f| {
                                let k = f.len().max(1) as f64;
                                AxisExcitation::schroeder(f.clone(), vec![0.25 / k.sqrt(); f.len()])
                            })
                            .collect();
                        let flown: Vec<usize> = (0..3).filter(|&a| !sets[a].is_empty()).collect();
                        let plan = MultisinePlan {
                            axes: flown.iter().map(|&a| excitations[a].clone()).collect(),
                            settle_s: settle,
                            window_s: (window / 0.01f64).round() * 0.01,
                            sample_period_s: 0.01,
                        };
                        let fit = |i: usize| {
                            let mut refs: [Vec<f64>; 3] =
                                std::array::from_fn(|_| vec![0.0; plan.sample_count().unwrap()]);
                            for (j, &a) in flown.iter().enumerate() {
                                refs[a] = plan.faded_reference(j, 0.5 * settle).unwrap();
                            }
                            let mut q = Quadrotor::new(specs[i].clone(), 3).unwrap();
                            let out = q
                                .fly(&Reference3 {
                                    sample_period_s: 0.01,
                                    axes: refs,
                                })
                                .unwrap();
                            let outputs: Vec<Vec<f64>> =
                                flown.iter().map(|&a| out.output[a].clone()).collect();
                            let f =
                                fit_multisine_with(&plan, &outputs, MultisineFitOptions { drift })
                                    .unwrap();
                            let y = flown.iter().position(|&a| a == 1).unwrap();
                            f.axes[y].samples[sets[1].iter().position(|&w| w == top).unwrap()]
                                .response()
                        };
                        let e = (fit(0) / fit(source) - 1.0).norm();
                        format!("{settle}s {:+.3}%", 100.0 * (e / truth - 1.0))
                    })
                    .collect();
                println!(
                    "s{source} {name} drift {drift}: truth {truth:.4}: {}",
                    row.join("  ")
                );
            }
        }
    }
}
