//! Real polynomials with coefficients highest power first, `p(s) = c₀ sⁿ + c₁ sⁿ⁻¹ + … + cₙ`.
//!
//! Arithmetic never drops a coefficient because it is small relative to the others: Padé factors and
//! products of fast and slow poles span many orders of magnitude. Only *exact* leading zeros are removed.

use num_complex::Complex64;

use crate::eigen;

/// A real polynomial, highest power first. The zero polynomial is `[0.0]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Polynomial {
    coefficients: Vec<f64>,
}

impl Polynomial {
    /// Builds a polynomial from coefficients, highest power first; exact leading zeros are removed.
    pub fn new(coefficients: &[f64]) -> Self {
        let first_nonzero = coefficients.iter().position(|&c| c != 0.0);
        let coefficients = match first_nonzero {
            Some(start) => coefficients[start..].to_vec(),
            None => vec![0.0],
        };
        Self { coefficients }
    }

    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Self {
        Self::new(&[c])
    }

    /// The monic polynomial `∏ (s − rᵢ)` with real coefficients, from roots closed under conjugation.
    /// Conjugate pairs are multiplied as `s² − 2 Re(r) s + |r|²`, so the coefficients stay real exactly.
    pub fn from_roots(roots: &[Complex64]) -> Self {
        let mut product = Self::constant(1.0);
        for factor in real_factors(roots) {
            product = product.multiply(&Self::new(&factor));
        }
        product
    }

    /// Coefficients, highest power first.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// Degree; the zero polynomial has degree 0.
    pub fn degree(&self) -> usize {
        self.coefficients.len() - 1
    }

    pub fn is_zero(&self) -> bool {
        self.coefficients.len() == 1 && self.coefficients[0] == 0.0
    }

    /// Leading coefficient c₀.
    pub fn leading(&self) -> f64 {
        self.coefficients[0]
    }

    /// Value at s = 0.
    pub fn constant_term(&self) -> f64 {
        self.coefficients[self.coefficients.len() - 1]
    }

    pub fn is_finite(&self) -> bool {
        self.coefficients.iter().all(|c| c.is_finite())
    }

    /// p(z) by Horner's rule.
    pub fn evaluate(&self, z: Complex64) -> Complex64 {
        self.coefficients
            .iter()
            .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * z + c)
    }

    /// p(jω), with the even and odd powers each summed by a real Horner chain in ω².
    pub fn evaluate_imaginary_axis(&self, omega: f64) -> Complex64 {
        let w2 = omega * omega;
        let n = self.degree();
        // a_k, the coefficient of s^k, is coefficients[n − k]; (jω)^k = (−1)^⌊k/2⌋ j^(k mod 2) ω^k.
        let chain = |parity: usize| {
            let top = if n % 2 == parity {
                n
            } else if n >= 1 {
                n - 1
            } else {
                return 0.0;
            };
            if top % 2 != parity {
                return 0.0;
            }
            let mut acc = 0.0;
            let mut k = top as isize;
            while k >= 0 {
                let ku = k as usize;
                let sign = if (ku / 2) % 2 == 0 { 1.0 } else { -1.0 };
                acc = acc * w2 + sign * self.coefficients[n - ku];
                k -= 2;
            }
            acc
        };
        Complex64::new(chain(0), chain(1) * omega)
    }

    /// p(jω)/(jω)ⁿ = Σ cᵢ (jω)^(−i) (n the degree), by Horner in 1/(jω): finite for every large
    /// ω, where p(jω) itself overflows.
    pub fn evaluate_imaginary_axis_reversed(&self, omega: f64) -> Complex64 {
        let x = Complex64::new(0.0, -1.0 / omega);
        self.coefficients
            .iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * x + c)
    }

    /// The largest |cᵢ| (0 for the zero polynomial).
    pub fn max_abs_coefficient(&self) -> f64 {
        self.coefficients.iter().fold(0.0, |m, c| m.max(c.abs()))
    }

    /// An estimate of the relative error of a computed root `z` caused by rounding the
    /// coefficients (relative perturbations of size ε): min over m of
    /// (ε Σ|cᵢ||z|ⁱ / |p⁽ᵐ⁾(z)/m!|)^(1/m), the radius within which m roots may lie for such a
    /// perturbation. A simple, well-separated root gives about ε·κ; a root of multiplicity m about
    /// ε^(1/m). Relative to max(|z|, 1e-300); 0 for an exact zero root of trailing zeros.
    pub fn root_accuracy(&self, z: Complex64) -> f64 {
        let n = self.degree();
        if n == 0 || z == Complex64::new(0.0, 0.0) {
            return 0.0;
        }
        let r = z.norm();
        // Σ|cᵢ| rⁱ and the Taylor coefficients p⁽ᵐ⁾(z)/m! by repeated synthetic division.
        let scale = self
            .coefficients
            .iter()
            .fold(0.0f64, |acc, c| acc * r + c.abs());
        let mut taylor: Vec<Complex64> = self
            .coefficients
            .iter()
            .map(|&c| Complex64::new(c, 0.0))
            .collect();
        let mut best = f64::INFINITY;
        for m in 0..=n {
            // After pass m, taylor[n − m] holds p⁽ᵐ⁾(z)/m!.
            for i in 1..=n - m {
                taylor[i] = taylor[i] + taylor[i - 1] * z;
            }
            if m == 0 {
                continue;
            }
            let coefficient = taylor[n - m].norm();
            if coefficient > 0.0 {
                let radius = (f64::EPSILON * scale / coefficient).powf(1.0 / m as f64);
                best = best.min(radius);
            }
        }
        best / r.max(1e-300)
    }

    pub fn scale(&self, factor: f64) -> Self {
        Self::new(
            &self
                .coefficients
                .iter()
                .map(|c| c * factor)
                .collect::<Vec<_>>(),
        )
    }

    /// Product, with each coefficient summed by compensated (Neumaier) summation.
    pub fn multiply(&self, other: &Self) -> Self {
        let (a, b) = (&self.coefficients, &other.coefficients);
        let mut out = Vec::with_capacity(a.len() + b.len() - 1);
        for k in 0..a.len() + b.len() - 1 {
            let lo = k.saturating_sub(b.len() - 1);
            let hi = k.min(a.len() - 1);
            out.push(compensated_sum((lo..=hi).map(|i| a[i] * b[k - i])));
        }
        Self::new(&out)
    }

    /// `self + sign·other`, aligned on the constant term.
    fn combine(&self, other: &Self, sign: f64) -> Self {
        let n = self.coefficients.len().max(other.coefficients.len());
        let pad = |c: &[f64]| {
            let mut v = vec![0.0; n - c.len()];
            v.extend_from_slice(c);
            v
        };
        let (a, b) = (pad(&self.coefficients), pad(&other.coefficients));
        Self::new(
            &a.iter()
                .zip(&b)
                .map(|(x, y)| x + sign * y)
                .collect::<Vec<_>>(),
        )
    }

    pub fn add(&self, other: &Self) -> Self {
        self.combine(other, 1.0)
    }

    pub fn subtract(&self, other: &Self) -> Self {
        self.combine(other, -1.0)
    }

    /// p(−s): the coefficient of sᵏ changes sign for odd k.
    pub fn mirror(&self) -> Self {
        let n = self.degree();
        Self::new(
            &self
                .coefficients
                .iter()
                .enumerate()
                .map(|(i, &c)| if (n - i) % 2 == 1 { -c } else { c })
                .collect::<Vec<_>>(),
        )
    }

    /// Roots, by the eigenvalues of a balanced companion matrix of the scaled polynomial
    /// p(α z) (α equalising the extreme coefficients), each then polished by Newton's method on p.
    /// Exact zero trailing coefficients give exact zero roots. The zero polynomial has no roots.
    pub fn roots(&self) -> Vec<Complex64> {
        let c = &self.coefficients;
        if self.degree() == 0 {
            return Vec::new();
        }
        let trailing_zeros = c.iter().rev().take_while(|&&x| x == 0.0).count();
        let core = &c[..c.len() - trailing_zeros];
        let mut roots = vec![Complex64::new(0.0, 0.0); trailing_zeros];
        let n = core.len() - 1;
        if n == 0 {
            return roots;
        }
        if n == 1 {
            roots.push(Complex64::new(-core[1] / core[0], 0.0));
            return roots;
        }
        if n == 2 {
            roots.extend(quadratic_roots(core[0], core[1], core[2]));
            return roots;
        }
        // p(α z) = Σ c_i α^(n−i) z^(n−i); choose α = |c_n / c_0|^(1/n) so that the scaled
        // polynomial has equal extreme coefficients in magnitude.
        let alpha = (core[n] / core[0]).abs().powf(1.0 / n as f64);
        let alpha = if alpha.is_finite() && alpha > 0.0 {
            alpha
        } else {
            1.0
        };
        let mut scaled: Vec<f64> = Vec::with_capacity(n + 1);
        for (i, &ci) in core.iter().enumerate() {
            scaled.push(ci * alpha.powi((n - i) as i32));
        }
        let lead = scaled[0];
        let companion = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            if i == 0 {
                -scaled[j + 1] / lead
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        let eigenvalues = eigen::eigenvalues(&companion);
        let original = Polynomial::new(core);
        let derivative = original.derivative();
        for z in eigenvalues {
            let root = original.newton_polish(&derivative, z * alpha);
            roots.push(root);
        }
        conjugate_symmetrise(&mut roots);
        roots
    }

    /// dp/ds.
    pub fn derivative(&self) -> Self {
        let n = self.degree();
        if n == 0 {
            return Self::constant(0.0);
        }
        Self::new(
            &self.coefficients[..n]
                .iter()
                .enumerate()
                .map(|(i, &c)| c * (n - i) as f64)
                .collect::<Vec<_>>(),
        )
    }

    /// Newton steps from `z`, each accepted only while it reduces |p|.
    fn newton_polish(&self, derivative: &Self, mut z: Complex64) -> Complex64 {
        let mut residual = self.evaluate(z).norm();
        for _ in 0..8 {
            let slope = derivative.evaluate(z);
            if slope.norm() == 0.0 || residual == 0.0 {
                break;
            }
            let candidate = z - self.evaluate(z) / slope;
            let candidate_residual = self.evaluate(candidate).norm();
            if candidate_residual.is_nan() || candidate_residual >= residual {
                break;
            }
            z = candidate;
            residual = candidate_residual;
        }
        z
    }
}

/// Roots of a x² + b x + c without cancellation.
fn quadratic_roots(a: f64, b: f64, c: f64) -> [Complex64; 2] {
    let discriminant = b * b - 4.0 * a * c;
    if discriminant >= 0.0 {
        let sign = if b < 0.0 { -1.0 } else { 1.0 };
        let q = -0.5 * (b + sign * discriminant.sqrt());
        let r1 = q / a;
        let r2 = if q != 0.0 { c / q } else { 0.0 };
        [Complex64::new(r1, 0.0), Complex64::new(r2, 0.0)]
    } else {
        let re = -b / (2.0 * a);
        let im = (-discriminant).sqrt() / (2.0 * a).abs();
        [Complex64::new(re, im), Complex64::new(re, -im)]
    }
}

/// Makes a root list from a real polynomial exactly conjugate-symmetric: roots whose imaginary part
/// is negligible become real, the others are paired and given exactly conjugate values.
fn conjugate_symmetrise(roots: &mut [Complex64]) {
    let n = roots.len();
    let mut used = vec![false; n];
    for i in 0..n {
        if used[i] {
            continue;
        }
        let r = roots[i];
        if r.im.abs() <= 1e-14 * r.norm().max(f64::MIN_POSITIVE) {
            roots[i] = Complex64::new(r.re, 0.0);
            used[i] = true;
            continue;
        }
        let partner = (0..n).filter(|&j| j != i && !used[j]).min_by(|&a, &b| {
            (roots[a] - r.conj())
                .norm()
                .total_cmp(&(roots[b] - r.conj()).norm())
        });
        used[i] = true;
        match partner {
            Some(j) if roots[j].im * r.im < 0.0 => {
                let re = 0.5 * (r.re + roots[j].re);
                let im = 0.5 * (r.im.abs() + roots[j].im.abs());
                roots[i] = Complex64::new(re, im * r.im.signum());
                roots[j] = Complex64::new(re, -im * r.im.signum());
                used[j] = true;
            }
            _ => roots[i] = Complex64::new(r.re, 0.0),
        }
    }
}

/// Real first- and second-order factors (coefficients highest power first) of `∏ (s − rᵢ)`.
pub(crate) fn real_factors(roots: &[Complex64]) -> Vec<Vec<f64>> {
    let mut factors = Vec::new();
    let mut positive: Vec<Complex64> = Vec::new();
    for r in roots {
        if r.im == 0.0 {
            factors.push(vec![1.0, -r.re]);
        } else if r.im > 0.0 {
            positive.push(*r);
        }
    }
    for r in positive {
        factors.push(vec![1.0, -2.0 * r.re, r.norm_sqr()]);
    }
    factors
}

/// Neumaier's compensated summation.
fn compensated_sum(terms: impl Iterator<Item = f64>) -> f64 {
    let mut sum = 0.0f64;
    let mut compensation = 0.0f64;
    for t in terms {
        let s = sum + t;
        if sum.abs() >= t.abs() {
            compensation += (sum - s) + t;
        } else {
            compensation += (t - s) + sum;
        }
        sum = s;
    }
    sum + compensation
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn exact_leading_zeros_are_removed_but_small_coefficients_kept() {
        let p = Polynomial::new(&[0.0, 0.0, 1e-14, 1.0, 1e14]);
        assert_eq!(p.coefficients(), &[1e-14, 1.0, 1e14]);
        assert_eq!(p.degree(), 2);
        assert!(Polynomial::new(&[0.0, 0.0]).is_zero());
    }

    #[test]
    fn product_and_difference() {
        let a = Polynomial::new(&[1.0, 2.0]);
        let b = Polynomial::new(&[1.0, -2.0]);
        assert_eq!(a.multiply(&b).coefficients(), &[1.0, 0.0, -4.0]);
        assert_eq!(a.subtract(&b).coefficients(), &[4.0]);
        assert!(a.subtract(&a).is_zero());
        assert_eq!(
            a.add(&Polynomial::new(&[3.0, 0.0, 1.0])).coefficients(),
            &[3.0, 1.0, 3.0]
        );
    }

    #[test]
    fn imaginary_axis_evaluation_matches_horner() {
        let p = Polynomial::new(&[2.0, -3.0, 0.5, 7.0, -1.0, 4.0]);
        for &w in &[0.0, 0.3, 1.0, 2.7, 40.0] {
            let a = p.evaluate(Complex64::new(0.0, w));
            let b = p.evaluate_imaginary_axis(w);
            assert_relative_eq!(a.re, b.re, max_relative = 1e-12, epsilon = 1e-12);
            assert_relative_eq!(a.im, b.im, max_relative = 1e-12, epsilon = 1e-12);
        }
    }

    #[test]
    fn mirror_flips_odd_powers() {
        let p = Polynomial::new(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(p.mirror().coefficients(), &[-1.0, 2.0, -3.0, 4.0]);
    }

    #[test]
    fn roots_of_widely_scaled_polynomial() {
        // (s + 1e-3)(s + 1)(s + 1e3)(s² + 0.1 s + 100)
        let expected = [
            Complex64::new(-1e-3, 0.0),
            Complex64::new(-1.0, 0.0),
            Complex64::new(-1e3, 0.0),
            Complex64::new(-0.05, (100.0f64 - 0.0025).sqrt()),
            Complex64::new(-0.05, -(100.0f64 - 0.0025).sqrt()),
        ];
        let p = Polynomial::from_roots(&expected).scale(3.0);
        let roots = p.roots();
        assert_eq!(roots.len(), 5);
        for e in expected {
            let nearest = roots
                .iter()
                .map(|r| (r - e).norm() / e.norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-10, "root {e} missing: {roots:?}");
        }
    }

    #[test]
    fn roots_at_zero_and_quadratics() {
        let p = Polynomial::new(&[1.0, 3.0, 2.0, 0.0]);
        let mut roots: Vec<f64> = p.roots().iter().map(|r| r.re).collect();
        roots.sort_by(f64::total_cmp);
        assert_eq!(roots, vec![-2.0, -1.0, 0.0]);
        let q = Polynomial::new(&[1.0, 0.0, 4.0]).roots();
        assert_relative_eq!(q[0].im.abs(), 2.0, max_relative = 1e-15);
    }
}
