//! Offline (acausal) smoothing for logs: a forward and a backward pass of the same filter,
//! combined per sample.
//!
//! The backward pass runs the samples in reverse order with the gyro negated (time reversal:
//! `dq/d(−t) = ½ q ⊗ (−ω)`; the step from sample `i + 1` back to `i` uses the rate of sample
//! `i + 1`, the one the forward pass used over that interval), starting from the forward pass's final gyro bias (negated, for the
//! same reason). Where the forward filter lags a tilt change, the backward one leads it by as
//! much; where one is still initialising, the other has converged. The tilts are blended by
//! inverse variance of the filters' own 1σ confidence (equal weights for filters without one);
//! the heading of the result is the forward pass's.
use nalgebra::{UnitQuaternion, Vector3};

use crate::filters::{update_with_inputs, Filter};
use crate::metrics::up_in_body_from_quaternion;
use crate::sample::ImuSample;

/// The rotation `r` with `R(r) u = v` for unit vectors (shortest arc).
fn rotation_between(u: &Vector3<f64>, v: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(u, v).unwrap_or_else(UnitQuaternion::identity)
}

fn weight(sigma_roll: f64, sigma_pitch: f64) -> f64 {
    let v = 0.5 * (sigma_roll * sigma_roll + sigma_pitch * sigma_pitch);
    if v.is_finite() && v > 0.0 {
        1.0 / v
    } else {
        1.0
    }
}

/// What a segment's samples come with besides the IMU, one value per sample in each slice (NaN,
/// or a slice shorter than the samples: none), given to both passes.
#[derive(Debug, Clone, Copy, Default)]
pub struct SideInputs<'a> {
    /// Speed along body X, m/s (see [`SpeedAided::set_speed`](crate::filters::SpeedAided::set_speed);
    /// a filter negates it when played backwards).
    pub speed_m_s: &'a [f64],
    /// The die temperature, °C (see
    /// [`BiasEstimating::set_temperature_c`](crate::filters::BiasEstimating::set_temperature_c)).
    pub temp_c: &'a [f64],
}

/// Smooth one continuous segment. `dt_s[i]` is the time from sample `i − 1` to sample `i`
/// (`dt_s[0]` is ignored); `inputs` the speed and temperature of each sample. `forward` and
/// `backward` must be fresh filters of the same kind and settings; `out` receives one attitude
/// per sample (body → level).
pub fn forward_backward(
    samples: &[ImuSample],
    dt_s: &[f64],
    inputs: SideInputs<'_>,
    forward: &mut dyn Filter,
    backward: &mut dyn Filter,
    out: &mut [UnitQuaternion<f64>],
    forward_weight: &mut [f64],
) {
    let n = samples
        .len()
        .min(dt_s.len())
        .min(out.len())
        .min(forward_weight.len());
    let finite = |x: &[f64], i: usize| x.get(i).copied().filter(|v| v.is_finite());
    let speed = |i: usize| finite(inputs.speed_m_s, i);
    let temp_c = |i: usize| finite(inputs.temp_c, i);
    for i in 0..n {
        let dt = if i == 0 { 0.0 } else { dt_s[i] };
        update_with_inputs(forward, &samples[i], dt, speed(i), temp_c(i));
        out[i] = forward.attitude();
        let st = forward.status();
        forward_weight[i] = if st.initialising {
            0.0
        } else {
            weight(st.roll_sigma_rad, st.pitch_sigma_rad)
        };
    }
    if let Some(b) = backward.time_reversible_mut() {
        b.set_time_reversed(true);
    }
    if let (Some(f), Some(b)) = (forward.bias_estimating(), backward.bias_estimating_mut()) {
        b.set_gyro_bias(-f.gyro_bias(), 0.05f64.to_radians());
    }
    for i in (0..n).rev() {
        // Going from sample i + 1 back to sample i covers the interval the forward pass covered
        // with sample i + 1's rate: use that rate (negated) with sample i's specific force.
        let (gyro, dt) = if i + 1 < n {
            (samples[i + 1].gyro_rad_s, dt_s[i + 1])
        } else {
            (samples[i].gyro_rad_s, 0.0)
        };
        let s = ImuSample::new(-gyro, samples[i].accel_m_s2);
        update_with_inputs(backward, &s, dt, speed(i), temp_c(i));
        let st = backward.status();
        let wb = if st.initialising {
            0.0
        } else {
            weight(st.roll_sigma_rad, st.pitch_sigma_rad)
        };
        let wf = forward_weight[i];
        let (wf, wb) = if wf + wb > 0.0 { (wf, wb) } else { (1.0, 1.0) };
        let qf = out[i];
        let uf = up_in_body_from_quaternion(&qf);
        let ub = up_in_body_from_quaternion(&backward.attitude());
        let blended = uf * wf + ub * wb;
        let norm = blended.norm();
        if norm > 1e-9 {
            let u = blended / norm;
            // q' = q ⊗ r with R(r) u = up_f: then up_in_body(q') = u.
            out[i] = qf * rotation_between(&u, &uf);
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::angles::EulerZyx;
    use crate::filters::default_tilt::DefaultTilt;
    use crate::metrics::inclination_error_rad;
    use crate::rotation::{dcm_from_rotation_vector, quaternion_from_dcm, up_in_body};
    use crate::sq;
    use std::{vec, vec::Vec};

    #[test]
    fn smoothing_beats_the_causal_filter_on_a_miscalibrated_gyro() {
        // Hand-held rotations with a 2 % gyro scale error and a bias: the causal filter carries
        // the gyro's error of the last few seconds, the smoother averages past and future.
        let dt = 0.01;
        let n = 12_000;
        let bias = Vector3::new(0.003, -0.002, 0.001);
        let mut c = EulerZyx::new(0.0, 0.0, 0.0).to_dcm();
        let mut samples = Vec::new();
        let mut truth = Vec::new();
        for i in 0..n {
            let t = i as f64 * dt;
            let w = if t > 20.0 && t < 105.0 {
                Vector3::new(
                    1.5 * (1.2 * t).cos(),
                    1.0 * (0.9 * t).sin(),
                    0.8 * (0.5 * t).cos(),
                )
            } else {
                Vector3::zeros()
            };
            c *= dcm_from_rotation_vector(&(w * dt));
            samples.push(ImuSample::new(w * 1.02 + bias, up_in_body(&c) * 9.81));
            truth.push(quaternion_from_dcm(&c));
        }
        let dts = vec![dt; n];
        let mut out = vec![UnitQuaternion::identity(); n];
        let mut w = vec![0.0; n];
        forward_backward(
            &samples,
            &dts,
            SideInputs::default(),
            &mut DefaultTilt::default(),
            &mut DefaultTilt::default(),
            &mut out,
            &mut w,
        );
        let mut causal = DefaultTilt::default();
        let (mut e_causal, mut e_smooth) = (0.0, 0.0);
        for i in 0..n {
            causal.update(&samples[i], if i == 0 { 0.0 } else { dt });
            if i as f64 * dt > 30.0 {
                e_causal += sq(inclination_error_rad(&truth[i], &causal.attitude()));
                e_smooth += sq(inclination_error_rad(&truth[i], &out[i]));
            }
        }
        assert!(
            e_smooth < 0.5 * e_causal,
            "smoothed {e_smooth:e} vs causal {e_causal:e}"
        );
    }
}
