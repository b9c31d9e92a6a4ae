"""Type stubs of the evld package (see __init__.py for the documentation)."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

PathLike = Union[str, os.PathLike[str]]
ArrayLike = npt.ArrayLike

__version__: str
__all__: List[str]

class EvldError(ValueError):
    """An input or setting evld refuses; the message names the file, sheet, row and column."""

class EvldFileNotFoundError(EvldError, FileNotFoundError):
    """A file evld was given does not exist: both an EvldError and a FileNotFoundError."""

class EvldWarning(UserWarning):
    """A warning of the evld library: a fall-back taken, a setting ignored, a caveat."""

BUNDLED_PREFIX: str

def bundled_files() -> Dict[str, bytes]: ...
def max_input_mb(mb: Optional[int] = ...) -> int:
    """The limit on every input's size [MB], as --max-input-mb; sets it when given."""

def read_map(
    path: PathLike,
    *,
    sheet: Optional[str] = ...,
    columns: Optional[str] = ...,
    units: Optional[str] = ...,
    duplicates: str = ...,
    format: str = ...,
) -> Dict[str, Any]:
    """Read a motor map file as evld reads it: speed_rpm, torque_nm, efficiency arrays, notes,
    warnings, envelope, weights."""

class Calibration:
    """A fitted loss model: its coefficients, quality, caveats, and the model evaluated."""

    @classmethod
    def from_json(cls, path: PathLike) -> Calibration:
        """A calibration from a fit.json file."""
    @property
    def fit_json(self) -> Dict[str, Any]:
        """The whole of fit.json, parsed."""
    @property
    def model(self) -> str:
        """The model's family."""
    @property
    def coefficients(self) -> Dict[str, Dict[str, float]]:
        """The coefficients, per region."""
    @property
    def quality(self) -> Dict[str, Dict[str, float]]:
        """Per region: rmse_w, r_squared, efficiency_rmse_pct_points, …"""
    @property
    def caveats(self) -> List[Dict[str, Any]]:
        """The fit's caveats: kind, value, text."""
    @property
    def warnings(self) -> List[Tuple[str, str]]:
        """Every warning, notes included: (kind, text)."""
    def loss(
        self, torque_nm: ArrayLike, shaft_speed_radps: ArrayLike, *, extrapolate: Union[bool, str] = ...
    ) -> npt.NDArray[np.float64]:
        """The model's loss [W] (broadcast like NumPy); (T, −ω) is (−T, ω); NaN outside the envelope."""
    def efficiency(
        self, torque_nm: ArrayLike, shaft_speed_radps: ArrayLike, *, extrapolate: Union[bool, str] = ...
    ) -> npt.NDArray[np.float64]:
        """The model's efficiency [fraction]; NaN where no power flows and outside the envelope."""
    def inside(self, torque_nm: ArrayLike, shaft_speed_radps: ArrayLike) -> npt.NDArray[np.bool_]:
        """Whether each point lies under the envelope."""
    @property
    def envelope(self) -> Dict[str, npt.NDArray[np.float64]]:
        """The envelope the model was fitted under: speed_rpm, max_torque_nm."""
    def to_json(self, path: PathLike) -> None:
        """Write fit.json."""
    def report(self, folder: PathLike) -> List[str]:
        """Write every output of `evld calibrate` under folder."""

@overload
def calibrate(
    map: Sequence[PathLike],
    *,
    envelope: Optional[PathLike] = ...,
    model: str = ...,
    regions: Optional[int] = ...,
    weights: str = ...,
    quadrants: Optional[str] = ...,
    report: bool = ...,
    on_error: str = ...,
    **options: Any,
) -> List[Optional[Calibration]]:
    """Fit a loss model to each of several maps (or a folder's), in parallel, as `evld calibrate A B`."""
@overload
def calibrate(
    map: Union[PathLike, Mapping[str, Any], ArrayLike, None] = ...,
    *,
    envelope: Union[PathLike, Mapping[str, Any], ArrayLike, None] = ...,
    model: str = ...,
    regions: Optional[int] = ...,
    weights: str = ...,
    quadrants: Optional[str] = ...,
    report: bool = ...,
    on_error: str = ...,
    **options: Any,
) -> Any:
    """Fit a loss model to a motor efficiency map (a file or a table), as `evld calibrate`: a
    Calibration (a folder of maps: a list of them)."""

class SimRun:
    """A finished simulation."""

    summary: Dict[str, Any]
    trace: Dict[str, npt.NDArray[np.float64]]
    @property
    def warnings(self) -> List[Tuple[str, str]]:
        """Every warning, notes included: (kind, text)."""
    def to_pandas(self) -> Any:
        """The trace as a pandas DataFrame."""
    def to_polars(self) -> Any:
        """The trace as a polars DataFrame."""
    def write(self, folder: PathLike) -> List[str]:
        """Write trace.csv, summary.json and the report under folder."""

def simulate(
    *,
    vehicle: Union[PathLike, Mapping[str, Any], None] = ...,
    cycle: Union[PathLike, Tuple[ArrayLike, ArrayLike], None] = ...,
    motor: Union[PathLike, Mapping[str, Any], Any, None] = ...,
    envelope: Union[PathLike, Mapping[str, Any], Any, None] = ...,
    losses: Union[Calibration, PathLike, Sequence[float], None] = ...,
    model: int = ...,
    report: bool = ...,
    **options: Any,
) -> SimRun:
    """Simulate EV Model 1 or 2 over a driving cycle, as `evld simulate`."""

class ListCertification:
    rows: Dict[str, Any]
    stats: List[Dict[str, Any]]
    calibration: Dict[str, Any]
    unreadable: List[str]
    def to_pandas(self) -> Any: ...
    def stats_to_pandas(self) -> Any: ...
    def write(self, folder: PathLike) -> List[str]: ...

class CarCertification:
    cycles: Dict[str, Any]
    combined_label_wh_per_km: float
    range_km: float
    motor: str
    @property
    def warnings(self) -> List[Tuple[str, str]]: ...
    def to_pandas(self) -> Any: ...
    def write(self, folder: PathLike) -> List[str]: ...

def certify(
    test_car_list: Optional[PathLike] = ...,
    *,
    vehicle: Optional[PathLike] = ...,
    rated_power_kw: Optional[float] = ...,
    losses: Optional[PathLike] = ...,
    motor: Optional[PathLike] = ...,
    envelope: Optional[PathLike] = ...,
    calibrate: bool = ...,
    calibration: Optional[PathLike] = ...,
    variants: bool = ...,
    report: bool = ...,
) -> Union[ListCertification, CarCertification]:
    """EPA's procedure, as `evld certify`: a test car list, or one car."""


def export(
    fit: Union[Calibration, PathLike],
    to: str,
    *,
    out: Optional[PathLike] = ...,
    grid_step_rpm: float = ...,
    grid_step_nm: float = ...,
    weighting: str = ...,
    vehicle: Optional[PathLike] = ...,
    cycle: Optional[PathLike] = ...,
    base_vehicle: Optional[PathLike] = ...,
) -> List[str]:
    """Write the fitted model in another tool's form, as `evld export`; the paths written."""

class Scaled:
    """A fitted motor scaled (`evld scale`)."""

    calibration: Calibration
    torque_factor: float
    speed_factor: float
    power_factor: float
    corner_radps: Optional[Tuple[float, float]]
    @property
    def warnings(self) -> List[Tuple[str, str]]: ...
    def write(self, folder: Optional[PathLike] = ..., *, report: bool = ...) -> List[str]:
        """Write fit.json, envelope.csv, map.csv and the report under folder."""

def scale(
    fit: Union[Calibration, PathLike],
    *,
    torque_factor: Optional[float] = ...,
    speed_factor: Optional[float] = ...,
    peak_torque_nm: Optional[float] = ...,
    top_speed_rpm: Optional[float] = ...,
    peak_power_kw: Optional[float] = ...,
    base_speed_rpm: Optional[float] = ...,
) -> Scaled:
    """Scale a fitted motor to another torque, speed or power, as `evld scale`."""

class Tuned:
    """PID gains tuned by Nelder–Mead (`evld tune`)."""

    start: Dict[str, float]
    tuned: Dict[str, float]
    iterations: int
    fragment: str
    warnings: List[Tuple[str, str]]
    def write(self, path: PathLike) -> List[str]:
        """Write the vehicle-file fragment."""

def tune(
    *,
    model: int = ...,
    cycle: Optional[PathLike] = ...,
    vehicle: Optional[PathLike] = ...,
    motor: Optional[PathLike] = ...,
    envelope: Optional[PathLike] = ...,
    oscillation_weight: float = ...,
    thesis: bool = ...,
) -> Tuned:
    """Tune the driver's PID gains, as `evld tune`."""

class Sweep:
    """A design sweep (`evld sweep`)."""

    columns: Dict[str, Any]
    best: Optional[Dict[str, Any]]
    @property
    def warnings(self) -> List[Tuple[str, str]]: ...
    def to_pandas(self) -> Any: ...
    def write(self, folder: PathLike) -> List[str]:
        """Write sweep.csv and the report under folder."""

def sweep(
    *,
    gear_ratio: Union[str, ArrayLike, None] = ...,
    mass_kg: Union[str, ArrayLike, None] = ...,
    torque_factor: Union[str, ArrayLike, None] = ...,
    speed_factor: Union[str, ArrayLike, None] = ...,
    vehicle: Union[PathLike, Mapping[str, Any], None] = ...,
    cycle: Optional[PathLike] = ...,
    motor: Optional[PathLike] = ...,
    envelope: Optional[PathLike] = ...,
    losses: Union[Calibration, PathLike, Sequence[float], None] = ...,
    model: int = ...,
    feed_forward: str = ...,
    report: bool = ...,
) -> Sweep:
    """Sweep design variables over a cycle, as `evld sweep`."""
