//! The supremum of |G(jω)| over a band W = [ω_min, ω_max], delays exact: a logarithmic grid (plus
//! caller-supplied candidate frequencies such as resonances) and golden-section refinement of the
//! largest local maxima.

use serde::Serialize;

use crate::hinf_norm::golden_section_max;
use crate::{log_space, FrequencyResponse, LtiError};

/// Default number of grid points; callers raise it for fast phase rotation (long delays).
pub const DEFAULT_GRID_POINTS: usize = 4000;

/// The most grid points one supremum evaluates (16 MB of frequencies and as many of values).
pub const MAX_GRID_POINTS: usize = 2_000_000;

/// Local maxima refined after the grid search.
const REFINED_MAXIMA: usize = 8;

/// sup over the band and where it is attained.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BandSupremum {
    pub value: f64,
    pub omega_rad_s: f64,
    pub band_low_rad_s: f64,
    pub band_high_rad_s: f64,
}

/// Checks a band: finite, 0 ≤ low < high.
pub fn check_band(low: f64, high: f64) -> Result<(), LtiError> {
    if !(low.is_finite() && high.is_finite() && low >= 0.0 && low < high) {
        return Err(LtiError::InvalidBand { low, high });
    }
    Ok(())
}

/// sup_{ω ∈ [low, high]} |G(jω)|, to about 1e-12 relative for peaks resolved by the grid or
/// listed in `candidates` (frequencies in rad/s; those outside the band are ignored). The grid has
/// `grid_points` points, from 16 to [`MAX_GRID_POINTS`]. The value is always finite: an infinite
/// |G(jω)| on the grid is [`LtiError::UnboundedResponse`]; points where |G(jω)| is not a number
/// (a removable 0/0) are left out, and a band with no finite point is
/// [`LtiError::NonFiniteResponse`].
pub fn band_supremum(
    system: &dyn FrequencyResponse,
    low: f64,
    high: f64,
    grid_points: usize,
    candidates: &[f64],
) -> Result<BandSupremum, LtiError> {
    check_band(low, high)?;
    let grid_points = grid_points.clamp(16, MAX_GRID_POINTS);
    let mut grid = if low > 0.0 {
        log_space(low, high, grid_points)
    } else {
        let mut g = vec![0.0];
        g.extend(log_space(high * 1e-6, high, grid_points - 1));
        g
    };
    grid.extend(
        candidates
            .iter()
            .copied()
            .filter(|w| *w >= low && *w <= high),
    );
    grid.retain(|w| w.is_finite() && *w >= low && *w <= high);
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let values: Vec<f64> = grid.iter().map(|&w| system.magnitude(w)).collect();
    if let Some(i) = values.iter().position(|v| v.is_infinite()) {
        return Err(LtiError::UnboundedResponse { omega: grid[i] });
    }
    // The finite points only, in order.
    let (grid, values): (Vec<f64>, Vec<f64>) = grid
        .into_iter()
        .zip(values)
        .filter(|(_, v)| v.is_finite())
        .unzip();
    if grid.is_empty() {
        return Err(LtiError::NonFiniteResponse { low, high });
    }

    // Local maxima of the grid, largest first.
    let mut maxima: Vec<usize> = (0..grid.len())
        .filter(|&i| {
            let left = i == 0 || values[i] >= values[i - 1];
            let right = i + 1 == grid.len() || values[i] >= values[i + 1];
            left && right
        })
        .collect();
    maxima.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    maxima.truncate(REFINED_MAXIMA);

    // The global grid maximum is always a local maximum, so `maxima` is not empty.
    let top = maxima.first().copied().unwrap_or(0);
    let mut best = (grid[top], values[top]);
    let magnitude = |w: f64| system.magnitude(w);
    for &i in &maxima {
        let a = if i == 0 { grid[0] } else { grid[i - 1] };
        let b = if i + 1 == grid.len() {
            grid[i]
        } else {
            grid[i + 1]
        };
        if a <= 0.0 || b <= a {
            continue;
        }
        let (w, value) = golden_section_max(&magnitude, a, b, 1e-14);
        if value.is_finite() && value > best.1 {
            best = (w, value);
        }
    }
    Ok(BandSupremum {
        value: best.1,
        omega_rad_s: best.0,
        band_low_rad_s: low,
        band_high_rad_s: high,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TransferFunction;
    use approx::assert_relative_eq;
    use num_complex::Complex64;

    #[test]
    fn resonance_inside_and_outside_the_band() {
        let g = TransferFunction::new(&[16.0], &[1.0, 0.4, 16.0], 0.0).unwrap();
        let zeta: f64 = 0.05;
        let inside = band_supremum(&g, 0.1, 20.0, DEFAULT_GRID_POINTS, &[]).unwrap();
        assert_relative_eq!(
            inside.value,
            1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt()),
            max_relative = 1e-12
        );
        let below = band_supremum(&g, 0.01, 1.0, DEFAULT_GRID_POINTS, &[]).unwrap();
        assert_relative_eq!(below.omega_rad_s, 1.0, max_relative = 1e-12);
        assert_relative_eq!(below.value, g.magnitude(1.0), max_relative = 1e-14);
    }

    #[test]
    fn band_including_zero() {
        let g = TransferFunction::new(&[1.0], &[1.0, 1.0], 0.0).unwrap();
        let result = band_supremum(&g, 0.0, 10.0, 100, &[]).unwrap();
        assert_eq!(result.omega_rad_s, 0.0);
        assert_eq!(result.value, 1.0);
    }

    #[test]
    fn bands_beyond_double_precision_give_a_finite_value_or_a_typed_error() {
        // Issue 11, item 1: the grid at 1e200 rad/s overflowed every |G(jω)| and the maxima were empty.
        let g = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        for (low, high) in [(1e200, 1e201), (1e300, 1e301), (1e307, 1.7e308)] {
            let result = band_supremum(&g, low, high, DEFAULT_GRID_POINTS, &[]).unwrap();
            assert!(result.value.is_finite() && result.value <= 2.0 / low);
        }
        let nan = |_: f64| Complex64::new(f64::NAN, 0.0);
        assert_eq!(
            band_supremum(&nan, 1.0, 2.0, 100, &[]),
            Err(LtiError::NonFiniteResponse {
                low: 1.0,
                high: 2.0
            })
        );
        let integrator = TransferFunction::new(&[1.0], &[1.0, 0.0], 0.0).unwrap();
        assert!(matches!(
            band_supremum(&integrator, 0.0, 1.0, 100, &[]),
            Err(LtiError::UnboundedResponse { omega }) if omega == 0.0
        ));
    }

    #[test]
    fn bad_bands_are_refused() {
        let g = TransferFunction::gain(1.0);
        assert!(band_supremum(&g, 2.0, 1.0, 100, &[]).is_err());
        assert!(band_supremum(&g, -1.0, 1.0, 100, &[]).is_err());
        assert!(band_supremum(&g, 0.0, f64::INFINITY, 100, &[]).is_err());
    }
}
