"""inclino: true pitch and roll from a MEMS IMU — the project's attitude filters, the offline
smoother and BROAD's inclination metric, on numpy arrays (float64, SI units, quaternions
body → level as [w, x, y, z], level frame Z up). A thin layer over the Rust library the
`inclino` command runs: the same filters, parameters and figures."""
from ._inclino import (
    Calibration,
    Filter,
    calibrate_accel,
    calibrate_gyro,
    describe_filters,
    evaluate,
    filters,
    inclination_error_deg,
    offline,
    read_log,
    simulate,
)

__all__ = [
    "Calibration",
    "Filter",
    "calibrate_accel",
    "calibrate_gyro",
    "describe_filters",
    "evaluate",
    "filters",
    "inclination_error_deg",
    "offline",
    "read_log",
    "simulate",
]
