//! The vehicle filter on a long drive without a stop or a speed input: the pitch axis's gyro bias
//! is then seen only through the speed, and a filter that lets a pitch error hide in it drifts off
//! with the speed until it diverges (with `pitch_bias_walk_deg_s_rt_s` = 0.006 this drive ends at
//! 49° of inclination RMSE, the speed estimate through zero and the roll upside down).
use inclino_core::filters::vehicle_tilt::VehicleTilt;
use inclino_core::metrics::inclination_error_rad;
use inclino_core::{Filter, ImuSample};
use inclino_sim::scenario::{build, simulate, ScenarioOptions};
use inclino_sim::sensor::{Sensor, SensorProfile};

#[test]
fn ten_minutes_of_highway_without_a_speed_input_stay_within_two_degrees() {
    let rate_hz = 100.0;
    let o = ScenarioOptions {
        duration_s: Some(600.0),
        seed: 1,
        ..Default::default()
    };
    let tr = build("highway", &o).unwrap();
    let profile = SensorProfile::load("mpu6050-calibrated").unwrap();
    let mut sensor = Sensor::new(profile, rate_hz, 1, None, false);
    let mut f = VehicleTilt::default();
    let (mut sum_sq, mut n, mut worst) = (0.0, 0u32, 0.0f64);
    simulate(tr.as_ref(), &mut sensor, rate_hz, |s| -> Result<(), ()> {
        let dt = if s.index == 0 { 0.0 } else { 1.0 / rate_hz };
        f.update(&ImuSample::new(s.output.gyro, s.output.accel), dt);
        if s.t_s >= 10.0 {
            let e = inclination_error_rad(&s.truth, &f.attitude()).to_degrees();
            sum_sq += e * e;
            n += 1;
            worst = worst.max(e);
        }
        Ok(())
    })
    .unwrap();
    let rmse = (sum_sq / f64::from(n)).sqrt();
    assert!(
        rmse <= 2.0 && worst <= 8.0,
        "RMSE {rmse:.2}°, worst {worst:.2}°"
    );
}
