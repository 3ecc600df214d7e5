"""Shared pieces of the pytest suite: robots simulated with python-control, the CLI binary."""

from __future__ import annotations

import os
import pathlib
import subprocess

import control
import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def fly(sys, delay: float, time: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """The output of a python-control system with a delay to `reference` held over each sample
    (zero-order hold, as a robot's controller holds its set-point), from rest: the system is
    sampled with `control.sample_system(..., 'zoh')` and flown by `control.forced_response`; the
    delay shifts the output, linearly interpolated, zero before it starts."""
    dt = float(time[1] - time[0])
    discrete = control.sample_system(sys, dt, method="zoh")
    response = control.forced_response(discrete, T=time, U=reference)
    output = np.asarray(response.outputs, dtype=float).reshape(-1)
    return np.interp(time - delay, time, output, left=0.0)


def cli() -> str:
    """The `shareguard` binary built from this tree (scripts/test sets SHAREGUARD_BIN)."""
    path = os.environ.get("SHAREGUARD_BIN", str(ROOT / "target" / "debug" / "shareguard"))
    if not pathlib.Path(path).exists():
        pytest.fail(f"{path}: build the CLI first (cargo build -p shareguard-cli)")
    return path


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([cli(), *args], capture_output=True, text=True, timeout=600)
