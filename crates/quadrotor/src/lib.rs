//! A simulated quadrotor fleet for shareguard: the paper's Crazyflie 2.0 target and its five
//! sources as 6-DOF rigid bodies with motors, drag, delays, noise and their baseline controllers.
//!
//! The per-axis linear behaviour the paper assumes (A2) is not built in: it is measured
//! (`identification`). Pure mathematics: no IO; randomness only from explicit seeds. SI units.

pub mod controllers;
pub mod delay;
pub mod design;
pub mod dynamics;
pub mod fleet;
pub mod hold;
pub mod identification;
pub mod motors;
pub mod robot;
pub mod simulation;

pub use fleet::{fleet, robot, Envelope, RobotSpec, ROBOT_NAMES};
pub use robot::AxisRobot;
pub use simulation::{Axis, Flight3, FlightError, Quadrotor, Reference3};
