"""The Python package against the CLI: the same library, so the same numbers.

Run by .ci/run through tools/pytest-installed.sh: the wheel installed into a fresh venv, this
folder copied to a temporary directory beside copies of the user inputs it reads (public maps,
EPA's list: EVLD_TEST_ROOT), the clone out of reach, EVLD_BIN a copy of the CLI `cargo test`
built. The bundled car, cycles and stand-in are read by their `bundled:` names, from the
package itself. Locally `pytest crates/evld-py/tests` after `maturin develop` (the CLI is then
run by `cargo run`).
"""

import csv
import io
import json
import math
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import evld

try:
    import tomllib
except ImportError:  # Python < 3.11: the vehicle is given as its file
    tomllib = None

ROOT = Path(os.environ.get("EVLD_TEST_ROOT") or Path(__file__).resolve().parents[3])
PM25 = ROOT / "data/motors/public/advisor_mc_pm25_long.csv"
PM25_ENVELOPE = ROOT / "data/motors/public/advisor_mc_pm25_envelope.csv"
AC59 = ROOT / "data/motors/public/advisor_mc_ac59_grid.csv"
AC59_ENVELOPE = ROOT / "data/motors/public/advisor_mc_ac59_envelope.csv"
PRIUS_WPD = ROOT / "data/motors/digitized/advisor_mc_prius_jpn_wpd_named.csv"


def cli(*args, cwd=ROOT):
    """Run the evld CLI; its completed process (exit status checked by the caller)."""
    binary = os.environ.get("EVLD_BIN")
    command = [binary] if binary else ["cargo", "run", "-q", "--bin", "evld", "--"]
    return subprocess.run(command + [str(a) for a in args], cwd=cwd, capture_output=True, text=True)


def same_json(a, b, path="$", rel=1e-12):
    """Every number of `a` within `rel` of `b`'s, every other value equal; the differences."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{path}: keys {sorted(a.keys() ^ b.keys())} differ"]
        return [d for k in a for d in same_json(a[k], b[k], f"{path}.{k}", rel)]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items against {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in same_json(x, y, f"{path}[{i}]", rel)]
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if a == b or abs(a - b) <= rel * max(abs(a), abs(b)):
            return []
        return [f"{path}: {a!r} against {b!r}"]
    return [] if a == b else [f"{path}: {a!r} against {b!r}"]


def test_the_calibration_of_a_public_map_is_the_clis_fit_json(tmp_path):
    out = tmp_path / "cli"
    done = cli("calibrate", PM25, "--envelope", PM25_ENVELOPE, "--regions", "2", "--out", out)
    assert done.returncode == 0, done.stderr
    expected = json.loads((out / "fit.json").read_text())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fit = evld.calibrate(PM25, envelope=PM25_ENVELOPE, regions=2)
    assert same_json(fit.fit_json, expected) == []
    # The CLI's warnings are the package's, through Python's warnings module.
    texts = [str(w.message) for w in caught if issubclass(w.category, evld.EvldWarning)]
    for line in done.stderr.splitlines():
        if line.startswith("warning: "):
            # In the package's words: keywords where the CLI names flags.
            said = evld._native.python_text(line[len("warning: "):])
            assert any(t.startswith(said) for t in texts), (said, texts)
    assert set(fit.coefficients) == {"constant_torque", "constant_power"}
    assert fit.quality["constant_torque"]["rmse_w"] > 0
    # Written by the package, read back by the CLI's reader: the same model.
    fit.to_json(tmp_path / "fit.json")
    again = evld.Calibration.from_json(tmp_path / "fit.json")
    t, w = np.meshgrid(np.linspace(-60, 60, 7), np.linspace(10, 600, 5))
    assert np.array_equal(again.loss(t, w), fit.loss(t, w), equal_nan=True)


def test_a_digitized_export_reads_with_its_weights_and_calibrates_as_the_cli(tmp_path):
    with pytest.raises(evld.EvldError, match=r'units="speed=rpm,torque=Nm"'):
        evld.read_map(PRIUS_WPD)
    read = evld.read_map(PRIUS_WPD, units="speed=rpm,torque=Nm")
    assert len(read["weights"]) == len(read["speed_rpm"]) == 146
    assert abs(read["weights"].mean() - 1) < 1e-12 and read["weights"].min() > 0
    assert read["envelope"]["max_torque_nm"].max() == pytest.approx(305.0)
    assert any("WebPlotDigitizer export" in n for n in read["notes"])
    out = tmp_path / "cli"
    done = cli("calibrate", PRIUS_WPD, "--units", "speed=rpm,torque=Nm", "--no-report", "--out", out)
    assert done.returncode == 0, done.stderr
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", evld.EvldWarning)
        fit = evld.calibrate(PRIUS_WPD, units="speed=rpm,torque=Nm", report=False)
    assert same_json(fit.fit_json, json.loads((out / "fit.json").read_text())) == []


def test_loss_and_efficiency_are_the_models_over_numpy_arrays():
    fit = evld.calibrate("bundled:motors/s3m3_standin.xlsx", report=False)
    c = fit.coefficients["all"]
    t = np.array([[10.0, -20.0], [40.0, 0.0]])
    w = np.array([100.0, 300.0])
    loss = fit.loss(t, w)
    tt, ww = np.broadcast_arrays(t, w)
    expected = c["p_base_w"] + c["k_t"] * tt**2 + c["k_i"] * ww + c["k_w"] * ww**3
    assert loss.shape == (2, 2)
    assert np.allclose(loss, expected, rtol=1e-13, atol=0)
    eta = fit.efficiency(t, w)
    p = tt * ww
    assert math.isclose(eta[0, 0], p[0, 0] / (p[0, 0] + loss[0, 0]), rel_tol=1e-15)
    assert math.isclose(eta[0, 1], (-p[0, 1] - loss[0, 1]) / -p[0, 1], rel_tol=1e-15)
    assert math.isnan(eta[1, 1])
    # The stand-in recovers the thesis's coefficients.
    assert abs(c["p_base_w"] - 300) < 0.1 and abs(c["k_t"] - 0.35) < 1e-3 and abs(c["k_i"] - 1.5) < 1e-2


def test_arrays_give_the_files_fit():
    points = evld.read_map(PM25)
    assert points["speed_rpm"].shape == points["efficiency"].shape == (85,)
    assert isinstance(points["notes"], list) and points["envelope"] is None
    envelope = np.loadtxt(PM25_ENVELOPE, delimiter=",", skiprows=1)
    from_file = evld.calibrate(PM25, envelope=PM25_ENVELOPE, report=False)
    from_arrays = evld.calibrate(
        {k: points[k] for k in ("speed_rpm", "torque_nm", "efficiency")},
        envelope={"speed_rpm": envelope[:, 0] * 30 / np.pi, "max_torque_nm": envelope[:, 1]},
        report=False,
    )
    assert same_json(from_arrays.coefficients, from_file.coefficients, rel=1e-12) == []
    assert from_arrays.fit_json["input"]["path"] == "the map table"


def test_the_trace_is_trace_csv_at_its_printed_precision(tmp_path):
    out = tmp_path / "sim"
    done = cli("simulate", "--model", "2", "--out", out, "--no-report")
    assert done.returncode == 0, done.stderr
    with open(out / "trace.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", evld.EvldWarning)
        run = evld.simulate(model=2, report=False)
    assert list(run.trace) == header
    expected_summary = json.loads((out / "summary.json").read_text())
    assert same_json(run.summary, expected_summary) == []
    for j, name in enumerate(header):
        values = run.trace[name]
        assert len(values) == len(rows), name
        for i, row in enumerate(rows):
            cell = row[j]
            if cell == "":
                assert math.isnan(values[i]), (name, i)
                continue
            decimals = len(cell.split(".")[1]) if "." in cell else 0
            half_ulp = 0.5 * 10.0**-decimals if name != "time_s" else 0.0
            assert abs(values[i] - float(cell)) <= half_ulp * (1 + 1e-9) + 1e-12, (name, i, values[i], cell)


def test_a_bad_map_raises_evld_error_naming_the_file_and_row(tmp_path):
    bad = tmp_path / "bad_map.csv"
    bad.write_text("speed_rpm,torque_nm,efficiency_pct\n1000,10,90\n2000,twenty,91\n3000,30,92\n")
    with pytest.raises(evld.EvldError) as raised:
        evld.calibrate(bad)
    message = str(raised.value)
    assert isinstance(raised.value, ValueError)
    assert "bad_map.csv" in message and "row 3" in message, message
    with pytest.raises(evld.EvldError, match=r"the map table, row 3, column 3 \(efficiency_frac\)"):
        evld.calibrate({"speed_rpm": [1000, 2000], "torque_nm": [10, 20], "efficiency_frac": [0.9, 1.5]})
    with pytest.raises(evld.EvldError, match="regions"):
        evld.calibrate(PM25, regions=3)
    with pytest.raises(evld.EvldError, match="unknown keyword"):
        evld.calibrate(PM25, region=2)


def test_simulate_takes_arrays_dicts_and_a_calibration(tmp_path):
    fit = evld.calibrate(AC59, envelope=AC59_ENVELOPE, report=False)
    fit.to_json(tmp_path / "fit.json")
    bundled = evld.bundled_files()
    udds = np.loadtxt(io.BytesIO(bundled["bundled:cycles/udds.csv"]), delimiter=",", skiprows=1, comments="#")
    car = "bundled:vehicles/thesis_city_car.toml"
    car_text = bundled[car].decode()
    with pytest.warns(evld.EvldWarning, match="mirror image"):
        run = evld.simulate(
            losses=fit,
            motor=AC59,
            envelope=AC59_ENVELOPE,
            cycle=(udds[:, 0], udds[:, 1]),
            vehicle=tomllib.loads(car_text) if tomllib else car,
            feed_forward="road-load-inertia",
            report=False,
        )
    done = cli(
        "simulate", "--losses", tmp_path / "fit.json", "--motor", AC59, "--envelope", AC59_ENVELOPE,
        "--cycle", "bundled:cycles/udds.csv", "--feed-forward", "road-load-inertia", "--no-report",
        "--out", tmp_path / "sim",
    )
    assert done.returncode == 0, done.stderr
    expected = json.loads((tmp_path / "sim" / "summary.json").read_text())
    for key in ("consumption_wh_per_km", "battery_energy_wh", "max_total_loss_w", "distance_km"):
        assert math.isclose(run.summary[key], expected[key], rel_tol=1e-12), key
    files = run.write(tmp_path / "py")
    assert {Path(f).name for f in files} == {"trace.csv", "summary.json"}
    assert (tmp_path / "py" / "trace.csv").read_text().splitlines()[0].split(",") == list(run.trace)


def test_the_readme_notebook_example_runs(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) == 6, code
    monkeypatch.chdir(ROOT)
    import matplotlib.pyplot as plt

    plt.close("all")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", evld.EvldWarning)
        exec(compile(code, "README.md", "exec"), {})
    # It plotted the fitted efficiency over its grid: filled bands, and a colour bar beside them.
    figure = plt.gcf()
    assert len(figure.axes) == 2, figure.axes
    from matplotlib.contour import ContourSet

    bands = [c for c in figure.axes[0].collections if isinstance(c, ContourSet)]
    assert len(bands) == 1 and len(bands[0].levels) >= 8, bands
    plt.close("all")


def test_design_settings_are_the_clis(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", evld.EvldWarning)
        fit = evld.calibrate(PM25, envelope=PM25_ENVELOPE, map_winding_temp_c=25, report=False)
        fit.to_json(tmp_path / "fit.json")
        run = evld.simulate(losses=fit, gear_ratio="auto", winding_temp_c=90, report=False)
    done = cli(
        "simulate", "--losses", tmp_path / "fit.json", "--gear-ratio", "auto", "--winding-temp-c", "90",
        "--no-report", "--out", tmp_path / "sim",
    )
    assert done.returncode == 0, done.stderr
    expected = json.loads((tmp_path / "sim" / "summary.json").read_text())
    assert run.summary["settings"]["gear_ratio"] == expected["settings"]["gear_ratio"] < 8.67
    assert run.summary["settings"]["map_winding_temp_c"] == 25
    assert math.isclose(run.summary["consumption_wh_per_km"], expected["consumption_wh_per_km"], rel_tol=1e-12)
    with pytest.raises(evld.EvldError, match="calibrate with map_winding_temp_c=θ_map"):
        evld.simulate(losses=evld.calibrate(PM25, envelope=PM25_ENVELOPE, report=False), winding_temp_c=90)


def python_blocks(page):
    """The ```python blocks of a Markdown page, each with the line it starts on."""
    blocks, lines, start = [], None, 0
    for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        if lines is None and line.strip() == "```python":
            lines, start = [], number + 1
        elif lines is not None and line.strip().startswith("```"):
            blocks.append((start, "\n".join(lines)))
            lines = None
        elif lines is not None:
            lines.append(line)
    return blocks


def test_the_readme_python_example_runs(tmp_path, monkeypatch):
    """The README's Python example runs as shown, from the clone's root."""
    blocks = python_blocks(ROOT / "README.md")
    assert blocks, "README.md shows no Python example"
    monkeypatch.chdir(ROOT)
    for start, code in blocks:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", evld.EvldWarning)
            exec(compile(code, f"README.md:{start}", "exec"), {"__name__": "readme"})


def test_every_bad_argument_raises_evld_error_naming_it(tmp_path):
    """Bad arguments are EvldError naming the parameter, never a bare TypeError, OverflowError,
    UnicodeDecodeError or IsADirectoryError (a missing file is also a FileNotFoundError)."""
    cases = [
        (lambda: evld.calibrate(42), "map:"),
        (lambda: evld.calibrate(PM25, regions="2"), "regions='2' (str)"),
        (lambda: evld.calibrate(PM25, regions=-1), "regions=-1 (int)"),
        (lambda: evld.Calibration.from_json(ROOT / "data/motors/public/advisor_mc_pm25_long.xlsx"), "not UTF-8 text"),
        (lambda: evld.Calibration.from_json(tmp_path), "cannot read the file"),
        (lambda: evld.simulate(model="one"), "model='one' (str)"),
    ]
    for call, needle in cases:
        with pytest.raises(evld.EvldError) as raised:
            call()
        assert needle in str(raised.value), (needle, str(raised.value))
    with pytest.raises(FileNotFoundError):
        evld.Calibration.from_json(tmp_path / "missing.json")
    with pytest.raises(evld.EvldError):
        evld.Calibration.from_json(tmp_path / "missing.json")


def test_a_vehicle_dict_key_cannot_inject_toml(tmp_path):
    """A key of a vehicle dict is data: a key holding TOML syntax is quoted, never read as a table."""
    vehicle = tomllib.loads(evld.bundled_files()["bundled:vehicles/thesis_city_car.toml"].decode()) if tomllib else None
    if vehicle is None:
        pytest.skip("tomllib needs Python 3.11")
    vehicle['battery]\ncapacity_ah = 1.0\n[x'] = {"a": 1.0}
    # Quoted, the key is one unknown table the vehicle reader refuses (never a 1 A·h battery).
    with pytest.raises(evld.EvldError) as raised:
        evld.simulate(vehicle=vehicle, report=False)
    assert "unknown" in str(raised.value), str(raised.value)


EPA_LIST = ROOT / "data/vehicles/epa/22-tstcar-dev-electric.csv"


def test_certify_a_list_gives_the_clis_certify_csv(tmp_path):
    """evld.certify on EPA's list: the rows and statistics of the CLI's certify.csv, the files it writes."""
    out = tmp_path / "cli"
    done = cli("certify", EPA_LIST, "--variants", "--no-report", "--out", out)
    assert done.returncode == 0, done.stderr
    run = evld.certify(EPA_LIST, variants=True, report=False)
    with open(out / "certify.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(run.rows["cycle"])
    for i, row in enumerate(rows):
        assert row["vehicle_id"] == run.rows["vehicle_id"][i] and row["cycle"] == run.rows["cycle"][i]
        assert row["flag"] == run.rows["flag"][i]
        for key in ("epa_wh_per_km_ac", "evld_wh_per_km_ac", "error_pct", "variant_error_pct"):
            value = run.rows[key][i]
            assert (row[key] == "" and math.isnan(value)) or abs(float(row[key]) - value) <= 0.006, (key, row, value)
    udds = [s for s in run.stats if s["set"] == "evld − EPA" and s["cycle"] == "udds"][0]
    assert udds["count"] >= 40 and udds["median_abs_error_pct"] <= 5.0
    assert any(s["set"] == "variants" for s in run.stats)
    assert run.calibration["source"].startswith("bundled")
    written = run.write(tmp_path / "py")
    assert sorted(Path(p).name for p in written) == ["certify.csv", "certify.json"]
    assert (tmp_path / "py/certify.csv").read_bytes() == (out / "certify.csv").read_bytes()


def test_certify_one_car_and_refusals(tmp_path):
    """One car: the CLI's certify.json figures; wrong combinations and missing files are named."""
    car = "bundled:vehicles/epa_test_car_example.toml"
    out = tmp_path / "cli"
    done = cli("certify", "--vehicle", car, "--rated-power-kw", "190", "--out", out)
    assert done.returncode == 0, done.stderr
    cli_json = json.loads((out / "certify.json").read_text())
    run = evld.certify(vehicle=car, rated_power_kw=190)
    assert abs(run.cycles["ac_wh_per_km"][0] - cli_json["udds"]["ac_wh_per_km"]) <= 1e-9 * run.cycles["ac_wh_per_km"][0]
    assert run.cycles["cycle"] == ["udds", "hwy"] and run.range_km > 0
    assert "generic motor" in run.motor
    with pytest.raises(evld.EvldError, match="one car"):
        evld.certify()
    with pytest.raises(evld.EvldError, match="a list's"):
        evld.certify(vehicle=car, rated_power_kw=190, variants=True)
    with pytest.raises(FileNotFoundError):
        evld.certify(tmp_path / "missing.csv")
    with pytest.raises(evld.EvldError, match="Represented Test Veh Make"):
        evld.certify("bundled:cycles/udds.csv")


def test_the_package_carries_its_bundled_data(tmp_path, monkeypatch):
    """From an empty folder, the package calibrates its own stand-in (the CI check 300 / 0.35 /
    1.5) and simulates its own car on its own cycles: nothing is looked up in a clone."""
    monkeypatch.chdir(tmp_path)
    if os.environ.get("EVLD_INSTALLED"):
        assert ROOT not in Path(evld.__file__).resolve().parents, evld.__file__
    fit = evld.calibrate(report=False)
    c = fit.coefficients["all"]
    assert abs(c["p_base_w"] - 300) < 0.5 and abs(c["k_t"] - 0.35) < 1e-3 and abs(c["k_i"] - 1.5) < 1e-2
    assert fit.fit_json["input"]["path"] == "bundled:motors/s3m3_standin.xlsx"
    run = evld.simulate(cycle="bundled:cycles/udds.csv", report=False)
    assert run.summary["settings"]["cycle"] == "bundled:cycles/udds.csv" and run.summary["distance_km"] > 11.9
    files = evld.bundled_files()
    assert "bundled:cycles/wltc_class3b.csv" in files and files["bundled:motors/s3m3_standin.xlsx"][:2] == b"PK"
    with pytest.raises(evld.EvldError, match="no file bundled into evld has this name"):
        evld.simulate(cycle="bundled:cycles/artemis.csv", report=False)
    assert list(tmp_path.iterdir()) == []


def _pandas():
    """pandas; required where the installed package is tested (CI), else the test is skipped."""
    if os.environ.get("EVLD_INSTALLED"):
        import pandas

        return pandas
    return pytest.importorskip("pandas")


PUBLIC = sorted((ROOT / "data/motors/public").glob("advisor_mc_*_*.csv"))


@pytest.mark.parametrize("map_file", [p for p in PUBLIC if not p.stem.endswith("_envelope")], ids=lambda p: p.stem)
def test_a_dataframe_read_by_pandas_calibrates_to_the_clis_fit(map_file, tmp_path):
    """Each public map as `pandas.read_csv` gives it (the file's own header, a grid's corner
    cell and torque columns included) fits to the CLI's fit.json on the file to 1e-12."""
    pd = _pandas()
    envelope = map_file.with_name(map_file.stem.rsplit("_", 1)[0] + "_envelope.csv")
    done = cli("calibrate", map_file, "--envelope", envelope, "--no-report", "--out", tmp_path)
    assert done.returncode == 0, done.stderr
    expected = json.loads((tmp_path / "fit.json").read_text())
    frame = pd.read_csv(map_file)
    fit = evld.calibrate(frame, envelope=pd.read_csv(envelope), report=False)
    assert fit.fit_json["input"]["path"] == "the map table"
    for key in ("model", "regions", "caveats"):
        assert same_json(fit.fit_json[key], expected[key]) == [], key


def test_an_n_by_3_array_with_units_and_a_units_row_dataframe_are_read_as_files_are(tmp_path):
    pd = _pandas()
    done = cli("calibrate", PM25, "--envelope", PM25_ENVELOPE, "--no-report", "--out", tmp_path)
    expected = json.loads((tmp_path / "fit.json").read_text())
    array = np.loadtxt(PM25, delimiter=",", skiprows=1)
    # --units applies to the envelope too (as in the CLI): without one, both use the upper hull.
    hull = evld.calibrate(PM25, report=False).fit_json["model"]
    fit = evld.calibrate(array, units="speed=rpm,torque=Nm", report=False)
    assert same_json(fit.fit_json["model"], hull) == []
    fit = evld.calibrate(tuple(array.T), units="speed=rpm,torque=Nm", report=False)
    assert same_json(fit.fit_json["model"], hull) == []
    with pytest.raises(evld.EvldError, match="has no unit"):
        evld.calibrate(array, report=False)
    # A dyno export's header and units row, as pandas reads it (every column text).
    dyno = tmp_path / "dyno.csv"
    rows = [["n", "M", "eta"], ["1/min", "Nm", "%"]] + [[repr(float(v)) for v in r] for r in array]
    dyno.write_text("\n".join(",".join(r) for r in rows) + "\n")
    fit = evld.calibrate(pd.read_csv(dyno), envelope=PM25_ENVELOPE, report=False)
    assert same_json(fit.fit_json["model"], expected["model"]) == []
    points = evld.read_map(pd.read_csv(dyno))
    assert points["speed_rpm"].shape == (85,)
    with pytest.raises(evld.EvldError, match=r"the map table, row 4, column 2 \(M \[Nm\]\): M \[Nm\] \"twenty\" is not a number"):
        bad = pd.read_csv(dyno)
        bad.iloc[2, 1] = "twenty"
        evld.calibrate(bad, envelope=PM25_ENVELOPE, report=False)
    with pytest.raises(evld.EvldError, match="map: give a file path, a DataFrame"):
        evld.calibrate(np.zeros((4, 5)))


def test_the_model_is_evaluated_only_where_it_was_fitted():
    """fit.loss/efficiency: a negative speed is the machine turning backwards, NaN above the
    envelope by default (extrapolate=True evaluates the formula, "error" raises), the envelope
    and the inside mask are the fit's."""
    fit = evld.calibrate(AC59, envelope=AC59_ENVELOPE, report=False)
    envelope = np.loadtxt(AC59_ENVELOPE, delimiter=",", skiprows=1)
    assert np.allclose(fit.envelope["speed_rpm"] * np.pi / 30, envelope[:, 0], rtol=1e-12)
    assert np.allclose(fit.envelope["max_torque_nm"], envelope[:, 1], rtol=1e-12)
    t = np.array([20.0, 100.0, 150.0])
    w = np.array([100.0, 200.0, 300.0])
    assert np.array_equal(fit.loss(t, -w), fit.loss(t, w)), "motoring-only fit: the mirror image"
    assert np.array_equal(fit.loss(-t, -w), fit.loss(t, w)), "motoring backwards is motoring"
    assert (fit.loss(0.0, -w) > 0).all()
    top = envelope[-1, 0]
    above = fit.efficiency(300.0, top * 0.9)
    assert math.isnan(above) and not fit.inside(300.0, top * 0.9)
    assert 0 < fit.efficiency(300.0, top * 0.9, extrapolate=True) < 1
    assert math.isnan(fit.loss(1.0, top * 1.01)) and fit.inside(0.0, top) and fit.inside(42.0, envelope[-2, 0])
    with pytest.raises(evld.EvldError, match="1 of 2 points lie outside the envelope"):
        fit.loss([10.0, 300.0], top * 0.9, extrapolate="error")
    with pytest.raises(evld.EvldError, match="extrapolate"):
        fit.loss(1.0, 1.0, extrapolate="yes")
    # The README's contour plot: the mask is the envelope.
    ww, tt = np.meshgrid(np.linspace(30, 830, 50), np.linspace(2, 190, 40))
    eta = fit.efficiency(tt, ww)
    assert np.array_equal(np.isnan(eta), ~fit.inside(tt, ww))


def test_a_missing_file_is_a_file_not_found_error_said_once(tmp_path):
    missing = tmp_path / "missing.csv"
    for call in (
        lambda: evld.calibrate(missing, report=False),
        lambda: evld.read_map(missing),
        lambda: evld.simulate(cycle=missing, report=False),
        lambda: evld.calibrate(envelope=missing, report=False),
    ):
        with pytest.raises(FileNotFoundError) as raised:
            call()
        assert isinstance(raised.value, evld.EvldError)
        message = str(raised.value)
        assert "missing.csv: cannot read the file" in message, message
        assert message.count("No such file") == 1, message
