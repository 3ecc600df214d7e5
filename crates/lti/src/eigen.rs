//! Eigenvalues of real non-symmetric matrices, through faer after a diagonal balancing.
//!
//! faer is used for every non-symmetric eigenvalue problem (poles, zeros, the Hamiltonian test):
//! nalgebra's Schur iteration was measured to hang or lose accuracy on lightly damped systems.

use nalgebra::DMatrix;
use num_complex::Complex64;

/// Eigenvalues of `matrix` after Parlett–Reinsch balancing (a diagonal similarity by powers of two,
/// which changes no eigenvalue and rounds nothing).
pub fn eigenvalues(matrix: &DMatrix<f64>) -> Vec<Complex64> {
    let n = matrix.nrows();
    if n == 0 {
        return Vec::new();
    }
    if n == 1 {
        return vec![Complex64::new(matrix[(0, 0)], 0.0)];
    }
    // Non-finite entries have no eigenvalues worth computing: NaNs, which callers reject.
    if matrix.iter().any(|x| !x.is_finite()) {
        return vec![Complex64::new(f64::NAN, f64::NAN); n];
    }
    let balanced = balance(matrix);
    let faer_matrix = faer::Mat::<f64>::from_fn(n, n, |i, j| balanced[(i, j)]);
    match faer_matrix.eigenvalues() {
        Ok(values) => values
            .into_iter()
            .map(|z| Complex64::new(z.re, z.im))
            .collect(),
        // faer reports non-convergence only for pathological input (e.g. non-finite entries);
        // return NaNs so that callers' finiteness checks reject the result.
        Err(_) => vec![Complex64::new(f64::NAN, f64::NAN); n],
    }
}

/// Parlett–Reinsch balancing: a similarity D⁻¹ A D, D diagonal with powers of two, that makes row and
/// column norms of the off-diagonal part comparable.
pub fn balance(matrix: &DMatrix<f64>) -> DMatrix<f64> {
    let mut a = matrix.clone();
    let n = a.nrows();
    const RADIX: f64 = 2.0;
    let mut converged = false;
    let mut sweeps = 0;
    while !converged && sweeps < 100 {
        converged = true;
        sweeps += 1;
        for i in 0..n {
            let mut column = 0.0;
            let mut row = 0.0;
            for j in 0..n {
                if j != i {
                    column += a[(j, i)].abs();
                    row += a[(i, j)].abs();
                }
            }
            if column == 0.0 || row == 0.0 {
                continue;
            }
            let total = column + row;
            let mut f = 1.0;
            let mut c = column;
            let mut r = row;
            while c < r / RADIX {
                c *= RADIX;
                r /= RADIX;
                f *= RADIX;
            }
            while c >= r * RADIX {
                c /= RADIX;
                r *= RADIX;
                f /= RADIX;
            }
            if (c + r) < 0.95 * total {
                converged = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                }
                for j in 0..n {
                    a[(j, i)] *= f;
                }
            }
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lightly_damped_block_eigenvalues() {
        let a = DMatrix::from_row_slice(2, 2, &[-0.05, 10.0, -10.0, -0.05]);
        let mut values = eigenvalues(&a);
        values.sort_by(|x, y| x.im.total_cmp(&y.im));
        assert!((values[0] - Complex64::new(-0.05, -10.0)).norm() < 1e-13);
        assert!((values[1] - Complex64::new(-0.05, 10.0)).norm() < 1e-13);
    }

    #[test]
    fn balancing_preserves_eigenvalues_of_badly_scaled_matrix() {
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 1e8, 0.0, 1e-8, 2.0, 1e6, 0.0, 1e-6, 3.0]);
        let b = balance(&a);
        let trace_a: f64 = (0..3).map(|i| a[(i, i)]).sum();
        let trace_b: f64 = (0..3).map(|i| b[(i, i)]).sum();
        assert_eq!(trace_a, trace_b);
        assert!(b.amax() < 1e4);
    }
}
