//! State-space realisations ẋ = A x + B u, y = C x + D u of SISO rational transfer functions.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::{LtiError, TransferFunction};

/// A SISO state-space model (A n×n, B n×1, C 1×n stored as a column, D scalar).
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub c: DVector<f64>,
    pub d: f64,
}

/// A real first- or second-order factor: monic polynomial coefficients (highest first) and its roots.
#[derive(Clone, Debug)]
struct Factor {
    roots: Vec<Complex64>,
}

impl Factor {
    fn degree(&self) -> usize {
        self.roots.len()
    }

    /// Characteristic magnitude, for pairing zeros with nearby poles.
    fn magnitude(&self) -> f64 {
        self.roots.iter().map(|r| r.norm()).fold(0.0, f64::max)
    }

    /// Monic coefficients, highest power first.
    fn coefficients(&self) -> Vec<f64> {
        match self.roots.as_slice() {
            [] => vec![1.0],
            [r] => vec![1.0, -r.re],
            [r1, r2] if r1.im != 0.0 => vec![1.0, -2.0 * r1.re, r1.norm_sqr()],
            [r1, r2] => vec![1.0, -(r1.re + r2.re), r1.re * r2.re],
            _ => unreachable!("factors have degree at most two"),
        }
    }
}

impl StateSpace {
    /// A cascade realisation of a proper rational transfer function: one first- or second-order
    /// section per real pole or pole pair (complex pairs in real modal form [[σ, ω], [−ω, σ]]), each
    /// carrying the nearest zeros, connected in series. Built from poles and zeros rather than from
    /// the polynomial coefficients, it stays well conditioned where a companion form does not.
    pub fn from_transfer_function(tf: &TransferFunction) -> Result<Self, LtiError> {
        if tf.delay() != 0.0 {
            return Err(LtiError::DelayNotRational { delay: tf.delay() });
        }
        if !tf.is_proper() {
            return Err(LtiError::Improper {
                numerator_degree: tf.num().degree(),
                denominator_degree: tf.den().degree(),
            });
        }
        if tf.is_zero() || tf.den().degree() == 0 {
            let d = tf.high_frequency_gain().unwrap_or(0.0);
            return Ok(Self {
                a: DMatrix::zeros(0, 0),
                b: DVector::zeros(0),
                c: DVector::zeros(0),
                d,
            });
        }
        Ok(Self::from_roots(tf, &tf.poles(), &tf.zeros()))
    }

    /// The cascade realisation of a proper, delay-free, non-zero `tf` whose poles and zeros are
    /// already known (see [`StateSpace::from_transfer_function`]).
    pub(crate) fn from_roots(
        tf: &TransferFunction,
        poles: &[Complex64],
        zeros: &[Complex64],
    ) -> Self {
        let gain = tf.num().leading() / tf.den().leading();
        let mut pole_factors = factors(poles);
        let zero_factors = factors(zeros);
        let quadratic_zeros = zero_factors.iter().filter(|f| f.degree() == 2).count();
        // Merge pairs of real poles into quadratic sections until every quadratic zero factor has a
        // quadratic pole section (always possible, the system being proper).
        while pole_factors.iter().filter(|f| f.degree() == 2).count() < quadratic_zeros {
            let mut real: Vec<usize> = (0..pole_factors.len())
                .filter(|&i| pole_factors[i].degree() == 1)
                .collect();
            let (i, j) = (real.remove(0), real.remove(0));
            let merged = Factor {
                roots: vec![pole_factors[i].roots[0], pole_factors[j].roots[0]],
            };
            pole_factors.remove(j);
            pole_factors[i] = merged;
        }
        let mut assigned: Vec<Vec<Complex64>> = vec![Vec::new(); pole_factors.len()];
        let place = |zero: &Factor, assigned: &mut Vec<Vec<Complex64>>| {
            let best = (0..pole_factors.len())
                .filter(|&i| pole_factors[i].degree() - assigned[i].len() >= zero.degree())
                .min_by(|&a, &b| {
                    distance(&pole_factors[a], zero).total_cmp(&distance(&pole_factors[b], zero))
                })
                .expect("a proper system has room for every zero");
            assigned[best].extend_from_slice(&zero.roots);
        };
        for zero in zero_factors.iter().filter(|f| f.degree() == 2) {
            place(zero, &mut assigned);
        }
        for zero in zero_factors.iter().filter(|f| f.degree() == 1) {
            place(zero, &mut assigned);
        }
        let mut system: Option<Self> = None;
        for (pole, zeros) in pole_factors.iter().zip(assigned) {
            let section = section(pole, &Factor { roots: zeros });
            system = Some(match system {
                None => section,
                Some(previous) => previous.then(&section),
            });
        }
        let mut system = system.expect("at least one pole");
        system.c *= gain;
        system.d *= gain;
        system
    }

    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// C (sI − A)⁻¹ B + D at a complex point.
    pub fn evaluate(&self, s: Complex64) -> Complex64 {
        let n = self.order();
        if n == 0 {
            return Complex64::new(self.d, 0.0);
        }
        let m = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
            let diagonal = if i == j { s } else { Complex64::new(0.0, 0.0) };
            diagonal - self.a[(i, j)]
        });
        let b = self.b.map(|x| Complex64::new(x, 0.0));
        let x = m.lu().solve(&b).expect("s is not an eigenvalue of A");
        let c = self.c.map(|x| Complex64::new(x, 0.0));
        c.dot(&x) + self.d
    }

    /// The series connection `next ∘ self` (self's output drives next's input).
    pub fn then(&self, next: &Self) -> Self {
        let (n1, n2) = (self.order(), next.order());
        let mut a = DMatrix::zeros(n1 + n2, n1 + n2);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&next.a);
        a.view_mut((n1, 0), (n2, n1))
            .copy_from(&(&next.b * self.c.transpose()));
        let mut b = DVector::zeros(n1 + n2);
        b.rows_mut(0, n1).copy_from(&self.b);
        b.rows_mut(n1, n2).copy_from(&(&next.b * self.d));
        let mut c = DVector::zeros(n1 + n2);
        c.rows_mut(0, n1).copy_from(&(&self.c * next.d));
        c.rows_mut(n1, n2).copy_from(&next.c);
        Self {
            a,
            b,
            c,
            d: self.d * next.d,
        }
    }
}

fn distance(pole: &Factor, zero: &Factor) -> f64 {
    let (p, z) = (pole.magnitude().max(1e-300), zero.magnitude().max(1e-300));
    (p / z).ln().abs()
}

/// Groups roots closed under conjugation into real factors of degree one (real roots) and two
/// (conjugate pairs).
fn factors(roots: &[Complex64]) -> Vec<Factor> {
    let mut out = Vec::new();
    for r in roots {
        if r.im == 0.0 {
            out.push(Factor { roots: vec![*r] });
        } else if r.im > 0.0 {
            out.push(Factor {
                roots: vec![*r, r.conj()],
            });
        }
    }
    out
}

/// Realises ∏(s − zᵢ)/∏(s − pᵢ) for one pole factor of degree 1 or 2 and at most as many zeros.
fn section(pole: &Factor, zeros: &Factor) -> StateSpace {
    let den = pole.coefficients();
    let mut num = zeros.coefficients();
    while num.len() < den.len() {
        num.insert(0, 0.0);
    }
    // Strictly proper remainder r(s) = num(s) − d·den(s), with d = num's leading coefficient.
    let d = num[0];
    let remainder: Vec<f64> = num.iter().zip(&den).map(|(n, q)| n - d * q).collect();
    match pole.roots.as_slice() {
        [p] => StateSpace {
            a: DMatrix::from_element(1, 1, p.re),
            b: DVector::from_element(1, 1.0),
            c: DVector::from_element(1, remainder[1]),
            d,
        },
        [p, _] if p.im != 0.0 => {
            // A = [[σ, ω], [−ω, σ]], B = [0, 1]ᵀ: C(sI − A)⁻¹B = (c₂ s + c₁ ω − c₂ σ)/((s − σ)² + ω²).
            let (sigma, omega) = (p.re, p.im.abs());
            let (r1, r0) = (remainder[1], remainder[2]);
            StateSpace {
                a: DMatrix::from_row_slice(2, 2, &[sigma, omega, -omega, sigma]),
                b: DVector::from_column_slice(&[0.0, 1.0]),
                c: DVector::from_column_slice(&[(r0 + r1 * sigma) / omega, r1]),
                d,
            }
        }
        [p1, p2] => {
            // A = [[p₁, 0], [1, p₂]], B = [1, 0]ᵀ: C(sI − A)⁻¹B = (c₁ (s − p₂) + c₂)/((s − p₁)(s − p₂)).
            let (r1, r0) = (remainder[1], remainder[2]);
            StateSpace {
                a: DMatrix::from_row_slice(2, 2, &[p1.re, 0.0, 1.0, p2.re]),
                b: DVector::from_column_slice(&[1.0, 0.0]),
                c: DVector::from_column_slice(&[r1, r0 + r1 * p2.re]),
                d,
            }
        }
        _ => unreachable!("pole factors have degree one or two"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(tf: &TransferFunction) {
        check_within(tf, 1e-10);
    }

    fn check_within(tf: &TransferFunction, tolerance: f64) {
        let ss = StateSpace::from_transfer_function(tf).unwrap();
        assert_eq!(ss.order(), tf.den().degree());
        for s in [
            Complex64::new(0.0, 0.3),
            Complex64::new(0.1, 2.0),
            Complex64::new(-0.7, 11.0),
            Complex64::new(0.0, 1e3),
        ] {
            let expected = tf.evaluate(s);
            let got = ss.evaluate(s);
            assert!(
                (expected - got).norm() <= tolerance * expected.norm().max(1e-12),
                "{tf}: at {s}, {got} vs {expected}"
            );
        }
    }

    #[test]
    fn realisations_match_transfer_functions() {
        check(&TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.0).unwrap());
        check(&TransferFunction::new(&[2.0, 1.0], &[1.0, 1.0], 0.0).unwrap());
        // A triple pole is only known to ε^(1/3) from its polynomial: the realisation inherits it.
        check_within(
            &TransferFunction::new(&[1.0, 0.0, 4.0], &[1.0, 3.0, 3.0, 1.0], 0.0).unwrap(),
            1e-5,
        );
        check(
            &TransferFunction::new(&[3.0, 1.0, 2.0, 5.0], &[1.0, 0.5, 30.0, 4.0, 90.0], 0.0)
                .unwrap(),
        );
        check(&TransferFunction::new(&[1.0, 0.0, 0.0, 1.0], &[1.0, 6.0, 11.0, 6.0], 0.0).unwrap());
        check(
            &TransferFunction::new(&[1.0], &[1.0, -1.0], 0.1)
                .unwrap()
                .with_pade(5)
                .unwrap(),
        );
    }

    #[test]
    fn static_gain_and_delay() {
        let ss = StateSpace::from_transfer_function(&TransferFunction::gain(2.5)).unwrap();
        assert_eq!(ss.order(), 0);
        assert_eq!(ss.d, 2.5);
        let delayed = TransferFunction::new(&[1.0], &[1.0, 1.0], 0.1).unwrap();
        assert!(StateSpace::from_transfer_function(&delayed).is_err());
    }
}
