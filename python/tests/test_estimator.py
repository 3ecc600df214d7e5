"""Algorithm 1 ask/tell from Python on robots that are python-control systems, against
`shareguard certify` flying the same systems."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

import shareguard as sg
from conftest import fly, run_cli

TARGET = (control.tf([16.0], [1.0, 2.4, 16.0]), 0.02)
SOURCES = {
    "parrot": (control.tf([4.0], [1.0, 3.2, 4.0]), 0.1),
    "fast": (control.tf([1.0], [0.1, 1.0]), 0.0),
}
BAND = (0.1, 20.0)


def certify_in_python(design: str) -> sg.Estimator:
    estimator = sg.Estimator(list(SOURCES), BAND, amplitude=1.0, seed=0, design=design)
    while (experiment := estimator.suggest()) is not None:
        target = fly(*TARGET, experiment.time, experiment.reference)
        sources = {
            name: fly(sys, delay, experiment.time, experiment.reference)
            for name, (sys, delay) in SOURCES.items()
        }
        estimator.observe(experiment, target, sources)
    return estimator


def systems_toml(design: str) -> str:
    def table(name, sys, delay):
        num, den = control.tfdata(sys)
        return (
            f"[systems.{name}]\nnum = {list(map(float, num[0][0]))}\n"
            f"den = {list(map(float, den[0][0]))}\ndelay = {delay}\n"
        )

    tables = [table("target", *TARGET)] + [table(n, *s) for n, s in SOURCES.items()]
    return "\n".join(tables) + (
        "\n[certify]\ntarget = \"target\"\n"
        f"sources = {json.dumps(list(SOURCES))}\nband = {list(BAND)}\n"
        f"noise_std = 0.0\namplitude = 1.0\nseed = 0\ndesign = \"{design}\"\n"
        "\n[[trajectories]]\nexpression = \"0.25*sin(1.087*t)\"\nduration = 20.0\n"
    )


@pytest.mark.parametrize("design", ["multisine", "paper"])
def test_ask_tell_matches_the_cli_on_the_same_systems(tmp_path, design):
    estimator = certify_in_python(design)
    assert estimator.converged
    config = tmp_path / "certify.toml"
    config.write_text(systems_toml(design))
    result = run_cli("certify", str(config), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert estimator.iterations == report["iterations"]
    assert estimator.target_seconds == pytest.approx(report["target_seconds"], rel=1e-9)
    estimates = estimator.estimates()
    for source in report["sources"]:
        mine = estimates[source["name"]]
        # The two simulations differ only by rounding (python-control's ZOH discretisation
        # against the library's): within one standard error of the fit, far below σ.
        assert mine["e_hat"] == pytest.approx(source["e_hat"], rel=1e-3)
        assert mine["omega_star_rad_s"] == pytest.approx(source["omega_star_rad_s"], rel=1e-2)
    # The certificate on the same trajectory, with the baseline flown on the target.
    t = np.arange(0, 20.0, 0.01)
    y_d = 0.25 * np.sin(1.087 * t)
    baseline = fly(*TARGET, t, y_d)
    baseline_error = float(np.sqrt(np.sum((baseline - y_d) ** 2) * 0.01))
    certificates = estimator.certify(t, y_d, baseline_error=baseline_error)
    for cli_certificate in report["certificates"]:
        mine = certificates[cli_certificate["source"]]
        assert set(mine) == set(cli_certificate)
        assert mine["verdict"] == cli_certificate["verdict"]
        assert mine["bound"] == pytest.approx(cli_certificate["bound"], rel=1e-3)
        assert mine["baseline_error"] == pytest.approx(cli_certificate["baseline_error"], rel=1e-3)


def test_a_certificate_without_baseline_guarantees_nothing():
    estimator = certify_in_python("multisine")
    t = np.arange(0, 20.0, 0.01)
    certificates = estimator.certify(t, 0.25 * np.sin(1.087 * t))
    for certificate in certificates.values():
        assert certificate["verdict"] == "not_certified"
        assert certificate["baseline_error"] is None
        assert any("no baseline" in reason for reason in certificate["certified"]["reasons"])


def test_an_unconverged_estimate_is_not_certified():
    estimator = sg.Estimator(["parrot"], BAND, design="paper")
    experiment = estimator.suggest()
    estimator.observe(
        experiment,
        fly(*TARGET, experiment.time, experiment.reference),
        {"parrot": fly(*SOURCES["parrot"], experiment.time, experiment.reference)},
    )
    assert not estimator.converged
    t = np.arange(0, 20.0, 0.01)
    certificate = estimator.certify(t, 0.25 * np.sin(1.087 * t), baseline_error=100.0)["parrot"]
    assert certificate["verdict"] == "not_certified"
    assert certificate["certified"]["converged"] is False
