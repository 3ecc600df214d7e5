//! Seeded training of one axis's network: inputs and targets standardised on the training set,
//! mean-squared error, Adam, shuffled mini-batches, a held-out validation set, the learning rate
//! halved after `plateau` epochs without improvement and early stopping after `patience`; the
//! weights of the best validation epoch are kept.

use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor, TensorData};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::dataset::Pairs;
use crate::mlp::{BurnMlp, MlpWeights};
use crate::InverseError;

/// Hyperparameters of one training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    pub hidden: usize,
    pub batch: usize,
    pub learning_rate: f64,
    pub max_epochs: usize,
    /// Epochs without a better validation error before the learning rate is halved…
    pub plateau: usize,
    /// … and before training stops.
    pub patience: usize,
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            hidden: 32,
            batch: 256,
            learning_rate: 3e-3,
            max_epochs: 80,
            plateau: 4,
            patience: 10,
            seed: 0,
        }
    }
}

/// Per-feature affine normalisation x̃ = (x − mean)/std.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalisation {
    pub input_mean: Vec<f32>,
    pub input_std: Vec<f32>,
    pub target_mean: f32,
    pub target_std: f32,
}

fn mean_std(values: impl Iterator<Item = f32> + Clone) -> (f32, f32) {
    let n = values.clone().count().max(1) as f64;
    let mean = values.clone().map(f64::from).sum::<f64>() / n;
    let var = values.map(|v| (f64::from(v) - mean).powi(2)).sum::<f64>() / n;
    (mean as f32, (var.sqrt() as f32).max(1e-6))
}

impl Normalisation {
    pub fn fit(pairs: &Pairs) -> Self {
        let m = pairs.inputs;
        let (input_mean, input_std) = (0..m)
            .map(|j| mean_std(pairs.features.iter().skip(j).step_by(m).copied()))
            .unzip();
        let (target_mean, target_std) = mean_std(pairs.targets.iter().copied());
        Self {
            input_mean,
            input_std,
            target_mean,
            target_std,
        }
    }

    pub fn inputs(&self, row: &[f32], out: &mut Vec<f32>) {
        out.clear();
        out.extend(
            row.iter()
                .zip(&self.input_mean)
                .zip(&self.input_std)
                .map(|((x, m), s)| (x - m) / s),
        );
    }
}

/// What a training run gives.
#[derive(Clone, Debug, PartialEq)]
pub struct Trained {
    pub weights: MlpWeights,
    pub normalisation: Normalisation,
    /// RMS error of the offset on the validation and training pairs, m.
    pub validation_rmse_m: f64,
    pub train_rmse_m: f64,
    /// Epochs run and the best one.
    pub epochs: usize,
    pub best_epoch: usize,
}

/// The offset predicted for a raw feature row.
pub fn predict(
    weights: &MlpWeights,
    normalisation: &Normalisation,
    row: &[f32],
    scratch: &mut (Vec<f32>, Vec<f32>, Vec<f32>, Vec<f32>),
) -> f64 {
    let (x, a, b, c) = scratch;
    normalisation.inputs(row, x);
    let mut s = (std::mem::take(a), std::mem::take(b), std::mem::take(c));
    let z = weights.forward(x, &mut s);
    (*a, *b, *c) = s;
    f64::from(z * normalisation.target_std + normalisation.target_mean)
}

/// RMS error of `weights` on `pairs`, in the targets' units.
pub fn rmse(weights: &MlpWeights, normalisation: &Normalisation, pairs: &Pairs) -> f64 {
    let mut scratch = Default::default();
    let sum: f64 = pairs
        .features
        .chunks(pairs.inputs)
        .zip(&pairs.targets)
        .map(|(row, t)| {
            (predict(weights, normalisation, row, &mut scratch) - f64::from(*t)).powi(2)
        })
        .sum();
    (sum / pairs.len().max(1) as f64).sqrt()
}

/// Trains on `train`, stopping early on `validation`. Deterministic in `config.seed` (weights
/// initialised and batches shuffled from it; burn's own generator is never used).
pub fn train(
    train: &Pairs,
    validation: &Pairs,
    config: &TrainConfig,
) -> Result<Trained, InverseError> {
    if train.len() < config.batch || validation.is_empty() {
        return Err(InverseError::Config(format!(
            "too little data: {} training and {} validation pairs (need at least one batch of {})",
            train.len(),
            validation.len(),
            config.batch
        )));
    }
    if config.hidden == 0
        || config.batch == 0
        || !(config.learning_rate.is_finite() && config.learning_rate > 0.0)
    {
        return Err(InverseError::Config(
            "hidden width, batch and learning rate must be positive".into(),
        ));
    }
    let m = train.inputs;
    let normalisation = Normalisation::fit(train);
    let mut x = Vec::with_capacity(train.features.len());
    let mut row = Vec::with_capacity(m);
    for r in train.features.chunks(m) {
        normalisation.inputs(r, &mut row);
        x.extend_from_slice(&row);
    }
    let y: Vec<f32> = train
        .targets
        .iter()
        .map(|t| (t - normalisation.target_mean) / normalisation.target_std)
        .collect();

    let device = Device::flex().autodiff();
    let initial = MlpWeights::init(m, config.hidden, config.seed);
    let mut model = BurnMlp::from_weights(&initial, &device);
    let mut optimizer = AdamConfig::new().init();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed);
    let mut order: Vec<usize> = (0..train.len()).collect();
    let mut lr = config.learning_rate;
    let mut best = (f64::INFINITY, initial, 0usize);
    let mut since_best = 0;
    let mut epochs = 0;
    let batches = train.len() / config.batch;
    let (mut xb, mut yb) = (
        Vec::with_capacity(config.batch * m),
        Vec::with_capacity(config.batch),
    );
    for epoch in 1..=config.max_epochs {
        epochs = epoch;
        order.shuffle(&mut rng);
        for b in 0..batches {
            xb.clear();
            yb.clear();
            for &i in &order[b * config.batch..(b + 1) * config.batch] {
                xb.extend_from_slice(&x[i * m..(i + 1) * m]);
                yb.push(y[i]);
            }
            let input =
                Tensor::<2>::from_data(TensorData::new(xb.clone(), [config.batch, m]), &device);
            let target =
                Tensor::<2>::from_data(TensorData::new(yb.clone(), [config.batch, 1]), &device);
            let diff = model.forward(input) - target;
            let loss = (diff.clone() * diff).mean();
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            model = optimizer.step(lr, model, grads);
        }
        let weights = model.weights();
        let v = rmse(&weights, &normalisation, validation);
        if !v.is_finite() {
            return Err(InverseError::Training(format!(
                "validation error is not finite at epoch {epoch}"
            )));
        }
        if v < best.0 * (1.0 - 1e-4) {
            best = (v, weights, epoch);
            since_best = 0;
        } else {
            since_best += 1;
            if since_best >= config.patience {
                break;
            }
            if since_best % config.plateau == 0 {
                lr *= 0.5;
            }
        }
    }
    let (validation_rmse_m, weights, best_epoch) = best;
    let train_rmse_m = rmse(&weights, &normalisation, train);
    Ok(Trained {
        weights,
        normalisation,
        validation_rmse_m,
        train_rmse_m,
        epochs,
        best_epoch,
    })
}
