"""The cost of `Estimator.observe` from Python against the Rust call it wraps.

The case of `crates/core/benches/iteration.rs`'s `ask_tell_20th/n5`: five first-order sources
(τ = 0.05, 0.2, 0.4, 0.7, 1.0 s) against G_t = 1/(0.3 s + 1), the paper's design, 19 experiments
observed, the 20th timed; outputs simulated by the library (TransferFunction.simulate), so the
samples are the Rust benchmark's. Each timed call observes on a fresh copy of the estimator.

    python python/benches/observe.py            # after `maturin develop --release`
    cargo bench -p shareguard --bench iteration -- ask_tell_20th
"""

from __future__ import annotations

import statistics
import time

import shareguard as sg

TAUS = [0.05, 0.2, 0.4, 0.7, 1.0]
NAMES = [f"s{i + 1}" for i in range(len(TAUS))]
SAMPLES = 20


def first_order(tau: float) -> sg.TransferFunction:
    return sg.TransferFunction([1.0], [tau, 1.0])


def setup():
    target = first_order(0.3)
    sources = [first_order(t) for t in TAUS]
    estimator = sg.Estimator(
        NAMES, (0.1, 20.0), design="paper", min_iterations=100, max_iterations=100
    )
    while True:
        experiment = estimator.suggest()
        dt = experiment.sample_period_s
        target_output = target.simulate(experiment.reference, dt)
        outputs = {n: g.simulate(experiment.reference, dt) for n, g in zip(NAMES, sources)}
        if estimator.iterations == SAMPLES - 1:
            return estimator, experiment, target_output, outputs
        estimator.observe(experiment, target_output, outputs)


def main(samples: int = 50) -> None:
    estimator, experiment, target_output, outputs = setup()
    print(f"ask/tell N = 5: the 20th experiment at ω = {experiment.frequencies_rad_s[0]:.6f} rad/s")
    copies = [estimator.copy() for _ in range(samples + 5)]
    times = []
    for copy in copies:
        start = time.perf_counter()
        copy.observe(experiment, target_output, outputs)
        times.append(time.perf_counter() - start)
    times = times[5:]  # warm-up
    print(
        f"Estimator.observe (N = 5, 20th experiment): median {statistics.median(times) * 1e3:.3f} ms, "
        f"mean {statistics.mean(times) * 1e3:.3f} ms over {len(times)} calls"
    )


if __name__ == "__main__":
    main()
