"""evld: electric-vehicle longitudinal dynamics and motor loss-model calibration.

The Python face of the evld library (the same code as the ``evld`` command line):

>>> import evld
>>> fit = evld.calibrate("data/motors/public/advisor_mc_pm25_long.csv",
...                      envelope="data/motors/public/advisor_mc_pm25_envelope.csv")
>>> fit.coefficients["all"]["p_base_w"]            # doctest: +SKIP
>>> run = evld.simulate(losses=fit, motor="data/motors/public/advisor_mc_pm25_long.csv")
>>> run.summary["consumption_wh_per_km"]  # doctest: +SKIP

Keyword arguments are the CLI's flags (``regions=2`` is ``--regions 2``). Errors raise
:class:`EvldError` (a ``ValueError``) whose message names the file, sheet, row and column;
the library's warnings are issued through :mod:`warnings` as :class:`EvldWarning`.
"""

from __future__ import annotations

import json
import math
import os
import warnings as _warnings
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import EvldError


class EvldFileNotFoundError(EvldError, FileNotFoundError):
    """A file evld was given does not exist: both an :class:`EvldError` and a ``FileNotFoundError``."""

__all__ = [
    "BUNDLED_PREFIX",
    "CarCertification",
    "Calibration",
    "EvldError",
    "EvldFileNotFoundError",
    "EvldWarning",
    "ListCertification",
    "Scaled",
    "SimRun",
    "Sweep",
    "Tuned",
    "bundled_files",
    "calibrate",
    "certify",
    "export",
    "max_input_mb",
    "read_map",
    "scale",
    "simulate",
    "sweep",
    "tune",
]

__version__ = _native.__version__

PathLike = Union[str, "os.PathLike[str]"]


class EvldWarning(UserWarning):
    """A warning of the evld library: a fall-back taken, a setting ignored, a caveat."""


def _warn(pairs: Sequence[Tuple[str, str]]) -> None:
    for kind, text in pairs:
        if kind != "note":
            _warnings.warn(f"{text} [{kind}]", EvldWarning, stacklevel=3)


def _float_array(values: Any, name: str) -> np.ndarray:
    try:
        array = np.ascontiguousarray(values, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise EvldError(f"{name}: not an array of numbers ({e})") from None
    if array.ndim != 1:
        raise EvldError(f"{name}: a one-dimensional array is needed, got shape {array.shape}")
    return array


def _is_path(value: Any) -> bool:
    return isinstance(value, (str, os.PathLike))


#: The names an N×3 array's (or a 3-tuple's) columns get: bare, so the speed's and torque's
#: units come from ``units=`` and the efficiency's from its values, as in a file with this header.
UNNAMED_COLUMNS = ("speed", "torque", "efficiency")


def _table(data: Any, name: str, unnamed: Sequence[str] = UNNAMED_COLUMNS) -> Tuple[list, list]:
    """A table a notebook holds, as its column names and columns (float64 arrays, or lists of
    text cells) for the library to read as the CSV file it would be saved as: a pandas or
    polars DataFrame, a dict of arrays, an N×k array or a tuple of k arrays (columns named
    ``unnamed``)."""
    if hasattr(data, "columns") and not isinstance(data, np.ndarray):  # pandas, polars
        names = [str(c) for c in data.columns]
        columns = [data[c] for c in data.columns]
    elif isinstance(data, Mapping):
        names = [str(k) for k in data.keys()]
        columns = list(data.values())
    else:
        try:
            array = data if isinstance(data, (tuple, list)) else np.asarray(data)
        except Exception:  # noqa: BLE001 - any object numpy cannot read is refused below
            array = None
        if isinstance(array, np.ndarray) and array.ndim == 2 and array.shape[1] == len(unnamed):
            columns = list(array.T)
        elif isinstance(array, (tuple, list)) and len(array) == len(unnamed):
            columns = list(array)
        else:
            raise EvldError(
                f"{name}: give a file path, a DataFrame, a dict of arrays, an N×{len(unnamed)} array "
                f"or {len(unnamed)} arrays ({', '.join(unnamed)}); got {type(data).__name__}"
            )
        names = list(unnamed)
    cells = []
    for column_name, column in zip(names, columns):
        values = column.to_numpy() if hasattr(column, "to_numpy") else np.asarray(column)
        if values.ndim != 1:
            raise EvldError(f"{name}: column '{column_name}' is not one-dimensional (shape {values.shape})")
        if values.dtype.kind in "biuf":
            cells.append(np.ascontiguousarray(values, dtype=np.float64))
        else:
            cells.append([None if v is None or (isinstance(v, float) and math.isnan(v)) else str(v) for v in values.tolist()])
    return names, cells


def _options(**kwargs: Any) -> Dict[str, Any]:
    return {k: (os.fspath(v) if isinstance(v, os.PathLike) else v) for k, v in kwargs.items() if v is not None}


def read_map(
    path: PathLike,
    *,
    sheet: Optional[str] = None,
    columns: Optional[str] = None,
    units: Optional[str] = None,
    duplicates: str = "error",
    format: str = "auto",
) -> Dict[str, Any]:
    """Read a motor map file (CSV in any dialect, long or grid, or WebPlotDigitizer's export of
    digitized iso-efficiency contours; xlsx, ods) as evld reads it.

    Returns a dict: ``speed_rpm``, ``torque_nm``, ``efficiency`` (fraction) as NumPy arrays,
    one entry per point kept (no-load points left out, exact repeats merged); ``notes`` and
    ``warnings`` (what the reader detected or found suspicious); ``envelope`` (a dict of
    ``speed_rpm`` and ``max_torque_nm``, or ``None``); ``weights`` (how much of the map each
    point stands for — a digitized contour's length around it, mean 1 — or ``None``: one
    each). The options are the CLI's ``--sheet``, ``--columns``, ``--units``, ``--duplicates``
    and ``--format`` (``"auto"`` or ``"wpd"``).
    """
    if _is_path(path):
        name, table = os.fspath(path), None
    else:
        name, table = "the map table", _table(path, "path")
    speed, torque, eta, notes, warns, envelope, weights = _native.read_map(
        name, sheet, columns, units, duplicates, format, table
    )
    return {
        "speed_rpm": speed,
        "torque_nm": torque,
        "efficiency": eta,
        "notes": list(notes),
        "warnings": list(warns),
        "envelope": None if envelope is None else {"speed_rpm": envelope[0], "max_torque_nm": envelope[1]},
        "weights": weights,
    }


class Calibration:
    """A fitted loss model: its coefficients, quality, caveats, and the model evaluated."""

    def __init__(self, native: Any) -> None:
        self._native = native
        self._json = json.loads(native.fit_json)
        self._path: Optional[str] = None

    @classmethod
    def from_json(cls, path: PathLike) -> "Calibration":
        """A calibration from a fit.json file written by ``evld calibrate`` or :meth:`to_json`.

        A missing file raises :class:`EvldFileNotFoundError` (both an ``EvldError`` and a
        ``FileNotFoundError``); a folder, a workbook or any file that is not a fit.json raises
        ``EvldError`` naming it."""
        if not _is_path(path):
            raise EvldError(f"path: a fit.json file's path, got {type(path).__name__}")
        name = os.fspath(path)
        try:
            with open(name, "rb") as f:
                raw = f.read()
        except FileNotFoundError as e:
            raise EvldFileNotFoundError(f"{name}: cannot read the file: no such file") from e
        except OSError as e:
            raise EvldError(f"{name}: cannot read the file: {e.strerror or e}") from None
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise EvldError(f"{name}: not UTF-8 text (byte {e.start}): expected a fit.json written by `evld calibrate`") from None
        calibration = cls(_native.NativeCalibration.from_json(text, name))
        calibration._path = name
        return calibration

    @property
    def fit_json(self) -> Dict[str, Any]:
        """The whole of fit.json, parsed."""
        return self._json

    @property
    def model(self) -> str:
        """The model's family (``thesis``, ``auckland``, …, ``custom``)."""
        return self._json["model"]["family"]

    @property
    def coefficients(self) -> Dict[str, Dict[str, float]]:
        """The coefficients, per region (``all``, or ``constant_torque`` and ``constant_power``)."""
        return {r["name"]: dict(r["coefficients"]) for r in self._json["model"]["regions"]}

    @property
    def quality(self) -> Dict[str, Dict[str, float]]:
        """Per region: ``rmse_w``, ``r_squared``, ``efficiency_rmse_pct_points`` and more."""
        keys = (
            "points",
            "rmse_w",
            "r_squared",
            "max_abs_residual_w",
            "efficiency_rmse_pct_points",
            "efficiency_max_abs_error_pct_points",
            "condition_number",
        )
        return {r["region"]: {k: r[k] for k in keys if k in r} for r in self._json.get("regions", [])}

    @property
    def caveats(self) -> list:
        """The fit's caveats: dicts of ``kind``, ``value`` and ``text``."""
        return list(self._json.get("caveats", []))

    @property
    def warnings(self) -> list:
        """Every warning of the calibration, notes included: (kind, text) pairs."""
        return list(self._native.warnings)

    def _pair(self, torque_nm: Any, shaft_speed_radps: Any) -> Tuple[np.ndarray, np.ndarray, Tuple[int, ...]]:
        t, w = np.broadcast_arrays(np.asarray(torque_nm, dtype=np.float64), np.asarray(shaft_speed_radps, dtype=np.float64))
        return np.ascontiguousarray(t).ravel(), np.ascontiguousarray(w).ravel(), t.shape

    def _evaluate(self, f: Any, torque_nm: Any, shaft_speed_radps: Any, extrapolate: Union[bool, str]) -> np.ndarray:
        if extrapolate not in (False, True, "error"):
            raise EvldError(f'extrapolate: False (NaN outside the envelope), True or "error"; got {extrapolate!r}')
        t, w, shape = self._pair(torque_nm, shaft_speed_radps)
        if extrapolate == "error":
            outside = ~np.asarray(self._native.inside(t, w), dtype=bool)
            if outside.any():
                i = int(np.argmax(outside))
                raise EvldError(
                    f"{int(outside.sum())} of {outside.size} points lie outside the envelope the model was fitted under, "
                    f"the first at T = {t[i]:.6g} N·m, ω = {w[i]:.6g} rad/s ({w[i] * 30 / math.pi:.6g} rpm): "
                    "the model is not evaluated there (extrapolate=True evaluates its formula anyway)"
                )
        return f(t, w, extrapolate is True).reshape(shape)

    def loss(self, torque_nm: Any, shaft_speed_radps: Any, *, extrapolate: Union[bool, str] = False) -> np.ndarray:
        """The model's loss [W] at torque [N·m] and shaft speed [rad/s] (broadcast like NumPy).

        A negative speed is the machine turning backwards: (T, −ω) is evaluated as (−T, ω),
        so a model fitted on motoring only (mirrored) gives ``loss(T, −ω) == loss(T, ω)``.
        Outside the envelope the model was fitted under (:attr:`envelope`) the result is NaN;
        ``extrapolate=True`` evaluates the formula anyway, ``extrapolate="error"`` raises."""
        return self._evaluate(self._native.loss, torque_nm, shaft_speed_radps, extrapolate)

    def efficiency(self, torque_nm: Any, shaft_speed_radps: Any, *, extrapolate: Union[bool, str] = False) -> np.ndarray:
        """The model's efficiency [fraction]; NaN where no power flows (T·ω = 0) and, unless
        ``extrapolate``, outside the envelope (as :meth:`loss`)."""
        return self._evaluate(self._native.efficiency, torque_nm, shaft_speed_radps, extrapolate)

    def inside(self, torque_nm: Any, shaft_speed_radps: Any) -> np.ndarray:
        """Whether each point lies under the envelope (|T| ≤ T_max(|ω|), |ω| ≤ the top speed):
        a boolean array, broadcast like NumPy; a mask for a contour plot."""
        t, w, shape = self._pair(torque_nm, shaft_speed_radps)
        return np.asarray(self._native.inside(t, w), dtype=bool).reshape(shape)

    @property
    def envelope(self) -> Dict[str, np.ndarray]:
        """The torque envelope the model was fitted under: ``speed_rpm`` and ``max_torque_nm``."""
        speed, torque = self._native.envelope
        return {"speed_rpm": speed, "max_torque_nm": torque}

    def to_json(self, path: PathLike) -> None:
        """Write fit.json (as ``evld calibrate`` writes it) to ``path``."""
        self._native.write_json(os.fspath(path))

    def report(self, folder: PathLike) -> list:
        """Write every output ``evld calibrate`` writes (fit.json, loss_map.csv, the datasheets,
        index.html and its figures) under ``folder``; returns the paths written."""
        return [str(p) for p in self._native.write_outputs(os.fspath(folder))]

    def __repr__(self) -> str:
        regions = ", ".join(
            f"{name}: " + ", ".join(f"{k}={v:.6g}" for k, v in c.items()) for name, c in self.coefficients.items()
        )
        return f"<evld.Calibration {self.model} ({regions})>"


def calibrate(
    map: Union[PathLike, Mapping[str, Any], None] = None,
    *,
    envelope: Union[PathLike, Mapping[str, Any], None] = None,
    model: str = "thesis",
    regions: Optional[int] = None,
    weights: str = "efficiency",
    quadrants: Optional[str] = None,
    report: bool = True,
    on_error: str = "raise",
    **options: Any,
) -> Any:
    """Fit a loss model to a motor efficiency map, with every decision ``evld calibrate`` takes.

    Several maps (a list of paths, or a folder of maps: ``evld calibrate`` with several maps)
    are calibrated in parallel, each with its paired envelope (``NAME_envelope.csv`` beside
    it) unless ``envelope`` is given; the result is a list of :class:`Calibration` in the
    maps' order. ``on_error="raise"`` raises the first map's error that failed (naming it);
    ``"skip"`` warns and leaves ``None`` in its place.

    ``map``: a file path (``None``: the bundled stand-in, ``bundled:motors/s3m3_standin.xlsx``),
    or a table as a notebook holds it: a pandas or polars DataFrame, a dict of arrays, an N×3
    array or three arrays (speed, torque, efficiency). A table is read as the CSV file it would
    be saved as: its column names meet the same vocabulary as a file's header (``Speed [rpm]``,
    ``eta [%]``, ``efficiency_frac``, ``n [1/min]``…), a units row under them is read, ``columns=``
    and ``units=`` choose and declare as for a file, the efficiency's unit is inferred from its
    values, and errors name its row (the names are row 1, as in the file pandas read) and
    column. An N×3 array's columns are bare ``speed``, ``torque``, ``efficiency``: give
    ``units="speed=rpm,torque=Nm"``. ``envelope``: a file path, or a table of a speed and a max
    torque column (an N×2 array: give their units); the map's own, else its upper hull, by default.
    ``model``: ``thesis``, ``auckland``, ``polito``, ``thesis+fw``, ``poly3``, ``custom``
    (with ``terms=``) or ``auto``. ``regions``: 1 or 2. Other keywords are the CLI's flags:
    ``base_speed_rpm``, ``continuity``, ``shape``, ``solver``, ``iron_exponent``,
    ``fit_iron_exponent``, ``fit_base_speed``, ``folds``, ``terms``, ``cycle``, ``vehicle``,
    ``sheet``, ``columns``, ``units``, ``duplicates``, ``format``, ``envelope_tolerance_pct``,
    ``keep_off_envelope``, ``grid_step_rpm``, ``grid_step_nm``, ``map_winding_temp_c``,
    ``efficiency_range`` (the efficiency maps' colour scale: ``(85, 97)`` or ``"85:97"``). ``report=False`` skips the
    report's content and its cycle check (:meth:`Calibration.report` then writes none).
    """
    settings = _options(model=model, regions=regions, weights=weights, quadrants=quadrants, report=report, **options)
    if _is_batch(map):
        return _calibrate_many(map, envelope, settings, on_error)
    path = table = envelope_path = envelope_table = None
    if map is None:
        map = BUNDLED_PREFIX + "motors/s3m3_standin.xlsx"
    if _is_path(map):
        path = os.fspath(map)
    else:
        table = _table(map, "map")
    if envelope is not None:
        if _is_path(envelope):
            envelope_path = os.fspath(envelope)
        else:
            envelope_table = _table(envelope, "envelope", ("speed", "max_torque"))
    native = _native.calibrate(path, table, envelope_path, envelope_table, settings)
    _warn(native.warnings)
    return Calibration(native)


def _is_batch(map: Any) -> bool:
    """Whether ``map`` names several maps: a list of paths, or a folder."""
    if isinstance(map, (list, tuple)):
        return len(map) > 0 and all(_is_path(m) for m in map)
    return _is_path(map) and os.path.isdir(os.fspath(map))


def _calibrate_many(maps: Any, envelope: Any, settings: Dict[str, Any], on_error: str) -> list:
    if on_error not in ("raise", "skip"):
        raise EvldError(f"on_error={on_error!r}: one of 'raise', 'skip'")
    if envelope is not None and not _is_path(envelope):
        raise EvldError("envelope: with several maps, give the envelope as a file path (or none: each map's paired one)")
    given = [os.fspath(m) for m in maps] if isinstance(maps, (list, tuple)) else [os.fspath(maps)]
    for m in given:
        _existing(m, "motor map")
    results = _native.calibrate_many(given, None if envelope is None else _existing(envelope, "envelope"), settings)
    out = []
    for path, native, error in results:
        if native is None:
            if on_error == "raise":
                raise EvldError(f"{path}: {error}" if str(path) not in error else error)
            _warnings.warn(f"{path}: not calibrated: {error}", EvldWarning, stacklevel=3)
            out.append(None)
        else:
            _warn(native.warnings)
            out.append(Calibration(native))
    return out


class SimRun:
    """A finished simulation: its summary (summary.json) and trace (trace.csv's columns)."""

    def __init__(self, native: Any) -> None:
        self._native = native
        self.summary: Dict[str, Any] = json.loads(native.summary_json)
        """summary.json, parsed: ``consumption_wh_per_km``, ``range_km``, the maxima, ``trace_check``, …"""
        self.trace: Dict[str, np.ndarray] = dict(native.trace)
        """trace.csv's columns at full precision, by trace.csv's names."""

    @property
    def warnings(self) -> list:
        """Every warning of the run, notes included: (kind, text) pairs."""
        return list(self._native.warnings)

    def to_pandas(self) -> Any:
        """The trace as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.trace)

    def to_polars(self) -> Any:
        """The trace as a polars DataFrame (polars must be installed)."""
        import polars as pl

        return pl.DataFrame(self.trace)

    def write(self, folder: PathLike) -> list:
        """Write trace.csv, summary.json and the report (unless ``report=False``) under ``folder``."""
        return [str(p) for p in self._native.write_outputs(os.fspath(folder))]

    def __repr__(self) -> str:
        f = self.summary
        return f"<evld.SimRun {f['distance_km']:.2f} km, {f['consumption_wh_per_km']:.1f} Wh/km>"


def _vehicle_tables(vehicle: Any) -> Dict[str, Any]:
    if not isinstance(vehicle, Mapping):
        raise EvldError(f"vehicle: give a vehicle file's path or a dict of its tables, got {type(vehicle).__name__}")
    return _plain(vehicle)


def _plain(table: Mapping[str, Any]) -> Dict[str, Any]:
    """A vehicle's tables as plain dicts (any Mapping), for the library to read as the file's."""
    return {k: (_plain(v) if isinstance(v, Mapping) else v) for k, v in table.items()}


def simulate(
    *,
    vehicle: Union[PathLike, Mapping[str, Any], None] = None,
    cycle: Union[PathLike, Tuple[Any, Any], None] = None,
    motor: Union[PathLike, Mapping[str, Any], Any, None] = None,
    envelope: Union[PathLike, Mapping[str, Any], Any, None] = None,
    losses: Union[Calibration, PathLike, Tuple[float, float, float, float], None] = None,
    model: int = 1,
    report: bool = True,
    **options: Any,
) -> SimRun:
    """Simulate EV Model 1 (pedal) or 2 (force) over a driving cycle, as ``evld simulate``.

    ``vehicle``: a vehicle file (TOML) or a dict of the same tables. ``cycle``: a cycle file,
    or ``(time_s, speed_kmh)`` arrays. ``motor``/``envelope``: a motor map and its envelope,
    each a file or a table as :func:`calibrate` takes it (a DataFrame, a dict of arrays: its
    column names say the units, as a file's header would).
    ``losses``: a :class:`Calibration`, a fit.json path, ``"map"``, or (P_base, K_T, K_I, K_W).
    Other keywords are the CLI's flags: ``thesis``, ``feed_forward``, ``gains``,
    ``on_trace_miss``, ``on_missing_quadrant``, ``efficiency_from``, ``gear_ratio`` (``"auto"``
    or a number), ``winding_temp_c``. With a :class:`Calibration` and no ``motor``, the
    envelope is the one its fit.json records.
    """
    motor_table = None if motor is None or _is_path(motor) else _table(motor, "motor")
    envelope_table = None if envelope is None or _is_path(envelope) else _table(envelope, "envelope", ("speed", "max_torque"))
    settings = _options(
        model=model,
        report=report,
        motor=motor if _is_path(motor) else None,
        envelope=envelope if _is_path(envelope) else None,
        **options,
    )
    cycle_arrays = vehicle_tables = calibration = None
    if cycle is not None:
        if _is_path(cycle):
            settings["cycle"] = os.fspath(cycle)
        else:
            try:
                time_s, speed_kmh = cycle
            except (TypeError, ValueError):
                raise EvldError("cycle: give a file path, or (time_s, speed_kmh) arrays") from None
            cycle_arrays = (_float_array(time_s, "time_s"), _float_array(speed_kmh, "speed_kmh"))
    if vehicle is not None:
        if _is_path(vehicle):
            settings["vehicle"] = os.fspath(vehicle)
        else:
            vehicle_tables = _vehicle_tables(vehicle)
    calibration = _losses(losses, settings)
    native = _native.simulate(settings, cycle_arrays, vehicle_tables, calibration, motor_table, envelope_table)
    _warn(native.warnings)
    return SimRun(native)


def _losses(losses: Any, settings: Dict[str, Any]) -> Any:
    """``losses`` into ``settings``; a :class:`Calibration`'s native model, returned."""
    if isinstance(losses, Calibration):
        return losses._native
    if losses is not None:
        settings["losses"] = tuple(float(v) for v in losses) if isinstance(losses, (tuple, list)) else os.fspath(losses)
    return None


BUNDLED_PREFIX = "bundled:"


def max_input_mb(mb: Optional[int] = None) -> int:
    """The limit on the size of every input evld reads [MB], as the CLI's ``--max-input-mb``
    (1000 MB by default): ``max_input_mb(50)`` sets it for the whole process (every reader,
    those running in parallel too); returns the limit in force."""
    if mb is not None and (isinstance(mb, bool) or not isinstance(mb, (int, np.integer)) or mb < 1):
        raise EvldError(f"max_input_mb={mb!r}: a whole number of MB, 1 or more")
    return _native.max_input_mb(None if mb is None else int(mb))


def bundled_files() -> Dict[str, bytes]:
    """The files bundled into evld (the default car, cycles and stand-in map, EPA's test car
    list), by name: ``{"bundled:cycles/udds.csv": b"...", ...}``. Every function that takes a
    file takes these names too (``evld.simulate(cycle="bundled:cycles/udds.csv")``); the
    bytes suit ``pandas.read_csv(io.BytesIO(...))``. ``evld bundled --extract DIR`` writes
    them out."""
    return {name: data for name, _what, data in _native.bundled_files()}


def _existing(path: PathLike, what: str) -> str:
    """``path`` as a string; a missing file raises :class:`EvldFileNotFoundError`."""
    text = os.fspath(path)
    if not text.startswith(BUNDLED_PREFIX) and not os.path.exists(text):
        raise EvldFileNotFoundError(f"{text}: cannot read the {what}: no such file")
    return text


class ListCertification:
    """EPA's test car list through the procedure (``evld certify LIST.csv``)."""

    def __init__(self, native: Any) -> None:
        self._native = native
        self.rows: Dict[str, Any] = dict(native.rows)
        """certify.csv's columns at full precision (numbers as NumPy arrays, NaN where none)."""
        self.stats: list = [
            dict(zip(("set", "cycle", "count", "median_abs_error_pct", "mean_abs_error_pct", "bias_pct",
                      "within_5_pct", "within_10_pct"), row))
            for row in native.stats
        ]
        """The statistics per set (``evld − EPA``, ``leave one car out``, ``variants``) and cycle."""
        accessory_w, charger, loss_scale, source = native.calibration
        self.calibration: Dict[str, Any] = {
            "accessory_power_w": accessory_w,
            "charger_efficiency_frac": charger,
            "motor_loss_scale": loss_scale,
            "source": source,
        }
        """The calibration the list ran with, and where it came from."""
        self.unreadable: list = list(native.unreadable)
        """The list's rows that could not be read, each with its cell."""

    def to_pandas(self) -> Any:
        """The rows as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.rows)

    def stats_to_pandas(self) -> Any:
        """The statistics as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.stats)

    def write(self, folder: PathLike) -> list:
        """Write certify.csv, certify.json and the report (unless ``report=False``) under ``folder``."""
        return [str(p) for p in self._native.write_outputs(os.fspath(folder))]

    def __repr__(self) -> str:
        parts = [f"{s['cycle']} {s['median_abs_error_pct']:.2f} %" for s in self.stats if s["set"] == "evld − EPA"]
        return f"<evld.ListCertification {len(self.rows['cycle'])} results, median |error| {', '.join(parts)}>"


class CarCertification:
    """One car through the procedure (``evld certify --vehicle CAR.toml``)."""

    def __init__(self, native: Any) -> None:
        self._native = native
        self.cycles: Dict[str, np.ndarray] = {}
        """Per cycle (``udds``, ``hwy``): DC and AC Wh/km, MPGe, label MPGe, km, time off trace."""
        names = ("cycle", "dc_wh_per_km", "ac_wh_per_km", "mpge", "label_mpge", "distance_km", "time_off_trace_s")
        rows = native.cycles
        self.cycles["cycle"] = [r[0] for r in rows]
        for i, name in enumerate(names[1:], start=1):
            self.cycles[name] = np.array([r[i] for r in rows])
        self.combined_label_wh_per_km: float = native.combined_label_wh_per_km
        """The combined 55/45 label AC energy per km [Wh/km]."""
        self.range_km: float = native.range_km
        """Range on the usable energy at the combined label consumption [km]."""
        self.motor: str = native.motor
        """The motor in words."""

    @property
    def warnings(self) -> list:
        """Every warning of the run: (kind, text) pairs."""
        return list(self._native.warnings)

    def to_pandas(self) -> Any:
        """The cycles as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.cycles)

    def write(self, folder: PathLike) -> list:
        """Write certify.json under ``folder``."""
        return [str(p) for p in self._native.write_outputs(os.fspath(folder))]

    def __repr__(self) -> str:
        return f"<evld.CarCertification combined label {self.combined_label_wh_per_km:.1f} Wh/km, range {self.range_km:.0f} km>"


def certify(
    test_car_list: Optional[PathLike] = None,
    *,
    vehicle: Optional[PathLike] = None,
    rated_power_kw: Optional[float] = None,
    losses: Optional[PathLike] = None,
    motor: Optional[PathLike] = None,
    envelope: Optional[PathLike] = None,
    calibrate: bool = False,
    calibration: Optional[PathLike] = None,
    variants: bool = False,
    report: bool = True,
) -> Union[ListCertification, CarCertification]:
    """EPA's procedure, as ``evld certify``: a test car list as EPA publishes it, or one car.

    ``test_car_list``: EPA's list (``22-tstcar.csv``): every battery-electric UDDS/Highway
    result run and compared; ``calibrate`` fits the shared unknowns and cross-validates,
    ``calibration`` runs with a saved one, ``variants`` predicts each car's other
    configurations. ``vehicle``: one car's vehicle file, with the generic motor at
    ``rated_power_kw``, or ``losses`` (a fit.json) with ``motor``/``envelope``, or the file's
    own ``[[motors]]``.
    """
    if (test_car_list is None) == (vehicle is None):
        raise EvldError("certify: give EPA's test car list, or one car (vehicle=CAR.toml)")
    if test_car_list is not None:
        if any(v is not None for v in (rated_power_kw, losses, motor, envelope)):
            raise EvldError("certify: rated_power_kw, losses, motor and envelope are one car's: give vehicle=")
        native = _native.certify_list_native(
            _existing(test_car_list, "test car list"),
            calibrate,
            None if calibration is None else _existing(calibration, "calibration"),
            variants,
            report,
        )
        for row in native.unreadable:
            _warnings.warn(f"left out: {row}", EvldWarning, stacklevel=2)
        return ListCertification(native)
    if calibrate or calibration is not None or variants:
        raise EvldError("certify: calibrate, calibration and variants are a list's: give the test car list")
    path = lambda p, what: None if p is None else _existing(p, what)  # noqa: E731
    native = _native.certify_car_native(
        _existing(vehicle, "vehicle file"),
        rated_power_kw,
        path(losses, "fitted model"),
        path(motor, "motor map"),
        path(envelope, "envelope"),
    )
    _warn(native.warnings)
    return CarCertification(native)



def _fit_source(fit: Any, what: str) -> Tuple[Optional[str], Any]:
    """A fit argument as (fit.json path, None) or (None, a Calibration's native model)."""
    if isinstance(fit, Calibration):
        return None, fit._native
    if _is_path(fit):
        return _existing(fit, "fitted model"), None
    raise EvldError(f"{what}: give a fit.json path or a Calibration, got {type(fit).__name__}")


def export(
    fit: Union[Calibration, PathLike],
    to: str,
    *,
    out: Optional[PathLike] = None,
    grid_step_rpm: float = 100.0,
    grid_step_nm: float = 5.0,
    weighting: str = "use",
    vehicle: Optional[PathLike] = None,
    cycle: Optional[PathLike] = None,
    base_vehicle: Optional[PathLike] = None,
) -> list:
    """Write the fitted model in another tool's form, as ``evld export FIT.json --to TO``.

    ``fit``: a fit.json path or a :class:`Calibration`. ``to``: ``matlab`` (``motor_loss.m``),
    ``python`` (``motor_loss.py``), ``lut-csv`` (a folder), ``lut-xlsx``, ``mat``
    (``motor_loss.mat``: the MATLAB tables and the lookup table), ``fastsim``
    (FASTSim 2's electric machine fields), ``fastsim3`` (a whole FASTSim 3 vehicle file:
    ``base_vehicle``, FASTSim's 2022 Renault Zoe by default, with the fitted machine) or
    ``json`` (the model alone). ``out``: the file (or
    folder) written; by default beside the fit.json, as the CLI (a Calibration made in Python
    has none: give ``out``). ``grid_step_rpm``/``grid_step_nm``: the lookup table's steps;
    ``weighting``, ``vehicle``, ``cycle``: how FASTSim's curve is averaged (``use``: over a
    simulated car's operating points; ``envelope``: over the envelope's speeds). Returns the
    paths written (all of them or none)."""
    path, native = _fit_source(fit, "fit")
    written = _native.export(
        path,
        native,
        to,
        None if out is None else os.fspath(out),
        float(grid_step_rpm),
        float(grid_step_nm),
        weighting,
        None if vehicle is None else _existing(vehicle, "vehicle file"),
        None if cycle is None else _existing(cycle, "cycle"),
        None if base_vehicle is None else _existing(base_vehicle, "FASTSim 3 base vehicle"),
    )
    return [str(p) for p in written]


class Scaled:
    """A fitted motor scaled to another torque, speed or power (``evld scale``)."""

    def __init__(self, native: Any, source: Optional[str]) -> None:
        self._native = native
        self._source = source
        self.calibration: Calibration = Calibration(native.calibration())
        """The scaled motor: its model, envelope and fit.json (``loss``, ``efficiency``, ``simulate(losses=)``)."""
        self.torque_factor, self.speed_factor = native.factors
        """s_T (up to the corner) and s_ω (the top speed's)."""
        self.power_factor: float = native.power_factor
        """s_P: the mechanical power's and losses' factor at corresponding points."""
        self.corner_radps: Optional[Tuple[float, float]] = native.corner_radps
        """(source, scaled) base speed [rad/s] when the corner moved, else ``None``."""

    @property
    def warnings(self) -> list:
        """What scaling found: (kind, text) pairs."""
        return list(self._native.warnings)

    def write(self, folder: Optional[PathLike] = None, *, report: bool = True) -> list:
        """Write fit.json, envelope.csv, map.csv (when the source map was read) and the report
        under ``folder`` (by default where ``evld scale`` writes: beside the source fit.json,
        named by the factors); returns the paths written."""
        if folder is None:
            if self._source is None:
                raise EvldError("folder: a Calibration made in Python has no fit.json to write beside: give folder=")
            folder = _native.scale_default_out(self._source, self.torque_factor, self.speed_factor)
        return [str(p) for p in self._native.write_outputs(os.fspath(folder), report)]

    def __repr__(self) -> str:
        return f"<evld.Scaled s_T={self.torque_factor:.4g}, s_w={self.speed_factor:.4g}, s_P={self.power_factor:.4g}>"


def scale(
    fit: Union[Calibration, PathLike],
    *,
    torque_factor: Optional[float] = None,
    speed_factor: Optional[float] = None,
    peak_torque_nm: Optional[float] = None,
    top_speed_rpm: Optional[float] = None,
    peak_power_kw: Optional[float] = None,
    base_speed_rpm: Optional[float] = None,
) -> Scaled:
    """Scale a fitted motor as ADVISOR's ``mc_trq_scale``/``mc_spd_scale`` do, as ``evld scale``:
    by factors, or to a peak torque, top speed, peak power or base speed (the corner moved and
    the model refitted on the source map's points warped). ``fit``: a fit.json path or a
    :class:`Calibration`. Nothing is written until :meth:`Scaled.write`."""
    path, native = _fit_source(fit, "fit")
    number = lambda v: None if v is None else float(v)  # noqa: E731
    result = _native.scale(
        path,
        native,
        number(torque_factor),
        number(speed_factor),
        number(peak_torque_nm),
        number(top_speed_rpm),
        number(peak_power_kw),
        number(base_speed_rpm),
    )
    _warn(result.warnings)
    return Scaled(result, path if native is None else fit._path)


_GAIN_FIELDS = ("kp", "ki", "kd", "rms_error_mps", "command_variation_per_step", "limited_steps", "cost")


class Tuned:
    """PID gains tuned by Nelder–Mead (``evld tune``)."""

    def __init__(self, start: tuple, tuned: tuple, iterations: int, fragment: str, warnings: list) -> None:
        self.start: Dict[str, float] = dict(zip(_GAIN_FIELDS, start))
        """The vehicle file's gains and their score (``kp``, ``ki``, ``kd``, ``rms_error_mps``, …)."""
        self.tuned: Dict[str, float] = dict(zip(_GAIN_FIELDS, tuned))
        """The tuned gains and their score."""
        self.iterations: int = iterations
        """Nelder–Mead iterations run."""
        self.fragment: str = fragment
        """The vehicle file's ``[driver.pedal]``/``[driver.force]`` section with the tuned gains (TOML)."""
        self.warnings: list = warnings
        """What reading the inputs found: (kind, text) pairs."""

    def write(self, path: PathLike) -> list:
        """Write :attr:`fragment` to ``path`` (a temporary file, then renamed)."""
        return [str(p) for p in _native.write_file(os.fspath(path), self.fragment.encode("utf-8"))]

    def __repr__(self) -> str:
        t = self.tuned
        return f"<evld.Tuned kp={t['kp']:.4g} ki={t['ki']:.4g} kd={t['kd']:.4g}, RMS {t['rms_error_mps']:.4f} m/s>"


def tune(
    *,
    model: int = 1,
    cycle: Optional[PathLike] = None,
    vehicle: Optional[PathLike] = None,
    motor: Optional[PathLike] = None,
    envelope: Optional[PathLike] = None,
    oscillation_weight: float = 1.0,
    thesis: bool = False,
) -> Tuned:
    """Tune the driver's PID gains on a cycle, as ``evld tune``: Nelder–Mead on the RMS speed
    error plus ``oscillation_weight`` × the command's variation. ``model``: 1 (pedal) or 2
    (force); the cycle, vehicle and motor default to the bundled ones."""
    path = lambda p, what: None if p is None else _existing(p, what)  # noqa: E731
    start, tuned, iterations, fragment, warnings = _native.tune(
        int(model),
        path(cycle, "cycle"),
        path(vehicle, "vehicle file"),
        path(motor, "motor map"),
        path(envelope, "envelope"),
        float(oscillation_weight),
        bool(thesis),
    )
    _warn(warnings)
    return Tuned(start, tuned, iterations, fragment, warnings)


class Sweep:
    """A design sweep (``evld sweep``): one simulation per point of the variables' product."""

    def __init__(self, native: Any, report: bool) -> None:
        self._native = native
        self._report = report
        self.columns: Dict[str, Any] = dict(native.columns)
        """sweep.csv's columns: the variables', then ``consumption_wh_per_km``,
        ``battery_energy_wh``, ``distance_km``, ``range_km``, ``limited_steps`` (NaN where a
        point did not run), ``trace_misses`` and ``not_run`` (text)."""
        best = native.best
        self.best: Optional[Dict[str, Any]] = None
        """The point of lowest consumption among those that followed the cycle (else among all
        that ran), as a row of :attr:`columns` with ``followed``; ``None`` when none ran."""
        if best is not None:
            index, followed = best
            self.best = {k: (v[index]) for k, v in self.columns.items()}
            self.best["followed"] = followed

    @property
    def warnings(self) -> list:
        """The base run's warnings: (kind, text) pairs."""
        return list(self._native.warnings)

    def to_pandas(self) -> Any:
        """The points as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.columns)

    def write(self, folder: PathLike) -> list:
        """Write sweep.csv and (unless ``report=False``) the report under ``folder``."""
        return [str(p) for p in self._native.write_outputs(os.fspath(folder), self._report)]

    def __repr__(self) -> str:
        n = len(self.columns["consumption_wh_per_km"])
        return f"<evld.Sweep {n} points>"


def sweep(
    *,
    gear_ratio: Any = None,
    mass_kg: Any = None,
    torque_factor: Any = None,
    speed_factor: Any = None,
    vehicle: Union[PathLike, Mapping[str, Any], None] = None,
    cycle: Optional[PathLike] = None,
    motor: Optional[PathLike] = None,
    envelope: Optional[PathLike] = None,
    losses: Union[Calibration, PathLike, Tuple[float, float, float, float], None] = None,
    model: int = 1,
    feed_forward: str = "road-load",
    report: bool = True,
) -> Sweep:
    """Sweep design variables over a cycle, as ``evld sweep``: each variable a sequence of
    values or ``"START:STOP:STEP"``; their product is run, each point the simulation
    :func:`simulate` would run (the vehicle's mass changed with its road load, the gear ratio
    set, the fitted motor scaled). ``torque_factor``/``speed_factor`` need ``losses`` (a
    fit.json or a :class:`Calibration`). ``vehicle``: a vehicle file, or a dict of its tables
    (as :func:`simulate` takes it)."""
    axes = []
    for name, values in (
        ("gear_ratio", gear_ratio),
        ("mass_kg", mass_kg),
        ("torque_factor", torque_factor),
        ("speed_factor", speed_factor),
    ):
        if values is None:
            continue
        if isinstance(values, str):
            axes.append((name, _native.parse_range(name, values)))
        else:
            axes.append((name, [float(v) for v in _float_array(np.atleast_1d(values), name)]))
    settings = _options(
        model=model, motor=motor, envelope=envelope, feed_forward=feed_forward, report=False,
        vehicle=_existing(vehicle, "vehicle file") if _is_path(vehicle) else None,
        cycle=None if cycle is None else _existing(cycle, "cycle"),
    )
    tables = None if vehicle is None or _is_path(vehicle) else _vehicle_tables(vehicle)
    calibration = _losses(losses, settings)
    native = _native.sweep(settings, axes, calibration, tables)
    _warn(native.warnings)
    return Sweep(native, report)

