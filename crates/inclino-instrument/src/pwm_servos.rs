//! The dials on Linux PWM sysfs channels (a Raspberry Pi's hardware PWM).
use std::path::Path;

use anyhow::Result;
use inclino_io::pwm_sysfs::PwmChannel;

use crate::source::ServoOut;

/// The two servos on PWM sysfs channels, addressed by the dial pins `run` uses.
pub struct PwmServos {
    channels: Vec<(u8, PwmChannel)>,
}

impl PwmServos {
    /// Open the chip's channels for the dials, `(pin, channel)` each, at `zero_us`.
    pub fn open(chip: &Path, dials: [(u8, u32); 2], zero_us: u16) -> Result<Self> {
        let mut channels = Vec::new();
        for (pin, ch) in dials {
            channels.push((pin, PwmChannel::open(chip, ch, zero_us)?));
        }
        Ok(Self { channels })
    }
}

impl ServoOut for PwmServos {
    fn attach(&mut self, _pin: u8, _min_us: u16, _max_us: u16) -> Result<()> {
        // The pulse limits live in the dial mapping; the channel only carries the pulses.
        Ok(())
    }
    fn write_us(&mut self, pin: u8, us: u16) -> Result<()> {
        for (p, ch) in &mut self.channels {
            if *p == pin {
                ch.set_pulse_us(us)?;
            }
        }
        Ok(())
    }
}
