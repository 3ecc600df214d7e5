"""python-control systems as plain coefficients, for the native module.

python-control's API is kept here, in Python: `control.tfdata` accepts any LTI system
(transfer function or state space) and returns MIMO-shaped nested arrays.
"""

from __future__ import annotations


def siso_coefficients(sys, name: str):
    """(num, den) of a continuous-time SISO python-control system, highest power first."""
    from . import InputError

    try:
        import control
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise InputError(
            f"{name}: a python-control system needs python-control (pip install control)"
        ) from error
    if not isinstance(sys, control.LTI):
        raise InputError(
            f"{name}: expected a python-control system, got {type(sys).__name__}"
        )
    if (sys.ninputs, sys.noutputs) != (1, 1):
        raise InputError(
            f"{name}: a {sys.noutputs}×{sys.ninputs} system; shareguard takes SISO systems "
            "(one input, one output): select one channel, e.g. sys[0, 0]"
        )
    if not control.isctime(sys, strict=True):
        raise InputError(
            f"{name}: a discrete-time system (dt = {sys.dt}); shareguard takes continuous-time "
            "systems (dt = 0)"
        )
    num, den = control.tfdata(sys)
    return [float(c) for c in num[0][0]], [float(c) for c in den[0][0]]
