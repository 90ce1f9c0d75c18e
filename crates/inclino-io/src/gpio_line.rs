//! One output line of a Linux GPIO character device (`/dev/gpiochipN`): the tilt alarm's buzzer
//! or LED on a Raspberry Pi (its 40-pin header is `/dev/gpiochip0` on a Pi 4, `/dev/gpiochip4`
//! on a Pi 5; the line is the BCM GPIO number).
use linux_embedded_hal::gpio_cdev::{Chip, LineHandle, LineRequestFlags};

/// `CHIP:LINE`, e.g. `/dev/gpiochip0:17`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GpioSpec {
    /// The chip's device path.
    pub chip: String,
    /// The line's offset on the chip.
    pub line: u32,
}

impl GpioSpec {
    /// Parse `CHIP:LINE` (a bare number means `/dev/gpiochip0`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let (chip, line) = match text.rsplit_once(':') {
            Some((c, l)) => (c.to_string(), l),
            None => ("/dev/gpiochip0".to_string(), text),
        };
        let line = line.parse::<u32>().map_err(|_| {
            format!("`{text}`: a GPIO line is CHIP:LINE, e.g. /dev/gpiochip0:17 (the BCM number)")
        })?;
        Ok(Self { chip, line })
    }
}

/// A line requested as an output, low.
pub struct GpioOutput {
    handle: LineHandle,
    spec: GpioSpec,
}

impl GpioOutput {
    /// Request `spec` as an output (the error says what to check).
    pub fn open(spec: &GpioSpec) -> Result<Self, String> {
        let mut chip = Chip::new(&spec.chip).map_err(|e| {
            format!(
                "cannot open {}: {e} (is it the board's GPIO chip? `ls /dev/gpiochip*`; the user needs the gpio group)",
                spec.chip
            )
        })?;
        let line = chip
            .get_line(spec.line)
            .map_err(|e| format!("{}: no line {}: {e}", spec.chip, spec.line))?;
        let handle = line
            .request(LineRequestFlags::OUTPUT, 0, "inclino-alarm")
            .map_err(|e| {
                format!(
                    "{} line {}: {e} (is another program using it?)",
                    spec.chip, spec.line
                )
            })?;
        Ok(Self {
            handle,
            spec: spec.clone(),
        })
    }

    /// Drive the line high or low.
    pub fn set(&self, high: bool) -> Result<(), String> {
        self.handle
            .set_value(u8::from(high))
            .map_err(|e| format!("{} line {}: {e}", self.spec.chip, self.spec.line))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_chip_colon_offset_and_a_missing_chip_says_what_to_check() {
        assert_eq!(
            GpioSpec::parse("/dev/gpiochip4:17").unwrap(),
            GpioSpec {
                chip: "/dev/gpiochip4".into(),
                line: 17
            }
        );
        assert_eq!(GpioSpec::parse("27").unwrap().chip, "/dev/gpiochip0");
        assert!(GpioSpec::parse("/dev/gpiochip0:x")
            .unwrap_err()
            .contains("CHIP:LINE"));
        let e = GpioOutput::open(&GpioSpec::parse("/dev/no-such-gpiochip:3").unwrap())
            .err()
            .unwrap();
        assert!(
            e.contains("/dev/no-such-gpiochip") && e.contains("gpio"),
            "{e}"
        );
    }
}
