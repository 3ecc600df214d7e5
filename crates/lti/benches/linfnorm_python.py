#!/usr/bin/env python3
"""Reference timing of python-control's L-infinity norm (for the lti criterion bench).

Times ``control.linfnorm(control.tf(num, den))`` -- i.e. including
python-control's TF construction and internal TF -> state-space conversion --
for the same three fixed systems that the Rust criterion bench uses:

  order 2: G2 = 16/(s^2 + 2.4 s + 16)
  order 4: G4 = G2 * 100/(s^2 + 1.0 s + 100)
  order 8: G8 = G4 * 2500/(s^2 + 5 s + 2500) * (0.1 s + 1)/(0.01 s + 1)
                   * 9/(s^2 + 0.3 s + 9)

linfnorm uses its default tolerance (1e-10).  Each system is timed with
timeit (repeat 7; `number` chosen so one repeat takes >= 0.2 s) and the
per-call median is reported in microseconds.

Usage:
    python3 crates/lti/benches/linfnorm_python.py          # human-readable
    python3 crates/lti/benches/linfnorm_python.py --json   # {"order_2_us": ..., ...}
"""

import argparse
import json
import platform
import statistics
import timeit

import numpy as np

import control
import slycot

REPEAT = 7
MIN_REPEAT_S = 0.2


def systems():
    g2_num, g2_den = [16.0], [1.0, 2.4, 16.0]
    g4_num = np.polymul(g2_num, [100.0])
    g4_den = np.polymul(g2_den, [1.0, 1.0, 100.0])
    g8_num = np.polymul(np.polymul(np.polymul(g4_num, [2500.0]), [0.1, 1.0]), [9.0])
    g8_den = np.polymul(np.polymul(np.polymul(g4_den, [1.0, 5.0, 2500.0]), [0.01, 1.0]),
                        [1.0, 0.3, 9.0])
    return [
        (2, [float(x) for x in g2_num], [float(x) for x in g2_den]),
        (4, [float(x) for x in g4_num], [float(x) for x in g4_den]),
        (8, [float(x) for x in g8_num], [float(x) for x in g8_den]),
    ]


def bench(num, den):
    stmt = lambda: control.linfnorm(control.tf(num, den))
    timer = timeit.Timer(stmt)
    number, _ = timer.autorange()  # smallest 1, 2, 5, 10, ... taking >= 0.2 s
    while timer.timeit(number) < MIN_REPEAT_S:
        number *= 2
    times = timer.repeat(repeat=REPEAT, number=number)
    return statistics.median(times) / number * 1e6, number


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true",
                    help='print only {"order_2_us": .., "order_4_us": .., "order_8_us": ..}')
    args = ap.parse_args()

    results = {}
    rows = []
    for order, num, den in systems():
        gpeak, fpeak = control.linfnorm(control.tf(num, den))
        us, number = bench(num, den)
        results["order_%d_us" % order] = us
        rows.append((order, float(gpeak), float(fpeak), us, number))

    if args.json:
        print(json.dumps(results))
        return

    print("python %s, control %s, slycot %s, numpy %s"
          % (platform.python_version(), control.__version__, slycot.__version__, np.__version__))
    print("control.linfnorm(control.tf(num, den)), timeit repeat=%d, median per call" % REPEAT)
    print("%-6s %20s %20s %12s %8s" % ("order", "norm", "peak_rad_s", "median_us", "number"))
    for order, gpeak, fpeak, us, number in rows:
        print("%-6d %20.15g %20.15g %12.2f %8d" % (order, gpeak, fpeak, us, number))


if __name__ == "__main__":
    main()
