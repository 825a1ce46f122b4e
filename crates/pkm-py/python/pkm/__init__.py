"""pkm: layouts of the UPV 3UPS-RPU knee-rehabilitation parallel robot away from singularities.

The Rust library `pkm-core` as a Python module, numpy in and out. Names mirror the library and
the keyword arguments are the CLI's option names:

    import pkm
    robot = pkm.Robot.preset()                      # the lab's robot
    cf1 = pkm.Geometry.preset("cf1")
    r = pkm.check(robot, cf1, "tr1", profile="lab")  # r.to_dict() == `pkm check tr1 --json ...`
    best = pkm.optimize(robot, "tr5", vars=7)        # best.feasible, best["geometry"]
    out = pkm.evaluate(robot, cf1, poses)            # poses: (N, 4) array -> dict of arrays

Bad input raises ValueError with the library's message; an infeasible answer is a result with
``feasible == False``. Long calls release the interpreter, accept ``progress=callable(n)`` and
stop on Ctrl-C (KeyboardInterrupt).
"""

from typing import Dict, Optional, Tuple

import numpy as _np

from . import _pkm
from ._pkm import (
    Geometry,
    PkmResult,
    Robot,
    Trajectory,
    __version__,
    certify,
    check,
    fk_all,
    holes,
    optimize,
    plan,
    study,
)


def evaluate(
    robot: Robot,
    geometry: Geometry,
    poses: "_np.typing.ArrayLike",
    velocities: "Optional[_np.typing.ArrayLike]" = None,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
) -> Dict[str, "_np.ndarray"]:
    """Evaluate N poses of a layout (see ``pkm._pkm.evaluate``).

    ``poses`` (and ``velocities``) may be any array-like of shape (N, 4): a list of lists, an
    integer or non-contiguous array; they are converted to contiguous float64 arrays.
    """
    poses = _np.ascontiguousarray(poses, dtype=_np.float64)
    if velocities is not None:
        velocities = _np.ascontiguousarray(velocities, dtype=_np.float64)
    return _pkm.evaluate(robot, geometry, poses, velocities, load, payload, no_friction)


__all__ = [
    "Geometry",
    "PkmResult",
    "Robot",
    "Trajectory",
    "__version__",
    "certify",
    "check",
    "evaluate",
    "fk_all",
    "holes",
    "optimize",
    "plan",
    "study",
]
