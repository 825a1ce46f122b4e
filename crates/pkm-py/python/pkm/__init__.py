"""pkm: layouts of the UPV 3UPS-RPU knee-rehabilitation parallel robot away from singularities.

The Rust library `pkm-core` as a Python module, numpy in and out. Names mirror the library and
the keyword arguments are the CLI's option names:

    import pkm
    robot = pkm.Robot.preset()                      # the lab's robot
    cf1 = pkm.Geometry.preset("cf1")
    r = pkm.check(robot, cf1, "tr1", profile="lab")  # r.to_dict() == `pkm check tr1 --json ...`
    best = pkm.optimize(robot, "tr5", vars=7)        # best.feasible, best["geometry"]
    out = pkm.evaluate(robot, cf1, poses)            # poses: (N, 4) array -> dict of arrays
    ex = pkm.exercise("knee-extension", "patient.toml", from_deg=90, to_deg=80, speed_deg_s=10)
    pkm.check(robot, cf1, ex["trajectory"])          # ex["pose"]: (N, 4), ex["knee_deg"]: (N,)

Bad input raises ValueError with the library's message; an infeasible answer is a result with
``feasible == False``. Long calls release the interpreter, accept ``progress=callable(n)`` and
stop on Ctrl-C (KeyboardInterrupt).
"""

from typing import Any, Dict, Optional, Tuple

import numpy as _np

from . import _pkm
from ._pkm import (
    Geometry,
    PkmResult,
    Robot,
    Trajectory,
    __version__,
    ask,
    certify,
    check,
    exercise,
    fk_all,
    session,
    calibrate,
    inspect,
    holes,
    optimize,
    plan,
    request,
    schema,
    study,
)


def _as_rows(name: str, value: Any) -> "_np.ndarray":
    """An (N, 4) float64 array, or a ValueError that says what was given."""
    try:
        rows = _np.ascontiguousarray(value, dtype=_np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected an (N, 4) array of numbers ({e})") from None
    if rows.ndim != 2 or rows.shape[1] != 4:
        raise ValueError(
            f"{name}: expected an (N, 4) array of xm, zm, θ, ψ, got shape {list(rows.shape)}"
            " (one pose is [[xm, zm, θ, ψ]])"
        )
    return rows


def evaluate(
    robot: Robot,
    geometry: Geometry,
    poses: "_np.typing.ArrayLike",
    velocities: "Optional[_np.typing.ArrayLike]" = None,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
    accelerations: "Optional[_np.typing.ArrayLike]" = None,
    dynamics: Optional[str] = None,
) -> Dict[str, "_np.ndarray"]:
    """Evaluate N poses of a layout (see ``pkm._pkm.evaluate``).

    ``poses`` (and ``velocities``, ``accelerations``) may be any array-like of shape (N, 4): a
    list of lists, an integer or non-contiguous array; they are converted to contiguous float64
    arrays. ``dynamics`` is ``"quasi-static"`` (default) or ``"full"``.
    """
    poses = _as_rows("poses", poses)
    if velocities is not None:
        velocities = _as_rows("velocities", velocities)
    if accelerations is not None:
        accelerations = _as_rows("accelerations", accelerations)
    return _pkm.evaluate(
        robot, geometry, poses, velocities, load, payload, no_friction, accelerations, dynamics
    )


__all__ = [
    "Geometry",
    "PkmResult",
    "Robot",
    "Trajectory",
    "__version__",
    "ask",
    "certify",
    "check",
    "evaluate",
    "exercise",
    "fk_all",
    "session",
    "calibrate",
    "inspect",
    "holes",
    "optimize",
    "plan",
    "request",
    "schema",
    "study",
]
