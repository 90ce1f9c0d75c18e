//! The vehicle filter's estimate of the sensor's own residual errors (the accelerometer's offset,
//! the gyro's g-sensitivity and its misalignment to Z) on simulated town drives: a sensor whose
//! calibration left 8 mg of offset, which at any one heading no filter can tell from a tilt, is
//! mended through the turns.
use inclino_core::filters::vehicle_tilt::{VehicleTilt, VehicleTiltParams};
use inclino_core::filters::Restorable;
use inclino_core::metrics::inclination_error_rad;
use inclino_core::{Filter, ImuSample, STANDARD_GRAVITY_M_S2 as G};
use inclino_sim::scenario::{build, simulate, ScenarioOptions};
use inclino_sim::sensor::{DrawnErrors, Sensor, SensorProfile};

/// Inclination RMSE from 10 s, °, the filter at the end, and the sensor's drawn errors.
fn town(seed: u64, params: VehicleTiltParams) -> (f64, VehicleTilt, DrawnErrors) {
    let rate_hz = 100.0;
    let o = ScenarioOptions {
        seed,
        ..Default::default()
    };
    let tr = build("town", &o).unwrap();
    let mut profile = SensorProfile::load("mpu6050-calibrated").unwrap();
    profile.accelerometer.bias_range_mg = [8.0; 3];
    let mut sensor = Sensor::new(profile, rate_hz, seed, None, false);
    let mut f = VehicleTilt::new(params);
    let (mut sum_sq, mut n) = (0.0, 0u32);
    simulate(tr.as_ref(), &mut sensor, rate_hz, |s| -> Result<(), ()> {
        let dt = if s.index == 0 { 0.0 } else { 1.0 / rate_hz };
        f.update(&ImuSample::new(s.output.gyro, s.output.accel), dt);
        if s.t_s >= 10.0 {
            sum_sq += inclination_error_rad(&s.truth, &f.attitude()).powi(2);
            n += 1;
        }
        Ok(())
    })
    .unwrap();
    let drawn = sensor.drawn();
    ((sum_sq / f64::from(n)).sqrt().to_degrees(), f, drawn)
}

#[test]
fn an_accelerometer_offset_is_found_through_the_turns_of_a_town_drive() {
    let blind = VehicleTiltParams {
        accel_offset_sigma_m_s2: 0.0,
        gyro_g_sensitivity_sigma_deg_s_per_g: 0.0,
        gyro_yaw_coupling_sigma_deg: 0.0,
        ..VehicleTiltParams::default()
    };
    for seed in 1..=3 {
        let (rmse, f, drawn) = town(seed, VehicleTiltParams::default());
        let (rmse_blind, _, _) = town(seed, blind);
        // What the accelerometer reads beside the tilt with Z up: its offset and the share of
        // gravity its misalignment puts on X and Y.
        let offset = [0, 1].map(|i| drawn.accel_bias_m_s2[i] + drawn.accel_scale[i][2] * G);
        let found = f.state().accel_offset_m_s2;
        // Measured (seeds 1-3): 0.161° against 0.177° (the offset 14 and 4 mm/s² found as 3 and
        // −14), 0.185° against 0.440° (−31, −61 found as −26, −39), 0.193° against 0.364°
        // (−52, −40 found as −45, −25).
        assert!(
            rmse <= rmse_blind + 0.01,
            "seed {seed}: {rmse:.3}° against {rmse_blind:.3}° without the sensor's errors"
        );
        if offset[0].hypot(offset[1]) > 0.03 {
            assert!(
                rmse < 0.6 * rmse_blind,
                "seed {seed}: {rmse:.3}° against {rmse_blind:.3}° without the sensor's errors"
            );
            for i in 0..2 {
                assert!(
                    (found[i] - offset[i]).abs() < 0.025,
                    "seed {seed}: offset {offset:?} m/s², found {found}"
                );
            }
        }
    }
}
