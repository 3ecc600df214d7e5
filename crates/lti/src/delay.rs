//! Padé approximation of a pure delay e^{−sτ}.

use crate::{LtiError, Polynomial};

/// Highest Padé order accepted; beyond it the coefficients lose meaning in double precision.
pub const MAX_PADE_ORDER: usize = 10;

/// The order-`order` Padé approximant N(s)/D(s) of e^{−sτ}, denominator monic (as python-control's
/// `pade`). A negative τ (a preview, e^{+s|τ|}) gives the reciprocal approximant, whose poles lie in
/// the right half-plane. τ = 0 gives 1/1.
///
/// D(s) = Σₖ cₖ sᵏ with cₖ = τᵏ (2n−k)! n! / ((2n)! k! (n−k)!), and N(s) = D(−s).
pub fn pade(tau: f64, order: usize) -> Result<(Polynomial, Polynomial), LtiError> {
    if !(1..=MAX_PADE_ORDER).contains(&order) {
        return Err(LtiError::PadeOrder { order });
    }
    if !tau.is_finite() {
        return Err(LtiError::NonFinite {
            what: "delay".into(),
        });
    }
    if tau == 0.0 {
        return Ok((Polynomial::constant(1.0), Polynomial::constant(1.0)));
    }
    let n = order;
    // Ascending powers: c₀ = 1, c_k = c_{k−1} τ (n − k + 1) / ((2n − k + 1) k).
    let mut ascending = vec![1.0f64; n + 1];
    for k in 1..=n {
        ascending[k] = ascending[k - 1] * tau * (n - k + 1) as f64 / ((2 * n - k + 1) * k) as f64;
    }
    let lead = ascending[n];
    let den: Vec<f64> = ascending.iter().rev().map(|c| c / lead).collect();
    let num: Vec<f64> = ascending
        .iter()
        .enumerate()
        .rev()
        .map(|(k, c)| if k % 2 == 1 { -c / lead } else { c / lead })
        .collect();
    if !(lead.is_finite() && lead != 0.0 && den.iter().chain(&num).all(|c| c.is_finite())) {
        return Err(LtiError::NonFiniteResult {
            what: format!("the Padé approximant of order {order} of the delay {tau} s"),
        });
    }
    Ok((Polynomial::new(&num), Polynomial::new(&den)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    #[test]
    fn first_order_pade() {
        // e^{−sτ} ≈ (1 − sτ/2)/(1 + sτ/2) = (s − 2/τ)/(s + 2/τ) · (−1)
        let (num, den) = pade(0.1, 1).unwrap();
        assert_eq!(den.coefficients(), &[1.0, 20.0]);
        assert_eq!(num.coefficients(), &[-1.0, 20.0]);
    }

    #[test]
    fn all_pass_and_accurate_at_low_frequency() {
        for order in 1..=MAX_PADE_ORDER {
            let (num, den) = pade(0.05, order).unwrap();
            for &w in &[0.1, 1.0, 10.0, 100.0] {
                let s = Complex64::new(0.0, w);
                let value = num.evaluate(s) / den.evaluate(s);
                assert!((value.norm() - 1.0).abs() < 1e-10);
            }
            let s = Complex64::new(0.0, 1.0);
            let exact = (-s * 0.05).exp();
            assert!((num.evaluate(s) / den.evaluate(s) - exact).norm() < 1e-3);
        }
    }

    #[test]
    fn preview_is_the_reciprocal() {
        let (n1, d1) = pade(0.3, 4).unwrap();
        let (n2, d2) = pade(-0.3, 4).unwrap();
        let s = Complex64::new(0.2, 1.7);
        let product = (n1.evaluate(s) / d1.evaluate(s)) * (n2.evaluate(s) / d2.evaluate(s));
        assert!((product - 1.0).norm() < 1e-12);
    }

    #[test]
    fn orders_out_of_range_are_refused() {
        assert!(pade(0.1, 0).is_err());
        assert!(pade(0.1, 11).is_err());
    }

    #[test]
    fn delays_beyond_double_precision_are_refused_not_returned_as_infinities() {
        assert!(matches!(
            pade(1e-300, 10),
            Err(LtiError::NonFiniteResult { .. })
        ));
        assert!(matches!(
            pade(1e300, 10),
            Err(LtiError::NonFiniteResult { .. })
        ));
        assert!(pade(1e3, 10).is_ok() && pade(1e-13, 10).is_ok());
    }
}
