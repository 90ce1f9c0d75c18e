//! `inclino experiment`: the static drift test and the moving-vehicle test.
use super::*;

#[test]
fn experiments_print_json_with_units_in_the_keys() {
    let v = json_of(
        &inclino()
            .args(["experiment", "static", "--duration", "120", "--json"])
            .assert()
            .success(),
    );
    let f = &v["filters"][0];
    for k in [
        "pitch_drift_deg",
        "roll_drift_rate_deg_s",
        "pitch_drift_ci95_deg",
        "pitch_mean_error_deg",
    ] {
        assert!(f[k].as_f64().is_some(), "{k}");
    }
    let v = json_of(
        &inclino()
            .args(["experiment", "vehicle", "--duration", "90", "--json"])
            .assert()
            .success(),
    );
    let names: Vec<&str> = v["filters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["filter"].as_str().unwrap())
        .collect();
    assert!(
        names.contains(&"accel-only") && names.iter().any(|n| n.starts_with("seed")),
        "{names:?}"
    );
    assert!(v["filters"][0]["pitch_rmse_deg"].as_f64().unwrap() > 0.0);
    // Any filter setting can be added as a row.
    let v = json_of(
        &inclino()
            .args(["experiment", "vehicle", "--duration", "60", "--json"])
            .args(["--filter", "kalman", "--param", "rejection=0.3"])
            .assert()
            .success(),
    );
    assert!(
        v["filters"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["filter"] == "kalman rejection=0.3"),
        "{v}"
    );
}

#[test]
fn on_the_simulated_drive_the_vehicle_profile_meets_the_target_and_the_speed_input_improves_it() {
    let a = inclino()
        .args(["experiment", "vehicle", "--json"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let row = |name: &str| {
        v["filters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["filter"] == name)
            .cloned()
            .unwrap_or_else(|| panic!("no row `{name}`"))
    };
    let get = |r: &serde_json::Value, k: &str| r[k].as_f64().unwrap();
    let vehicle = row("default (vehicle profile)");
    let general = row("default (general profile)");
    // The target of the issue: pitch and roll RMSE ≤ 0.3°, max ≤ 1°, without any speed input;
    // the general profile cannot tell a turn from a tilt (several degrees).
    for k in ["pitch_rmse_deg", "roll_rmse_deg"] {
        assert!(get(&vehicle, k) <= 0.3, "{k} {}", get(&vehicle, k));
        assert!(get(&vehicle, k) < 0.2 * get(&general, k), "{k}");
    }
    for k in ["pitch_max_deg", "roll_max_deg"] {
        assert!(get(&vehicle, k) <= 1.0, "{k} {}", get(&vehicle, k));
    }
    // With the drive's speed as input, both profiles do better than without: a smaller RMSE
    // and a smaller worst error.
    let worst = |r: &serde_json::Value| get(r, "pitch_max_deg").max(get(r, "roll_max_deg"));
    for (profile, without) in [("vehicle", &vehicle), ("general", &general)] {
        let with = row(&format!("default ({profile} profile) + speed input"));
        let k = "inclination_rmse_deg";
        assert!(get(&with, k) < get(without, k), "{profile} {k}");
        assert!(worst(&with) < worst(without), "{profile} worst error");
        for k in ["pitch_rmse_deg", "roll_rmse_deg"] {
            assert!(get(&with, k) <= 0.3, "{profile} {k} with speed");
        }
    }
}

/// `experiment static --temperature cold-start`: the tilt drifts with the warming sensor, and
/// the row compensated by a warm-up's thermal calibration holds it within 0.03°.
#[test]
fn the_static_test_with_a_cold_start_shows_what_the_thermal_calibration_buys() {
    let a = inclino()
        .args([
            "experiment",
            "static",
            "--duration",
            "1800",
            "--temperature",
            "cold-start",
        ])
        .args([
            "--sensor",
            "mpu6050-calibrated",
            "--seed",
            "3",
            "--rate",
            "50",
            "--json",
        ])
        .assert()
        .success();
    let j = json_of(&a);
    let rows = j["filters"].as_array().expect("filters");
    let drift = |r: &serde_json::Value| {
        r["pitch_drift_deg"]
            .as_f64()
            .unwrap()
            .abs()
            .max(r["roll_drift_deg"].as_f64().unwrap().abs())
    };
    let plain = rows
        .iter()
        .find(|r| r["filter"].as_str().unwrap().starts_with("project default"))
        .unwrap();
    let comp = rows
        .iter()
        .find(|r| {
            r["filter"]
                .as_str()
                .unwrap()
                .contains("thermal calibration")
        })
        .unwrap();
    assert!(drift(plain) > 0.1, "uncompensated {}", drift(plain));
    assert!(
        drift(comp) < 0.03,
        "compensated {} (uncompensated {})",
        drift(comp),
        drift(plain)
    );
}

/// `experiment vehicle --temperature`: the drive with a warming cab has the row of the vehicle
/// profile on thermally compensated samples, scored like every other.
#[test]
fn the_vehicle_test_with_a_warming_cab_has_a_compensated_row() {
    let a = inclino()
        .args([
            "experiment",
            "vehicle",
            "--duration",
            "60",
            "--temperature",
            "cold-start",
        ])
        .args(["--rate", "50", "--json"])
        .assert()
        .success();
    let j = json_of(&a);
    let rows = j["filters"].as_array().expect("filters");
    let comp = rows
        .iter()
        .find(|r| {
            r["filter"]
                .as_str()
                .unwrap()
                .contains("thermal calibration")
        })
        .expect("a compensated row");
    let rmse = comp["pitch_rmse_deg"].as_f64().unwrap();
    assert!(rmse.is_finite() && rmse < 2.0, "{comp}");
}
