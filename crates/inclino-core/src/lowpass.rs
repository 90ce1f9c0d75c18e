//! Low-pass filters with their coefficients derived from a time constant and the sample time.

/// Second-order Butterworth low-pass, one channel per element of `N`, bilinear transform with
/// pre-warping. Cut-off `f_c = √2 / (2π τ)` (VQF's choice: its step response settles like a
/// first-order filter of time constant τ).
#[derive(Debug, Clone, Copy)]
pub struct Butterworth2<const N: usize> {
    b: [f64; 3],
    a: [f64; 2],
    state: [[f64; 2]; N],
    tau_s: f64,
    dt_s: f64,
    initialised: bool,
}

impl<const N: usize> Butterworth2<N> {
    /// A filter of time constant `tau_s` (≤ 0: pass-through), not yet initialised.
    pub fn new(tau_s: f64) -> Self {
        Self {
            b: [1.0, 0.0, 0.0],
            a: [0.0, 0.0],
            state: [[0.0; 2]; N],
            tau_s,
            dt_s: f64::NAN,
            initialised: false,
        }
    }

    fn coefficients(&mut self, dt_s: f64) {
        if same_step(dt_s, self.dt_s) {
            return;
        }
        self.dt_s = dt_s;
        if self.tau_s <= 0.0 || dt_s <= 0.0 {
            self.b = [1.0, 0.0, 0.0];
            self.a = [0.0, 0.0];
            return;
        }
        let fc = core::f64::consts::SQRT_2 / (2.0 * core::f64::consts::PI * self.tau_s);
        // Keep the corner below Nyquist for very short τ.
        let w = libm::tan(core::f64::consts::PI * (fc * dt_s).min(0.45));
        let c = 1.0 / w;
        let s2 = core::f64::consts::SQRT_2;
        let d = 1.0 + s2 * c + c * c;
        self.b = [1.0 / d, 2.0 / d, 1.0 / d];
        self.a = [2.0 * (1.0 - c * c) / d, (1.0 - s2 * c + c * c) / d];
    }

    /// Start at a steady state equal to `x` (no transient).
    pub fn reset_to(&mut self, x: [f64; N], dt_s: f64) {
        self.coefficients(dt_s);
        for (s, &xi) in self.state.iter_mut().zip(x.iter()) {
            // Transposed direct form II steady state for input = output = xi.
            s[0] = xi * (1.0 - self.b[0]);
            s[1] = xi * (self.b[2] - self.a[1]);
        }
        self.initialised = true;
    }

    /// Whether the filter has been started.
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }

    /// Filter one sample (the first sample initialises the filter at steady state).
    #[inline]
    pub fn step(&mut self, x: [f64; N], dt_s: f64) -> [f64; N] {
        if !self.initialised {
            self.reset_to(x, dt_s);
            return x;
        }
        // A step of several sample times (samples lost, `lost_samples::LOST_STEPS`): the
        // coefficients of the long step against a state built with the short one would ring,
        // so the step is taken as that many short ones, the input held.
        if dt_s > crate::lost_samples::LOST_STEPS * self.dt_s && self.dt_s > 0.0 {
            return self.substeps(x, dt_s);
        }
        self.step_once(x, dt_s)
    }

    /// [`Self::step`] over a long step: that many short ones, the input held.
    #[cold]
    #[inline(never)]
    fn substeps(&mut self, x: [f64; N], dt_s: f64) -> [f64; N] {
        let n = libm::round(dt_s / self.dt_s).min(MAX_SUBSTEPS);
        let h = dt_s / n;
        let mut y = x;
        for _ in 0..(n as u32) {
            y = self.step_once(x, h);
        }
        y
    }

    #[inline(always)]
    fn step_once(&mut self, x: [f64; N], dt_s: f64) -> [f64; N] {
        self.coefficients(dt_s);
        let mut y = [0.0; N];
        for i in 0..N {
            let s = &mut self.state[i];
            let yi = self.b[0] * x[i] + s[0];
            s[0] = self.b[1] * x[i] - self.a[0] * yi + s[1];
            s[1] = self.b[2] * x[i] - self.a[1] * yi;
            y[i] = yi;
        }
        y
    }
}

/// At most this many short steps for one long one (a 1 s gap at 1 kHz).
const MAX_SUBSTEPS: f64 = 1000.0;

/// True when a sample time equals the one coefficients were derived for, to 1e-9 relative:
/// timestamps printed in decimal make consecutive differences disagree in their last bits (BROAD's
/// 0.0035 s steps come out as 0.0034999999999998366, 0.0035000000000000586, …), which would otherwise
/// recompute every coefficient (an `exp` or a `tan`) on every sample. A coefficient from a step
/// 1e-9 away is the same to 1e-9 relative.
#[inline]
pub fn same_step(dt_s: f64, cached_s: f64) -> bool {
    (dt_s - cached_s).abs() <= 1e-9 * cached_s.abs()
}

/// First-order low-pass `y ← y + (x − y)(1 − e^{−h/τ})`.
#[derive(Debug, Clone, Copy)]
pub struct FirstOrder<const N: usize> {
    y: [f64; N],
    tau_s: f64,
    dt_s: f64,
    k: f64,
    initialised: bool,
}

impl<const N: usize> FirstOrder<N> {
    /// A filter of time constant `tau_s`.
    pub fn new(tau_s: f64) -> Self {
        Self {
            y: [0.0; N],
            tau_s,
            dt_s: f64::NAN,
            k: 1.0,
            initialised: false,
        }
    }

    /// Filter one sample (the first one initialises).
    #[inline]
    pub fn step(&mut self, x: [f64; N], dt_s: f64) -> [f64; N] {
        if !self.initialised {
            self.y = x;
            self.initialised = true;
            return x;
        }
        if !same_step(dt_s, self.dt_s) {
            self.dt_s = dt_s;
            self.k = if self.tau_s > 0.0 {
                1.0 - libm::exp(-dt_s / self.tau_s)
            } else {
                1.0
            };
        }
        for (y, xi) in self.y.iter_mut().zip(x) {
            *y += (xi - *y) * self.k;
        }
        self.y
    }

    /// The current output.
    pub fn value(&self) -> [f64; N] {
        self.y
    }

    /// Whether the filter has been started.
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }

    /// Move the output by `offset`, as if every past input had been that much larger (a
    /// correction of what the input is measured against, which is no change of the signal).
    pub fn shift(&mut self, offset: [f64; N]) {
        for (y, d) in self.y.iter_mut().zip(offset) {
            *y += d;
        }
    }
}

/// The accelerometer's low-pass in the gyro-integrated frame: the specific force is turned into
/// the frame the gyros carry along (so that a rotation of the body does not smear it), low-passed
/// there, and a rejected sample (a saturated accelerometer) repeats the last accepted one so the
/// filter's memory of the acceleration stays balanced. The caller turns the sample into the frame
/// (each filter keeps its own gyro-integrated attitude) and the output back out of it.
#[derive(Debug, Clone, Copy)]
pub struct GyroFrameLowPass {
    low_pass: Butterworth2<3>,
    last_f_m_s2: Option<nalgebra::Vector3<f64>>,
}

impl GyroFrameLowPass {
    /// A low-pass of time constant `tau_s`, not yet started.
    pub fn new(tau_s: f64) -> Self {
        Self {
            low_pass: Butterworth2::new(tau_s),
            last_f_m_s2: None,
        }
    }

    /// Start at a steady state equal to `f_m_s2` (given in the gyro-integrated frame).
    pub fn reset_to(&mut self, f_m_s2: nalgebra::Vector3<f64>, dt_s: f64) {
        self.low_pass.reset_to(f_m_s2.into(), dt_s);
        self.last_f_m_s2 = Some(f_m_s2);
    }

    /// Filter one sample: `f_in_frame` gives the specific force in the gyro-integrated frame, and
    /// is not called when the sample is `rejected` and an accepted one came before.
    #[inline]
    pub fn step(
        &mut self,
        rejected: bool,
        f_in_frame: impl FnOnce() -> nalgebra::Vector3<f64>,
        dt_s: f64,
    ) -> nalgebra::Vector3<f64> {
        let f = match (rejected, self.last_f_m_s2) {
            (true, Some(last)) => last,
            _ => f_in_frame(),
        };
        self.last_f_m_s2 = Some(f);
        nalgebra::Vector3::from(self.low_pass.step(f.into(), dt_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_passes_dc_and_settles_within_a_few_tau() {
        let mut f = Butterworth2::<1>::new(1.0);
        f.step([0.0], 0.01);
        let mut y = [0.0];
        for _ in 0..100 {
            y = f.step([1.0], 0.01);
        }
        // After one τ the step response is 1 − e⁻¹(cos 1 + sin 1) ≈ 0.49; after 10 τ it is there.
        assert!((y[0] - 0.492).abs() < 0.02, "{y:?}");
        for _ in 0..900 {
            y = f.step([1.0], 0.01);
        }
        assert!((y[0] - 1.0).abs() < 1e-4);
        // Steady-state start: no transient.
        let mut g = Butterworth2::<2>::new(3.0);
        g.reset_to([2.0, -1.0], 0.0035);
        let y = g.step([2.0, -1.0], 0.0035);
        assert!((y[0] - 2.0).abs() < 1e-12 && (y[1] + 1.0).abs() < 1e-12);
    }
    #[test]
    fn a_step_of_many_sample_times_is_those_steps_with_the_input_held() {
        // Samples lost: one step of 0.5 s after steps of 0.01 s. Its own coefficients against
        // the state of the short steps would ring (a steady input would come out changed).
        let (mut long, mut short) = (Butterworth2::<1>::new(2.5), Butterworth2::<1>::new(2.5));
        for i in 0..300 {
            let x = [libm::sin(f64::from(i) * 0.01)];
            long.step(x, 0.01);
            short.step(x, 0.01);
        }
        let y = long.step([1.0], 0.5);
        let mut want = [0.0];
        for _ in 0..50 {
            want = short.step([1.0], 0.01);
        }
        assert!((y[0] - want[0]).abs() < 1e-12, "{y:?} vs {want:?}");
        // At steady state a long step leaves it there.
        let mut f = Butterworth2::<1>::new(2.5);
        f.reset_to([9.8], 0.01);
        let y = f.step([9.8], 0.5);
        assert!((y[0] - 9.8).abs() < 1e-12, "{y:?}");
        // A step of 10¹² sample times is at most MAX_SUBSTEPS steps, and a finite one.
        let mut f = Butterworth2::<1>::new(2.5);
        f.step([1.0], 1e-9);
        f.step([1.0], 1e-9);
        assert!(f.step([2.0], 1e3)[0].is_finite());
    }

    #[test]
    fn gyro_frame_low_pass_repeats_the_last_accepted_sample_when_one_is_rejected() {
        use nalgebra::Vector3;
        let g = Vector3::new(0.0, 0.0, 9.81);
        let mut a = GyroFrameLowPass::new(1.0);
        let mut b = GyroFrameLowPass::new(1.0);
        a.reset_to(g, 0.01);
        b.reset_to(g, 0.01);
        let kick = Vector3::new(3.0, 0.0, 9.81);
        a.step(false, || kick, 0.01);
        b.step(false, || kick, 0.01);
        // A rejected sample is never turned into the frame: the filter sees the kick again.
        let ya = a.step(true, || panic!("a rejected sample is not read"), 0.01);
        let yb = b.step(false, || kick, 0.01);
        assert_eq!(ya, yb);
        // Before any accepted sample, a rejected one is all there is.
        let mut c = GyroFrameLowPass::new(1.0);
        assert_eq!(c.step(true, || g, 0.01), g);
    }
}
