//! SISO transfer functions with a pure delay, G(s) = N(s)/D(s) · e^{−sτ}.

use num_complex::Complex64;

use crate::{delay, FrequencyResponse, LtiError, Polynomial};

/// Tolerance, relative to |p| (and absolutely near 0), under which a root's real part counts as zero.
pub const IMAGINARY_AXIS_TOLERANCE: f64 = 1e-10;

/// G(s) = N(s)/D(s) · e^{−sτ}, coefficients highest power first, delay τ in seconds.
///
/// A negative τ is a preview (it arises as the delay of an inverse). Constructed through
/// [`TransferFunction::new`], the system is proper with finite coefficients and a non-zero leading
/// denominator coefficient; [`TransferFunction::inverse`] may give an improper one.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    num: Polynomial,
    den: Polynomial,
    delay: f64,
}

impl TransferFunction {
    /// A validated, proper transfer function. Exact leading zeros of `num` are dropped; a zero leading
    /// coefficient of `den` is refused (it would silently lower the order the user wrote).
    pub fn new(num: &[f64], den: &[f64], delay: f64) -> Result<Self, LtiError> {
        let tf = Self::new_allow_improper(num, den, delay)?;
        if !tf.is_proper() {
            return Err(LtiError::Improper {
                numerator_degree: tf.num.degree(),
                denominator_degree: tf.den.degree(),
            });
        }
        Ok(tf)
    }

    /// As [`TransferFunction::new`] but accepting an improper system (an inverse).
    pub fn new_allow_improper(num: &[f64], den: &[f64], delay: f64) -> Result<Self, LtiError> {
        if num.is_empty() {
            return Err(LtiError::EmptyCoefficients {
                what: "numerator".into(),
            });
        }
        if den.is_empty() {
            return Err(LtiError::EmptyCoefficients {
                what: "denominator".into(),
            });
        }
        if let Some(i) = num.iter().position(|c| !c.is_finite()) {
            return Err(LtiError::NonFinite {
                what: format!("numerator coefficient {} ({})", i + 1, num[i]),
            });
        }
        if let Some(i) = den.iter().position(|c| !c.is_finite()) {
            return Err(LtiError::NonFinite {
                what: format!("denominator coefficient {} ({})", i + 1, den[i]),
            });
        }
        if !delay.is_finite() {
            return Err(LtiError::NonFinite {
                what: format!("delay ({delay})"),
            });
        }
        if den[0] == 0.0 {
            return Err(LtiError::ZeroLeadingDenominator);
        }
        Ok(Self::from_polynomials(
            Polynomial::new(num),
            Polynomial::new(den),
            delay,
        ))
    }

    /// Internal constructor from polynomials already known to be finite with a non-zero denominator.
    pub(crate) fn from_polynomials(num: Polynomial, den: Polynomial, delay: f64) -> Self {
        Self { num, den, delay }
    }

    /// The constant gain `k`.
    pub fn gain(k: f64) -> Self {
        Self::from_polynomials(Polynomial::constant(k), Polynomial::constant(1.0), 0.0)
    }

    pub fn num(&self) -> &Polynomial {
        &self.num
    }

    pub fn den(&self) -> &Polynomial {
        &self.den
    }

    /// Pure delay τ in seconds (negative: a preview).
    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// The same rational part without the delay.
    pub fn rational_part(&self) -> Self {
        Self::from_polynomials(self.num.clone(), self.den.clone(), 0.0)
    }

    pub fn is_zero(&self) -> bool {
        self.num.is_zero()
    }

    /// G(s) at a complex point, delay included.
    pub fn evaluate(&self, s: Complex64) -> Complex64 {
        let rational = self.num.evaluate(s) / self.den.evaluate(s);
        if self.delay == 0.0 {
            rational
        } else {
            rational * (-s * self.delay).exp()
        }
    }

    /// N(jω)/D(jω), without the delay. Where N(jω) or D(jω) overflows (large ω, high degree), the
    /// ratio is evaluated as (jω)^(deg N − deg D) · Ñ(1/jω)/D̃(1/jω) with the reversed polynomials,
    /// which stays finite.
    pub fn rational_response(&self, omega: f64) -> Complex64 {
        let (n, d) = (
            self.num.evaluate_imaginary_axis(omega),
            self.den.evaluate_imaginary_axis(omega),
        );
        if d == Complex64::new(0.0, 0.0) && n != d {
            // A pole exactly at jω: |G| is infinite (n / d would be NaN).
            return Complex64::new(f64::INFINITY, 0.0);
        }
        if (n.is_finite() && d.is_finite()) || !omega.is_finite() || omega == 0.0 {
            return n / d;
        }
        let ratio = self.num.evaluate_imaginary_axis_reversed(omega)
            / self.den.evaluate_imaginary_axis_reversed(omega);
        let r = self.num.degree() as i32 - self.den.degree() as i32;
        // j^r with r mod 4, times ω^r.
        let j_power = match r.rem_euclid(4) {
            0 => Complex64::new(1.0, 0.0),
            1 => Complex64::new(0.0, 1.0),
            2 => Complex64::new(-1.0, 0.0),
            _ => Complex64::new(0.0, -1.0),
        };
        ratio * j_power * omega.powi(r)
    }

    /// The same system with numerator and denominator scaled by one power of two so that the
    /// largest coefficient lies in [0.5, 1): G is unchanged, exactly (no rounding), and products
    /// of several such systems stay far from overflow.
    pub fn normalized(&self) -> Self {
        let largest = self
            .num
            .max_abs_coefficient()
            .max(self.den.max_abs_coefficient());
        if !(largest.is_finite() && largest > 0.0) {
            return self.clone();
        }
        let exponent = largest.log2().floor() as i32 + 1;
        if exponent == 0 {
            return self.clone();
        }
        let factor = 2f64.powi(-exponent);
        if factor == 0.0 || !factor.is_finite() {
            return self.clone();
        }
        Self::from_polynomials(self.num.scale(factor), self.den.scale(factor), self.delay)
    }

    /// The worst estimated relative accuracy of the computed poles (see
    /// [`Polynomial::root_accuracy`]): about ε for simple, well-separated poles, ε^(1/m) for a
    /// pole of multiplicity m.
    pub fn pole_accuracy(&self) -> f64 {
        worst_accuracy(&self.den, &self.poles())
    }

    /// As [`TransferFunction::pole_accuracy`], for the zeros (0 without zeros).
    pub fn zero_accuracy(&self) -> f64 {
        if self.is_zero() {
            return 0.0;
        }
        worst_accuracy(&self.num, &self.zeros())
    }

    /// Relative degree r = deg D − deg N (negative when improper). The zero system counts deg N = 0.
    pub fn relative_degree(&self) -> isize {
        self.den.degree() as isize - self.num.degree() as isize
    }

    pub fn is_proper(&self) -> bool {
        self.relative_degree() >= 0 || self.is_zero()
    }

    pub fn is_strictly_proper(&self) -> bool {
        self.relative_degree() > 0 || self.is_zero()
    }

    /// Roots of D.
    pub fn poles(&self) -> Vec<Complex64> {
        sorted(self.den.roots())
    }

    /// Roots of N (none for the zero system).
    pub fn zeros(&self) -> Vec<Complex64> {
        if self.is_zero() {
            Vec::new()
        } else {
            sorted(self.num.roots())
        }
    }

    /// Every pole strictly in the open left half-plane.
    pub fn is_stable(&self) -> bool {
        self.poles()
            .iter()
            .all(|p| p.re < 0.0 && !on_imaginary_axis(*p))
    }

    /// Every zero strictly in the open left half-plane (so that the inverse's rational part is stable).
    pub fn is_minimum_phase(&self) -> bool {
        !self.is_zero()
            && self
                .zeros()
                .iter()
                .all(|z| z.re < 0.0 && !on_imaginary_axis(*z))
    }

    /// Poles on the imaginary axis (within [`IMAGINARY_AXIS_TOLERANCE`]).
    pub fn imaginary_axis_poles(&self) -> Vec<Complex64> {
        self.poles()
            .into_iter()
            .filter(|p| on_imaginary_axis(*p))
            .collect()
    }

    /// G(0) = N(0)/D(0); `None` with a pole at the origin.
    pub fn dc_gain(&self) -> Option<f64> {
        let d = self.den.constant_term();
        (d != 0.0).then(|| self.num.constant_term() / d)
    }

    /// lim_{ω→∞} of the rational part: the feed-through D of a realisation. `None` when improper.
    pub fn high_frequency_gain(&self) -> Option<f64> {
        match self.relative_degree() {
            0 => Some(self.num.leading() / self.den.leading()),
            r if r > 0 || self.is_zero() => Some(0.0),
            _ => None,
        }
    }

    /// Series connection `other · self` (order does not matter for SISO); delays add.
    pub fn series(&self, other: &Self) -> Self {
        Self::from_polynomials(
            self.num.multiply(&other.num),
            self.den.multiply(&other.den),
            self.delay + other.delay,
        )
    }

    /// G⁻¹ = D/N · e^{+sτ}; improper when G is strictly proper.
    pub fn inverse(&self) -> Result<Self, LtiError> {
        if self.is_zero() {
            return Err(LtiError::ZeroSystemInverse);
        }
        Ok(Self::from_polynomials(
            self.den.clone(),
            self.num.clone(),
            -self.delay,
        ))
    }

    /// `self − other`, over the common denominator D₁D₂; the delays must be equal.
    pub fn difference(&self, other: &Self) -> Result<Self, LtiError> {
        if self.delay != other.delay {
            return Err(LtiError::DelayMismatch {
                left: self.delay,
                right: other.delay,
            });
        }
        let num = if self.den == other.den {
            self.num.subtract(&other.num)
        } else {
            self.num
                .multiply(&other.den)
                .subtract(&other.num.multiply(&self.den))
        };
        let den = if self.den == other.den {
            self.den.clone()
        } else {
            self.den.multiply(&other.den)
        };
        Ok(Self::from_polynomials(num, den, self.delay))
    }

    /// The rational system with the delay replaced by its Padé approximant of `order`.
    pub fn with_pade(&self, order: usize) -> Result<Self, LtiError> {
        if self.delay == 0.0 {
            return Ok(self.clone());
        }
        let (pade_num, pade_den) = delay::pade(self.delay, order)?;
        Ok(Self::from_polynomials(
            self.num.multiply(&pade_num),
            self.den.multiply(&pade_den),
            0.0,
        ))
    }
}

impl FrequencyResponse for TransferFunction {
    fn frequency_response(&self, omega: f64) -> Complex64 {
        let rational = self.rational_response(omega);
        if self.delay == 0.0 {
            rational
        } else {
            rational * Complex64::from_polar(1.0, -omega * self.delay)
        }
    }
}

impl std::fmt::Display for TransferFunction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "({}) / ({})",
            format_polynomial(&self.num),
            format_polynomial(&self.den)
        )?;
        if self.delay != 0.0 {
            write!(f, " · exp(−{} s)", self.delay)?;
        }
        Ok(())
    }
}

/// `2 s^2 + 0.5 s + 1`, in the variable s.
pub fn format_polynomial(p: &Polynomial) -> String {
    let n = p.degree();
    let mut out = String::new();
    for (i, &c) in p.coefficients().iter().enumerate() {
        let power = n - i;
        if c == 0.0 && n > 0 {
            continue;
        }
        let magnitude = c.abs();
        if out.is_empty() {
            if c < 0.0 {
                out.push('-');
            }
        } else {
            out.push_str(if c < 0.0 { " - " } else { " + " });
        }
        let show_coefficient = magnitude != 1.0 || power == 0;
        if show_coefficient {
            out.push_str(&format!("{magnitude}"));
        }
        match power {
            0 => {}
            1 => out.push_str(if show_coefficient { " s" } else { "s" }),
            k => out.push_str(&format!("{}s^{k}", if show_coefficient { " " } else { "" })),
        }
    }
    out
}

/// Whether a root lies on the imaginary axis, relative to its magnitude.
pub fn on_imaginary_axis(z: Complex64) -> bool {
    z.re.abs() <= IMAGINARY_AXIS_TOLERANCE * z.norm().max(1e-300) || z.norm() == 0.0
}

fn worst_accuracy(p: &Polynomial, roots: &[Complex64]) -> f64 {
    roots
        .iter()
        .map(|z| p.root_accuracy(*z))
        .fold(0.0, |worst, a| {
            if a.is_nan() {
                f64::INFINITY
            } else {
                worst.max(a)
            }
        })
}

/// Roots sorted by real part, then imaginary part, for stable output.
fn sorted(mut roots: Vec<Complex64>) -> Vec<Complex64> {
    roots.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    roots
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn validation_refuses_bad_input() {
        assert!(matches!(
            TransferFunction::new(&[1.0, 0.0, 0.0], &[1.0, 1.0], 0.0),
            Err(LtiError::Improper { .. })
        ));
        assert!(matches!(
            TransferFunction::new(&[1.0], &[0.0, 1.0], 0.0),
            Err(LtiError::ZeroLeadingDenominator)
        ));
        assert!(matches!(
            TransferFunction::new(&[f64::NAN], &[1.0, 1.0], 0.0),
            Err(LtiError::NonFinite { .. })
        ));
        assert!(TransferFunction::new(&[1.0], &[1.0, 1.0], f64::INFINITY).is_err());
        assert!(TransferFunction::new(&[0.0, 2.0], &[1.0, 1.0], 0.0).is_ok());
    }

    #[test]
    fn second_order_properties() {
        let g = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        assert_eq!(g.relative_degree(), 2);
        assert!(g.is_stable());
        assert!(g.is_minimum_phase());
        assert_eq!(g.dc_gain(), Some(1.0));
        let poles = g.poles();
        assert_relative_eq!(poles[0].re, -1.2, max_relative = 1e-14);
        assert_relative_eq!(poles[1].im, (16.0f64 - 1.44).sqrt(), max_relative = 1e-14);
        // The delay rotates the phase, not the magnitude.
        let w = 3.0;
        let with_delay = g.frequency_response(w);
        let without = g.rational_response(w);
        assert_relative_eq!(with_delay.norm(), without.norm(), max_relative = 1e-14);
        assert_relative_eq!(
            (with_delay / without).arg(),
            -w * 0.02,
            max_relative = 1e-12
        );
    }

    #[test]
    fn series_inverse_difference() {
        let g = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.1).unwrap();
        let inverse = g.inverse().unwrap();
        assert_eq!(inverse.delay(), -0.1);
        assert!(!inverse.is_proper());
        let identity = inverse.series(&g);
        let s = Complex64::new(0.3, 2.0);
        assert_relative_eq!((identity.evaluate(s) - 1.0).norm(), 0.0, epsilon = 1e-14);
        let h = TransferFunction::new(&[2.0], &[1.0, 3.0], 0.1).unwrap();
        let d = g.difference(&h).unwrap();
        assert_relative_eq!(
            (d.evaluate(s) - (g.evaluate(s) - h.evaluate(s))).norm(),
            0.0,
            epsilon = 1e-14
        );
        assert!(g.difference(&g.rational_part()).is_err());
        assert!(g.difference(&g).unwrap().is_zero());
    }

    #[test]
    fn non_minimum_phase_and_unstable_are_detected() {
        let g = TransferFunction::new(&[-1.0, 1.0], &[1.0, 2.0, 1.0], 0.0).unwrap();
        assert!(g.is_stable());
        assert!(!g.is_minimum_phase());
        let u = TransferFunction::new(&[1.0], &[1.0, -1.0], 0.0).unwrap();
        assert!(!u.is_stable());
        let integrator = TransferFunction::new(&[1.0], &[1.0, 0.0], 0.0).unwrap();
        assert_eq!(integrator.imaginary_axis_poles().len(), 1);
        assert_eq!(integrator.dc_gain(), None);
    }

    #[test]
    fn formatting() {
        let g = TransferFunction::new(&[16.0], &[1.0, -2.4, 16.0], 0.02).unwrap();
        assert_eq!(g.to_string(), "(16) / (s^2 - 2.4 s + 16) · exp(−0.02 s)");
    }
}
