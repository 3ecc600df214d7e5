//! Example 1 of the paper: first-order pairs G = 1/(τ s + 1). With E_{t,s} = ((τ_s − τ_t)/τ_t)(1 − G_t)
//! the transferred error is the baseline error scaled, e_{t,s} = −((τ_s − τ_t)/τ_t) e_{t,b}, for every
//! y_d: transfer is positive iff |τ_s − τ_t| < τ_t, i.e. iff τ_s < 2τ_t.

use serde::Serialize;
use shareguard_lti::{simulate, two_norm, ErrorSystem, LtiError, TransferFunction};

/// The closed form beside the simulation, for one pair and one trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Example1 {
    pub tau_target_s: f64,
    pub tau_source_s: f64,
    /// |τ_s − τ_t|/τ_t = ‖e_{t,s}‖₂/‖e_{t,b}‖₂ (= ‖E_{t,s}‖∞, attained at ω → ∞).
    pub closed_form_ratio: f64,
    /// τ_s < 2τ_t.
    pub closed_form_positive: bool,
    /// ‖e_{t,s}‖₂/‖e_{t,b}‖₂ from simulating the pair on the trajectory.
    pub simulated_ratio: f64,
    pub simulated_positive: bool,
}

/// τ when `g` is a delay-free unit-DC-gain first-order lag c/(a s + c), a, c > 0.
pub fn time_constant(g: &TransferFunction) -> Option<f64> {
    let (num, den) = (g.num().coefficients(), g.den().coefficients());
    let is_lag = g.delay() == 0.0
        && num.len() == 1
        && den.len() == 2
        && num[0] == den[1]
        && den[0] * den[1] > 0.0;
    is_lag.then(|| den[0] / den[1])
}

/// The first-order lag 1/(τ s + 1).
pub fn first_order(tau: f64) -> Result<TransferFunction, LtiError> {
    TransferFunction::new(&[1.0], &[tau, 1.0], 0.0)
}

/// Example 1 for time constants τ_t, τ_s on the sampled trajectory `desired` (period Δt).
pub fn example1(
    tau_target: f64,
    tau_source: f64,
    desired: &[f64],
    sample_period: f64,
) -> Result<Example1, LtiError> {
    let target = first_order(tau_target)?;
    let source = first_order(tau_source)?;
    let transferred = ErrorSystem::new(&target, &source)?.simulate_error(desired, sample_period)?;
    let baseline: Vec<f64> = simulate(&target, desired, sample_period)?
        .iter()
        .zip(desired)
        .map(|(y, d)| y - d)
        .collect();
    let simulated_ratio =
        two_norm(&transferred, sample_period) / two_norm(&baseline, sample_period);
    Ok(Example1 {
        tau_target_s: tau_target,
        tau_source_s: tau_source,
        closed_form_ratio: (tau_source - tau_target).abs() / tau_target,
        closed_form_positive: tau_source < 2.0 * tau_target,
        simulated_ratio,
        simulated_positive: simulated_ratio < 1.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SumOfSinusoids;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn asymmetry_of_the_paper_pair() {
        let y = SumOfSinusoids::parse("0.25*sin(4*t) + 0.1*sin(7*t)", 10.0).unwrap();
        let dt = 1e-3;
        let samples = y.sample(dt).unwrap();
        let forward = example1(0.5, 0.2, &samples, dt).unwrap();
        assert_relative_eq!(forward.closed_form_ratio, 0.6, max_relative = 1e-15);
        assert_relative_eq!(forward.simulated_ratio, 0.6, max_relative = 1e-9);
        assert!(forward.closed_form_positive && forward.simulated_positive);
        let reverse = example1(0.2, 0.5, &samples, dt).unwrap();
        assert_relative_eq!(reverse.simulated_ratio, 1.5, max_relative = 1e-9);
        assert!(!reverse.closed_form_positive && !reverse.simulated_positive);
    }

    #[test]
    fn time_constants_are_recognised() {
        assert_eq!(time_constant(&first_order(0.25).unwrap()), Some(0.25));
        let scaled = TransferFunction::new(&[4.0], &[2.0, 4.0], 0.0).unwrap();
        assert_eq!(time_constant(&scaled), Some(0.5));
        let gain_two = TransferFunction::new(&[2.0], &[1.0, 1.0], 0.0).unwrap();
        assert_eq!(time_constant(&gain_two), None);
    }

    proptest! {
        /// Positive transfer iff τ_s < 2τ_t, by simulation, for any pair and trajectory.
        #[test]
        fn positive_iff_source_is_less_than_twice_as_slow(
            tau_t in 0.05f64..2.0,
            ratio in 0.05f64..4.0,
            omega in 0.2f64..20.0,
        ) {
            prop_assume!((ratio - 2.0).abs() > 1e-3);
            let tau_s = tau_t * ratio;
            let y = SumOfSinusoids::parse(&format!("sin({omega}*t) + 0.3*cos({}*t)", 1.7 * omega), 5.0).unwrap();
            let dt = 2e-3;
            let result = example1(tau_t, tau_s, &y.sample(dt).unwrap(), dt).unwrap();
            prop_assert!((result.simulated_ratio - result.closed_form_ratio).abs() <= 1e-8 * result.closed_form_ratio.max(1.0));
            prop_assert_eq!(result.simulated_positive, result.closed_form_positive);
        }
    }
}
