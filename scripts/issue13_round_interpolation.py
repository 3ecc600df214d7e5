"""Issue 13, BENCHMARKS.md ("Session 7"): how much of the posterior's σ at an interior maximum
after `reproduce --seed 2`'s first round is interpolation and how much is the samples' noise.

The y axis' s2 pair after the round: its four samples (ω rad/s, f, standard error) and the GP's
fitted hyperparameters (Matérn 5/2, linear input, noise scale c = 1), as the estimator printed
them. Ordinary kriging (a constant mean with its own uncertainty, as
`GaussianProcess::with_mean_uncertainty`), with the samples' errors scaled down: the 3σ/μ left at
ω* = 2.187 rad/s when they are measured ever more precisely.

Run: python3 scripts/issue13_round_interpolation.py (numpy).
"""
import numpy as np

OMEGA = np.array([1.874, 0.625, 2.498, 1.249])
VALUE = np.array([0.04237, 0.01871, 0.04264, 0.03389])
ERROR = np.array([1.92e-4, 6.97e-4, 7.95e-4, 3.08e-4])
AMPLITUDE, LENGTH = 2.3267e-4, 1.448
OMEGA_STAR = 2.187


def matern52(a, b):
    r = np.sqrt(5.0) * np.abs(a[:, None] - b[None, :]) / LENGTH
    return AMPLITUDE * (1.0 + r + r * r / 3.0) * np.exp(-r)


def ordinary_kriging(errors, at):
    k = matern52(OMEGA, OMEGA) + np.diag(errors**2)
    inverse = np.linalg.inv(k)
    one = np.ones(len(OMEGA))
    weight = one @ inverse @ one
    level = (one @ inverse @ VALUE) / weight
    cross = matern52(at, OMEGA)
    mean = level + cross @ inverse @ (VALUE - level)
    variance = AMPLITUDE - np.sum(cross @ inverse * cross, axis=1)
    left = 1.0 - cross @ inverse @ one
    return mean, np.sqrt(variance + left * left / weight)


for scale in [1.0, 0.5, 0.25, 0.01]:
    mean, sigma = ordinary_kriging(ERROR * scale, np.array([OMEGA_STAR]))
    print(f"errors x {scale}: mu = {mean[0]:.5f}, 3 sigma / mu = {100 * 3 * sigma[0] / mean[0]:.2f} %")
