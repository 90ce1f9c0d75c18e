"""The Python package against the `inclino` command on the vendored recordings: the same
numbers, every filter through both APIs, and bad input raising, never crashing."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import inclino

ROOT = pathlib.Path(__file__).resolve().parents[3]
TRIALS = sorted((ROOT / "data" / "broad").glob("*.csv.gz"))
DRIVE = ROOT / "data" / "vehicle" / "comma2k19_rav4_highway_60s.csv.gz"
CLI = os.environ.get("INCLINO_BIN", str(ROOT / "target" / "debug" / "inclino"))


def cli(*args):
    return subprocess.run([CLI, *map(str, args)], check=True, capture_output=True, text=True).stdout


def cli_replay(path, *args):
    out = cli("replay", path, "-o", "-", *args)
    rows = [l.split(",") for l in out.strip().splitlines()]
    return rows[0], np.array([[float(x) for x in r] for r in rows[1:]])


@pytest.mark.parametrize("trial", TRIALS, ids=lambda p: p.name)
def test_evaluate_gives_the_cli_figures(trial):
    for args, kwargs in [((), {}), (("--offline",), {"offline": True}), (("--filter", "madgwick"), {"filter": "madgwick"})]:
        want = json.loads(cli("evaluate", trial, "--json", *args))["files"][0]
        got = inclino.evaluate(trial, **kwargs)
        for key in ["inclination_rmse_deg", "inclination_p95_deg", "inclination_max_deg", "roll_rmse_deg", "pitch_rmse_deg"]:
            assert got[key] == pytest.approx(want[key], abs=1e-9), (args, key)
        assert got["scored_samples"] == want["scored_samples"]


def test_a_filter_switched_on_later_in_the_real_drive_scores_as_the_cli():
    for start_s in [0.0, 25.0]:
        want = json.loads(cli("evaluate", DRIVE, "--motion-profile", "vehicle", "--json", "--start-s", start_s))["files"][0]
        got = inclino.evaluate(DRIVE, motion_profile="vehicle", start_s=start_s)
        for key in ["inclination_rmse_deg", "inclination_max_deg", "scored_samples"]:
            assert got[key] == pytest.approx(want[key], abs=1e-9), (start_s, key)
    with pytest.raises(ValueError, match="before --start-s 60"):
        inclino.evaluate(DRIVE, motion_profile="vehicle", start_s=60.0)
    with pytest.raises(ValueError, match="at least 0 s"):
        inclino.evaluate(DRIVE, start_s=-1.0)


@pytest.mark.parametrize("name", inclino.filters())
def test_every_filter_matches_the_cli_replay_and_both_apis_agree(name):
    log = inclino.read_log(TRIALS[0])
    n = 4000
    gyr, acc, t = log["gyr"][:n], log["acc"][:n], log["t"][:n]
    batch = inclino.Filter(name).update_batch(gyr, acc, t=t)
    header, want = cli_replay(TRIALS[0], "--filter", name)
    # The CLI prints 10 decimals of the quaternion and 8 of the angles.
    np.testing.assert_allclose(batch["quat"], want[:n, 1:5], rtol=0, atol=6e-11)
    np.testing.assert_allclose(batch["roll_deg"], want[:n, 5], rtol=0, atol=6e-9)
    np.testing.assert_allclose(batch["pitch_deg"], want[:n, 6], rtol=0, atol=6e-9)
    f = inclino.Filter(name)
    one = []
    for i in range(n):
        f.update(gyr[i], acc[i], t=t[i])
        one.append(f.quat())
    assert np.array_equal(np.array(one), batch["quat"]), "per sample and batch: the same bits"
    # Two batches carry the state over: the same as one.
    f = inclino.Filter(name)
    first = f.update_batch(gyr[: n // 2], acc[: n // 2], t=t[: n // 2])
    second = f.update_batch(gyr[n // 2 :], acc[n // 2 :], t=t[n // 2 :])
    assert np.array_equal(np.vstack([first["quat"], second["quat"]]), batch["quat"])


def test_the_offline_smoother_and_the_vehicle_profile_with_its_speed_match_the_cli():
    log = inclino.read_log(TRIALS[0])
    out = inclino.offline(log["gyr"], log["acc"], t=log["t"])
    _, want = cli_replay(TRIALS[0], "--offline")
    np.testing.assert_allclose(out["quat"], want[:, 1:5], rtol=0, atol=6e-11)
    drive = inclino.read_log(DRIVE)
    f = inclino.Filter("default", motion_profile="vehicle")
    out = f.update_batch(drive["gyr"], drive["acc"], t=drive["t"], speed=drive["speed"])
    _, want = cli_replay(DRIVE, "--motion-profile", "vehicle")
    np.testing.assert_allclose(out["quat"], want[:, 1:5], rtol=0, atol=6e-11)
    assert f.name == "vehicle" and f.status()["speed_m_s"] > 5


def test_parameters_are_keyword_arguments_with_the_cli_names_and_checks():
    f = inclino.Filter("complementary", tau_s=3.0, integrator="trapezoid")
    assert f.params["tau_s"] == 3.0 and f.params["k"] == 0.05
    assert inclino.Filter("default").params["tau_acc_s"] == 2.5
    assert "tau_acc_s" in inclino.describe_filters()
    with pytest.raises(ValueError, match="valid filters"):
        inclino.Filter("kalmann")
    with pytest.raises(ValueError, match="has no parameter `beat`; its parameters: beta"):
        inclino.Filter("madgwick", beat=0.1)
    with pytest.raises(ValueError, match="`kp` must be a finite number"):
        inclino.Filter("mahony", kp=float("inf"))
    with pytest.raises(ValueError, match="must be ≥ 0"):
        inclino.Filter("complementary", k=-0.1)
    with pytest.raises(ValueError, match="valid profiles"):
        inclino.Filter("default", motion_profile="car")
    with pytest.raises(TypeError, match="a number is needed"):
        inclino.Filter("madgwick", beta="fast")


def test_bad_input_raises_a_clear_exception_and_nan_rows_are_skipped():
    f = inclino.Filter("default", rate_hz=100.0)
    z = np.zeros((10, 3))
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        f.update_batch(np.zeros((10, 2)), z)
    with pytest.raises(ValueError, match="same number of rows"):
        f.update_batch(z, np.zeros((9, 3)))
    with pytest.raises(TypeError, match="float64"):
        f.update_batch(z.astype(np.float32), z)
    with pytest.raises(TypeError, match="float64"):
        f.update_batch([[0, 0, 0]], z[:1])
    with pytest.raises(ValueError, match="t must have 10 entries"):
        f.update_batch(z, z, t=np.zeros(3))
    with pytest.raises(ValueError, match="dt must be > 0"):
        g = inclino.Filter("default")
        g.update(np.zeros(3), np.array([0, 0, 9.81]), dt=0.01)
        g.update(np.zeros(3), np.array([0, 0, 9.81]), dt=-1.0)
    with pytest.raises(ValueError, match="rate_hz"):
        inclino.Filter("default").update_batch(z, z)
    # A speed for a filter that cannot use one is refused, not ignored.
    no_speed = "`madgwick` has no speed input \\(drop speed, or use one of: default, vehicle\\)"
    with pytest.raises(ValueError, match=no_speed):
        inclino.Filter("madgwick", rate_hz=100.0).update_batch(z, z, speed=np.zeros(10))
    with pytest.raises(ValueError, match=no_speed):
        inclino.Filter("madgwick", rate_hz=100.0).update(np.zeros(3), np.zeros(3), speed=1.0)
    with pytest.raises(ValueError, match=no_speed):
        inclino.offline(z, z, rate_hz=100.0, speed=np.zeros(10), filter="madgwick")
    acc = np.tile([0.0, 0.0, 9.81], (500, 1))
    gyr = np.zeros((500, 3))
    gyr[100:110] = np.nan
    acc[200] = 1e300
    out = f.update_batch(gyr[:, ::1], acc[::1])
    assert np.isfinite(out["quat"]).all()
    assert "NaN/infinite" in f.report() and "beyond any MEMS IMU" in f.report()
    # A strided or Fortran-ordered view is read as it is: the same arrays as a contiguous copy.
    log = inclino.read_log(TRIALS[0])
    g, a, t = log["gyr"][:4000], log["acc"][:4000], log["t"][:4000]
    want = inclino.Filter("default").update_batch(g[::2].copy(), a[::2].copy(), t=t[::2].copy())
    strided = inclino.Filter("default").update_batch(g[::2], a[::2], t=t[::2])
    fortran = inclino.Filter("default").update_batch(
        np.asfortranarray(g[::2]), np.asfortranarray(a[::2]), t=t[::2].copy()
    )
    assert not g[::2].flags.c_contiguous and not np.asfortranarray(g[::2]).flags.c_contiguous
    for out in (strided, fortran):
        for k in want:
            np.testing.assert_array_equal(out[k], want[k])


def test_the_metric_is_the_clis():
    log = inclino.read_log(TRIALS[0])
    est = inclino.Filter("default").update_batch(log["gyr"], log["acc"], t=log["t"])
    e = inclino.inclination_error_deg(log["quat"], est["quat"])
    assert e.shape == (len(log["t"]),) and np.nanmax(e) < 10
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        inclino.inclination_error_deg(log["quat"][:, :3], est["quat"][:, :3])


def test_simulate_gives_the_clis_log(tmp_path):
    log = tmp_path / "drive.csv"
    cli("simulate", "vehicle", "--duration", "60", "--seed", "3", "--sensor", "mpu6050-calibrated", "-o", log)
    want = inclino.read_log(log)
    got = inclino.simulate("vehicle", duration_s=60, seed=3, sensor="mpu6050-calibrated")
    for key in ["t", "gyr", "acc", "speed"]:
        assert np.array_equal(got[key], want[key]), key
    np.testing.assert_allclose(got["quat"], want["quat"], rtol=0, atol=1e-15)
    assert "temp_c" not in want
    warm = tmp_path / "warm.csv"
    cli("simulate", "static", "--duration", "30", "--temperature", "cold-start", "-o", warm)
    temp = inclino.read_log(warm)["temp_c"]
    assert temp.shape == want["t"].shape[:0] + (3001,) and 8.5 < temp[0] < 11.5
    with pytest.raises(ValueError, match="valid scenarios"):
        inclino.simulate("moon")
    with pytest.raises(ValueError, match="at most"):
        inclino.simulate("static", duration_s=1e6, rate_hz=1000)


def test_a_calibration_profile_applies_the_seeds_model():
    tomllib = pytest.importorskip("tomllib")

    path = ROOT / "profiles" / "seed-kpi-2020.toml"
    cal = inclino.Calibration.from_toml(path)
    prof = tomllib.loads(path.read_text())
    raw_g = np.array([[10.0, -5.0, 3.0], [0.0, 0.0, 0.0]])
    raw_a = np.array([[0.1, 9.8, -0.3], [9.81, 0.0, 0.0]])
    g, a = cal.apply(raw_g, raw_a)
    k = np.array(prof["accelerometer"]["scale"])
    want_a = np.linalg.solve(k, (raw_a - prof["accelerometer"]["offset"]).T).T
    np.testing.assert_allclose(a, want_a, rtol=1e-12, atol=1e-12)
    assert g.shape == (2, 3) and np.isfinite(g).all()
    same_g, same_a = inclino.Calibration.identity().apply(raw_g, raw_a)
    assert np.array_equal(same_g, raw_g) and np.array_equal(same_a, raw_a)
    with pytest.raises(ValueError, match="no-such.toml"):
        inclino.Calibration.from_toml("no-such.toml")


def test_the_calibration_estimators_give_the_clis_profile(tmp_path):
    tomllib = pytest.importorskip("tomllib")

    # Static poses of a simulated, miscalibrated MPU6050, unknown and known (the sidecar's poses).
    pos = tmp_path / "pos.csv"
    cli("simulate", "positions", "--seed", "3", "-o", pos)
    log = inclino.read_log(pos)
    assert log["units"] == "si"
    want = json.loads(cli("calibrate", "accel", pos, "--poses", pos.with_suffix(".json"), "--json"))
    side = json.loads(pos.with_suffix(".json").read_text())
    poses = np.array([p["up_body"] for p in side["trajectory"]["poses"]])
    got = inclino.calibrate_accel([log], poses=poses)
    fit = want["report"]["accelerometer"]["fit"]
    np.testing.assert_array_equal(got["scale"], np.array(fit["scale"]))
    np.testing.assert_array_equal(got["offset"], np.array(fit["offset"]))
    assert got["residual_rms_m_s2"] == fit["residual_rms_m_s2"] and got["poses"] == fit["poses"] == 6
    assert got["static_intervals"] == [6]
    assert tomllib.loads(got["calibration"].to_toml()) == want["profile"]
    # Six poses are too few when they are not known: the command's refusal.
    with pytest.raises(ValueError, match="at least 9 well-spread poses"):
        inclino.calibrate_accel([log])
    # Turntable runs about x, y and z, then the gyro on top of that accelerometer.
    runs = []
    for axis in "xyz":
        path = tmp_path / f"tt_{axis}.csv"
        cli("simulate", "turntable", "--seed", "3", "--axis", axis, "-o", path)
        runs.append((path, axis))
    want = json.loads(cli("calibrate", "gyro", *[a for p, x in runs for a in ("--turntable", f"{p}:{x}:90")], "--json"))
    accel = got["calibration"]
    got = inclino.calibrate_gyro(turntable=[(inclino.read_log(p), x, 90.0) for p, x in runs], accel=accel)
    fit = want["report"]["gyroscope"]
    np.testing.assert_array_equal(got["scale"], np.array(fit["scale"]))
    np.testing.assert_array_equal(got["offset"], np.array(fit["offset"]))
    profile = tomllib.loads(got["calibration"].to_toml())
    assert profile["gyroscope"] == want["profile"]["gyroscope"]
    assert profile["accelerometer"] == tomllib.loads(accel.to_toml())["accelerometer"]
    # What cannot be fitted is refused with what to record.
    still = {"t": np.arange(500) / 100.0, "gyr": np.zeros((500, 3)), "acc": np.tile([0.0, 0.0, 9.81], (500, 1))}
    with pytest.raises(ValueError, match="no static interval found"):
        inclino.calibrate_accel([still])
    with pytest.raises(ValueError, match="`acc` is missing"):
        inclino.calibrate_accel([{"t": still["t"], "gyr": still["gyr"]}])
    with pytest.raises(ValueError, match="give turntable runs"):
        inclino.calibrate_gyro()
    with pytest.raises(ValueError, match="axis `w`"):
        inclino.calibrate_gyro(turntable=[(still, "w", 90.0)])
    with pytest.raises(TypeError, match="recording, axis, rate_deg_s"):
        inclino.calibrate_gyro(turntable=[still])


def test_the_die_temperature_reaches_the_filter_as_in_the_cli(tmp_path):
    warm = tmp_path / "warm.csv"
    cli("simulate", "static", "--duration", "120", "--temperature", "cold-start", "-o", warm)
    log = inclino.read_log(warm)
    header, want = cli_replay(warm, "--filter", "kalman", "--with-status")
    told = inclino.Filter("kalman").update_batch(log["gyr"], log["acc"], t=log["t"], temp_c=log["temp_c"])
    np.testing.assert_allclose(told["quat"], want[:, 1:5], rtol=0, atol=6e-11)
    sigma = want[:, header.index("roll_sigma_deg")]
    np.testing.assert_allclose(told["sigma_roll_deg"], sigma, rtol=0, atol=6e-9)
    # Not told, the warming adds nothing to the bias's uncertainty.
    untold = inclino.Filter("kalman").update_batch(log["gyr"], log["acc"], t=log["t"])
    assert untold["sigma_roll_deg"][-1] < told["sigma_roll_deg"][-1]
    f = inclino.Filter("kalman")
    for i in range(len(log["t"])):
        f.update(log["gyr"][i], log["acc"][i], t=log["t"][i], temp_c=log["temp_c"][i])
    assert np.array_equal(f.quat(), told["quat"][-1])
    # The smoother's two passes are told it too, as `replay --offline` tells them.
    _, want = cli_replay(warm, "--filter", "kalman", "--offline")
    smooth = inclino.offline(log["gyr"], log["acc"], t=log["t"], filter="kalman", temp_c=log["temp_c"])
    np.testing.assert_allclose(smooth["quat"], want[:, 1:5], rtol=0, atol=6e-11)
    untold = inclino.offline(log["gyr"], log["acc"], t=log["t"], filter="kalman")
    assert not np.array_equal(untold["quat"], smooth["quat"])


def test_the_gyro_bias_estimate_is_read_and_set_as_in_vqf():
    # At rest on the simulated sensor for 60 s: the vehicle filter learns its bias; a second
    # filter started from it knows it at once, with the 1σ it was given.
    s = inclino.simulate("static", duration_s=60, rate_hz=100, seed=3)
    f = inclino.Filter("vehicle", rate_hz=100)
    f.update_batch(s["gyr"], s["acc"])
    bias, sigma = f.bias_estimate()
    assert bias.shape == (3,) and sigma.shape == (3,)
    assert np.all(np.degrees(sigma) < 0.05) and np.all(np.abs(np.degrees(bias)) < 0.5)
    g = inclino.Filter("vehicle", rate_hz=100)
    g.set_bias_estimate(bias, 1e-4)
    b2, s2 = g.bias_estimate()
    assert np.array_equal(b2, bias) and np.allclose(s2, 1e-4)
    assert inclino.Filter("madgwick").bias_estimate() is None
    with pytest.raises(ValueError, match="does not estimate a gyro bias.*vehicle"):
        inclino.Filter("madgwick").set_bias_estimate([0, 0, 0], 0.001)
    with pytest.raises(ValueError, match="3 elements"):
        g.set_bias_estimate([0.0, 0.0], 0.001)
    with pytest.raises(ValueError, match="finite"):
        g.set_bias_estimate([0.0, float("nan"), 0.0], 0.001)


def test_the_report_names_an_accelerometer_in_g():
    # Gravity read as about 1: the report says what the command line says, and m/s² draws nothing.
    gyr = np.zeros((200, 3))
    for scale, named in [(1.0, True), (9.81, False)]:
        f = inclino.Filter("complementary", rate_hz=100.0)
        f.update_batch(gyr, np.tile([0.0, 0.0, scale], (200, 1)))
        assert ("a log in g reads about 1" in f.report()) == named, f.report()
