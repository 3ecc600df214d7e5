"""`shareguard.analyze` on python-control systems against `control.linfnorm` (the Padé models)
and a dense frequency grid (the exact delays), and against `shareguard analyze --json`."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

import shareguard as sg
from conftest import run_cli

TARGET = (control.tf([16.0], [1.0, 2.4, 16.0]), 0.02)
SOURCES = {
    "parrot": (control.tf([4.0], [1.0, 3.2, 4.0]), 0.1),
    "light": (control.tf([17.64], [1.0, 2.52, 17.64]), 0.02),
    "lag": (control.tf([1.0], [0.25, 1.0]), 0.0),
}
BAND = (0.1, 20.0)


def error_system_pade(target, source, order):
    """E = G_s⁻¹ G_t − 1 with the net delay τ_t − τ_s as a Padé model (python-control)."""
    (gt, tau_t), (gs, tau_s) = target, source
    rational = control.minreal(gt / gs, verbose=False)
    net = tau_t - tau_s
    if net != 0.0:
        num, den = control.pade(abs(net), order)
        pade = control.tf(num, den) if net > 0 else control.tf(den, num)
        rational = rational * pade
    return rational - 1


def error_response(target, source, omega):
    (gt, tau_t), (gs, tau_s) = target, source
    s = 1j * omega
    response = lambda g: control.evalfr(g, s) if np.isscalar(s) else g(s)  # noqa: E731
    return response(gt) / response(gs) * np.exp(-s * (tau_t - tau_s)) - 1


@pytest.fixture(scope="module")
def report():
    return sg.analyze(TARGET, SOURCES, band=BAND, pade_order=3)


def test_the_norm_is_python_controls_linfnorm_of_the_pade_model(report):
    assert [p["source"] for p in report["pairs"]] == list(SOURCES)
    for pair in report["pairs"]:
        source = SOURCES[pair["source"]]
        expected, _ = control.linfnorm(error_system_pade(TARGET, source, 3))
        assert pair["hinf_norm"]["status"] == "finite"
        assert pair["hinf_norm"]["value"] == pytest.approx(expected, rel=1e-6)
        reverse_system = error_system_pade(source, TARGET, 3)
        num, den = control.tfdata(reverse_system)
        if len(np.trim_zeros(num[0][0], "f")) > len(np.trim_zeros(den[0][0], "f")):
            # The target's inverse on a source of lower relative degree: E is improper, ‖E‖∞ = ∞.
            assert pair["reverse_hinf_norm"]["status"] == "infinite"
            assert pair["asymmetry_ratio"] is None
            continue
        reverse, _ = control.linfnorm(reverse_system)
        assert pair["reverse_hinf_norm"]["value"] == pytest.approx(reverse, rel=1e-6)
        assert pair["asymmetry_ratio"] == pytest.approx(expected / reverse, rel=1e-6)


def test_the_band_supremum_is_the_dense_grids_maximum_with_exact_delays(report):
    omega = np.geomspace(*BAND, 200_001)
    for pair in report["pairs"]:
        magnitude = np.abs(error_response(TARGET, SOURCES[pair["source"]], omega))
        band_sup = pair["band_sup"]["value"]
        # Never below what the grid sees, and no higher than the grid's refinement allows.
        assert band_sup >= magnitude.max() * (1 - 1e-12)
        assert band_sup <= magnitude.max() * (1 + 1e-6)


def test_python_and_the_cli_give_the_same_analysis(tmp_path, report):
    def table(name, sys, delay):
        num, den = control.tfdata(sys)
        return f"[systems.{name}]\nnum = {list(map(float, num[0][0]))}\nden = {list(map(float, den[0][0]))}\ndelay = {delay}\n"

    path = tmp_path / "systems.toml"
    path.write_text("\n".join([table("target", *TARGET)] + [table(n, *s) for n, s in SOURCES.items()]))
    args = ["analyze", str(path), "--target", "target", "--band", f"{BAND[0]}:{BAND[1]}"]
    for name in SOURCES:
        args += ["--source", name]
    result = run_cli(*args, "--json")
    assert result.returncode == 0, result.stderr
    from_cli = json.loads(result.stdout)
    assert from_cli.pop("file") == str(path)
    assert report.pop("file") is None
    assert report == from_cli


def test_trajectories_are_certified_in_every_form():
    t = np.arange(0, 20, 0.001)
    report = sg.analyze(
        TARGET,
        {"lag": SOURCES["lag"]},
        trajectories=["0.25*sin(1.087*t)", ("0.1*sin(3*t)", 10.0), (t, 0.25 * np.sin(1.087 * t))],
    )
    checks = report["pairs"][0]["trajectories"]
    assert len(checks) == 3
    assert checks[0]["desired_norm"] == pytest.approx(checks[2]["desired_norm"], rel=1e-6)
    for check in checks:
        # Theorem 1 on the simulated error of the exact inverse: ‖e‖₂ ≤ ‖E‖∞ ‖y_d‖₂.
        assert check["theorem_applies"]
        assert check["exact_inverse_error"] <= check["bound"] * (1 + 1e-9)
        assert check["bound"] == pytest.approx(check["error_norm"] * check["desired_norm"], rel=1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"band": (20.0, 0.1)},
        {"pade_order": 0},
        {"sample_period": -1.0},
        {"trajectories": ["sin("]},
        {"trajectories": [42]},
        # 1 100 trajectories of 1 000 s at 1 ms on one source: 1.1e9 samples, beyond the run limit.
        {"trajectories": [("sin(t)", 1000.0)] * 1100},
    ],
)
def test_bad_settings_raise_input_error(kwargs):
    with pytest.raises(sg.InputError):
        sg.analyze(TARGET, {"lag": SOURCES["lag"]}, **kwargs)


def test_bad_systems_raise_input_error():
    with pytest.raises(sg.InputError, match="sources"):
        sg.analyze(TARGET, {})
    with pytest.raises(sg.InputError, match="zero"):
        sg.analyze(TARGET, {"zero": sg.TransferFunction([0.0], [1.0, 1.0])})
    with pytest.raises(sg.InputError, match="expected"):
        sg.analyze(TARGET, {"x": "not a system"})
    with pytest.raises(sg.InputError, match="dict"):
        sg.analyze(TARGET, [SOURCES["lag"]])
