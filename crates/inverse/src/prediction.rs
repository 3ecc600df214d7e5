//! A source's module on a desired trajectory, predicted from the source's own side without a
//! flight: the module's reference y_r = M y_d is computed offline, and the source's output under it,
//! z = G_s y_r, is predicted by a model Ĝ_s identified on the baseline data the module was trained
//! on (`shareguard::identification`). This is the evidence of `shareguard::bound::module_bound`:
//! ẑ, the predicted residual ‖ẑ − y_d‖₂ and δ = [`MODEL_ERROR_FACTOR`]·ε‖y_r‖₂, ε the model's
//! held-out relative error (the assumption: the model errs on y_r by no more than that).

use serde::Serialize;
use shareguard::identification::{identify, IdentificationOptions, Identified, Segment};
use shareguard_lti::signal::two_norm;
use shareguard_quadrotor::{Axis, Reference3};

use crate::{Dataset, InverseError, InverseModule};

/// δ = `MODEL_ERROR_FACTOR`·ε‖y_r‖₂: ε is an average over the training data's spectrum, and on
/// one new sinusoid the error of the fleet's models reached 1.9 ε (s3/s5 x and y; 0.4–0.8 ε on
/// the others), on random LTI loops at most 1.29 ε (`crates/core/tests/identification.rs`).
pub const MODEL_ERROR_FACTOR: f64 = 2.0;

/// Ĝ_s per axis, identified from a robot's baseline dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct BaselineModel {
    pub robot: String,
    pub axes: [Identified; 3],
}

/// One axis of a prediction (units m, norms m·√s).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisPrediction {
    /// ẑ = Ĝ_s y_r, sampled like y_d.
    pub output: Vec<f64>,
    /// ‖ẑ − y_d‖₂, the predicted residual of the module on its own robot.
    pub residual: f64,
    /// δ = [`MODEL_ERROR_FACTOR`]·ε‖y_r‖₂, the model's error allowance on this y_r.
    pub model_error: f64,
}

/// Identifies every axis of a baseline dataset (reference → output, hover at the origin).
pub fn identify_baseline(
    dataset: &Dataset,
    options: &IdentificationOptions,
) -> Result<BaselineModel, InverseError> {
    let axis = |a: Axis| {
        let segments: Vec<Segment> = dataset
            .segments
            .iter()
            .map(|s| Segment {
                input: &s.reference[a.index()],
                output: &s.output[a.index()],
            })
            .collect();
        identify(&segments, dataset.sample_period_s, options).map_err(|e| {
            InverseError::Config(format!(
                "identifying {}'s baseline on {}: {e}",
                dataset.robot,
                a.name()
            ))
        })
    };
    Ok(BaselineModel {
        robot: dataset.robot.clone(),
        axes: [axis(Axis::X)?, axis(Axis::Y)?, axis(Axis::Z)?],
    })
}

impl BaselineModel {
    /// The module `module` (of this model's robot) on `desired`, predicted per axis.
    pub fn predict(
        &self,
        module: &InverseModule,
        desired: &Reference3,
    ) -> Result<[AxisPrediction; 3], InverseError> {
        if module.header.robot != self.robot {
            return Err(InverseError::Transfer(format!(
                "the module of {} cannot be predicted on the model of {}",
                module.header.robot, self.robot
            )));
        }
        let reference = module.references(desired)?;
        let dt = desired.sample_period_s;
        let axis = |a: Axis| {
            let i = a.index();
            let identified = &self.axes[i];
            if (identified.model.sample_period_s - dt).abs() > 1e-9 * dt {
                return Err(InverseError::Transfer(format!(
                    "the model of {} samples every {} s, the trajectory every {dt} s",
                    self.robot, identified.model.sample_period_s
                )));
            }
            let output = identified.model.simulate(&reference.axes[i]);
            let residual: Vec<f64> = output
                .iter()
                .zip(&desired.axes[i])
                .map(|(z, d)| z - d)
                .collect();
            Ok(AxisPrediction {
                residual: two_norm(&residual, dt),
                model_error: MODEL_ERROR_FACTOR
                    * identified.validation_error
                    * two_norm(&reference.axes[i], dt),
                output,
            })
        };
        Ok([axis(Axis::X)?, axis(Axis::Y)?, axis(Axis::Z)?])
    }
}
