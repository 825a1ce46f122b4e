"""Type stubs of the compiled module (see the package docstring)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Robot:
    @staticmethod
    def preset(name: str = "upv-3ups-rpu") -> "Robot": ...
    @staticmethod
    def from_toml(text: str, source: str = "robot.toml") -> "Robot": ...
    @staticmethod
    def from_dict(d: Dict[str, Any]) -> "Robot": ...
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...

class Geometry:
    @staticmethod
    def preset(name: str, robot: Optional["Robot"] = None) -> "Geometry": ...
    @staticmethod
    def from_values(values: Sequence[float]) -> "Geometry": ...
    @staticmethod
    def from_seven(values: Sequence[float]) -> "Geometry": ...
    @staticmethod
    def from_four(
        values: Sequence[float], mobile: Optional[Tuple[float, float, float]] = None
    ) -> "Geometry": ...
    def values(self) -> List[float]: ...
    @property
    def label(self) -> str: ...

class Trajectory:
    @staticmethod
    def builtin(name: str) -> "Trajectory": ...
    @staticmethod
    def from_toml(text: str, source: str = "trajectory.toml") -> "Trajectory": ...
    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> "Trajectory": ...
    @staticmethod
    def from_lab_dir(
        folder: Union[str, PathLike[str]],
        robot: Optional["Robot"] = None,
        geometry: Optional[Geometry] = None,
    ) -> "Trajectory": ...
    def with_force_file(self, path: Union[str, PathLike[str]]) -> "Trajectory": ...
    @property
    def has_force(self) -> bool: ...
    @property
    def name(self) -> str: ...
    @property
    def duration(self) -> float: ...
    def sample(
        self, dt: float = 0.01
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

class PkmResult:
    def to_dict(self) -> Dict[str, Any]: ...
    def to_json(self) -> str: ...
    @property
    def feasible(self) -> bool: ...
    @property
    def kind(self) -> str: ...
    def __getitem__(self, key: str) -> Any: ...

Exercise = Union[str, Trajectory]
Progress = Optional[Callable[[int], object]]

def evaluate(
    robot: Robot,
    geometry: Geometry,
    poses: npt.ArrayLike,
    velocities: Optional[npt.ArrayLike] = None,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
    accelerations: Optional[npt.ArrayLike] = None,
    dynamics: Optional[str] = None,
) -> Dict[str, npt.NDArray[np.float64]]: ...
def check(
    robot: Robot,
    geometry: Geometry,
    exercise: Exercise,
    *,
    dt: Optional[float] = None,
    samples: Optional[int] = None,
    profile: Optional[str] = None,
    stroke_margin_mm: Optional[float] = None,
    angle_margin_deg: Optional[float] = None,
    min_ots_deg: Optional[float] = None,
    min_abs_det: Optional[float] = None,
    max_force_n: Optional[float] = None,
    capacity: bool = False,
    tolerance: Optional[Tuple[float, float]] = None,
    builds: Optional[int] = None,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
    wrench_box: Optional[Tuple[float, float, float, float, float, float]] = None,
    wrench_frame: Optional[str] = None,
    wrench_polytope: Optional[str] = None,
    dynamics: Optional[str] = None,
    progress: Progress = None,
) -> PkmResult: ...
def optimize(
    robot: Robot,
    exercise: Exercise,
    *,
    vars: int = 7,
    fixed_mobile: Optional[Tuple[float, float, float]] = None,
    via: int = 11,
    starts: int = 160,
    seed: int = 1,
    seeds: int = 1,
    paper: bool = False,
    solver: str = "slsqp",
    max_evals: int = 400,
    start: Optional[Geometry] = None,
    profile: Optional[str] = None,
    stroke_margin_mm: Optional[float] = None,
    angle_margin_deg: Optional[float] = None,
    min_ots_deg: Optional[float] = None,
    min_abs_det: Optional[float] = None,
    max_force_n: Optional[float] = None,
    capacity: bool = False,
    tolerance: Optional[Tuple[float, float]] = None,
    certify: bool = False,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
    wrench_box: Optional[Tuple[float, float, float, float, float, float]] = None,
    wrench_frame: Optional[str] = None,
    wrench_polytope: Optional[str] = None,
    dynamics: Optional[str] = None,
    objective: str = "sum-squares",
    bounds: Optional[List[Tuple[float, float]]] = None,
    polish: Optional[int] = None,
    screen_evals: Optional[int] = None,
    hops: Optional[int] = None,
    angle_corners: Optional[int] = None,
    dense_rounds: int = 8,
    dt: Optional[float] = None,
    samples: Optional[int] = None,
    progress: Progress = None,
) -> PkmResult: ...
def study(
    robot: Optional[Robot] = None,
    *,
    file: Optional[Union[str, PathLike[str]]] = None,
    mobile: str = "median",
    starts: Optional[int] = None,
    seed: Optional[int] = None,
    via: Optional[int] = None,
    solver: str = "slsqp",
    profile: Optional[str] = None,
    stroke_margin_mm: Optional[float] = None,
    angle_margin_deg: Optional[float] = None,
    min_ots_deg: Optional[float] = None,
    min_abs_det: Optional[float] = None,
    max_force_n: Optional[float] = None,
    capacity: bool = False,
    tolerance: Optional[Tuple[float, float]] = None,
    no_buildable: bool = False,
    catalogue: str = "built",
    dt: Optional[float] = None,
    samples: Optional[int] = None,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
    wrench_box: Optional[Tuple[float, float, float, float, float, float]] = None,
    wrench_frame: Optional[str] = None,
    wrench_polytope: Optional[str] = None,
    dynamics: Optional[str] = None,
    objective: str = "sum-squares",
    progress: Progress = None,
) -> PkmResult: ...
def holes(
    robot: Robot,
    exercise: Union[Exercise, Sequence[Exercise]],
    *,
    catalogue: str = "built",
    suggest: bool = False,
    grid: Optional[str] = None,
    dt: Optional[float] = None,
    samples: Optional[int] = None,
    ranking: int = 5,
    no_continuous: bool = False,
    certify: bool = False,
    profile: Optional[str] = None,
    stroke_margin_mm: Optional[float] = None,
    angle_margin_deg: Optional[float] = None,
    min_ots_deg: Optional[float] = None,
    min_abs_det: Optional[float] = None,
    max_force_n: Optional[float] = None,
    capacity: bool = False,
    tolerance: Optional[Tuple[float, float]] = None,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
    wrench_box: Optional[Tuple[float, float, float, float, float, float]] = None,
    wrench_frame: Optional[str] = None,
    wrench_polytope: Optional[str] = None,
    dynamics: Optional[str] = None,
    max_layouts: Optional[float] = None,
    progress: Progress = None,
) -> PkmResult: ...
def plan(
    robot: Robot,
    exercises: Sequence[Exercise],
    *,
    catalogue: str = "built",
    dt: Optional[float] = None,
    samples: Optional[int] = None,
    profile: Optional[str] = None,
    stroke_margin_mm: Optional[float] = None,
    angle_margin_deg: Optional[float] = None,
    min_ots_deg: Optional[float] = None,
    min_abs_det: Optional[float] = None,
    max_force_n: Optional[float] = None,
    capacity: bool = False,
    tolerance: Optional[Tuple[float, float]] = None,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
    wrench_box: Optional[Tuple[float, float, float, float, float, float]] = None,
    wrench_frame: Optional[str] = None,
    wrench_polytope: Optional[str] = None,
    dynamics: Optional[str] = None,
    max_layouts: Optional[float] = None,
    progress: Progress = None,
) -> PkmResult: ...
def certify(
    robot: Robot,
    geometry: Geometry,
    exercise: Exercise,
    *,
    boxes: int = 2000000,
    profile: Optional[str] = None,
    stroke_margin_mm: Optional[float] = None,
    angle_margin_deg: Optional[float] = None,
    min_ots_deg: Optional[float] = None,
    min_abs_det: Optional[float] = None,
    max_force_n: Optional[float] = None,
    capacity: bool = False,
    tolerance: Optional[Tuple[float, float]] = None,
    load: Optional[Tuple[float, float, float]] = None,
    payload: bool = False,
    no_friction: bool = False,
    wrench_box: Optional[Tuple[float, float, float, float, float, float]] = None,
    wrench_frame: Optional[str] = None,
    wrench_polytope: Optional[str] = None,
    dynamics: Optional[str] = None,
    progress: Progress = None,
) -> PkmResult: ...
def fk_all(
    robot: Robot,
    geometry: Geometry,
    lengths: Sequence[float],
    *,
    profile: Optional[str] = None,
) -> PkmResult: ...
def session(
    robot: Robot,
    geometry: Geometry,
    dir: Union[str, "PathLike[str]"],
    *,
    from_s: Optional[float] = None,
    to_s: Optional[float] = None,
    newton_per_volt: Optional[Sequence[float]] = None,
    traces: bool = False,
) -> PkmResult:
    """A recorded session read back against the model (``pkm session DIR --json``)."""
    ...
def calibrate(
    robot: Robot,
    geometry: Geometry,
    sessions: Sequence[Union[str, "PathLike[str]"]],
    *,
    validate: Optional[Sequence[Union[str, "PathLike[str]"]]] = None,
    stride: Optional[int] = None,
    registration: Optional[bool] = None,
    correlated_rows: Optional[float] = None,
) -> PkmResult:
    """The layout and the encoders' offsets from recorded sessions (``pkm calibrate --json``)."""
    ...
def exercise(
    kind: str,
    patient: Union[str, "PathLike[str]", Dict[str, Any]],
    *,
    from_deg: Optional[float] = None,
    to_deg: Optional[float] = None,
    angles_deg: Optional[Sequence[float]] = None,
    start_deg: Optional[float] = None,
    return_to_start: Optional[bool] = None,
    knee_deg: Optional[float] = None,
    hip_deg: Optional[float] = None,
    speed_deg_s: Optional[float] = None,
    duration_s: Optional[float] = None,
    motion: Optional[str] = None,
    accel_deg_s2: Optional[float] = None,
    hold_s: Optional[float] = None,
    reps: Optional[int] = None,
    rest_s: Optional[float] = None,
    shift_mm: Optional[float] = None,
    force_n: Optional[float] = None,
    ramp_s: Optional[float] = None,
    rate_hz: Optional[float] = None,
    name: Optional[str] = None,
) -> Dict[str, Any]: ...
def inspect(
    exercise: Exercise,
    patient: Union[str, "PathLike[str]", Dict[str, Any]],
) -> Dict[str, Any]: ...
def ask(
    question: str,
    /,
    *,
    progress: Optional[Callable[[int], Any]] = None,
    **fields: Any,
) -> Dict[str, Any]: ...
def request(question: str, /, **fields: Any) -> Dict[str, Any]: ...
def schema(question: Optional[str] = None) -> Dict[str, Any]: ...
