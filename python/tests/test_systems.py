"""TransferFunction, fit_response and the exceptions, against python-control and numpy."""

from __future__ import annotations

import control
import numpy as np
import pytest

import shareguard as sg
from conftest import fly


def test_from_control_keeps_the_coefficients_and_adds_the_delay():
    sys = control.tf([2.0, 1.0], [1.0, 3.0, 2.0])
    g = sg.TransferFunction.from_control(sys, delay=0.05)
    assert g.num == [2.0, 1.0]
    assert g.den == [1.0, 3.0, 2.0]
    assert g.delay == 0.05
    omega = np.logspace(-2, 2, 50)
    expected = control.frequency_response(sys, omega).complex.reshape(-1) * np.exp(
        -1j * omega * 0.05
    )
    assert np.allclose(g.frequency_response(omega), expected, rtol=1e-12, atol=1e-15)
    assert np.allclose(np.sort_complex(g.poles), np.sort_complex(control.poles(sys)))


def test_a_state_space_system_is_taken_too():
    sys = control.ss(control.tf([16.0], [1.0, 2.4, 16.0]))
    g = sg.TransferFunction.from_control(sys)
    assert np.allclose(g.frequency_response([1.0, 4.0]), [16 / (16 - 1 + 2.4j), 16 / (2.4 * 4j)])


def test_simulate_is_the_zero_order_hold_response_of_python_control():
    sys = control.tf([16.0], [1.0, 2.4, 16.0])
    g = sg.TransferFunction.from_control(sys, delay=0.023)
    t = np.arange(0, 10, 0.01)
    u = np.sin(1.3 * t) + 0.2 * np.sign(np.sin(0.4 * t))
    assert np.allclose(g.simulate(u, 0.01), fly(sys, 0.023, t, u), atol=1e-9)


def test_fit_response_recovers_a_multisine_log():
    sys = control.tf([16.0], [1.0, 2.4, 16.0])
    g = sg.TransferFunction.from_control(sys, delay=0.02)
    dt = 0.01
    t = np.arange(0, 60, dt)
    lines = np.array([0.5, 1.5, 3.0, 7.0])
    reference = sum(0.2 * np.sin(w * t + k) for k, w in enumerate(lines))
    output = fly(sys, 0.02, t, reference)
    rng = np.random.default_rng(0)
    noisy = output + rng.normal(0, 0.01, t.size)
    settled = t >= 20
    fit = sg.fit_response(t[settled], reference[settled], noisy[settled], lines)
    # ZOH: the held reference is the sampled one delayed by Δt/2 on average.
    truth = g.frequency_response(lines) * np.exp(-0.5j * lines * dt)
    error = np.abs(fit["response"] - truth)
    assert np.all(error < 4 * fit["standard_error"] + 2e-3 * np.abs(truth)), (error, fit)
    assert np.all(fit["reference_amplitude"] == pytest.approx(0.2, rel=1e-2))


@pytest.mark.parametrize(
    "call",
    [
        lambda: sg.TransferFunction([1.0], [0.0, 1.0]),
        lambda: sg.TransferFunction([1.0, 2.0, 3.0], [1.0, 1.0]),
        lambda: sg.TransferFunction([1.0], [1.0, 1.0], delay=float("nan")),
        lambda: sg.TransferFunction("abc", [1.0]),
        lambda: sg.TransferFunction.from_control(control.tf([1], [1, 1], 0.1)),
        lambda: sg.TransferFunction.from_control(control.tf([[[1]], [[1]]], [[[1, 1]], [[1, 2]]])),
        lambda: sg.TransferFunction.from_control("not a system"),
        lambda: sg.Estimator([], (0.1, 20.0)),
        lambda: sg.Estimator(["a", "a"], (0.1, 20.0)),
        lambda: sg.Estimator([f"s{i}" for i in range(100_000)], (0.1, 20.0)),
        lambda: sg.Estimator(["a"], (0.1, 20.0), max_iterations=10**9),
        lambda: sg.Estimator(["a"], (1e-6, 20.0), min_window=3600.0),
        lambda: sg.Estimator(["a"], (20.0, 0.1)),
        lambda: sg.Estimator(["a"], (0.1, 20.0), design="fastest"),
        lambda: sg.Estimator(["a"], (0.1, 20.0), unknown_key=3),
        lambda: sg.Estimator(["a"], (0.1, 20.0), min_settle=-1.0),
        lambda: sg.fit_response([0, 1, 2], [0, 1], [0, 1, 2], [1.0]),
        lambda: sg.fit_response(np.arange(100.0), np.zeros(100), np.zeros(100), [1.0]),
        lambda: sg.fit_response(np.arange(100.0), np.ones(100), np.ones(100), [float("inf")]),
    ],
)
def test_bad_input_raises_input_error(call):
    with pytest.raises(sg.InputError) as raised:
        call()
    assert isinstance(raised.value, ValueError)
    assert str(raised.value)


def test_an_observation_of_the_wrong_shape_changes_nothing():
    estimator = sg.Estimator(["a"], (0.1, 20.0), design="paper")
    experiment = estimator.suggest()
    n = experiment.time.size
    with pytest.raises(sg.InputError, match="output samples"):
        estimator.observe(experiment, np.zeros(n - 1), {"a": np.zeros(n)})
    with pytest.raises(sg.InputError, match="not a source"):
        estimator.observe(experiment, np.zeros(n), {"a": np.zeros(n), "b": np.zeros(n)})
    with pytest.raises(sg.InputError, match="finite"):
        estimator.observe(experiment, np.full(n, np.nan), {"a": np.zeros(n)})
    assert estimator.iterations == 0
    # A log that is not a response (all zeros) is a flight to fly again.
    with pytest.raises(sg.InputError):
        estimator.observe(experiment, np.zeros(n), {"a": np.zeros(n)})
    assert estimator.iterations == 0
    assert estimator.suggest().iteration == 0
