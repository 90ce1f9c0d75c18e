//! Servo pulses from Linux's PWM sysfs interface (`/sys/class/pwm/pwmchipN`): the Raspberry Pi's
//! hardware PWM (GPIO 18 and 19 with `dtoverlay=pwm-2chan` in `/boot/firmware/config.txt`), or
//! any other board's PWM controller.
//!
//! A channel `k` is exported by writing `k` to `export`, then driven through `pwmK/period`,
//! `pwmK/duty_cycle` (both in nanoseconds) and `pwmK/enable`. Servos want a 20 ms period and a
//! pulse of 0.5–2.5 ms. Every error names the file and says what to check.
use std::fs;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Servo frame period, ns (50 Hz).
pub const SERVO_PERIOD_NS: u64 = 20_000_000;

/// An error of the PWM sysfs interface.
#[derive(Debug, thiserror::Error)]
pub enum PwmError {
    /// The chip's folder does not exist.
    #[error(
        "{chip}: no such PWM chip (on a Raspberry Pi add `dtoverlay=pwm-2chan` to \
         /boot/firmware/config.txt and reboot; `ls /sys/class/pwm` lists the chips)"
    )]
    NoChip {
        /// The folder given.
        chip: PathBuf,
    },
    /// The channel is beyond the chip's `npwm`.
    #[error("{chip}: channel {channel} does not exist (the chip has {npwm})")]
    NoChannel {
        /// The chip.
        chip: PathBuf,
        /// The channel asked for.
        channel: u32,
        /// Channels of the chip.
        npwm: u32,
    },
    /// A sysfs file could not be written or read.
    #[error("{file}: {source} (permissions: run as root or add a udev rule for the pwm group)")]
    Io {
        /// The file.
        file: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// The exported channel's folder did not appear.
    #[error("{dir}: did not appear within 2 s of the export")]
    NotExported {
        /// The folder awaited.
        dir: PathBuf,
    },
}

fn write(file: PathBuf, value: impl std::fmt::Display) -> Result<(), PwmError> {
    fs::write(&file, value.to_string()).map_err(|source| PwmError::Io { file, source })
}

/// One exported PWM channel driving a servo.
#[derive(Debug)]
pub struct PwmChannel {
    dir: PathBuf,
    last_duty_ns: Option<u64>,
}

impl PwmChannel {
    /// Export channel `channel` of `chip` (if it is not yet), set the 20 ms servo period and a
    /// first pulse of `initial_us`, and enable it.
    pub fn open(chip: &Path, channel: u32, initial_us: u16) -> Result<Self, PwmError> {
        if !chip.is_dir() {
            return Err(PwmError::NoChip {
                chip: chip.to_path_buf(),
            });
        }
        if let Ok(text) = fs::read_to_string(chip.join("npwm")) {
            if let Ok(npwm) = text.trim().parse::<u32>() {
                if channel >= npwm {
                    return Err(PwmError::NoChannel {
                        chip: chip.to_path_buf(),
                        channel,
                        npwm,
                    });
                }
            }
        }
        let dir = chip.join(format!("pwm{channel}"));
        if !dir.is_dir() {
            write(chip.join("export"), channel)?;
            // udev creates the folder (and fixes its permissions) shortly after the export.
            let start = Instant::now();
            while !dir.join("duty_cycle").exists() {
                if start.elapsed() > Duration::from_secs(2) {
                    return Err(PwmError::NotExported { dir });
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        // The duty cycle must never exceed the period: shrink it before changing the period.
        let mut ch = Self {
            dir,
            last_duty_ns: None,
        };
        write(ch.dir.join("duty_cycle"), 0)?;
        write(ch.dir.join("period"), SERVO_PERIOD_NS)?;
        ch.set_pulse_us(initial_us)?;
        write(ch.dir.join("enable"), 1)?;
        Ok(ch)
    }

    /// Set the pulse width, µs (clamped to the period; unchanged values are not rewritten).
    pub fn set_pulse_us(&mut self, us: u16) -> Result<(), PwmError> {
        let ns = (u64::from(us) * 1000).min(SERVO_PERIOD_NS);
        if self.last_duty_ns != Some(ns) {
            write(self.dir.join("duty_cycle"), ns)?;
            self.last_duty_ns = Some(ns);
        }
        Ok(())
    }

    /// The channel's folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for PwmChannel {
    /// Stop the pulses (a servo without pulses holds still and draws no holding current).
    fn drop(&mut self) {
        let _ = fs::write(self.dir.join("enable"), "0");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fake chip: `npwm`, `export`, and channel folders as the kernel would create them.
    fn fake_chip(channels: &[u32]) -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        fs::write(d.path().join("npwm"), "2\n").unwrap();
        fs::write(d.path().join("export"), "").unwrap();
        for c in channels {
            let p = d.path().join(format!("pwm{c}"));
            fs::create_dir(&p).unwrap();
            for f in ["period", "duty_cycle", "enable"] {
                fs::write(p.join(f), "0").unwrap();
            }
        }
        d
    }

    fn read(p: &Path) -> String {
        fs::read_to_string(p).unwrap()
    }

    #[test]
    fn a_channel_gets_the_servo_period_its_pulses_and_is_disabled_on_drop() {
        let chip = fake_chip(&[0, 1]);
        let dir = chip.path().join("pwm1");
        {
            let mut ch = PwmChannel::open(chip.path(), 1, 1472).unwrap();
            assert_eq!(read(&dir.join("period")), "20000000");
            assert_eq!(read(&dir.join("duty_cycle")), "1472000");
            assert_eq!(read(&dir.join("enable")), "1");
            ch.set_pulse_us(2400).unwrap();
            assert_eq!(read(&dir.join("duty_cycle")), "2400000");
            // Beyond the period: clamped.
            ch.set_pulse_us(30_000).unwrap();
            assert_eq!(read(&dir.join("duty_cycle")), "20000000");
        }
        assert_eq!(read(&dir.join("enable")), "0");
        // The export file was not touched: the channel existed.
        assert_eq!(read(&chip.path().join("export")), "");
    }

    #[test]
    fn missing_chips_channels_and_exports_are_explained() {
        let e = PwmChannel::open(Path::new("/nonexistent/pwmchip9"), 0, 1500).unwrap_err();
        assert!(e.to_string().contains("dtoverlay=pwm-2chan"), "{e}");
        let chip = fake_chip(&[]);
        let e = PwmChannel::open(chip.path(), 5, 1500).unwrap_err();
        assert!(
            e.to_string()
                .contains("channel 5 does not exist (the chip has 2)"),
            "{e}"
        );
        // Nothing creates pwm0 after the export here: the wait times out with the folder named.
        let e = PwmChannel::open(chip.path(), 0, 1500).unwrap_err();
        assert!(e.to_string().contains("pwm0: did not appear"), "{e}");
        assert_eq!(read(&chip.path().join("export")), "0");
    }
}
