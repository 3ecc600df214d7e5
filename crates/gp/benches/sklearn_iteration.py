#!/usr/bin/env python3
"""Reference timing of ONE Bayesian-optimisation iteration with scikit-learn (crates/gp bench).

One iteration, for N sources with K = 20 samples each:

  for each source n:
      c_n = mean(y_n)
      fit GaussianProcessRegressor(
              ConstantKernel(a0, var(y_n) * [1e-4, 1e3])
              * Matern(1.0, [1e-2, 1e2], nu=2.5)
              + WhiteKernel(1e-4, [1e-8, 1e-1]),
              alpha=0.0, n_restarts_optimizer=3, normalize_y=False,
              random_state=n)
          on (x_k = log omega_k, y_n,k - c_n),   a0 = var(y_n)
      on a grid of 1000 points u in [log 0.1, log 20]:
          mu, s = predict(u, return_std=True); mu += c_n
          sigma   = sqrt(max(s^2 - fitted WhiteKernel noise, 0))   (latent std)
          f_max   = max_k y_n,k
          z       = (mu - f_max) / sigma
          EI_n(u) = (mu - f_max) Phi(z) + sigma phi(z)   (= max(mu - f_max, 0) where sigma == 0)
  alpha(u) = max_n EI_n(u);  u_next = argmax_u alpha(u)

Synthetic data (deterministic, np.random.default_rng(20261216), generated
outside the timed region): f_n(omega) = |G_n(j omega)^-1 G_t(j omega) - 1|
with G_n = 1/(tau_n s + 1), tau_n ~ U[0.05, 1], G_t = 1/(0.3 s + 1); one
shared set of K = 20 frequencies omega_k log-uniform in [0.1, 20] (sorted);
y_n,k = f_n(omega_k) + N(0, 0.01^2).

Timing: timeit.repeat(number=1); median over >= 5 repeats for N = 5 (default
7) and >= 2 repeats for N = 1000 (default 2), reported in milliseconds per
iteration.  ConvergenceWarnings are silenced.  BLAS/OpenMP thread pools are
limited to 1 thread with threadpoolctl (``--blas-threads 0`` keeps the library
default): the matrices are 20x20, so extra threads cannot help, and on a small
shared machine multi-threaded OpenBLAS made the timings several times slower
and very noisy.  The loop itself is sequential (one process, no joblib).
The machine should otherwise be idle; the script prints each repeat so that
interference is visible.

Usage:
    pip install scikit-learn    # numpy, scipy
    python3 crates/gp/benches/sklearn_iteration.py            # human-readable
    python3 crates/gp/benches/sklearn_iteration.py --json     # {"n5_ms": ..., "n1000_ms": ...}
"""

import argparse
import json
import os
import platform
import statistics
import timeit
import warnings

import numpy as np
import scipy
import sklearn
from scipy.stats import norm
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
from threadpoolctl import threadpool_info, threadpool_limits

K_SAMPLES = 20
GRID = np.linspace(np.log(0.1), np.log(20.0), 1000)
GRID_X = GRID[:, None]
TAU_T = 0.3
AMP_REL = (1e-4, 1e3)
ELL_BOUNDS = (1e-2, 1e2)
NOISE_BOUNDS = (1e-8, 1e-1)


def make_data(n_sources, seed=20261216):
    rng = np.random.default_rng(seed)
    omega = np.sort(np.exp(rng.uniform(np.log(0.1), np.log(20.0), K_SAMPLES)))
    tau = rng.uniform(0.05, 1.0, n_sources)
    s = 1j * omega[None, :]
    # G_n^-1 G_t - 1 = (tau_n s + 1) / (0.3 s + 1) - 1
    f = np.abs((tau[:, None] * s + 1.0) / (TAU_T * s + 1.0) - 1.0)
    y = f + rng.normal(0.0, 0.01, f.shape)
    return np.log(omega)[:, None], y


def make_kernel(v):
    ba = (AMP_REL[0] * v, AMP_REL[1] * v)
    return (ConstantKernel(float(np.clip(v, *ba)), ba) * Matern(1.0, ELL_BOUNDS, nu=2.5)
            + WhiteKernel(1e-4, NOISE_BOUNDS))


def iteration(x, y):
    best = np.full(GRID.shape, -np.inf)
    for n in range(y.shape[0]):
        yn = y[n]
        c = yn.mean()
        gpr = GaussianProcessRegressor(kernel=make_kernel(float(np.var(yn))), alpha=0.0,
                                       n_restarts_optimizer=3, normalize_y=False, random_state=n)
        gpr.fit(x, yn - c)
        mu, std = gpr.predict(GRID_X, return_std=True)
        mu = mu + c
        noise = gpr.kernel_.k2.noise_level
        sigma = np.sqrt(np.maximum(std * std - noise, 0.0))
        imp = mu - yn.max()
        pos = sigma > 0.0
        z = np.where(pos, imp / np.where(pos, sigma, 1.0), 0.0)
        ei = np.where(pos, imp * norm.cdf(z) + sigma * norm.pdf(z), np.maximum(imp, 0.0))
        np.maximum(best, ei, out=best)
    i = int(np.argmax(best))
    return GRID[i], best[i]


def bench(n_sources, repeats):
    x, y = make_data(n_sources)
    u, a = iteration(x, y)  # warm-up + result for the report
    times = timeit.repeat(lambda: iteration(x, y), number=1, repeat=repeats)
    return statistics.median(times) * 1e3, times, u, a


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help='print {"n5_ms": .., "n1000_ms": ..} only')
    ap.add_argument("--n5-repeats", type=int, default=7)
    ap.add_argument("--n1000-repeats", type=int, default=2)
    ap.add_argument("--blas-threads", type=int, default=1, help="0 = library default")
    args = ap.parse_args()
    assert args.n5_repeats >= 5 and args.n1000_repeats >= 2

    warnings.simplefilter("ignore", ConvergenceWarning)
    limits = args.blas_threads if args.blas_threads > 0 else None
    with threadpool_limits(limits=limits):
        pools = ", ".join(f"{p['internal_api']}={p['num_threads']}" for p in threadpool_info())
        r5 = bench(5, args.n5_repeats)
        r1000 = bench(1000, args.n1000_repeats)

    if args.json:
        print(json.dumps({"n5_ms": r5[0], "n1000_ms": r1000[0]}))
        return
    print(f"Python {platform.python_version()}, scikit-learn {sklearn.__version__}, "
          f"numpy {np.__version__}, scipy {scipy.__version__}; {platform.machine()}, "
          f"{os.cpu_count()} CPUs; threads: {pools}")
    print(f"one BO iteration (K = {K_SAMPLES} samples/source, n_restarts_optimizer=3, "
          f"EI on {GRID.size} grid points):")
    for n, (med, times, u, a) in ((5, r5), (1000, r1000)):
        print(f"  N = {n:4d}: median {med:10.1f} ms/iteration, min {min(times) * 1e3:.1f}  ({med / n:.2f} ms/source; "
              f"{len(times)} repeats: {', '.join(f'{t * 1e3:.1f}' for t in times)} ms)  "
              f"argmax u = {u:.4f} (omega = {np.exp(u):.4f}), alpha = {a:.4e}")


if __name__ == "__main__":
    main()
