//! The per-axis adapter: a quadrotor seen as the SISO baseline y_r → y_a of one axis (the others
//! hold 0), as Algorithm 1 flies it through `shareguard::robot::Robot`.

use shareguard::robot::{Robot, RobotError};

use crate::fleet::RobotSpec;
use crate::simulation::{Axis, FlightError, Quadrotor, Reference3};

/// One axis of a quadrotor; flights start in hover at (r(0), 0, 0) for x (likewise y, z).
#[derive(Clone, Debug)]
pub struct AxisRobot {
    quadrotor: Quadrotor,
    axis: Axis,
    name: String,
}

impl AxisRobot {
    pub fn new(spec: RobotSpec, axis: Axis, seed: u64) -> Result<Self, FlightError> {
        let name = format!("{}/{}", spec.name, axis.name());
        Ok(Self {
            quadrotor: Quadrotor::new(spec, seed)?,
            axis,
            name,
        })
    }

    pub fn axis(&self) -> Axis {
        self.axis
    }

    pub fn quadrotor(&self) -> &Quadrotor {
        &self.quadrotor
    }
}

impl Robot for AxisRobot {
    fn name(&self) -> &str {
        &self.name
    }

    fn run(&mut self, reference: &[f64], sample_period: f64) -> Result<Vec<f64>, RobotError> {
        let reference3 =
            Reference3::single_axis(self.axis, reference.to_vec(), sample_period, [0.0; 3]);
        let mut flight = self
            .quadrotor
            .fly(&reference3)
            .map_err(|e| RobotError::Refused {
                robot: self.name.clone(),
                message: e.to_string(),
            })?;
        Ok(std::mem::take(&mut flight.output[self.axis.index()]))
    }

    fn seconds_flown(&self) -> f64 {
        self.quadrotor.seconds_flown()
    }
}
