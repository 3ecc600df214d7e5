//! Simulation of sampled inputs through a transfer function with delay.

use nalgebra::{DMatrix, DVector};

use crate::{LtiError, StateSpace, TransferFunction};

/// Response of G to the zero-order-held input u (u_k held on [kΔt, (k+1)Δt)), from rest, sampled
/// at t_k = kΔt. The rational part is discretised exactly (x_{k+1} = Φ x_k + Γ u_k, with
/// [[Φ, Γ], [0, 1]] = exp([[A, B], [0, 0]] Δt)); the delay τ then shifts the sampled output,
/// y(t_k) = y₀(t_k − τ), linearly interpolated, zero before it starts. A negative τ (preview) reads
/// ahead and holds the last sample past the end of the record.
pub fn simulate(
    tf: &TransferFunction,
    input: &[f64],
    sample_period: f64,
) -> Result<Vec<f64>, LtiError> {
    if !(sample_period.is_finite() && sample_period > 0.0) {
        return Err(LtiError::InvalidSamplePeriod { sample_period });
    }
    if let Some(index) = input.iter().position(|u| !u.is_finite()) {
        return Err(LtiError::NonFiniteSignal { index });
    }
    let ss = StateSpace::from_transfer_function(&tf.rational_part())?;
    let undelayed = simulate_state_space(&ss, input, sample_period);
    Ok(shift(&undelayed, tf.delay() / sample_period))
}

/// The exact continuous response of G, from rest, to u(t) = A sin(ωt) (zero for t < 0), sampled at
/// t_k = kΔt, k = 0 … count − 1: the realisation is augmented with the generator
/// ż = [[0, ω], [−ω, 0]] z of (sin ωt, cos ωt) and propagated by matrix exponentials; the delay is
/// applied exactly, y(t) = y₀(t − τ).
pub fn sinusoid_response(
    tf: &TransferFunction,
    amplitude: f64,
    omega: f64,
    sample_period: f64,
    count: usize,
) -> Result<Vec<f64>, LtiError> {
    if !(sample_period.is_finite() && sample_period > 0.0) {
        return Err(LtiError::InvalidSamplePeriod { sample_period });
    }
    let ss = StateSpace::from_transfer_function(&tf.rational_part())?;
    let n = ss.order();
    let mut m = DMatrix::zeros(n + 2, n + 2);
    m.view_mut((0, 0), (n, n)).copy_from(&ss.a);
    m.view_mut((0, n), (n, 1)).copy_from(&(&ss.b * amplitude));
    m[(n, n + 1)] = omega;
    m[(n + 1, n)] = -omega;
    let output = |state: &DVector<f64>| {
        ss.c.dot(&state.rows(0, n).into_owned()) + ss.d * amplitude * state[n]
    };
    let mut initial = DVector::zeros(n + 2);
    initial[n + 1] = 1.0;
    let tau = tf.delay();
    let step = (&m * sample_period).exp();
    let mut samples = Vec::with_capacity(count);
    let mut state: Option<DVector<f64>> = None;
    for k in 0..count {
        let t = k as f64 * sample_period - tau;
        if t < 0.0 {
            samples.push(0.0);
            continue;
        }
        let current = match state.take() {
            Some(previous) => &step * previous,
            None => (&m * t).exp() * &initial,
        };
        samples.push(output(&current));
        state = Some(current);
    }
    Ok(samples)
}

/// Exact ZOH simulation of a realisation.
fn simulate_state_space(ss: &StateSpace, input: &[f64], dt: f64) -> Vec<f64> {
    let n = ss.order();
    if n == 0 {
        return input.iter().map(|u| ss.d * u).collect();
    }
    let mut augmented = DMatrix::zeros(n + 1, n + 1);
    augmented.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * dt));
    augmented.view_mut((0, n), (n, 1)).copy_from(&(&ss.b * dt));
    let exponential = augmented.exp();
    let phi = exponential.view((0, 0), (n, n)).into_owned();
    let gamma: DVector<f64> = exponential.view((0, n), (n, 1)).column(0).into_owned();
    let mut x = DVector::zeros(n);
    let mut output = Vec::with_capacity(input.len());
    for &u in input {
        output.push(ss.c.dot(&x) + ss.d * u);
        x = &phi * &x + &gamma * u;
    }
    output
}

/// y_k = y₀(k − shift) by linear interpolation between samples; zero before the record, the last
/// value after it.
fn shift(samples: &[f64], shift: f64) -> Vec<f64> {
    if shift == 0.0 {
        return samples.to_vec();
    }
    let last = samples.len() as isize - 1;
    let at = |i: isize| {
        if i < 0 {
            0.0
        } else if i > last {
            samples[last as usize]
        } else {
            samples[i as usize]
        }
    };
    (0..samples.len())
        .map(|k| {
            let position = k as f64 - shift;
            let lower = position.floor();
            let fraction = position - lower;
            let i = lower as isize;
            at(i) * (1.0 - fraction) + at(i + 1) * fraction
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn first_order_step_response_is_exact_at_the_samples() {
        let tau = 0.5;
        let g = TransferFunction::new(&[1.0], &[tau, 1.0], 0.0).unwrap();
        let dt = 0.01;
        let y = simulate(&g, &vec![1.0; 300], dt).unwrap();
        for (k, value) in y.iter().enumerate() {
            let t = k as f64 * dt;
            assert_relative_eq!(*value, 1.0 - (-t / tau).exp(), epsilon = 1e-13);
        }
    }

    #[test]
    fn delay_shifts_with_interpolation() {
        let g = TransferFunction::new(&[1.0], &[1.0], 0.015).unwrap();
        let input: Vec<f64> = (0..10).map(|k| k as f64).collect();
        let y = simulate(&g, &input, 0.01).unwrap();
        assert_relative_eq!(y[0], 0.0);
        assert_relative_eq!(y[1], 0.0);
        assert_relative_eq!(y[2], 0.5, epsilon = 1e-12);
        assert_relative_eq!(y[5], 3.5, epsilon = 1e-12);
    }

    #[test]
    fn sinusoid_response_is_exact() {
        // 1/(s + 1) driven by sin t from rest: y = (sin t − cos t + e^{−t})/2, delayed by τ.
        let tau = 0.013;
        let g = TransferFunction::new(&[1.0], &[1.0, 1.0], tau).unwrap();
        let y = sinusoid_response(&g, 2.0, 1.0, 0.01, 1000).unwrap();
        for (k, value) in y.iter().enumerate() {
            let t = k as f64 * 0.01 - tau;
            let expected = if t < 0.0 {
                0.0
            } else {
                t.sin() - t.cos() + (-t).exp()
            };
            assert_relative_eq!(*value, expected, epsilon = 1e-12);
        }
    }

    #[test]
    fn bad_input_is_refused() {
        let g = TransferFunction::new(&[1.0], &[1.0, 1.0], 0.0).unwrap();
        assert!(simulate(&g, &[0.0, f64::NAN], 0.01).is_err());
        assert!(simulate(&g, &[0.0], 0.0).is_err());
    }
}
