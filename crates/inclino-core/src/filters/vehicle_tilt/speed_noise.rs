//! A speed input's noise, where it is larger than declared (`speed_noise_m_s`): a phone's GNSS
//! speed scatters by 0.2–1 m/s, and taken at 0.05 m/s it is believed so much that the filter
//! runs away (the simulated town drive with a 5 Hz GNSS speed scattering by 0.5 m/s went to
//! 151° inclination RMSE).
//!
//! The innovations alone cannot tell the input's noise from the estimate's own error (a start
//! in motion, an age not yet found): both make them large. Their change from one input to the
//! next can: the next innovation is the last one's residual after its update, less what the
//! other channels corrected the speed by since, plus the two inputs' noise and what the
//! propagation in between made uncertain (the growth of `h P hᵀ`); an error of the estimate
//! that lasts cancels. So half its mean square, less that growth, is the input's variance. It is
//! taken only from inputs at most [`SPEED_NOISE_SPACING_S`] apart (over a second, an error of
//! the tilt makes as much as the noise), that are new values (not a repeat of the last), while
//! the speed is known. The variance used is the larger of the declared one and this.

/// Memory of the noise estimate, s (a running mean over the first of it).
pub const SPEED_NOISE_MEMORY_S: f64 = 30.0;
/// The longest spacing of two inputs whose change is counted from the start, s.
pub const SPEED_NOISE_SPACING_S: f64 = 0.5;
/// After inputs that could be counted have lasted this long, s, sparser ones are counted too
/// (the first seconds' errors of the estimate have settled).
pub const SPEED_NOISE_SETTLED_S: f64 = 30.0;

/// The speed input's noise as its innovations show it.
#[derive(Debug, Clone, Copy, Default)]
pub struct SpeedNoise {
    /// Its variance, (m/s)² (0: none seen yet).
    pub variance_m2_s2: f64,
    /// How many changes it holds.
    pub count: u64,
    /// The last counted input's residual after its update, m/s, and its variance then, (m/s)².
    last: Option<(f64, f64)>,
    /// The speed's corrections since, m/s.
    corrected_m_s: f64,
    /// How long inputs that could be counted have lasted, s.
    pub settled_s: f64,
}

impl SpeedNoise {
    /// An input's `innovation` against an estimate of variance `hph` (`h P hᵀ`), with
    /// `pending_m_s` of correction of the speed already in this sample's update, `since_s` after
    /// the last input; `counted`: whether it may be counted (see the module). Returns the
    /// variance to use given the declared `declared_m2_s2` (scaled to the input's spacing).
    pub fn observe(
        &mut self,
        innovation: f64,
        hph: f64,
        pending_m_s: f64,
        since_s: f64,
        counted: bool,
        declared_m2_s2: f64,
    ) -> f64 {
        if counted {
            self.settled_s += since_s.min(1.0);
        }
        let counted = counted
            && (since_s <= SPEED_NOISE_SPACING_S || self.settled_s >= SPEED_NOISE_SETTLED_S);
        if let (true, Some((previous, posterior))) = (counted, self.last) {
            self.count += 1;
            let w = (since_s / SPEED_NOISE_MEMORY_S).max(1.0 / self.count as f64);
            let change = innovation - previous + self.corrected_m_s + pending_m_s;
            let grown = (hph - posterior).max(0.0);
            let sample = 0.5 * (change * change - grown).max(0.0);
            self.variance_m2_s2 += (sample - self.variance_m2_s2) * w;
        }
        // (Inputs faster than one per `SPEED_STEP_S` share their errors: as the declared one.)
        let spacing = (super::SPEED_STEP_S / since_s.max(1e-6)).max(1.0);
        let var = declared_m2_s2.max(self.variance_m2_s2 * spacing);
        // (Not across an input not counted: its update moved the estimate.)
        self.last = counted.then(|| (innovation * var / (hph + var), hph * var / (hph + var)));
        var
    }

    /// After the input's update, whose correction of the speed is `own_m_s` of this sample's
    /// `dx`: the corrections from here on are counted from 0.
    pub fn updated(&mut self, own_m_s: f64) {
        self.corrected_m_s = -own_m_s;
    }

    /// A sample's correction of the speed, m/s (after its update is injected).
    pub fn corrected(&mut self, dv_m_s: f64) {
        self.corrected_m_s += dv_m_s;
    }
}
