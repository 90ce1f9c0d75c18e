//! The workload both benches run: the same samples for every filter and for the peer.
use inclino_core::filters::default_tilt::DefaultTilt;
use inclino_core::filters::kalman::Kalman;
use inclino_core::filters::madgwick::Madgwick;
use inclino_core::filters::mahony::Mahony;
use inclino_core::filters::vehicle_tilt::VehicleTilt;
use inclino_core::nalgebra::Vector3;
use inclino_core::{Complementary, ComplementaryParams, Filter, Gain, ImuSample};

/// Sample time of the workload, s (BROAD's rate).
pub const DT_S: f64 = 0.0035;

/// `n` samples of a body rocking in roll and pitch with a 0.3 m/s² vibration.
pub fn samples(n: usize) -> Vec<ImuSample> {
    (0..n)
        .map(|i| {
            let t = i as f64 * DT_S;
            let roll = 0.35 * (0.8 * t).sin();
            let pitch = 0.25 * (0.6 * t + 1.0).sin();
            ImuSample::new(
                Vector3::new(0.28 * (0.8 * t).cos(), 0.15 * (0.6 * t + 1.0).cos(), 0.01),
                Vector3::new(
                    -9.81 * pitch.sin() + 0.3 * (75.0 * t).sin(),
                    9.81 * roll.sin() * pitch.cos(),
                    9.81 * roll.cos() * pitch.cos(),
                ),
            )
        })
        .collect()
}

/// The peer: the `ahrs` crate's Madgwick `update_imu` over the samples (its own vector type),
/// its state kept from pass to pass.
pub struct Peer {
    gyro: Vec<Vector3<f64>>,
    accel: Vec<Vector3<f64>>,
    filter: ahrs::Madgwick<f64>,
}

impl Peer {
    /// The peer's copy of the samples.
    pub fn new(data: &[ImuSample]) -> Self {
        Self {
            gyro: data.iter().map(|s| s.gyro_rad_s).collect(),
            accel: data.iter().map(|s| s.accel_m_s2).collect(),
            filter: ahrs::Madgwick::new(DT_S, 0.033),
        }
    }

    /// One pass over the samples.
    pub fn run(&mut self) -> f64 {
        use ahrs::Ahrs;
        for (g, a) in self.gyro.iter().zip(&self.accel) {
            let _ = self.filter.update_imu(g, a);
        }
        self.filter.quat.w
    }
}

/// A pass over the samples by one filter, which keeps its state from pass to pass (so a short
/// workload is not dominated by the initial alignment).
pub type Pass = Box<dyn FnMut(&[ImuSample]) -> f64>;

/// One filter through its concrete type (static dispatch, as the peer's call; the boxed call is
/// once per pass, not per sample).
fn pass<F: Filter + 'static>(mut f: F) -> Pass {
    Box::new(move |data: &[ImuSample]| {
        for s in data {
            f.update(s, DT_S);
        }
        f.attitude().w
    })
}

/// Every filter of the project at its defaults (complementary at τ = 3 s), by name.
pub fn filters() -> Vec<(&'static str, Pass)> {
    vec![
        (
            "complementary",
            pass(Complementary::new(ComplementaryParams {
                gain: Gain::TimeConstant { tau_s: 3.0 },
                ..Default::default()
            })),
        ),
        ("default", pass(DefaultTilt::default())),
        ("madgwick", pass(Madgwick::new(Default::default()))),
        ("mahony", pass(Mahony::new(Default::default()))),
        ("vehicle", pass(VehicleTilt::default())),
        ("kalman", pass(Kalman::new(Default::default()))),
    ]
}

/// Keep this thread on the CPU it runs on (Linux; elsewhere a no-op). Unpinned, some runs on a
/// shared 2-CPU host moved every filter's ratio up by 25–40 % for seconds at a time (the peer's
/// time by 5 %); pinned runs agree to 0.02.
pub fn pin_to_current_cpu() {
    #[cfg(target_os = "linux")]
    // SAFETY: plain libc calls on a zeroed, stack-owned `cpu_set_t`; a failure only leaves the
    // thread unpinned, which the message says.
    unsafe {
        let cpu = libc::sched_getcpu();
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if cpu >= 0 {
            libc::CPU_SET(cpu as usize, &mut set);
        }
        if cpu < 0 || libc::sched_setaffinity(0, std::mem::size_of_val(&set), &set) != 0 {
            eprintln!("could not pin the bench to one CPU; ratios may move between runs");
        }
    }
}
