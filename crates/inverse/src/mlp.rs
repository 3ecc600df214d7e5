//! The network: a feed-forward MLP on the normalised window, two tanh hidden layers plus a linear
//! skip path, z = W₃ tanh(W₂ tanh(W₁x + b₁) + b₂) + b₃ + Sx. The skip path carries the (nearly
//! linear) inverse of the baseline, the hidden layers what is left. It sees only the window of the
//! desired output — no state — so the module is a fixed map from y_d to y_r, the G_s⁻¹ of the
//! analysis.
//!
//! Training uses burn ([`BurnMlp`]); the trained weights live in plain [`MlpWeights`] for
//! evaluation and the module file (evaluation is a few hundred multiply-adds per sample, cheaper
//! without a tensor runtime, and checked against burn's forward in the tests).

use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One dense layer, row-major weights `[inputs][outputs]` (burn's `Linear` layout).
#[derive(Clone, Debug, PartialEq)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

impl Dense {
    fn apply(&self, x: &[f32], out: &mut Vec<f32>, tanh: bool) {
        out.clear();
        out.extend_from_slice(&self.bias);
        for (i, xi) in x.iter().enumerate() {
            let row = &self.weight[i * self.outputs..(i + 1) * self.outputs];
            for (o, w) in out.iter_mut().zip(row) {
                *o += xi * w;
            }
        }
        if tanh {
            out.iter_mut().for_each(|v| *v = v.tanh());
        }
    }
}

/// The trained network's weights.
#[derive(Clone, Debug, PartialEq)]
pub struct MlpWeights {
    pub hidden1: Dense,
    pub hidden2: Dense,
    pub output: Dense,
    /// The linear skip path, one weight per input.
    pub skip: Vec<f32>,
}

impl MlpWeights {
    /// Seeded initialisation: uniform ±√(1/fan_in) (burn's default Kaiming-uniform scale for
    /// `Linear`), biases zero, skip path zero. Drawn from ChaCha8 so that the result depends on
    /// the seed only, not on burn's global generator or the thread.
    pub fn init(inputs: usize, hidden: usize, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut dense = |i: usize, o: usize| {
            let bound = (1.0 / i as f32).sqrt();
            Dense {
                inputs: i,
                outputs: o,
                weight: (0..i * o)
                    .map(|_| rng.random_range(-bound..bound))
                    .collect(),
                bias: vec![0.0; o],
            }
        };
        Self {
            hidden1: dense(inputs, hidden),
            hidden2: dense(hidden, hidden),
            output: dense(hidden, 1),
            skip: vec![0.0; inputs],
        }
    }

    pub fn inputs(&self) -> usize {
        self.hidden1.inputs
    }

    pub fn hidden(&self) -> usize {
        self.hidden1.outputs
    }

    /// The network's output for one normalised input row.
    pub fn forward(&self, x: &[f32], scratch: &mut (Vec<f32>, Vec<f32>, Vec<f32>)) -> f32 {
        let (a, b, c) = scratch;
        self.hidden1.apply(x, a, true);
        self.hidden2.apply(a, b, true);
        self.output.apply(b, c, false);
        c[0] + x.iter().zip(&self.skip).map(|(x, s)| x * s).sum::<f32>()
    }

    /// Every parameter, for checks.
    pub fn parameters(&self) -> impl Iterator<Item = f32> + '_ {
        [&self.hidden1, &self.hidden2, &self.output]
            .into_iter()
            .flat_map(|d| d.weight.iter().chain(&d.bias))
            .chain(&self.skip)
            .copied()
    }
}

/// The same network as a burn module, for training.
#[derive(Module, Debug)]
pub struct BurnMlp {
    pub hidden1: Linear,
    pub hidden2: Linear,
    pub output: Linear,
    pub skip: Linear,
}

fn linear(dense: &Dense, device: &Device) -> Linear {
    Linear {
        weight: Param::from_data(
            TensorData::new(dense.weight.clone(), [dense.inputs, dense.outputs]),
            device,
        ),
        bias: Some(Param::from_data(
            TensorData::new(dense.bias.clone(), [dense.outputs]),
            device,
        )),
    }
}

fn dense(linear: &Linear) -> Dense {
    let w = linear.weight.val();
    let [inputs, outputs] = w.dims();
    Dense {
        inputs,
        outputs,
        weight: w.into_data().try_to_vec::<f32>().expect("f32 weights"),
        bias: linear
            .bias
            .as_ref()
            .map(|b| b.val().into_data().try_to_vec::<f32>().expect("f32 bias"))
            .unwrap_or_else(|| vec![0.0; outputs]),
    }
}

impl BurnMlp {
    pub fn from_weights(weights: &MlpWeights, device: &Device) -> Self {
        let skip = Linear {
            weight: Param::from_data(
                TensorData::new(weights.skip.clone(), [weights.inputs(), 1]),
                device,
            ),
            bias: None,
        };
        Self {
            hidden1: linear(&weights.hidden1, device),
            hidden2: linear(&weights.hidden2, device),
            output: linear(&weights.output, device),
            skip,
        }
    }

    pub fn weights(&self) -> MlpWeights {
        MlpWeights {
            hidden1: dense(&self.hidden1),
            hidden2: dense(&self.hidden2),
            output: dense(&self.output),
            skip: dense(&self.skip).weight,
        }
    }

    /// Batch forward: `[batch, inputs]` → `[batch, 1]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let h = self.hidden1.forward(x.clone()).tanh();
        let h = self.hidden2.forward(h).tanh();
        self.output.forward(h) + self.skip.forward(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_forward_matches_burn() {
        let mut w = MlpWeights::init(6, 8, 5);
        w.skip = vec![0.1, -0.2, 0.3, 0.0, 0.5, -0.6];
        w.output.bias = vec![0.25];
        let device = Device::flex();
        let net = BurnMlp::from_weights(&w, &device);
        assert_eq!(net.weights(), w);
        let rows: Vec<f32> = (0..18).map(|k| (k as f32 * 0.37).sin()).collect();
        let out = net
            .forward(Tensor::<2>::from_data(
                TensorData::new(rows.clone(), [3, 6]),
                &device,
            ))
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        let mut scratch = Default::default();
        for (r, o) in rows.chunks(6).zip(&out) {
            let plain = w.forward(r, &mut scratch);
            assert!((plain - o).abs() < 1e-5, "{plain} vs {o}");
        }
        assert_eq!(MlpWeights::init(6, 8, 5), MlpWeights::init(6, 8, 5));
        assert_ne!(MlpWeights::init(6, 8, 5), MlpWeights::init(6, 8, 6));
    }
}
