#!/usr/bin/env python3
"""Generate golden reference values for the L-infinity norm (crates/lti).

What it generates
-----------------
``linfnorm.json`` (written next to this script) with three sections:

* ``cases``: rational SISO transfer functions (no delay) with their L-infinity
  norm ``norm`` and peak frequency ``peak_rad_s`` (rad/s; ``null`` when the
  peak is at infinity), computed by ``control.linfnorm(sys, tol=1e-12)``
  (slycot AB13DD).  Includes stable, unstable (no imaginary-axis poles),
  non-minimum-phase, lightly damped, badly scaled, Pade-augmented and random
  stable systems.
* ``pade``: ``control.pade(tau, n)`` for tau in {0.02, 0.1, 0.5}, n = 1..10,
  num/den exactly as returned.
* ``error_cases``: model-mismatch errors
      E(s) = G_s(s)^-1 G_t(s) P(s) - 1,
  where P approximates exp(-s*tau_net), tau_net = tau_t - tau_s:
  tau_net > 0 -> P = pade(tau_net, n);
  tau_net < 0 -> P = den/num of pade(|tau_net|, n) (preview, numerator and
  denominator swapped); tau_net == 0 -> P = 1.
  e_num = num_t*den_s*P_num - den_t*num_s*P_den, e_den = den_t*num_s*P_den
  (numpy polymul/polysub), then ``control.tf(e_num, e_den)`` and linfnorm.

All polynomial coefficients are highest power first (python-control/MATLAB
order).  Random systems use ``np.random.default_rng(20261214)``, so the output
is deterministic.

Versions used to produce the committed JSON
-------------------------------------------
python-control 0.10.2, slycot 0.7.1, numpy 2.4.6 (the exact versions are
also recorded in the JSON header).

How to re-run
-------------
    python3 crates/lti/tests/golden/generate_linfnorm.py

(from any working directory; the JSON is always written next to this file).
After generation the script cross-checks every norm against a dense
frequency grid (np.logspace(-4, 4, 200001), plus local refinement around the
grid maximum) and prints a summary table.  A case whose linfnorm fails, emits
a warning, or disagrees with the grid (norm below the sampled maximum, or more
than 1e-6 relative away from it for a finite in-grid peak) is DROPPED from the
JSON and reported.  With the versions above exactly one case is dropped:
random_3, for which AB13DD with tol=1e-12 returns the local maximum
5.16921505104634 at 9.70 rad/s instead of the global 5.25735111 at
~15.11 rad/s (tol=1e-10 finds the right value).
"""

import json
import math
import os
import sys
import warnings

import numpy as np
import scipy.optimize

import control
import slycot

TOL = 1e-12
SEED = 20261214
HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "linfnorm.json")
GRID = np.logspace(-4, 4, 200001)


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------
def flist(p):
    return [float(x) for x in np.atleast_1d(np.asarray(p, dtype=float))]


def tf_coeffs(g):
    """num/den (highest power first) of a SISO control.TransferFunction."""
    num = np.atleast_1d(np.asarray(g.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(g.den[0][0], dtype=float))
    return num, den


def series(*gs):
    out = gs[0]
    for g in gs[1:]:
        out = out * g
    return out


def linfnorm_checked(num, den):
    """control.linfnorm on tf(num, den), refusing any warning."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        g = control.tf(num, den)
        try:
            gpeak, fpeak = control.linfnorm(g, tol=TOL)
        except Exception:  # fall back to an explicit state-space realisation
            gpeak, fpeak = control.linfnorm(control.tf2ss(g), tol=TOL)
    if w:
        raise RuntimeError("warnings: " + "; ".join(str(x.message) for x in w))
    gpeak = float(gpeak)
    fpeak = float(fpeak)
    if not math.isfinite(gpeak):
        raise RuntimeError("non-finite norm %r" % gpeak)
    return gpeak, (None if math.isinf(fpeak) else fpeak)


def mag_poly(num, den, w):
    s = 1j * np.asarray(w, dtype=float)
    return np.abs(np.polyval(num, s) / np.polyval(den, s))


def pade_exact(tau, n):
    num, den = control.pade(tau, n)
    return np.asarray(num, dtype=float), np.asarray(den, dtype=float)


def pade_tf(tau, n):
    num, den = pade_exact(tau, n)
    return control.tf(num, den)


# --------------------------------------------------------------------------
# cases: rational TFs without delay
# --------------------------------------------------------------------------
def tf(num, den):
    return control.tf(num, den)


def so(wn, zeta, k=None):
    """k*wn^2/(s^2 + 2 zeta wn s + wn^2); k defaults to 1."""
    k = 1.0 if k is None else k
    return tf([k * wn * wn], [1.0, 2.0 * zeta * wn, wn * wn])


def build_cases():
    cases = []

    def add(name, desc, g):
        num, den = tf_coeffs(g)
        cases.append({"name": name, "description": desc, "num": num, "den": den})

    s = tf([1.0, 0.0], [1.0])

    # first order
    add("lp1", "first-order low-pass 1/(s+1); order 1, rd 1, peak at w=0",
        tf([1.0], [1.0, 1.0]))
    add("lp1_gain", "first-order low-pass 5/(0.1s+1); order 1, rd 1, peak at w=0",
        tf([5.0], [0.1, 1.0]))
    add("hf_rd0", "(2s+1)/(s+1); order 1, rd 0, peak at w=inf",
        tf([2.0, 1.0], [1.0, 1.0]))
    add("lead_rd0", "lead filter (0.1s+1)/(0.01s+1); order 1, rd 0, peak at w=inf (norm 10)",
        tf([0.1, 1.0], [0.01, 1.0]))
    add("lag_rd0", "lag filter (0.1s+1)/(s+1); order 1, rd 0, peak at w=0",
        tf([0.1, 1.0], [1.0, 1.0]))

    # second order
    add("so_w4_z0p3", "16/(s^2+2.4s+16); wn=4, zeta=0.3, order 2, rd 2, finite resonance",
        so(4.0, 0.3))
    add("so_w4_z0p05", "16/(s^2+0.4s+16); wn=4, zeta=0.05, order 2, rd 2, sharp resonance",
        so(4.0, 0.05))
    add("so_w10_z0p01", "100/(s^2+0.2s+100); wn=10, zeta=0.01, order 2, rd 2, very sharp resonance",
        so(10.0, 0.01))
    add("so_overdamped", "1/((s+1)(s+2)); order 2, rd 2, peak at w=0",
        tf([1.0], np.polymul([1.0, 1.0], [1.0, 2.0])))
    add("so_zero_rd1", "(s+3)/(s^2+0.5s+9); wn=3, zeta=1/12, order 2, rd 1, finite resonance",
        tf([1.0, 3.0], [1.0, 0.5, 9.0]))
    add("so_rd0_resonant", "(s^2+0.5s+4)/(s^2+0.2s+1); order 2, rd 0, zeta=0.1 resonance",
        tf([1.0, 0.5, 4.0], [1.0, 0.2, 1.0]))

    # third / fourth order
    add("third_rd3", "1/((s+1)(s^2+0.2s+1)); order 3, rd 3, zeta=0.1",
        tf([1.0], np.polymul([1.0, 1.0], [1.0, 0.2, 1.0])))
    add("third_rd1_lead", "(s^2+2s+10)/((0.5s+1)(s^2+0.4s+4)); order 3, rd 1, zeta=0.1",
        tf([1.0, 2.0, 10.0], np.polymul([0.5, 1.0], [1.0, 0.4, 4.0])))
    add("fourth_rd3", "(s+5)/((s+2)(s^2+0.3s+9)(0.1s+1)); order 4, rd 3, zeta=0.05",
        tf([1.0, 5.0], np.polymul(np.polymul([1.0, 2.0], [1.0, 0.3, 9.0]), [0.1, 1.0])))
    add("fourth_two_modes", "1/((s^2+0.1s+1)(s^2+0.4s+4)); order 4, rd 4, zeta=0.05 and 0.1",
        tf([1.0], np.polymul([1.0, 0.1, 1.0], [1.0, 0.4, 4.0])))
    add("fourth_rd0", "(s^2+s+4)(s^2+2s+25)/((s^2+0.2s+1)(s^2+3s+36)); order 4, rd 0",
        tf(np.polymul([1.0, 1.0, 4.0], [1.0, 2.0, 25.0]),
           np.polymul([1.0, 0.2, 1.0], [1.0, 3.0, 36.0])))

    # unstable, no imaginary-axis poles
    add("unstable_1", "1/(s-1); unstable, order 1, peak at w=0",
        tf([1.0], [1.0, -1.0]))
    add("unstable_2", "(s+2)/(s^2-0.5s+4); unstable complex pair, order 2, rd 1",
        tf([1.0, 2.0], [1.0, -0.5, 4.0]))
    add("unstable_3", "10/((s-2)(s+5)); one unstable real pole, order 2, rd 2",
        tf([10.0], np.polymul([1.0, -2.0], [1.0, 5.0])))

    # non-minimum phase
    add("nmp_1", "(-0.5s+1)/((s+1)(0.1s+1)); RHP zero at 2, order 2, rd 1",
        tf([-0.5, 1.0], np.polymul([1.0, 1.0], [0.1, 1.0])))
    add("nmp_2", "(s-2)(s+3)/((s+1)(s^2+0.6s+9)); RHP zero at 2, order 3, rd 1, zeta=0.1",
        tf(np.polymul([1.0, -2.0], [1.0, 3.0]), np.polymul([1.0, 1.0], [1.0, 0.6, 9.0])))
    add("nmp_rd0", "(s-1)(s-4)/((s+0.5)(s+2)); two RHP zeros, order 2, rd 0",
        tf(np.polymul([1.0, -1.0], [1.0, -4.0]), np.polymul([1.0, 0.5], [1.0, 2.0])))

    # badly scaled coefficients
    add("wide_1", "(s/100+1)/((s/0.01+1)(s^2/1e4+0.1s/100+1)); coefficients over many decades, order 3, rd 2",
        tf([1.0 / 100.0, 1.0],
           np.polymul([1.0 / 0.01, 1.0], [1.0 / 1e4, 0.1 / 100.0, 1.0])))
    add("wide_2", "1e6/((s+1e3)(s+1e-3)); poles six decades apart, order 2, rd 2, peak at w=0",
        tf([1e6], np.polymul([1.0, 1e3], [1.0, 1e-3])))
    add("wide_3", "1e4(s+1)/((s+1e-2)(s^2+10s+1e6)); resonance at 1e3 rad/s (zeta=0.005), order 3, rd 2",
        tf([1e4, 1e4], np.polymul([1.0, 1e-2], [1.0, 10.0, 1e6])))

    # rational systems with a Pade factor of a delay
    add("pade1_so", "16/(s^2+2.4s+16) * pade(0.02, 1); order 3",
        series(so(4.0, 0.3), pade_tf(0.02, 1)))
    add("pade2_so", "100/(s^2+2s+100) * pade(0.05, 2); order 4",
        series(so(10.0, 0.1), pade_tf(0.05, 2)))
    add("pade3_lead", "(0.1s+1)/(0.01s+1) * pade(0.1, 3); order 4, rd 0, peak at w=inf",
        series(tf([0.1, 1.0], [0.01, 1.0]), pade_tf(0.1, 3)))
    add("pade4_lp", "1/(s+1) * pade(0.3, 4); order 5, peak at w=0",
        series(tf([1.0], [1.0, 1.0]), pade_tf(0.3, 4)))
    add("pade5_so", "16/(s^2+0.4s+16) * pade(0.1, 5); order 7, zeta=0.05",
        series(so(4.0, 0.05), pade_tf(0.1, 5)))
    L = series(tf([2.0], [1.0, 1.0]), pade_tf(0.3, 3))
    add("pade3_closed_loop", "T = L/(1+L), L = 2/(s+1) * pade(0.3, 3); order 4, delay-induced peaking",
        control.feedback(L, 1))

    # random stable systems, orders 1..4 (nine are drawn; random_3 is dropped
    # by the grid check because slycot AB13DD with tol=1e-12 misses its flat
    # global maximum, see main())
    rng = np.random.default_rng(SEED)
    for idx, order in enumerate([1, 2, 3, 4, 1, 2, 3, 4, 3]):
        poles = []
        remaining = order
        while remaining > 0:
            re = -rng.uniform(0.1, 10.0)
            if remaining >= 2 and rng.uniform() < 0.5:
                im = rng.uniform(0.5, 10.0)
                poles += [complex(re, im), complex(re, -im)]
                remaining -= 2
            else:
                poles.append(complex(re, 0.0))
                remaining -= 1
        nz = int(rng.integers(0, order + 1))  # relative degree order-nz in 0..order
        zeros = list(rng.uniform(-10.0, 10.0, size=nz))
        gain = float(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-1.0, 1.0))
        den = np.real(np.poly(poles)) if poles else np.array([1.0])
        num = gain * (np.real(np.poly(zeros)) if zeros else np.array([1.0]))
        add("random_%d" % (idx + 1),
            "random stable system (seed %d), order %d, rd %d, poles %s, zeros %s, gain %.6g"
            % (SEED, order, order - nz,
               "[" + ", ".join("%.4g%+.4gj" % (p.real, p.imag) for p in poles) + "]",
               "[" + ", ".join("%.4g" % z for z in zeros) + "]", gain),
            tf(num, den))
    return cases


# --------------------------------------------------------------------------
# error cases
# --------------------------------------------------------------------------
def rel_degree(num, den):
    return (len(np.trim_zeros(den, "f")) - 1) - (len(np.trim_zeros(num, "f")) - 1)


def net_pade(tau_net, n):
    if tau_net > 0:
        return pade_exact(tau_net, n)
    if tau_net < 0:
        pn, pd = pade_exact(-tau_net, n)
        return pd, pn  # preview: e^{+s|tau|} ~ den/num
    return np.array([1.0]), np.array([1.0])


def error_poly(t, s, n):
    tau_net = t["delay"] - s["delay"]
    pn, pd = net_pade(tau_net, n)
    e_num = np.polysub(np.polymul(np.polymul(t["num"], s["den"]), pn),
                       np.polymul(np.polymul(t["den"], s["num"]), pd))
    e_den = np.polymul(np.polymul(t["den"], s["num"]), pd)
    return np.asarray(e_num, float), np.asarray(e_den, float), pn, pd


def build_error_cases():
    def sys_(num, den, delay):
        return {"num": np.asarray(num, float), "den": np.asarray(den, float),
                "delay": float(delay)}

    def so_(wn, zeta):
        return [wn * wn], [1.0, 2.0 * zeta * wn, wn * wn]

    lp05 = ([1.0], [0.5, 1.0])
    lp02 = ([1.0], [0.2, 1.0])
    g16 = ([16.0], [1.0, 2.4, 16.0])
    lp025 = ([1.0], [0.25, 1.0])
    w4 = so_(4.0, 0.05)
    w5 = so_(5.0, 0.05)

    spec = [
        ("paper_t05_s02", "paper first-order pair: G_t=1/(0.5s+1), G_s=1/(0.2s+1), no delay",
         sys_(*lp05, 0.0), sys_(*lp02, 0.0), 1),
        ("paper_t02_s05", "paper first-order pair reversed: G_t=1/(0.2s+1), G_s=1/(0.5s+1), no delay",
         sys_(*lp02, 0.0), sys_(*lp05, 0.0), 1),
        ("so16_d002_vs_lp025_n1", "G_t=16/(s^2+2.4s+16) e^{-0.02s}, G_s=1/(0.25s+1); Pade 1",
         sys_(*g16, 0.02), sys_(*lp025, 0.0), 1),
        ("so16_d002_vs_lp025_n3", "G_t=16/(s^2+2.4s+16) e^{-0.02s}, G_s=1/(0.25s+1); Pade 3",
         sys_(*g16, 0.02), sys_(*lp025, 0.0), 3),
        ("so16_d002_vs_lp025_n5", "G_t=16/(s^2+2.4s+16) e^{-0.02s}, G_s=1/(0.25s+1); Pade 5",
         sys_(*g16, 0.02), sys_(*lp025, 0.0), 5),
        ("preview_lp05_vs_lp02_d005", "G_t=1/(0.5s+1), G_s=1/(0.2s+1) e^{-0.05s}: tau_net=-0.05 (preview), Pade 2",
         sys_(*lp05, 0.0), sys_(*lp02, 0.05), 2),
        ("light_w4_d01_vs_w5", "zeta=0.05 pair: G_t=16/(s^2+0.4s+16) e^{-0.1s}, G_s=25/(s^2+0.5s+25); Pade 3",
         sys_(*w4, 0.1), sys_(*w5, 0.0), 3),
        ("light_w5_vs_w4_d01_preview", "zeta=0.05 pair: G_t=25/(s^2+0.5s+25), G_s=16/(s^2+0.4s+16) e^{-0.1s}: preview 0.1, Pade 4",
         sys_(*w5, 0.0), sys_(*w4, 0.1), 4),
        ("rd0_lead_d005_vs_rd0_lag", "rd 0/0: G_t=(0.1s+1)/(0.01s+1) e^{-0.05s}, G_s=(s+1)/(0.5s+1); Pade 1",
         sys_([0.1, 1.0], [0.01, 1.0], 0.05), sys_([1.0, 1.0], [0.5, 1.0], 0.0), 1),
        ("rd3_d03_vs_rd1_d01", "rd 3/1: G_t=1/((0.1s+1)(s^2+1.4s+1)) e^{-0.3s}, G_s=1/(0.3s+1) e^{-0.1s}: tau_net=0.2, Pade 4",
         sys_([1.0], np.polymul([0.1, 1.0], [1.0, 1.4, 1.0]), 0.3), sys_([1.0], [0.3, 1.0], 0.1), 4),
        ("rd2_d01_vs_rd2_d03_preview", "rd 2/2: G_t=1/((s+1)(0.5s+1)) e^{-0.1s}, G_s=4/(s^2+2s+4) e^{-0.3s}: preview 0.2, Pade 5",
         sys_([1.0], np.polymul([1.0, 1.0], [0.5, 1.0]), 0.1), sys_([4.0], [1.0, 2.0, 4.0], 0.3), 5),
        ("rd3_d005_vs_rd0", "rd 3/0: G_t=27/(s+3)^3 e^{-0.05s}, G_s=(0.5s+1)/(0.1s+1); Pade 2",
         sys_([27.0], np.poly([-3.0, -3.0, -3.0]), 0.05), sys_([0.5, 1.0], [0.1, 1.0], 0.0), 2),
        ("rd1_vs_rd0_equal_delay", "rd 1/0: G_t=4(s+2)/((s+1)(s+4)) e^{-0.1s}, G_s=(s+2)/(0.5s+1) e^{-0.1s}: tau_net=0 so P=1",
         sys_([4.0, 8.0], np.polymul([1.0, 1.0], [1.0, 4.0]), 0.1), sys_([1.0, 2.0], [0.5, 1.0], 0.1), 3),
        ("rd3_light_vs_rd3", "rd 3/3: G_t=1/((0.2s+1)(s^2+0.2s+1)) e^{-0.2s}, G_s=2/((s+2)(s^2+s+1)) e^{-0.05s}: tau_net=0.15, Pade 3",
         sys_([1.0], np.polymul([0.2, 1.0], [1.0, 0.2, 1.0]), 0.2),
         sys_([2.0], np.polymul([1.0, 2.0], [1.0, 1.0, 1.0]), 0.05), 3),
        ("rd2_light_w2_vs_rd1", "rd 2/1: G_t=4/(s^2+0.2s+4) e^{-0.02s} (zeta=0.05), G_s=2/(s+2); Pade 2",
         sys_(*so_(2.0, 0.05), 0.02), sys_([2.0], [1.0, 2.0], 0.0), 2),
    ]

    out = []
    for name, desc, t, s, n in spec:
        for g in (t, s):
            assert np.all(np.real(np.roots(g["den"])) < 0), name + ": unstable"
            if len(g["num"]) > 1:
                assert np.all(np.real(np.roots(g["num"])) < 0), name + ": non-minimum phase"
        assert rel_degree(t["num"], t["den"]) >= rel_degree(s["num"], s["den"]), name
        e_num, e_den, pn, pd = error_poly(t, s, n)
        out.append({"name": name, "description": desc, "target": t, "source": s,
                    "pade_order": n, "e_num": e_num, "e_den": e_den, "_pn": pn, "_pd": pd})
    return out


# --------------------------------------------------------------------------
# grid verification
# --------------------------------------------------------------------------
def grid_check(magfun, norm, peak):
    """Return (grid_max, refined_max, ok, note)."""
    m = magfun(GRID)
    i = int(np.argmax(m))
    gmax = float(m[i])
    lo = math.log10(GRID[max(i - 1, 0)])
    hi = math.log10(GRID[min(i + 1, len(GRID) - 1)])
    res = scipy.optimize.minimize_scalar(lambda x: -float(magfun(np.array([10.0 ** x]))[0]),
                                         bounds=(lo, hi), method="bounded",
                                         options={"xatol": 1e-13})
    rmax = max(gmax, -float(res.fun))
    notes = []
    ok = True
    # linfnorm must dominate the sampled magnitude
    if gmax > norm * (1 + 1e-9):
        ok = False
        notes.append("grid max exceeds norm")
    if rmax > norm * (1 + 1e-9):
        ok = False
        notes.append("refined max exceeds norm")
    # value at the reported peak
    if peak is None:
        at_peak = float(magfun(np.array([1e12]))[0])
    else:
        at_peak = float(magfun(np.array([max(peak, 1e-12)]))[0])
    if abs(at_peak - norm) > 1e-6 * norm:
        ok = False
        notes.append("|G(j peak)|=%.12g" % at_peak)
    in_grid = peak is not None and GRID[0] <= peak <= GRID[-1]
    if in_grid and abs(norm - rmax) > 1e-6 * norm:
        ok = False
        notes.append("refined grid max differs by %.3g" % ((norm - rmax) / norm))
    if not in_grid:
        notes.append("peak outside grid; checked |G(j%s)|" % ("inf" if peak is None else "%.3g" % peak))
    return gmax, rmax, ok, "; ".join(notes)


def main():
    results = {
        "generator": "crates/lti/tests/golden/generate_linfnorm.py",
        "control_version": control.__version__,
        "slycot_version": slycot.__version__,
        "numpy_version": np.__version__,
        "cases": [],
        "pade": [],
        "error_cases": [],
        # Cases where linfnorm(tol=1e-12) disagrees with the dense grid: kept with the refined grid
        # maximum as the reference value, to check that shareguard does not fall into the same trap.
        "grid_cases": [],
    }
    dropped = []
    rows = []

    for c in build_cases():
        try:
            norm, peak = linfnorm_checked(c["num"], c["den"])
        except Exception as exc:
            dropped.append((c["name"], str(exc)))
            continue
        gmax, rmax, ok, note = grid_check(lambda w, c=c: mag_poly(c["num"], c["den"], w), norm, peak)
        rows.append(("case", c["name"], norm, peak, gmax, ok, note))
        if not ok:
            dropped.append((c["name"], "linfnorm(tol=%g) disagrees with the frequency grid "
                            "(norm %.15g at %s, refined grid max %.15g): %s"
                            % (TOL, norm, peak, rmax, note)))
            results["grid_cases"].append({"name": c["name"], "description": c["description"],
                                          "num": flist(c["num"]), "den": flist(c["den"]),
                                          "norm_grid": rmax, "linfnorm_tol_1e-12": norm})
            continue
        results["cases"].append({"name": c["name"], "description": c["description"],
                                 "num": flist(c["num"]), "den": flist(c["den"]),
                                 "norm": norm, "peak_rad_s": peak})

    for tau in (0.02, 0.1, 0.5):
        for n in range(1, 11):
            num, den = control.pade(tau, n)
            results["pade"].append({"delay": float(tau), "order": int(n),
                                    "num": flist(num), "den": flist(den)})

    for e in build_error_cases():
        try:
            norm, peak = linfnorm_checked(e["e_num"], e["e_den"])
        except Exception as exc:
            dropped.append((e["name"], str(exc)))
            continue
        t, s, pn, pd = e["target"], e["source"], e["_pn"], e["_pd"]

        def emag(w, t=t, s=s, pn=pn, pd=pd):
            jw = 1j * np.asarray(w, float)
            gt = np.polyval(t["num"], jw) / np.polyval(t["den"], jw)
            gs = np.polyval(s["num"], jw) / np.polyval(s["den"], jw)
            p = np.polyval(pn, jw) / np.polyval(pd, jw)
            return np.abs(gt * p / gs - 1.0)

        # factored form vs expanded polynomials
        ep = mag_poly(e["e_num"], e["e_den"], GRID[::100])
        ef = emag(GRID[::100])
        poly_ok = bool(np.all(np.abs(ep - ef) <= 1e-8 * np.maximum(1.0, ef)))
        gmax, rmax, ok, note = grid_check(emag, norm, peak)
        if not poly_ok:
            ok = False
            note = (note + "; " if note else "") + "expanded poly != factored form"
        rows.append(("error", e["name"], norm, peak, gmax, ok, note))
        if not ok:
            dropped.append((e["name"], "linfnorm(tol=%g) disagrees with the frequency grid "
                            "(norm %.15g at %s, refined grid max %.15g): %s"
                            % (TOL, norm, peak, rmax, note)))
            continue
        ser = lambda g: {"num": flist(g["num"]), "den": flist(g["den"]), "delay": float(g["delay"])}
        results["error_cases"].append({
            "name": e["name"], "description": e["description"],
            "target": ser(t), "source": ser(s), "pade_order": int(e["pade_order"]),
            "e_num": flist(e["e_num"]), "e_den": flist(e["e_den"]),
            "norm": norm, "peak_rad_s": peak})

    with open(OUT, "w") as f:
        json.dump(results, f, indent=1)
        f.write("\n")

    print("control %s, slycot %s, numpy %s" % (control.__version__, slycot.__version__, np.__version__))
    print("wrote %s: %d cases, %d pade, %d error_cases"
          % (OUT, len(results["cases"]), len(results["pade"]), len(results["error_cases"])))
    print("%-6s %-28s %22s %22s %22s %-4s %s" % ("kind", "name", "norm", "peak_rad_s", "grid_max", "ok", "note"))
    for kind, name, norm, peak, gmax, ok, note in rows:
        print("%-6s %-28s %22.15g %22s %22.15g %-4s %s"
              % (kind, name, norm, "inf" if peak is None else "%.15g" % peak, gmax,
                 "ok" if ok else "FAIL", note))
    for name, why in dropped:
        print("DROPPED %s: %s" % (name, why))


if __name__ == "__main__":
    main()
