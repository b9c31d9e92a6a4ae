"""evld.export, evld.scale, evld.tune, evld.sweep and the batch of evld.calibrate against the
CLI's commands: the same library, so the same files, byte for byte (or to full precision)."""

import csv
import json
import math
import warnings

import numpy as np
import pytest

import evld
from test_evld import AC59, AC59_ENVELOPE, PM25, PM25_ENVELOPE, ROOT, cli, same_json


@pytest.fixture(scope="module")
def pm25_fit(tmp_path_factory):
    """The CLI's fit.json of the PM25 map, two regions."""
    out = tmp_path_factory.mktemp("pm25")
    done = cli("calibrate", PM25, "--envelope", PM25_ENVELOPE, "--regions", "2", "--no-report", "--out", out)
    assert done.returncode == 0, done.stderr
    return out / "fit.json"


def files_of(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize(
    "to, name, extra",
    [
        ("matlab", "motor_loss.m", []),
        ("python", "motor_loss.py", []),
        ("json", "model.json", []),
        ("lut-csv", "lut", ["--grid-step-rpm", "500", "--grid-step-nm", "10"]),
        ("lut-xlsx", "motor_loss_lut.xlsx", ["--grid-step-rpm", "500", "--grid-step-nm", "10"]),
        ("mat", "motor_loss.mat", ["--grid-step-rpm", "500", "--grid-step-nm", "10"]),
        ("fastsim", "fastsim_mc.yaml", ["--weighting", "envelope"]),
        ("fastsim", "fastsim_mc.yaml", []),
        ("fastsim3", "fastsim3_vehicle.yaml", ["--weighting", "envelope"]),
    ],
)
def test_export_writes_the_clis_files(pm25_fit, tmp_path, to, name, extra):
    cli_out, py_out, from_json = tmp_path / "cli" / name, tmp_path / "py" / name, tmp_path / "json" / name
    done = cli("export", pm25_fit, "--to", to, "--out", cli_out, *extra)
    assert done.returncode == 0, done.stderr
    options = {}
    for flag, value in zip(extra[::2], extra[1::2]):
        key = flag[2:].replace("-", "_")
        options[key] = value if key == "weighting" else float(value)
    written = evld.export(pm25_fit, to, out=py_out, **options)
    assert written, "nothing written"
    # A Calibration read from the same fit.json is the same model, named by the same path.
    evld.export(evld.Calibration.from_json(pm25_fit), to, out=from_json, **options)
    if cli_out.is_dir():
        assert files_of(cli_out) == files_of(py_out) == files_of(from_json)
    else:
        assert cli_out.read_bytes() == py_out.read_bytes() == from_json.read_bytes()


def test_export_beside_the_fit_and_of_a_calibration_made_here(pm25_fit, tmp_path):
    # By default beside fit.json, as the CLI.
    folder = tmp_path / "beside"
    folder.mkdir()
    (folder / "fit.json").write_bytes(pm25_fit.read_bytes())
    assert evld.export(folder / "fit.json", "json") == [str(folder / "model.json")]
    # A calibration made in Python: the model the CLI exports from its own fit.json.
    fit = evld.calibrate(PM25, envelope=PM25_ENVELOPE, regions=2, report=False)
    with pytest.raises(evld.EvldError, match="give out="):
        evld.export(fit, "json")
    evld.export(fit, "json", out=tmp_path / "model.json")
    assert json.loads((tmp_path / "model.json").read_text()) == json.loads((folder / "model.json").read_text())
    with pytest.raises(evld.EvldError, match='to="simulink"'):
        evld.export(fit, "simulink", out=tmp_path / "x")
    with pytest.raises(evld.EvldError, match="fit: give a fit.json path or a Calibration"):
        evld.export(3, "json", out=tmp_path / "x")
    with pytest.raises(FileNotFoundError):
        evld.export(tmp_path / "missing.json", "json")


@pytest.mark.parametrize(
    "flags, keywords",
    [
        (["--torque-factor", "1.3", "--speed-factor", "0.8"], {"torque_factor": 1.3, "speed_factor": 0.8}),
        (["--peak-power-kw", "40"], {"peak_power_kw": 40.0}),
        (["--base-speed-rpm", "3000"], {"base_speed_rpm": 3000.0}),
    ],
)
def test_scale_writes_the_clis_files(pm25_fit, tmp_path, flags, keywords):
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    done = cli("scale", pm25_fit, *flags, "--no-report", "--out", cli_out)
    assert done.returncode == 0, done.stderr
    scaled = evld.scale(pm25_fit, **keywords)
    scaled.write(py_out, report=False)
    assert files_of(cli_out) == files_of(py_out)
    # The scaled motor is a calibration: its model evaluated, its envelope the scaled one.
    fit = scaled.calibration
    envelope_rpm, envelope_nm = fit.envelope.values()
    assert np.isclose(fit.efficiency(envelope_nm[:1] * 0.5, envelope_rpm[:1] * 0 + 100.0)[0], fit.efficiency(
        np.array([envelope_nm[0] * 0.5]), np.array([100.0]))[0])
    source = evld.Calibration.from_json(pm25_fit)
    if "torque_factor" in keywords:
        # Proportional scaling: L'(T, w) = s_T s_w L(T / s_T, w / s_w).
        s_t, s_w = keywords["torque_factor"], keywords["speed_factor"]
        t, w = np.array([20.0, 40.0]), np.array([200.0, 400.0])
        assert np.allclose(fit.loss(t, w), s_t * s_w * source.loss(t / s_t, w / s_w), rtol=1e-9)
        assert (scaled.torque_factor, scaled.speed_factor) == (s_t, s_w)
        assert scaled.corner_radps is None


def test_scale_of_a_calibration_and_its_refusals(pm25_fit, tmp_path):
    fit = evld.Calibration.from_json(pm25_fit)
    scaled = evld.scale(fit, torque_factor=2.0)
    assert scaled.power_factor == pytest.approx(2.0)
    written = scaled.write(report=False)
    assert any(p.endswith("fit.json") for p in written)
    made_here = evld.calibrate(PM25, envelope=PM25_ENVELOPE, report=False)
    with pytest.raises(evld.EvldError, match="give folder="):
        evld.scale(made_here, speed_factor=1.5).write()
    with pytest.raises(evld.EvldError, match="nothing to scale by"):
        evld.scale(fit)
    with pytest.raises(evld.EvldError, match="must be a finite number above 0"):
        evld.scale(fit, torque_factor=-1.0)


def test_tune_is_the_clis_fragment(tmp_path):
    out = tmp_path / "driver.toml"
    done = cli("tune", "--model", "2", "--out", out)
    assert done.returncode == 0, done.stderr
    tuned = evld.tune(model=2)
    assert tuned.fragment == out.read_text()
    assert tuned.tuned["rms_error_mps"] <= tuned.start["rms_error_mps"]
    assert f"{tuned.tuned['kp']:.4f}" in done.stdout
    tuned.write(tmp_path / "again.toml")
    assert (tmp_path / "again.toml").read_text() == out.read_text()
    with pytest.raises(evld.EvldError, match="model=3"):
        evld.tune(model=3)


def test_sweep_is_the_clis_sweep_csv(pm25_fit, tmp_path):
    cli_out, py_out = tmp_path / "cli", tmp_path / "py"
    done = cli(
        "sweep", "--gear-ratio", "3.5:4.5:0.5", "--torque-factor", "0.9:1.1:0.1", "--losses", pm25_fit,
        "--no-report", "--out", cli_out,
    )
    assert done.returncode == 0, done.stderr
    result = evld.sweep(gear_ratio="3.5:4.5:0.5", torque_factor=[0.9, 1.0, 1.1], losses=pm25_fit, report=False)
    result.write(py_out)
    cli_csv = (cli_out / "sweep.csv").read_text()
    # 0.9 + 0.1 as the CLI's range makes it against the list's 1.0: the same within a ulp.
    rows = list(csv.DictReader(cli_csv.splitlines()))
    assert len(rows) == len(result.columns["consumption_wh_per_km"]) == 9
    for i, row in enumerate(rows):
        for key in ("gear_ratio", "torque_factor", "consumption_wh_per_km", "battery_energy_wh", "distance_km"):
            assert math.isclose(float(row[key]), result.columns[key][i], rel_tol=1e-12), (key, i)
        assert row["trace_misses"] == result.columns["trace_misses"][i]
    same_range = evld.sweep(gear_ratio="3.5:4.5:0.5", torque_factor="0.9:1.1:0.1", losses=pm25_fit, report=False)
    same_range.write(tmp_path / "range")
    assert (tmp_path / "range" / "sweep.csv").read_text() == cli_csv
    best = result.best
    assert best is not None and best["consumption_wh_per_km"] == min(result.columns["consumption_wh_per_km"])
    assert f"{best['consumption_wh_per_km']:.2f} Wh/km" in done.stdout
    # With the report: its page beside the table.
    assert any(p.endswith("index.html") for p in evld.sweep(mass_kg=[1200, 1400]).write(tmp_path / "report"))
    with pytest.raises(evld.EvldError, match="mass_kg"):
        evld.sweep(mass_kg=["heavy"])
    with pytest.raises(evld.EvldError, match="scale a fitted motor"):
        evld.sweep(torque_factor=[1.0, 1.1])


def test_a_calibration_sweeps_without_a_file():
    fit = evld.calibrate(PM25, envelope=PM25_ENVELOPE, report=False)
    result = evld.sweep(gear_ratio=[4.0, 4.5], speed_factor=[1.0], losses=fit, motor=PM25, report=False)
    assert np.all(np.isfinite(result.columns["consumption_wh_per_km"])), result.columns["not_run"]
    # A point is the simulation of the same calibration with that gear ratio.
    run = evld.simulate(losses=fit, motor=PM25, gear_ratio=4.0, report=False)
    assert math.isclose(result.columns["consumption_wh_per_km"][0], run.summary["consumption_wh_per_km"], rel_tol=1e-12)


def test_a_folder_of_maps_calibrates_as_the_clis_batch(tmp_path):
    folder = tmp_path / "maps"
    folder.mkdir()
    for source in (PM25, PM25_ENVELOPE, AC59, AC59_ENVELOPE):
        (folder / source.name).write_bytes(source.read_bytes())
    done = cli("calibrate", folder, "--no-report", "--out", tmp_path / "cli")
    assert done.returncode == 0, done.stderr
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fits = evld.calibrate(folder, report=False)
        assert [f.fit_json["input"]["path"] for f in evld.calibrate([folder / AC59.name], report=False)] == [
            str(folder / AC59.name)
        ]
        single = evld.calibrate(AC59, envelope=AC59_ENVELOPE, report=False)
    # The maps sorted, each with its paired envelope, as the CLI finds them.
    assert [f.fit_json["input"]["path"] for f in fits] == [str(folder / AC59.name), str(folder / PM25.name)]
    for fit in fits:
        stem = fit.fit_json["input"]["path"].rsplit("/", 1)[-1].rsplit(".", 1)[0]
        expected = json.loads((tmp_path / "cli" / stem / "fit.json").read_text())
        assert same_json(fit.fit_json["model"], expected["model"]) == [], stem
    assert fits[0].fit_json["model"]["envelope"] == single.fit_json["model"]["envelope"]


def test_a_batch_with_a_bad_map(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("speed_rpm,torque_nm,efficiency\n1000,10,not a number\n")
    with pytest.raises(evld.EvldError, match="bad.csv"):
        evld.calibrate([PM25, bad], report=False)
    with pytest.warns(evld.EvldWarning, match="bad.csv: not calibrated"):
        fits = evld.calibrate([PM25, bad], report=False, on_error="skip")
    assert fits[1] is None and isinstance(fits[0], evld.Calibration)
    with pytest.raises(evld.EvldError, match="on_error='ignore'"):
        evld.calibrate([PM25], on_error="ignore")


@pytest.mark.parametrize(
    "library, python",
    [
        ("give --losses FIT.json", "give losses=FIT.json"),
        ("try `--model auto` (every family)", 'try `model="auto"` (every family)'),
        ("or `--regions 2`", "or `regions=2`"),
        ("give --envelope or --motor", "give envelope= or motor="),
        ("--no-report skips it", "report=False skips it"),
        ("with --thesis, the printed program", "with thesis=True, the printed program"),
        ("--losses 300,0.35,1.5,0: four numbers", 'losses="300,0.35,1.5,0": four numbers'),
        ("-r--r--r-- a--b.csv x--y", "-r--r--r-- a--b.csv x--y"),
        ("--envelope-tolerance 5 is", "envelope_tolerance_pct=5 is"),
        ("give them with --units speed=rpm,torque=Nm (X", 'give them with units="speed=rpm,torque=Nm" (X'),
        ("--gear-ratio START:STOP:STEP", "gear_ratio=START:STOP:STEP"),
        ("calibrate with --map-winding-temp-c θ_map (the", "calibrate with map_winding_temp_c=θ_map (the"),
        ("a range -- not a flag", "a range -- not a flag"),
    ],
)
def test_library_messages_are_said_in_keywords(library, python):
    assert evld._native.python_text(library) == python


def test_errors_name_the_keyword_not_the_flag(pm25_fit):
    with pytest.raises(evld.EvldError) as caught:
        evld.sweep(torque_factor=[1.0, 1.1])
    assert "losses=FIT.json" in str(caught.value) and "--" not in str(caught.value)
    with pytest.raises(evld.EvldError, match=r"gains=\"tune\" does not combine with a sweep"):
        evld._native.sweep({"gains": "tune"}, [("mass_kg", [1000.0])])


def bundled_car():
    tomllib = pytest.importorskip("tomllib")
    return tomllib.loads(evld.bundled_files()["bundled:vehicles/thesis_city_car.toml"].decode())


def test_a_vehicle_dict_is_read_as_its_file_without_text():
    car = bundled_car()
    # NumPy values in the dict are numbers as in the file.
    car["mass"]["vehicle_kg"] = np.float64(car["mass"]["vehicle_kg"])
    car["wheels"]["count"] = np.int64(car["wheels"]["count"])
    by_dict = evld.simulate(vehicle=car, report=False)
    by_file = evld.simulate(vehicle="bundled:vehicles/thesis_city_car.toml", report=False)
    assert by_dict.summary["consumption_wh_per_km"] == by_file.summary["consumption_wh_per_km"]
    car["mass"]["vehicle_kg"] = object()
    with pytest.raises(evld.EvldError, match=r"vehicle: `mass.vehicle_kg` = <object object"):
        evld.simulate(vehicle=car, report=False)
    car["mass"]["vehicle_kg"] = "heavy"
    with pytest.raises(evld.EvldError, match="the vehicle dict"):
        evld.simulate(vehicle=car, report=False)
    with pytest.raises(evld.EvldError, match="vehicle: give a vehicle file's path or a dict"):
        evld.simulate(vehicle=3, report=False)


def test_a_mass_sweep_builds_the_vehicle_again_from_its_description(tmp_path):
    car = bundled_car()
    by_dict = evld.sweep(mass_kg=[900, 1100], vehicle=car, report=False)
    by_file = evld.sweep(mass_kg=[900, 1100], report=False)
    assert list(by_dict.columns["consumption_wh_per_km"]) == list(by_file.columns["consumption_wh_per_km"])
    # One point is the simulation of the file with that mass.
    car["mass"]["vehicle_kg"] = 1100.0
    run = evld.simulate(vehicle=car, report=False)
    assert by_file.columns["consumption_wh_per_km"][1] == run.summary["consumption_wh_per_km"]
    # A certification sheet's car gives its test weight; the sweep's mass takes its place.
    epa = evld.bundled_files()["bundled:vehicles/epa_test_car_example.toml"]
    (tmp_path / "epa.toml").write_bytes(epa)
    swept = evld.sweep(mass_kg=[1500, 1700], vehicle=tmp_path / "epa.toml", report=False)
    assert np.all(np.isfinite(swept.columns["consumption_wh_per_km"])), swept.columns["not_run"]


def test_the_input_limit_is_the_clis(tmp_path):
    assert evld.max_input_mb() == 1000
    big = tmp_path / "big.csv"
    big.write_text("speed_rpm,torque_nm,efficiency\n" + "1000,10,0.9\n" * 200_000)
    try:
        assert evld.max_input_mb(1) == 1
        with pytest.raises(evld.EvldError, match="big.csv"):
            evld.calibrate(big, report=False)
    finally:
        evld.max_input_mb(1000)
    with pytest.raises(evld.EvldError, match="max_input_mb=0"):
        evld.max_input_mb(0)


def test_a_motor_table_simulates_as_its_file():
    pd = pytest.importorskip("pandas")
    frame, envelope = pd.read_csv(PM25), pd.read_csv(PM25_ENVELOPE)
    for losses in ("map", None):
        by_table = evld.simulate(motor=frame, envelope=envelope, losses=losses, gear_ratio="auto", report=False)
        by_file = evld.simulate(motor=PM25, envelope=PM25_ENVELOPE, losses=losses, gear_ratio="auto", report=False)
        assert by_table.summary["consumption_wh_per_km"] == by_file.summary["consumption_wh_per_km"], losses
    # The table's name is what messages say.
    with pytest.raises(evld.EvldError, match="the motor table"):
        evld.simulate(motor={"speed_rpm": [1000.0], "torque_nm": [10.0], "efficiency": [2.0]}, report=False)


def test_the_efficiency_range_is_the_clis(tmp_path):
    fit = evld.calibrate(efficiency_range=(85, 95))
    written = fit.report(tmp_path / "r")
    assert any(p.endswith("efficiency_map.png") for p in written)
    assert "The colour scale is fixed at 85–95 %" in (tmp_path / "r" / "index.html").read_text()
    with pytest.raises(evld.EvldError, match='efficiency_range="95:85": `95:85` is no efficiency range'):
        evld.calibrate(efficiency_range="95:85", report=False)
