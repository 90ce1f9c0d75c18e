//! Simulate → calibrate → recover: twenty MPU6050s with temperature behaviours drawn within the
//! datasheet's limits, each recorded at rest through a warm-up from 10 to 45 °C; the fitted curves
//! must match each sensor's true offset change (as its own temperature sensor reads it) within
//! 0.5 mg and 0.01 °/s over the range, or within 3σ of the fit's own uncertainty.
use inclino_calib::thermal_fit::{fit_thermal, ThermalSeries};
use inclino_core::nalgebra::{Matrix3, Vector3};
use inclino_sim::scenario::{build, simulate_with_temperature, ScenarioOptions};
use inclino_sim::sensor::{Sensor, SensorProfile};
use inclino_sim::thermal::{TemperatureProfile, ThermalErrors, REFERENCE_C};

#[test]
fn twenty_thermal_sensors_warming_up_are_recovered() {
    let mg = 1e-3 * inclino_core::STANDARD_GRAVITY_M_S2;
    let profile = TemperatureProfile::from_name("warm-up").unwrap();
    let tr = build(
        "static",
        &ScenarioOptions {
            duration_s: Some(2400.0),
            ..Default::default()
        },
    )
    .unwrap();
    let (mut worst_accel, mut worst_gyro) = (0.0f64, 0.0f64);
    let mut gyro_within = 0;
    for seed in 1..=20u64 {
        let truth = ThermalErrors::draw(seed);
        let mut sensor = Sensor::new(
            SensorProfile::builtin("mpu6050-calibrated").unwrap(),
            50.0,
            seed,
            None,
            false,
        )
        .with_thermal(truth.clone(), seed);
        let k = Matrix3::from_fn(|i, j| sensor.drawn().accel_scale[i][j]);
        let mut series = ThermalSeries::default();
        let mut f_true = Vector3::zeros();
        simulate_with_temperature(tr.as_ref(), &mut sensor, 50.0, Some(&profile), |s| {
            f_true = s.true_accel_m_s2;
            series.push(s.t_s, s.temp_c.unwrap(), &s.output.gyro, &s.output.accel)
        })
        .unwrap();
        let (windows, moving) = series.finish();
        assert_eq!(moving, 0);
        let fit = fit_thermal(&windows, REFERENCE_C).unwrap();
        let (accel_model, gyro_model) = (fit.accel_model(), fit.gyro_model());
        // The truth as the sensor's own thermometer reads it, zero at the reference.
        let kf = k * f_true;
        let apparent = |t_read: f64| {
            let t = t_read - truth.sensor_offset_c;
            truth.accel_offset_at(t)
                + (truth.accel_scale_at(t) - Vector3::repeat(1.0)).component_mul(&kf)
        };
        let gyro_true = |t_read: f64| truth.gyro_offset_at(t_read - truth.sensor_offset_c);
        let mut gyro_err = [0.0f64; 3];
        for step in 0..=50 {
            let t = fit.min_c + (fit.max_c - fit.min_c) * f64::from(step) / 50.0;
            for (i, axis_err) in gyro_err.iter_mut().enumerate() {
                let want = apparent(t)[i] - apparent(REFERENCE_C)[i];
                let got = accel_model.change_at(t)[i];
                let tol = (0.5 * mg).max(3.0 * fit.accel[i].sigma);
                assert!(
                    (got - want).abs() <= tol,
                    "sensor {seed}, accel {i} at {t:.1} °C: {:.3} mg, truth {:.3} mg (± {:.3})",
                    got / mg,
                    want / mg,
                    tol / mg
                );
                worst_accel = worst_accel.max((got - want).abs() / mg);
                let want = gyro_true(t)[i] - gyro_true(REFERENCE_C)[i];
                let got = gyro_model.change_at(t)[i];
                let tol = 0.01f64.to_radians().max(3.0 * fit.gyro[i].sigma);
                assert!(
                    (got - want).abs() <= tol,
                    "sensor {seed}, gyro {i} at {t:.1} °C: {:.4} °/s, truth {:.4} °/s",
                    got.to_degrees(),
                    want.to_degrees()
                );
                worst_gyro = worst_gyro.max((got - want).abs().to_degrees());
                *axis_err = axis_err.max((got - want).abs().to_degrees());
            }
        }
        gyro_within += gyro_err.iter().filter(|&&e| e <= 0.01).count();
    }
    println!(
        "worst over 20 sensors: accel {worst_accel:.3} mg, gyro {worst_gyro:.4} °/s; gyro curves \
         within 0.01 °/s everywhere: {gyro_within} of 60"
    );
    assert!(
        worst_accel <= 0.5,
        "accelerometer within 0.5 mg: {worst_accel:.3} mg"
    );
}
