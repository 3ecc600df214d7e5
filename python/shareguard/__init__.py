"""shareguard: to share or not to share an inverse-dynamics module between robots.

The same engine as the ``shareguard`` command line, native (Rust, PyO3):

- :class:`TransferFunction` and :func:`analyze` — exact analysis of known models (Theorem 1,
  ‖E‖∞, the band supremum, the ν-gap, asymmetry);
- :class:`Estimator` — Algorithm 1 ask/tell on robots you fly yourself, and its certificates;
- :class:`Study` — the study store of ``shareguard study`` (plans, logs, certificates);
- :func:`fit_response` — frequency responses from any log;
- :func:`read_bag` — a ROS 2 bag's flight log as arrays, for :meth:`Study.ingest`;
- :func:`reproduce` — the paper's Sec. V in simulation.

Bad input raises :class:`InputError` (a ``ValueError``), a log to fly again
:class:`LogRejected`, a failure of the numerics ``RuntimeError``, of a file ``OSError``.
"""

from ._shareguard import (
    Estimator,
    Experiment,
    InputError,
    LogRejected,
    Study,
    TransferFunction,
    __version__,
    analyze,
    fit_response,
    read_bag,
    reproduce,
)

__all__ = [
    "Estimator",
    "Experiment",
    "InputError",
    "LogRejected",
    "Study",
    "TransferFunction",
    "__version__",
    "analyze",
    "fit_response",
    "read_bag",
    "reproduce",
]
