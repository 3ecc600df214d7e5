"""Type stubs of the shareguard package (the native module `shareguard._shareguard`)."""

import os
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.ArrayLike, Sequence[float]]
#: A system: a shareguard TransferFunction, a SISO python-control system, or (system, delay_s).
System = Union["TransferFunction", Any, Tuple[Any, float]]
PathLike = Union[str, "os.PathLike[str]"]

class InputError(ValueError):
    """Bad input: the message names the value, array, file or setting and what would fix it."""

class LogRejected(InputError):
    """A flight log that cannot be used (cut short, saturated, not linear, …): fly it again."""

class TransferFunction:
    """G(s) = num(s)/den(s)·e^(−s·delay): coefficients highest power of s first, delay in s."""

    def __init__(self, num: ArrayLike, den: ArrayLike, delay: float = 0.0) -> None: ...
    @classmethod
    def from_control(cls, sys: Any, delay: float = 0.0) -> "TransferFunction":
        """A SISO continuous-time python-control system (python-control carries no delay)."""
    @property
    def num(self) -> list[float]: ...
    @property
    def den(self) -> list[float]: ...
    @property
    def delay(self) -> float:
        """τ, seconds."""
    @property
    def poles(self) -> npt.NDArray[np.complex128]: ...
    @property
    def zeros(self) -> npt.NDArray[np.complex128]: ...
    def frequency_response(self, omega_rad_s: ArrayLike) -> npt.NDArray[np.complex128]:
        """G(jω) at every ω (rad/s), the delay exact."""
    def simulate(self, u: ArrayLike, sample_period: float) -> npt.NDArray[np.float64]:
        """The output from rest for u held over each sample period (exact ZOH), delay shifted."""

def analyze(
    target: System,
    sources: Mapping[str, System],
    band: Optional[Tuple[float, float]] = None,
    pade_order: int = 3,
    trajectories: Optional[Sequence[Union[str, Tuple[str, float], Tuple[ArrayLike, ArrayLike]]]] = None,
    sample_period: float = 0.001,
) -> dict[str, Any]:
    """Exact analysis of known models: the dict of `shareguard analyze --json`.

    Per source: Theorem 1's conditions, ‖G_s⁻¹G_t − 1‖∞ both ways and their asymmetry, the exact
    supremum of |E(jω)| over `band` (rad/s), the ν-gap and, per trajectory, ‖y_d‖₂, the bound,
    the baseline and exact-inverse errors. A trajectory is an expression ("0.25*sin(1.087*t)",
    20 s), an (expression, duration_s) pair or a (t, y_d) pair of arrays.
    """

class Experiment:
    """One experiment to fly on the target and every source."""

    @property
    def time(self) -> npt.NDArray[np.float64]:
        """t_k = k·Δt, s."""
    @property
    def reference(self) -> npt.NDArray[np.float64]:
        """The reference r(t_k) to fly."""
    @property
    def frequencies_rad_s(self) -> npt.NDArray[np.float64]: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def sample_period_s(self) -> float: ...
    @property
    def iteration(self) -> int: ...
    def plan(self) -> dict[str, Any]: ...

class Estimator:
    """Algorithm 1 for one axis, ask/tell: `suggest()`, fly it, `observe(...)`, until None.

    `options` are the keys of `[certify]`: relative_tolerance, consecutive, min_iterations,
    max_iterations, min_settle, settle_periods, periods, min_window, sample_period, grid_points,
    kernel ("matern52" | "squared_exponential"), input ("linear" | "log").
    """

    def __init__(
        self,
        sources: Union[Sequence[str], Mapping[str, Any]],
        band: Tuple[float, float],
        amplitude: float = 1.0,
        seed: int = 0,
        design: Optional[str] = None,
        **options: Any,
    ) -> None: ...
    def suggest(self) -> Optional[Experiment]: ...
    def observe(
        self,
        experiment: Experiment,
        target_output: ArrayLike,
        source_outputs: Mapping[str, ArrayLike],
    ) -> None: ...
    @property
    def converged(self) -> bool: ...
    @property
    def iterations(self) -> int: ...
    @property
    def target_seconds(self) -> float: ...
    @property
    def sources(self) -> list[str]: ...
    @property
    def design(self) -> str: ...
    def estimates(self) -> dict[str, dict[str, float]]:
        """Per source: e_hat (Ê* = μ + 3σ at ω*), omega_star_rad_s, mean, sigma."""
    def certify(
        self, t: ArrayLike, y_d: ArrayLike, baseline_error: Optional[float] = None
    ) -> dict[str, dict[str, Any]]:
        """Per source, the certificate of `certify --json`'s certificates[] on y_d(t)."""
    def copy(self) -> "Estimator": ...
    def __copy__(self) -> "Estimator": ...

class Study:
    """The study store of `shareguard study` (SQLite): plans, logs and certificates on real
    robots. Each call reopens the file, as each CLI command does, so Python and the CLI can take
    turns on one store."""

    @staticmethod
    def create(path: PathLike, config: Union[str, Mapping[str, Any]]) -> "Study":
        """A new store at `path` from a config dict or TOML text (`study new`)."""
    @staticmethod
    def open(path: PathLike) -> "Study": ...
    @property
    def path(self) -> "os.PathLike[str]": ...
    @property
    def target(self) -> str: ...
    @property
    def sources(self) -> list[str]: ...
    @property
    def axes(self) -> list[str]: ...
    @property
    def design(self) -> str:
        """"paper" (one sinusoid per axis and robot) or "multisine" (one flight per robot)."""
    def describe(self) -> dict[str, Any]:
        """The dict of `study new --json`."""
    def next(self) -> list[dict[str, Any]]:
        """`study next --json`'s items, each with `time` (s) and `reference` (an array, or a dict
        axis → array for a multisine flight); an empty list once every axis has finished."""
    def ingest(
        self,
        robot: str,
        plan_id: str,
        t: ArrayLike,
        reference: Union[ArrayLike, Mapping[str, ArrayLike]],
        output: Union[ArrayLike, Mapping[str, ArrayLike]],
        time_unit: str = "s",
    ) -> dict[str, Any]:
        """A log of `plan_id` flown by `robot` (the dict of `study ingest --json`); `time_unit`
        is t's unit ("s", "ms", "us", "ns"), from any origin; raises LogRejected for a log to
        fly again, and nothing is stored then."""
    def status(self) -> dict[str, Any]:
        """The dict of `study status --json`."""
    def certify(
        self,
        t: ArrayLike,
        y_d: Union[ArrayLike, Mapping[str, ArrayLike]],
        baseline_output: Optional[Union[ArrayLike, Mapping[str, ArrayLike]]] = None,
        source_outputs: Optional[Mapping[str, Union[ArrayLike, Mapping[str, ArrayLike]]]] = None,
    ) -> dict[str, Any]:
        """Certificates on y_d(t) (`study certify --json`'s keys); `baseline_output` is the
        target's logged output flying y_d without a module, its noise energy taken off;
        `source_outputs` maps a source to its output flying y_d with its own module
        (`--source-residual`), which gives it the learned module's bound."""
    def import_from(self, path: PathLike, robot: str) -> int:
        """Imports `robot`'s samples from another study's store; returns how many."""

def fit_response(
    t: ArrayLike, reference: ArrayLike, output: ArrayLike, frequencies_rad_s: ArrayLike
) -> dict[str, npt.NDArray[Any]]:
    """Ĝ(jω) from a log of any excitation: frequencies_rad_s, response (complex),
    standard_error, reference_amplitude."""

def read_bag(
    path: PathLike,
    reference_topic: str,
    output_topic: str,
    axes: Sequence[str] = ("x", "y", "z"),
) -> dict[str, Any]:
    """The flight log a ROS 2 bag (MCAP) holds, as `study ingest LOG.mcap` reads it: `t` (s from
    the first reference message) and `reference`, `output` (dicts axis → array, the output
    interpolated onto the reference's stamps); raises InputError naming the bag's topics when one
    is missing."""

def reproduce(out: Optional[PathLike] = None, seed: int = 0, quick: bool = False) -> dict[str, Any]:
    """The paper's Sec. V in simulation: the dict of `reproduce --json` (files into `out`)."""
