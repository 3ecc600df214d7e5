#!/usr/bin/env python3
"""Generate golden reference values for 1-D Gaussian-process regression (crates/gp).

What it generates
-----------------
``gp.json`` (written next to this script) with two sections.

Definitions (1-D input u, used exactly as stored; r = |u - u'|; amplitude a is
a signal VARIANCE; l is the length scale):

  "matern52":            k(r) = a (1 + sqrt(5) r/l + 5 r^2/(3 l^2)) exp(-sqrt(5) r/l)
                         == ConstantKernel(a) * Matern(length_scale=l, nu=2.5)
  "squared_exponential": k(r) = a exp(-r^2 / (2 l^2))
                         == ConstantKernel(a) * RBF(length_scale=l)

Gaussian noise variance s2 = sigma_n^2 is added on the diagonal of the
training covariance only.  A constant prior mean c is used: the GP models
y - c (scikit-learn with normalize_y=False is fitted on y - c and c is added
back to the predicted mean).

* ``posterior_cases``: fixed hyperparameters.
      GaussianProcessRegressor(kernel=ConstantKernel(a, "fixed")
                                      * Matern(l, nu=2.5, "fixed")   (or RBF),
                               alpha=s2, optimizer=None, normalize_y=False)
  fitted on (x, y - c).
    - mean_test     = predict(x_test) + c
    - variance_test = predict(x_test, return_std=True)[1] ** 2, i.e. the LATENT
                      variance k(x*,x*) - k*^T (K + s2 I)^-1 k* (no noise term;
                      scikit-learn clamps negative round-off values to 0).
    - log_marginal_likelihood = log_marginal_likelihood_value_ of y - c:
          -1/2 (y-c)^T (K + s2 I)^-1 (y-c) - 1/2 log det(K + s2 I) - n/2 log(2 pi)
    - lml_gradient_log_params = [dLML/dlog a, dLML/dlog l, dLML/dlog s2],
      from the equivalent model  ConstantKernel(a) * Matern(l) + WhiteKernel(s2)
      with alpha=0.0, via log_marginal_likelihood(theta, eval_gradient=True),
      reordered from scikit-learn's theta order into [a, l, s2]. (Its LML is
      asserted to equal the alpha-based LML to 1e-10 relative.)
* ``fit_cases``: hyperparameters maximising the LML of y - c, c = mean(y):
      GaussianProcessRegressor(
          kernel=ConstantKernel(a0, bounds_a) * Matern(l0, bounds_l, nu=2.5)
                 + WhiteKernel(n0, bounds_n)            (or RBF instead of Matern),
          alpha=0.0, n_restarts_optimizer=20, normalize_y=False,
          random_state=<int drawn from the rng>)
  with a0 = var(y), l0 = 1, n0 = 1e-4 (clipped into the bounds),
  bounds_a = var(y) * [1e-4, 1e3], bounds_l = [1e-2, 1e2], bounds_n = [1e-8, 1e-1]
  (var = np.var, ddof 0).  Recorded: the optimum LML
  (log_marginal_likelihood_value_) and the fitted hyperparameters
  (exp(theta), named amplitude / length_scale / noise_variance).  These are
  L-BFGS-B local optima from 21 starts, i.e. a lower bound on the global
  maximum: a correct optimiser should reach an LML >= the recorded value
  (minus a small tolerance); after the first 20 restarts the script also runs
  a 200-restart search and prints how much (if at all) it improves on it.

Data: x is either log(omega) with omega in [0.1, 20] rad/s or omega itself on
a linear [0.1, 20] scale; y are smooth functions such as
|E(j omega)| = |G_s(j omega)^-1 G_t(j omega) - 1| of stable first/second order
pairs, sin/polynomials, plus small Gaussian noise.  All randomness comes from
np.random.default_rng(20261215), so the output is deterministic.

Sanity checks performed before writing (assertions)
---------------------------------------------------
For every posterior case the mean, variance, LML and LML gradient are
recomputed with a plain numpy/scipy Cholesky implementation of the formulas
above and must agree with scikit-learn to 1e-9 relative (absolute floor
1e-12 * a for the mean/variance, which only matters where the latent
variance is ~0); the gradient is additionally checked against central finite
differences.  For every fit case the recorded LML is recomputed from the
recorded hyperparameters.  If mpmath is installed, the posterior cases are
also evaluated in 50-digit arithmetic and the maximum deviation of the stored
(double-precision) values from the exact ones is printed -- a guide for the
tolerance a double-precision reimplementation can expect, notably for the
near-coincident-inputs and noise 1e-10 stress cases.

Versions used to produce the committed JSON
-------------------------------------------
scikit-learn 1.9.1, numpy 2.4.6, scipy 1.17.1, Python 3.11.7 (the exact
versions are also recorded in the JSON header).

How to re-run
-------------
    pip install scikit-learn        # numpy, scipy
    python3 crates/gp/tests/golden/generate_gp.py

(from any working directory; the JSON is always written next to this file).
"""

import json
import math
import os
import warnings

import numpy as np
import scipy
import scipy.linalg as sla
import sklearn
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "gp.json")
GENERATOR = "crates/gp/tests/golden/generate_gp.py"

RNG = np.random.default_rng(20261215)

KERNELS = ("matern52", "squared_exponential")
WIDE = (1e-30, 1e30)  # bounds for the gradient model (must not be "fixed")


# ----------------------------------------------------------------------------
# data helpers
# ----------------------------------------------------------------------------
def first_order(tau):
    """1/(tau s + 1) as (num, den), highest power first."""
    return (np.array([1.0]), np.array([tau, 1.0]))


def second_order(wn, zeta):
    """wn^2/(s^2 + 2 zeta wn s + wn^2)."""
    return (np.array([wn * wn]), np.array([1.0, 2.0 * zeta * wn, wn * wn]))


def abs_error(omega, gs, gt):
    """|G_s(jw)^-1 G_t(jw) - 1|."""
    s = 1j * np.asarray(omega, dtype=float)
    ns, ds = gs
    nt, dt = gt
    val = (np.polyval(ds, s) * np.polyval(nt, s)) / (np.polyval(ns, s) * np.polyval(dt, s))
    return np.abs(val - 1.0)


def random_stable(rng):
    """Random stable first- or second-order low-pass system."""
    if rng.random() < 0.5:
        return first_order(float(rng.uniform(0.05, 1.0)))
    return second_order(float(rng.uniform(1.0, 10.0)), float(rng.uniform(0.3, 1.2)))


def log_uniform_omega(rng, n, lo=0.1, hi=20.0):
    return np.sort(np.exp(rng.uniform(np.log(lo), np.log(hi), n)))


# ----------------------------------------------------------------------------
# scikit-learn kernels
# ----------------------------------------------------------------------------
def base_kernel(kind, ell, ell_bounds):
    if kind == "matern52":
        return Matern(length_scale=ell, length_scale_bounds=ell_bounds, nu=2.5)
    if kind == "squared_exponential":
        return RBF(length_scale=ell, length_scale_bounds=ell_bounds)
    raise ValueError(kind)


def reorder_theta(kernel, values):
    """Map a vector in sklearn's theta order to [amplitude, length_scale, noise]."""
    names = [h.name for h in kernel.hyperparameters if not h.fixed]
    want = []
    for suffix in ("constant_value", "length_scale", "noise_level"):
        idx = [i for i, nm in enumerate(names) if nm.endswith(suffix)]
        assert len(idx) == 1, (names, suffix)
        want.append(idx[0])
    return [float(values[i]) for i in want], names


# ----------------------------------------------------------------------------
# independent numpy reference implementation
# ----------------------------------------------------------------------------
def np_kernel(kind, a, ell, u, v):
    r = np.abs(np.asarray(u)[:, None] - np.asarray(v)[None, :])
    if kind == "matern52":
        s = math.sqrt(5.0) * r / ell
        return a * (1.0 + s + s * s / 3.0) * np.exp(-s)
    return a * np.exp(-(r * r) / (2.0 * ell * ell))


def np_kernel_dlog_ell(kind, a, ell, u, v):
    r = np.abs(np.asarray(u)[:, None] - np.asarray(v)[None, :])
    if kind == "matern52":
        s = math.sqrt(5.0) * r / ell
        return a * s * s * (1.0 + s) / 3.0 * np.exp(-s)
    return a * np.exp(-(r * r) / (2.0 * ell * ell)) * (r * r) / (ell * ell)


def np_posterior(kind, a, ell, s2, c, x, y, xt):
    x = np.asarray(x)
    yc = np.asarray(y) - c
    n = len(x)
    k_sig = np_kernel(kind, a, ell, x, x)
    K = k_sig + s2 * np.eye(n)
    L = np.linalg.cholesky(K)
    w = sla.solve_triangular(L, yc, lower=True)
    alpha = sla.solve_triangular(L.T, w, lower=False)
    ks = np_kernel(kind, a, ell, xt, x)
    mean = ks @ alpha + c
    V = sla.solve_triangular(L, ks.T, lower=True)
    var = a - np.sum(V * V, axis=0)
    lml = -0.5 * yc @ alpha - np.sum(np.log(np.diag(L))) - 0.5 * n * math.log(2 * math.pi)
    Kinv = sla.solve_triangular(L.T, sla.solve_triangular(L, np.eye(n), lower=True), lower=False)
    W = np.outer(alpha, alpha) - Kinv
    grad = [
        0.5 * np.sum(W * k_sig),
        0.5 * np.sum(W * np_kernel_dlog_ell(kind, a, ell, x, x)),
        0.5 * np.sum(W * (s2 * np.eye(n))),
    ]
    return mean, var, lml, np.array(grad)


def np_lml(kind, a, ell, s2, c, x, y):
    return np_posterior(kind, a, ell, s2, c, x, y, x[:1])[2]


def mp_posterior(kind, a, ell, s2, c, x, y, xt, dps=50):
    """50-digit reference (optional, informational only)."""
    import mpmath as mp

    mp.mp.dps = dps

    def k(u, v):
        r = abs(mp.mpf(u) - mp.mpf(v))
        if kind == "matern52":
            s = mp.sqrt(5) * r / mp.mpf(ell)
            return mp.mpf(a) * (1 + s + s * s / 3) * mp.exp(-s)
        return mp.mpf(a) * mp.exp(-(r * r) / (2 * mp.mpf(ell) ** 2))

    n = len(x)
    K = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            K[i, j] = k(x[i], x[j]) + (mp.mpf(s2) if i == j else 0)
    L = mp.cholesky(K)
    yc = mp.matrix([mp.mpf(float(v)) - mp.mpf(c) for v in y])
    alpha = mp.cholesky_solve(K, yc)
    logdet = 2 * mp.fsum(mp.log(L[i, i]) for i in range(n))
    lml = -(yc.T * alpha)[0] / 2 - logdet / 2 - n * mp.log(2 * mp.pi) / 2
    means, vars_ = [], []
    for t in xt:
        ks = mp.matrix([k(t, xi) for xi in x])
        means.append((ks.T * alpha)[0] + mp.mpf(c))
        vars_.append(mp.mpf(a) - (ks.T * mp.cholesky_solve(K, ks))[0])
    return [float(v) for v in means], [float(v) for v in vars_], float(lml)


def rel_err(got, ref, floor=0.0):
    got = np.atleast_1d(np.asarray(got, dtype=float))
    ref = np.atleast_1d(np.asarray(ref, dtype=float))
    return float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), floor)))


# ----------------------------------------------------------------------------
# posterior cases
# ----------------------------------------------------------------------------
def posterior_case(name, kind, a, ell, s2, c, x, y, xt):
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    xt = np.asarray(xt, dtype=float)
    assert 3 <= len(x) <= 25 and 15 <= len(xt) <= 40, (name, len(x), len(xt))
    X = x[:, None]
    Xt = xt[:, None]
    yc = y - c

    kernel = ConstantKernel(a, "fixed") * base_kernel(kind, ell, "fixed")
    gpr = GaussianProcessRegressor(kernel=kernel, alpha=s2, optimizer=None, normalize_y=False)
    gpr.fit(X, yc)
    with warnings.catch_warnings(record=True) as wlist:
        warnings.simplefilter("always")
        mu, std = gpr.predict(Xt, return_std=True)
    clamped = any("smaller than 0" in str(w.message) for w in wlist)
    mean_test = mu + c
    var_test = std**2
    lml = float(gpr.log_marginal_likelihood_value_)

    # gradient model: noise as a WhiteKernel, alpha = 0
    kg = ConstantKernel(a, WIDE) * base_kernel(kind, ell, WIDE) + WhiteKernel(s2, WIDE)
    gg = GaussianProcessRegressor(kernel=kg, alpha=0.0, optimizer=None, normalize_y=False)
    gg.fit(X, yc)
    theta = gg.kernel_.theta
    lml_g, grad_sk = gg.log_marginal_likelihood(theta, eval_gradient=True)
    assert abs(lml_g - lml) <= 1e-10 * max(1.0, abs(lml)), (name, lml_g, lml)
    vals, names = reorder_theta(gg.kernel_, np.exp(theta))
    assert np.allclose(vals, [a, ell, s2], rtol=1e-14, atol=0), (name, vals, names)
    grad, _ = reorder_theta(gg.kernel_, grad_sk)

    # independent numpy recomputation
    m_np, v_np, lml_np, g_np = np_posterior(kind, a, ell, s2, c, x, y, xt)
    scale_m = 1e-12 * max(math.sqrt(a), np.max(np.abs(y)))
    err_m = rel_err(mean_test, m_np, floor=scale_m / 1e-9)
    err_v = rel_err(var_test, np.maximum(v_np, 0.0), floor=1e-12 * a / 1e-9)
    err_l = rel_err(lml, lml_np, floor=1.0)
    gscale = max(1.0, float(np.max(np.abs(g_np))))
    err_g = float(np.max(np.abs(np.array(grad) - g_np))) / gscale
    assert err_m <= 1e-9 and err_v <= 1e-9 and err_l <= 1e-9, (name, err_m, err_v, err_l)
    assert err_g <= 1e-9, (name, grad, g_np)
    # central finite differences of the LML in log-parameter space
    h = 1e-5
    fd = []
    base = np.log([a, ell, s2])
    for i in range(3):
        tp, tm = base.copy(), base.copy()
        tp[i] += h
        tm[i] -= h
        fp = np_lml(kind, *np.exp(tp), c, x, y)
        fm = np_lml(kind, *np.exp(tm), c, x, y)
        fd.append((fp - fm) / (2 * h))
    err_fd = float(np.max(np.abs(np.array(fd) - np.array(grad)))) / gscale
    assert err_fd <= 1e-5, (name, fd, grad)

    case = {
        "name": name,
        "kernel": kind,
        "amplitude": float(a),
        "length_scale": float(ell),
        "noise_variance": float(s2),
        "mean": float(c),
        "x": x.tolist(),
        "y": y.tolist(),
        "x_test": xt.tolist(),
        "mean_test": mean_test.tolist(),
        "variance_test": var_test.tolist(),
        "log_marginal_likelihood": lml,
        "lml_gradient_log_params": grad,
    }
    info = {
        "err_numpy": max(err_m, err_v, err_l, err_g),
        "err_fd": err_fd,
        "clamped": clamped,
        "min_var": float(np.min(var_test)),
        "cond": float(np.linalg.cond(np_kernel(kind, a, ell, x, x) + s2 * np.eye(len(x)))),
    }
    return case, info


def test_grid(x, n, pad=0.15, include_train=2):
    """n test points: a linspace slightly beyond the data + a few training x."""
    lo, hi = float(np.min(x)), float(np.max(x))
    span = hi - lo
    m = n - include_train
    grid = np.linspace(lo - pad * span, hi + pad * span, m)
    extra = [float(x[i]) for i in np.linspace(0, len(x) - 1, include_train).astype(int)]
    return np.concatenate([grid, extra])


def build_posterior_cases(rng):
    specs = []
    noise = lambda n, sd=0.01: rng.normal(0.0, sd, n)  # noqa: E731

    # 1-2: |E| of a first-order pair on log-frequency, both kernels
    w = log_uniform_omega(rng, 8)
    y = abs_error(w, first_order(0.2), first_order(0.3)) + noise(8)
    x = np.log(w)
    for kind, ell in (("matern52", 1.2), ("squared_exponential", 0.9)):
        specs.append((f"abs_err_first_order_logw_{kind}", kind, 0.05, ell, 1e-4, float(np.mean(y)), x, y,
                      test_grid(x, 25)))

    # 3-4: second-order pair, 25 points on log-frequency
    w = log_uniform_omega(rng, 25)
    y = abs_error(w, second_order(4.0, 0.5), second_order(5.0, 0.7)) + noise(25)
    x = np.log(w)
    specs.append(("abs_err_second_order_25pts_matern52", "matern52", 0.2, 0.8, 1e-4, float(np.mean(y)), x, y,
                  test_grid(x, 40)))
    specs.append(("abs_err_second_order_25pts_se", "squared_exponential", 0.2, 0.5, 1e-4, float(np.mean(y)), x, y,
                  test_grid(x, 40)))

    # 5-6: sin on a linear [0.1, 20] scale
    w = np.sort(rng.uniform(0.1, 20.0, 15))
    y = np.sin(0.4 * w) + 0.05 * w + noise(15)
    specs.append(("sin_linear_scale_matern52", "matern52", 1.0, 3.0, 1e-3, 0.0, w, y, test_grid(w, 30)))
    specs.append(("sin_linear_scale_se", "squared_exponential", 0.8, 2.5, 1e-3, float(np.mean(y)), w, y,
                  test_grid(w, 30)))

    # 7-8: polynomial on linear scale, only 3 points
    w = np.array([0.5, 7.3, 18.2])
    y = 0.01 * w**2 - 0.1 * w + 1.0 + noise(3)
    specs.append(("poly_3pts_matern52", "matern52", 2.0, 8.0, 1e-2, float(np.mean(y)), w, y, test_grid(w, 15)))
    specs.append(("poly_3pts_se", "squared_exponential", 2.0, 6.0, 1e-2, 1.0, w, y, test_grid(w, 15)))

    # 9-10: two nearly coincident inputs (difference 1e-6), noise 1e-6
    w = log_uniform_omega(rng, 9)
    x = np.log(w)
    x = np.sort(np.concatenate([x, [x[4] + 1e-6]]))
    y = abs_error(np.exp(x), first_order(0.6), first_order(0.3)) + noise(len(x), 0.001)
    specs.append(("near_coincident_noise1e-6_matern52", "matern52", 0.1, 1.0, 1e-6, float(np.mean(y)), x, y,
                  test_grid(x, 30)))
    specs.append(("near_coincident_noise1e-6_se", "squared_exponential", 0.1, 0.7, 1e-6, float(np.mean(y)), x, y,
                  test_grid(x, 30)))

    # 11-12: essentially noise-free interpolation, noise 1e-10
    x = np.log(np.array([0.1, 0.35, 1.2, 4.0, 12.0, 20.0]))
    y = np.sin(x) + 0.3 * x
    specs.append(("noise1e-10_matern52", "matern52", 1.0, 1.0, 1e-10, 0.0, x, y, test_grid(x, 30, include_train=3)))
    x5 = np.log(np.array([0.1, 0.5, 2.0, 8.0, 20.0]))
    y5 = np.cos(0.7 * x5)
    specs.append(("noise1e-10_se", "squared_exponential", 0.5, 1.0, 1e-10, float(np.mean(y5)), x5, y5,
                  test_grid(x5, 25, include_train=3)))

    # 13: large amplitude, long length scale (linear scale)
    w = np.sort(rng.uniform(0.1, 20.0, 12))
    y = 3.0 + 0.2 * w - 0.004 * w**2 + noise(12)
    specs.append(("large_amp_long_ell_matern52", "matern52", 100.0, 30.0, 1e-4, float(np.mean(y)), w, y,
                  test_grid(w, 20)))

    # 14: noise-dominated (tiny amplitude, large noise)
    w = log_uniform_omega(rng, 10)
    x = np.log(w)
    y = 0.05 * np.tanh(x) + noise(10, 0.1)
    specs.append(("noise_dominated_se", "squared_exponential", 1e-3, 1.0, 1e-2, 0.0, x, y, test_grid(x, 20)))

    # 15-16: unsorted inputs + far extrapolation (variance -> a, mean -> c)
    w = np.exp(rng.uniform(np.log(0.1), np.log(20.0), 7))  # NOT sorted
    x = np.log(w)
    y = abs_error(w, second_order(2.0, 0.9), first_order(0.4)) + noise(7)
    xt = np.concatenate([np.linspace(-8.0, 9.0, 16), x[:2]])
    specs.append(("unsorted_extrapolation_matern52", "matern52", 0.3, 0.6, 1e-4, 0.25, x, y, xt))
    specs.append(("unsorted_extrapolation_se", "squared_exponential", 0.3, 0.6, 1e-4, float(np.mean(y)), x, y, xt))

    # 17-18: short length scale relative to spacing (posterior ~ prior between points)
    x = np.log(log_uniform_omega(rng, 6))
    y = np.sin(2.0 * x) + noise(6)
    specs.append(("short_ell_matern52", "matern52", 0.7, 0.25, 1e-3, 0.1, x, y, test_grid(x, 35)))
    specs.append(("short_ell_se", "squared_exponential", 0.7, 0.25, 1e-3, 0.1, x, y, test_grid(x, 35)))

    cases, infos = [], []
    for spec in specs:
        case, info = posterior_case(*spec)
        cases.append(case)
        infos.append(info)
    return cases, infos


# ----------------------------------------------------------------------------
# fit cases
# ----------------------------------------------------------------------------
BOUNDS_AMP_REL = (1e-4, 1e3)  # times var(y)
BOUNDS_ELL = (1e-2, 1e2)
BOUNDS_NOISE = (1e-8, 1e-1)


def fit_kernel(kind, v):
    ba = (BOUNDS_AMP_REL[0] * v, BOUNDS_AMP_REL[1] * v)
    a0 = float(np.clip(v, *ba))
    ell0 = float(np.clip(1.0, *BOUNDS_ELL))
    n0 = float(np.clip(1e-4, *BOUNDS_NOISE))
    k = ConstantKernel(a0, ba) * base_kernel(kind, ell0, BOUNDS_ELL) + WhiteKernel(n0, BOUNDS_NOISE)
    return k, ba


def fit_case(name, kind, x, y, seed):
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    assert 4 <= len(x) <= 20
    c = float(np.mean(y))
    v = float(np.var(y))
    kernel, ba = fit_kernel(kind, v)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gpr = GaussianProcessRegressor(kernel=kernel, alpha=0.0, n_restarts_optimizer=20,
                                       normalize_y=False, random_state=seed)
        gpr.fit(x[:, None], y - c)
    lml = float(gpr.log_marginal_likelihood_value_)
    (a, ell, s2), names = reorder_theta(gpr.kernel_, np.exp(gpr.kernel_.theta))
    lml_np = np_lml(kind, a, ell, s2, c, x, y)
    assert abs(lml_np - lml) <= 1e-9 * max(1.0, abs(lml)), (name, lml, lml_np)

    # informational: a much more thorough multi-start search
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        ref = GaussianProcessRegressor(kernel=fit_kernel(kind, v)[0], alpha=0.0, n_restarts_optimizer=200,
                                       normalize_y=False, random_state=seed + 1)
        ref.fit(x[:, None], y - c)
    at_bound = []
    for nm, val, (lo, hi) in zip(("amplitude", "length_scale", "noise_variance"), (a, ell, s2),
                                 (ba, BOUNDS_ELL, BOUNDS_NOISE)):
        if val <= lo * (1 + 1e-6) or val >= hi * (1 - 1e-6):
            at_bound.append(nm)
    case = {
        "name": name,
        "kernel": kind,
        "mean": c,
        "x": x.tolist(),
        "y": y.tolist(),
        "bounds": {"amplitude": [float(ba[0]), float(ba[1])], "length_scale": list(BOUNDS_ELL),
                   "noise_variance": list(BOUNDS_NOISE)},
        "sklearn_log_marginal_likelihood": lml,
        "sklearn_hyperparameters": {"amplitude": a, "length_scale": ell, "noise_variance": s2},
    }
    info = {"ref200": float(ref.log_marginal_likelihood_value_), "at_bound": at_bound}
    return case, info


def build_fit_cases(rng):
    specs = []
    sizes = [4, 6, 8, 10, 12, 15, 20, 5, 9, 14, 18, 20]
    for i, n in enumerate(sizes):
        kind = KERNELS[i % 2]
        gs = random_stable(rng)
        gt = random_stable(rng)
        w = log_uniform_omega(rng, n)
        y = abs_error(w, gs, gt) + rng.normal(0.0, 0.01, n)
        desc = "fo" if len(gs[1]) == 2 else "so"
        desc += "_fo" if len(gt[1]) == 2 else "_so"
        specs.append((f"abs_err_{desc}_{n}pts_{kind}", kind, np.log(w), y))
    # other smooth shapes
    w = log_uniform_omega(rng, 12)
    specs.append(("sin_logw_12pts_matern52", "matern52", np.log(w), np.sin(1.3 * np.log(w)) + rng.normal(0, 0.01, 12)))
    w = log_uniform_omega(rng, 10)
    specs.append(("sin_logw_10pts_se", "squared_exponential", np.log(w),
                  0.5 * np.sin(np.log(w)) + 0.2 + rng.normal(0, 0.01, 10)))
    w = np.sort(rng.uniform(0.1, 20.0, 16))
    specs.append(("poly_linear_16pts_matern52", "matern52", w,
                  1.0 + 0.1 * w - 0.006 * w**2 + rng.normal(0, 0.01, 16)))
    w = np.sort(rng.uniform(0.1, 20.0, 7))
    specs.append(("poly_linear_7pts_se", "squared_exponential", w,
                  0.2 + 0.05 * w + rng.normal(0, 0.01, 7)))

    cases, infos = [], []
    for name, kind, x, y in specs:
        seed = int(rng.integers(0, 2**31 - 1))
        case, info = fit_case(name, kind, x, y, seed)
        cases.append(case)
        infos.append(info)
    return cases, infos


# ----------------------------------------------------------------------------
def main():
    post, pinfo = build_posterior_cases(RNG)
    fits, finfo = build_fit_cases(RNG)
    assert len(post) >= 12 and len(fits) >= 12
    assert {c["kernel"] for c in post} == set(KERNELS) and {c["kernel"] for c in fits} == set(KERNELS)

    try:
        import mpmath  # noqa: F401

        have_mp = True
    except ImportError:
        have_mp = False

    print(f"scikit-learn {sklearn.__version__}, numpy {np.__version__}, scipy {scipy.__version__}")
    print(f"\nposterior cases ({len(post)}):")
    print(f"  {'name':44s} {'n':>3s} {'LML':>14s} {'cond(K)':>9s} {'min var':>9s} "
          f"{'err np':>8s} {'err fd':>8s}" + (f" {'mp dev':>8s}" if have_mp else ""))
    for c, info in zip(post, pinfo):
        line = (f"  {c['name']:44s} {len(c['x']):3d} {c['log_marginal_likelihood']:14.6f} {info['cond']:9.2e} "
                f"{info['min_var']:9.2e} {info['err_numpy']:8.1e} {info['err_fd']:8.1e}")
        if have_mp:
            mm, mv, ml = mp_posterior(c["kernel"], c["amplitude"], c["length_scale"], c["noise_variance"],
                                      c["mean"], c["x"], c["y"], c["x_test"])
            a = c["amplitude"]
            dev = max(rel_err(c["mean_test"], mm, floor=1e-3 * max(math.sqrt(a), 1e-300)),
                      rel_err(c["variance_test"], np.maximum(mv, 0), floor=1e-3 * a),
                      rel_err(c["log_marginal_likelihood"], ml, floor=1.0))
            line += f" {dev:8.1e}"
        if info["clamped"]:
            line += "  (sklearn clamped <0 variance)"
        print(line)
    if have_mp:
        print("  mp dev = max deviation from 50-digit values, relative with floors "
              "1e-3*sqrt(a) (mean), 1e-3*a (variance), 1 (LML)")

    print(f"\nfit cases ({len(fits)}):")
    print(f"  {'name':40s} {'n':>3s} {'LML (20 restarts)':>18s} {'200 restarts':>13s} "
          f"{'amplitude':>10s} {'length':>10s} {'noise':>10s}  at bound")
    for c, info in zip(fits, finfo):
        h = c["sklearn_hyperparameters"]
        print(f"  {c['name']:40s} {len(c['x']):3d} {c['sklearn_log_marginal_likelihood']:18.8f} "
              f"{info['ref200'] - c['sklearn_log_marginal_likelihood']:+13.2e} "
              f"{h['amplitude']:10.3e} {h['length_scale']:10.3e} {h['noise_variance']:10.3e}  "
              f"{','.join(info['at_bound'])}")

    out = {
        "generator": GENERATOR,
        "sklearn_version": sklearn.__version__,
        "numpy_version": np.__version__,
        "scipy_version": scipy.__version__,
        "posterior_cases": post,
        "fit_cases": fits,
    }
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print(f"\nwrote {OUT}")


if __name__ == "__main__":
    main()
