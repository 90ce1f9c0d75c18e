"""Type stubs of inclino (the filters, the offline smoother and the metric on numpy arrays)."""
from os import PathLike
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]
Path = Union[str, PathLike]

class Filter:
    """An attitude filter by name with its parameters as keyword arguments (`inclino filters`)."""

    def __init__(
        self,
        name: str = "default",
        rate_hz: Optional[float] = None,
        motion_profile: Optional[str] = None,
        integrator: Optional[str] = None,
        **params: float,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def params(self) -> dict[str, float]: ...
    def update(
        self,
        gyr: Array,
        acc: Array,
        dt: Optional[float] = None,
        speed: Optional[float] = None,
        t: Optional[float] = None,
        temp_c: Optional[float] = None,
    ) -> None: ...
    def update_batch(
        self,
        gyr: Array,
        acc: Array,
        t: Optional[Array] = None,
        speed: Optional[Array] = None,
        temp_c: Optional[Array] = None,
    ) -> dict[str, np.ndarray]: ...
    def quat(self) -> Array: ...
    def status(self) -> dict[str, Union[bool, float, None]]: ...
    def bias_estimate(self) -> Optional[tuple[np.ndarray, np.ndarray]]: ...
    def set_bias_estimate(self, bias: Sequence[float], sigma: float) -> None: ...
    def report(self) -> str: ...
    def reset(self) -> None: ...

def offline(
    gyr: Array,
    acc: Array,
    t: Optional[Array] = None,
    rate_hz: Optional[float] = None,
    speed: Optional[Array] = None,
    filter: str = "default",
    motion_profile: Optional[str] = None,
    temp_c: Optional[Array] = None,
    **params: float,
) -> dict[str, np.ndarray]: ...
def inclination_error_deg(q_true: Array, q_est: Array) -> Array: ...
def read_log(path: Path) -> dict[str, Array]: ...
def evaluate(
    path: Path,
    filter: str = "default",
    motion_profile: Optional[str] = None,
    offline: bool = False,
    start_s: float = 0.0,
    **params: float,
) -> dict[str, float]: ...
def filters() -> list[str]: ...
def describe_filters() -> str: ...

class Calibration:
    """A calibration profile (eqs. 1-2), as `--calibration` takes it."""

    @staticmethod
    def from_toml(path: Path) -> "Calibration": ...
    @staticmethod
    def identity() -> "Calibration": ...
    def apply(self, gyr_raw: Array, acc_raw: Array) -> tuple[Array, Array]: ...
    def to_toml(self) -> str: ...

def calibrate_accel(
    recordings: Sequence[Mapping[str, Any]], poses: Optional[Array] = None
) -> dict[str, Any]: ...
def calibrate_gyro(
    turntable: Optional[Sequence[tuple[Mapping[str, Any], str, float]]] = None,
    rotations: Optional[Sequence[Mapping[str, Any]]] = None,
    accel: Optional[Calibration] = None,
) -> dict[str, Any]: ...

def simulate(
    scenario: str,
    duration_s: Optional[float] = None,
    rate_hz: float = 100.0,
    seed: int = 1,
    sensor: str = "mpu6050-calibrated",
) -> dict[str, Array]: ...
