//! Number formatting shared by the text reports.

use shareguard_lti::PeakFrequency;

pub use shareguard::text::significant;

/// A root list as `-1.2 ± 3.8j, -4`.
pub fn roots(values: &[[f64; 2]]) -> String {
    if values.is_empty() {
        return "none".into();
    }
    let mut parts = Vec::new();
    for &[re, im] in values {
        if im < 0.0 {
            continue;
        }
        if im == 0.0 {
            parts.push(significant(re, 6));
        } else {
            parts.push(format!("{} ± {}j", significant(re, 6), significant(im, 6)));
        }
    }
    parts.join(", ")
}

/// A peak frequency as `3.98999 rad/s`, `0 rad/s` or `∞`.
pub fn peak(p: &PeakFrequency) -> String {
    match p {
        PeakFrequency::Zero => "0 rad/s".into(),
        PeakFrequency::Finite(w) => format!("{} rad/s", significant(*w, 6)),
        PeakFrequency::Infinite => "∞".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(significant(0.6000000001, 6), "0.6");
        assert_eq!(significant(1.74714139453653, 9), "1.74714139");
        assert_eq!(significant(1234.5678, 6), "1234.57");
        assert_eq!(significant(1.5e-7, 3), "1.5e-7");
        assert_eq!(
            roots(&[[-1.2, 3.8], [-1.2, -3.8], [-4.0, 0.0]]),
            "-1.2 ± 3.8j, -4"
        );
    }
}
