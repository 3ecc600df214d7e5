//! Transport delays as sample-delay lines: y_k = x_{k−n} for a delay of n samples, pre-filled with
//! the initial value (the system starts in steady state).

use std::collections::VecDeque;

#[derive(Clone, Debug)]
pub struct DelayLine<T: Copy> {
    buffer: VecDeque<T>,
}

impl<T: Copy> DelayLine<T> {
    /// A delay of `samples` samples, holding `initial` for the first `samples` outputs.
    pub fn new(samples: usize, initial: T) -> Self {
        Self {
            buffer: std::iter::repeat_n(initial, samples).collect(),
        }
    }

    /// Pushes x_k and returns x_{k−n} (x_k itself when n = 0).
    pub fn push(&mut self, x: T) -> T {
        self.buffer.push_back(x);
        // The buffer holds n + 1 ≥ 1 values here.
        self.buffer.pop_front().unwrap_or(x)
    }
}

#[cfg(test)]
mod tests {
    use super::DelayLine;

    #[test]
    fn delays_by_n_samples() {
        let mut d = DelayLine::new(2, 0.0);
        let out: Vec<f64> = (1..=5).map(|k| d.push(k as f64)).collect();
        assert_eq!(out, vec![0.0, 0.0, 1.0, 2.0, 3.0]);
        let mut z = DelayLine::new(0, 0.0);
        assert_eq!(z.push(4.0), 4.0);
    }
}
