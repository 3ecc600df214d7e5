//! The evidence of one shared module's certificate on the fleet, for
//! `shareguard::soundness::certify`: per axis the estimate of Algorithm 1, the upper curve
//! U(ω) ≥ |E_t,s(jω)| (the GP's μ + 3σ on W, and below W the hold experiment's U_low when it was
//! flown), the spectrum of y_d against U, and, for a learned module, its predicted residual and the
//! spectrum of its predicted output ẑ (`crate::prediction`).

use shareguard::estimator::Estimator;
use shareguard::low_frequency::LowFrequencyBound;
use shareguard::soundness::{
    self, AxisEstimate, AxisEvidence, Evidence, ModuleEvidence, ModuleOrigin, Refusal,
};
use shareguard::spectral::BandSpectrum;
use shareguard_lti::signal::two_norm;
use shareguard_quadrotor::{Axis, Reference3};

use crate::prediction::AxisPrediction;

/// One axis' upper curve U(ω) for source `source` of `estimator`.
#[derive(Clone, Copy)]
pub struct AxisUpper<'a> {
    pub estimator: &'a Estimator,
    pub source: usize,
    /// U_low on [0, ω_min] from the hold experiments of the target and this source.
    pub low: Option<&'a LowFrequencyBound>,
}

impl AxisUpper<'_> {
    /// The band U covers, rad/s: [0, ω_max] with U_low, else the estimator's W.
    pub fn band(&self) -> (f64, f64) {
        let (low, high) = self.estimator.config().band;
        match self.low {
            Some(_) => (0.0, high),
            None => (low, high),
        }
    }

    /// U(ω): U_low below W, μ + 3σ on W (infinite where there is no evidence).
    pub fn at(&self, omega: f64) -> f64 {
        let (low, _) = self.estimator.config().band;
        match self.low {
            Some(bound) if omega < low => bound.upper_at(omega),
            _ => self
                .estimator
                .upper_band(self.source, omega)
                .unwrap_or(f64::INFINITY),
        }
    }

    /// Where U rests on measurements: the estimator's samples, and [0, ω_min] with U_low.
    pub fn support(&self) -> Vec<(f64, f64)> {
        let covered_below = self.low.map(|_| self.estimator.config().band.0);
        self.estimator.measured_support(self.source, covered_below)
    }

    fn estimate(&self) -> Option<AxisEstimate> {
        self.estimator.axis_estimate(self.source)
    }
}

/// The spectra of y_d's three axes on each band they are wanted on, computed once per trajectory.
pub struct DesiredSpectra {
    pub desired: Reference3,
    spectra: Vec<((f64, f64), [BandSpectrum; 3])>,
}

impl DesiredSpectra {
    /// y_d's spectra on every band in `bands` (rad/s).
    pub fn new(desired: &Reference3, bands: &[(f64, f64)]) -> Result<Self, Refusal> {
        let mut spectra = Vec::new();
        for &band in bands {
            if spectra.iter().any(|(b, _)| *b == band) {
                continue;
            }
            let axis = |a: Axis| {
                soundness::band_spectrum(
                    a.name(),
                    &desired.axes[a.index()],
                    desired.sample_period_s,
                    band,
                )
            };
            spectra.push((band, [axis(Axis::X)?, axis(Axis::Y)?, axis(Axis::Z)?]));
        }
        Ok(Self {
            desired: desired.clone(),
            spectra,
        })
    }

    fn on(&self, band: (f64, f64), axis: Axis) -> Option<&BandSpectrum> {
        self.spectra
            .iter()
            .find(|(b, _)| *b == band)
            .map(|(_, s)| &s[axis.index()])
    }
}

/// The evidence for sharing a module whose per-axis uppers are `uppers` (x, y, z), on the
/// trajectory of `desired`, against `baseline_error` = ‖e_t,b‖₂ when known. With `predicted`
/// (the module's own output predicted on y_d) the module counts as learned; without, as the
/// exact inverse.
pub fn pair_evidence(
    desired: &DesiredSpectra,
    uppers: &[AxisUpper; 3],
    predicted: Option<&[AxisPrediction; 3]>,
    baseline_error: Option<f64>,
) -> Result<Evidence, Refusal> {
    let dt = desired.desired.sample_period_s;
    let mut axes = Vec::with_capacity(3);
    for axis in Axis::ALL {
        let i = axis.index();
        let upper = uppers[i];
        let band = upper.band();
        let samples = &desired.desired.axes[i];
        let support = upper.support();
        let at = |w: f64| upper.at(w);
        let spectrum = match desired.on(band, axis) {
            Some(s) => soundness::spectrum_against(axis.name(), s, at, Some(&support))?,
            None => soundness::signal_spectrum(axis.name(), samples, dt, band, at, Some(&support))?,
        };
        let module = predicted
            .map(|p| -> Result<ModuleEvidence, Refusal> {
                let output = soundness::signal_spectrum(
                    axis.name(),
                    &p[i].output,
                    dt,
                    band,
                    at,
                    Some(&support),
                )?;
                Ok(ModuleEvidence {
                    origin: ModuleOrigin::Predicted,
                    residual: p[i].residual,
                    model_error: p[i].model_error,
                    output: Some(output),
                })
            })
            .transpose()?;
        axes.push(AxisEvidence {
            axis: axis.name().to_string(),
            desired_norm: two_norm(samples, dt),
            has_content: samples.iter().any(|v| *v != 0.0),
            estimate: upper.estimate(),
            band: upper.estimator.config().band,
            module,
            spectrum: Some(spectrum),
        });
    }
    Ok(Evidence {
        axes,
        baseline_error,
    })
}
