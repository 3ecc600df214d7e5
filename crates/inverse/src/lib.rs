//! Learned inverse-dynamics modules for the shareguard fleet (the paper's DNN inverse modules):
//! a dataset from the robot's baseline flight under a rich random reference
//! ([`dataset`]), one feed-forward MLP per axis trained with burn ([`mlp`], [`training`]), a
//! safetensors module file with a readable header ([`module_file`]), and the module pre-cascaded to
//! a robot's baseline ([`transfer`]).
//!
//! Pure computation: no IO, randomness only from explicit seeds.

pub mod certificate;
pub mod dataset;
pub mod mlp;
pub mod module_file;
pub mod prediction;
pub mod training;
pub mod transfer;

use rayon::prelude::*;
use serde::Serialize;
use shareguard_quadrotor::{Axis, FlightError, RobotSpec};

pub use dataset::{Dataset, Excitation, Window};
pub use training::{Normalisation, TrainConfig};

/// Why a module could not be built, read or used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InverseError {
    #[error(transparent)]
    Flight(#[from] FlightError),
    #[error("{0}")]
    Config(String),
    #[error("training failed: {0}")]
    Training(String),
    #[error("{0}")]
    ModuleFile(String),
    #[error("{0}")]
    Transfer(String),
}

/// The readable header of a module.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModuleHeader {
    /// The robot whose baseline the module inverts (`t`, `s1` … `s5`).
    pub robot: String,
    pub description: String,
    pub window: Window,
    /// Sample period of the references the module reads and writes, s; the window's samples are
    /// `window.step` of them apart.
    pub reference_sample_period_s: f64,
    /// Seconds of baseline flight in the training data.
    pub training_seconds: f64,
    pub seed: u64,
    pub hidden: usize,
}

impl ModuleHeader {
    /// The module's own sample period (the window's spacing), s.
    pub fn sample_period_s(&self) -> f64 {
        self.window.step as f64 * self.reference_sample_period_s
    }
}

/// One axis's trained network.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisModule {
    pub axis: Axis,
    pub weights: mlp::MlpWeights,
    pub normalisation: Normalisation,
    /// RMS error of the predicted offset r − y_d on held-out data, m.
    pub validation_rmse_m: f64,
    pub train_rmse_m: f64,
    pub epochs: usize,
    pub best_epoch: usize,
}

/// A robot's inverse module: one network per axis.
#[derive(Clone, Debug, PartialEq)]
pub struct InverseModule {
    pub header: ModuleHeader,
    pub axes: [AxisModule; 3],
}

/// Everything a training run needs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrainingPlan {
    pub excitation: Excitation,
    pub window: Window,
    pub config: TrainConfig,
    /// Fraction of each flight held out for validation.
    pub validation_fraction: f64,
    /// Every `stride`-th reference sample is a training pair.
    pub stride: usize,
}

impl Default for TrainingPlan {
    /// 400 s of flight; a window at 20 Hz of 1 s of past and 0.5 s of preview (20 past and 10
    /// future samples 0.05 s apart). The preview covers the baselines' delays (30 ms Crazyflie,
    /// 50 ms Parrot) and their lags: inverting a relative-degree-n loop needs y_d's first n
    /// derivatives at t + delay, which the window's differences give; 0.5 s is an eighth of the
    /// slowest loop's 2π/ω_n ≈ 4 s and a sixth of a period at 2 rad/s. The longer past serves the
    /// slow modes (the Crazyflie's integral action): measured on `t` over the five test
    /// trajectories flown from t = 0 (before flights started from hover), past/future 10/10 gave
    /// −90.2 %, 20/10 −90.7 %, 40/10 −91.7 %, 20/6 −90.6 %; `examples/window_choice.rs` compares
    /// windows on flights from hover.
    fn default() -> Self {
        Self {
            excitation: Excitation::default(),
            window: Window {
                past: 20,
                future: 10,
                step: 5,
            },
            config: TrainConfig::default(),
            validation_fraction: 0.2,
            stride: 5,
        }
    }
}

impl TrainingPlan {
    /// A reduced plan for tests: 120 s of flight, a narrower net and fewer epochs.
    pub fn quick() -> Self {
        let mut plan = Self::default();
        plan.excitation.seconds = 120.0;
        plan.excitation.segment_s = 40.0;
        plan.config.hidden = 16;
        plan.config.max_epochs = 30;
        plan
    }
}

/// Trains one axis on a dataset.
pub fn train_axis(
    dataset: &Dataset,
    axis: Axis,
    plan: &TrainingPlan,
    seed: u64,
) -> Result<AxisModule, InverseError> {
    let (train, validation) = dataset::pairs(
        dataset,
        axis,
        &plan.window,
        plan.validation_fraction,
        plan.stride,
    );
    let config = TrainConfig {
        seed: seed.wrapping_mul(31).wrapping_add(axis.index() as u64 + 1),
        ..plan.config.clone()
    };
    let t = training::train(&train, &validation, &config)?;
    Ok(AxisModule {
        axis,
        weights: t.weights,
        normalisation: t.normalisation,
        validation_rmse_m: t.validation_rmse_m,
        train_rmse_m: t.train_rmse_m,
        epochs: t.epochs,
        best_epoch: t.best_epoch,
    })
}

/// The module from a dataset already flown (the three axes in parallel).
pub fn train_module(
    spec: &RobotSpec,
    dataset: &Dataset,
    plan: &TrainingPlan,
    seed: u64,
    on_axis: &(dyn Fn(Axis) + Sync),
) -> Result<InverseModule, InverseError> {
    let axes: Vec<AxisModule> = Axis::ALL
        .par_iter()
        .map(|&axis| {
            let m = train_axis(dataset, axis, plan, seed);
            on_axis(axis);
            m
        })
        .collect::<Result<_, _>>()?;
    Ok(InverseModule {
        header: ModuleHeader {
            robot: spec.name.clone(),
            description: spec.description.clone(),
            window: plan.window,
            reference_sample_period_s: dataset.sample_period_s,
            training_seconds: dataset.seconds(),
            seed,
            hidden: plan.config.hidden,
        },
        axes: axes.try_into().expect("three axes"),
    })
}

/// Flies the excitation on `spec` and trains its module; deterministic in `seed`.
pub fn train_robot(
    spec: &RobotSpec,
    plan: &TrainingPlan,
    seed: u64,
    on_axis: &(dyn Fn(Axis) + Sync),
) -> Result<InverseModule, InverseError> {
    let dataset = dataset::collect(spec, &plan.excitation, seed)?;
    train_module(spec, &dataset, plan, seed, on_axis)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shareguard_quadrotor::fleet;

    #[test]
    fn module_file_round_trip() {
        let spec = fleet::robot("s1").unwrap();
        let mut plan = TrainingPlan::quick();
        plan.excitation.seconds = 40.0;
        plan.config.max_epochs = 2;
        let module = train_robot(&spec, &plan, 7, &|_| {}).unwrap();
        let bytes = module_file::to_bytes(&module);
        let back = module_file::from_bytes(&bytes).unwrap();
        assert_eq!(back.header, module.header);
        for (a, b) in back.axes.iter().zip(&module.axes) {
            assert_eq!(a.weights, b.weights);
            assert_eq!(a.normalisation, b.normalisation);
            assert_eq!(a.validation_rmse_m, b.validation_rmse_m);
        }
        // Readable header.
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        let text = std::str::from_utf8(&bytes[8..8 + n]).unwrap();
        assert!(text.contains("\"robot\": \"s1\"") && text.contains("x.validation_rmse_m"));
        // Malformed files name the field at fault.
        let e = module_file::from_bytes(&bytes[..100])
            .unwrap_err()
            .to_string();
        assert!(e.contains("header length"), "{e}");
        let mut broken = bytes.clone();
        let at = broken
            .windows(13)
            .position(|w| w == b"\"window_past\"")
            .unwrap();
        broken[at + 11] = b'X';
        let e = module_file::from_bytes(&broken).unwrap_err().to_string();
        assert!(e.contains("window_past"), "{e}");
        assert!(module_file::from_bytes(b"abc").is_err());
    }
}
