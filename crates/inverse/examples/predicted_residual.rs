//! Each robot's module on its own baseline, predicted (Ĝ_s identified on the training data, no
//! flight) against flown, over the paper's five test trajectories started from hover:
//! `cargo run --release -p shareguard-inverse --example predicted_residual [-- quick ROBOT…]`.
//! Per axis: the measured ‖e_s,s‖₂, the predicted ‖ẑ − y_d‖₂, the allowance δ = ε‖y_r‖₂ and
//! whether predicted + δ covers the measured residual and ‖z − ẑ‖₂.

use shareguard::identification::IdentificationOptions;
use shareguard::trajectory::Onset;
use shareguard_inverse::prediction::identify_baseline;
use shareguard_inverse::transfer::{paper_trajectory, track};
use shareguard_inverse::{dataset, train_module, TrainingPlan};
use shareguard_lti::signal::two_norm;
use shareguard_quadrotor::{fleet, Quadrotor};

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let plan = if quick {
        TrainingPlan::quick()
    } else {
        TrainingPlan::default()
    };
    let only: Vec<String> = std::env::args().skip(1).filter(|a| a != "quick").collect();
    let (mut covered, mut cases) = (0, 0);
    for spec in fleet::fleet() {
        if !only.is_empty() && !only.contains(&spec.name) {
            continue;
        }
        let data = dataset::collect(&spec, &plan.excitation, 1).unwrap();
        let module = train_module(&spec, &data, &plan, 1, &|_| {}).unwrap();
        let start = std::time::Instant::now();
        let model = identify_baseline(&data, &IdentificationOptions::default()).unwrap();
        let identified = start.elapsed().as_secs_f64();
        let orders: Vec<String> = model
            .axes
            .iter()
            .map(|a| {
                format!(
                    "order {} delay {} ε {:.4}",
                    a.order, a.model.delay, a.validation_error
                )
            })
            .collect();
        println!(
            "{}: identified in {identified:.2} s: {}",
            spec.name,
            orders.join("; ")
        );
        for k in 0..5 {
            let desired = paper_trajectory(k, 30.0, 0.01, Onset::FROM_HOVER);
            let predicted = model.predict(&module, &desired).unwrap();
            let mut q = Quadrotor::new(spec.clone(), 100 + k as u64).unwrap();
            let flown = track(&mut q, Some(&module), &desired).unwrap();
            let mut line = format!("  paper-{}:", k + 1);
            for (i, p) in predicted.iter().enumerate() {
                let z = &flown.flight.output[i];
                let miss: Vec<f64> = z.iter().zip(&p.output).map(|(a, b)| a - b).collect();
                let miss = two_norm(&miss, 0.01);
                let measured = flown.axis_errors[i];
                let ok = measured <= p.residual + p.model_error && miss <= p.model_error;
                covered += usize::from(ok);
                cases += 1;
                line += &format!(
                    " {}: e_s,s {measured:.4} pred {:.4} δ {:.4} ‖z−ẑ‖ {miss:.4}{}",
                    ["x", "y", "z"][i],
                    p.residual,
                    p.model_error,
                    if ok { "" } else { " ✗" }
                );
            }
            println!("{line}");
        }
    }
    println!("covered by prediction + δ: {covered} of {cases} axis cases");
}
