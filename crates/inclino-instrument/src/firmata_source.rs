//! The MPU6050 behind a StandardFirmata Arduino.
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use inclino_core::nalgebra::Vector3;
use inclino_io::firmata::{FirmataClient, FirmataI2c, Message, PinMode};
use inclino_mpu6050::{self as mpu6050, Mpu6050, RawSample};

use crate::source::{mpu6050_full_scale_m_s2, DigitalOut, Reading, ServoOut, Source};

/// An MPU6050 read through a stock StandardFirmata Arduino on a serial port; its servos are the
/// dials' outputs.
pub struct FirmataSource {
    path: PathBuf,
    notice: Notice,
    client: FirmataClient<serialport::TTYPort>,
    config: mpu6050::Config,
    interval_ms: u16,
    n: u64,
    pending_gap: u64,
}

fn open_port(path: &std::path::Path) -> Result<serialport::TTYPort> {
    let p = serialport::new(path.to_string_lossy(), 57600)
        .timeout(Duration::from_millis(20))
        .open_native()
        .with_context(|| {
            format!(
                "cannot open {}: check the cable and the port name",
                path.display()
            )
        })?;
    Ok(p)
}

/// Where a source tells what it noticed on the way (a clone chip, a lost connection, a
/// reconnection, the board's own messages); the front end shows it.
pub type Notice = Box<dyn FnMut(&str) + Send>;

impl FirmataSource {
    /// Open the port, check the firmware, set up the MPU6050 and start reading at `rate_hz`;
    /// what it notices on the way goes to `notice`.
    pub fn connect(path: &std::path::Path, rate_hz: f64, mut notice: Notice) -> Result<Self> {
        let (client, config, interval_ms) = Self::open(path, rate_hz, &mut notice)?;
        Ok(Self {
            path: path.to_path_buf(),
            notice,
            client,
            config,
            interval_ms,
            n: 0,
            pending_gap: 0,
        })
    }

    fn open(
        path: &std::path::Path,
        rate_hz: f64,
        notice: &mut Notice,
    ) -> Result<(FirmataClient<serialport::TTYPort>, mpu6050::Config, u16)> {
        let port = open_port(path)?;
        let mut client = FirmataClient::new(port);
        let (major, minor, name) = client
            .handshake(Duration::from_millis(4000))
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        if !name.starts_with("StandardFirmata") {
            notice(&format!(
                "{}: firmware `{name}` {major}.{minor} is not StandardFirmata; trying anyway",
                path.display()
            ));
        }
        if (major, minor) < (2, 5) && rate_hz > 100.0 {
            notice(&format!(
                "{}: StandardFirmata {major}.{minor} reads at most 100 times a second",
                path.display()
            ));
        }
        client.i2c_config()?;
        let config = mpu6050::Config::default();
        let id = {
            let mut m = Mpu6050::new(FirmataI2c::new(&mut client, Duration::from_millis(1000)));
            m.init(config).map_err(|e| match e {
                mpu6050::Error::NotFound { .. } => anyhow::anyhow!("no MPU6050 at 0x68 — check SDA→A4, SCL→A5, 3.3 V"),
                mpu6050::Error::I2c(_) => anyhow::anyhow!("no MPU6050 at 0x68 — check SDA→A4, SCL→A5, 3.3 V (the board's I2C read failed)"),
            })?
        };
        if !id.genuine {
            notice(&format!("WHO_AM_I answered 0x{:02X}, not 0x68: a clone or a related chip (MPU6500/9250?); continuing", id.who_am_i));
        }
        let interval_ms = (1000.0 / rate_hz).round().clamp(1.0, 16383.0) as u16;
        client.sampling_interval(interval_ms)?;
        client.i2c_read_continuous(0x68, 0x3B, 14)?;
        Ok((client, config, interval_ms))
    }

    fn reconnect(&mut self, stop: &AtomicBool) -> Result<bool> {
        let mut wait = Duration::from_millis(500);
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(wait);
            let rate_hz = 1000.0 / f64::from(self.interval_ms);
            match Self::open(&self.path, rate_hz, &mut self.notice) {
                Ok((client, _, _)) => {
                    (self.notice)(&format!("{}: reconnected", self.path.display()));
                    self.client = client;
                    return Ok(true);
                }
                Err(e) => {
                    (self.notice)(&format!(
                        "{}: reconnect failed ({e:#}); retrying in {:.1} s",
                        self.path.display(),
                        wait.as_secs_f64()
                    ));
                    wait = (wait * 2).min(Duration::from_secs(5));
                }
            }
        }
        Ok(false)
    }
}

impl Source for FirmataSource {
    fn accel_full_scale_m_s2(&self) -> Option<f64> {
        Some(mpu6050_full_scale_m_s2(
            mpu6050::Config::default().accel_range,
        ))
    }
    fn next(&mut self, stop: &AtomicBool) -> Result<Option<Reading>> {
        let dt = f64::from(self.interval_ms) / 1000.0;
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            match self.client.recv(Duration::from_millis(200)) {
                Ok(Some(Message::I2cReply {
                    address: 0x68,
                    register: 0x3B,
                    data,
                })) if data.len() == 14 => {
                    let arrived = Instant::now();
                    let mut b = [0u8; 14];
                    b.copy_from_slice(&data);
                    let raw = RawSample::from_bytes(&b);
                    let si = mpu6050::to_si(&raw, &self.config);
                    // Device time: one sampling interval per reply (the firmware catches up
                    // back-to-back when it falls behind, so host-time silences are not losses);
                    // a lost connection adds the samples it could not deliver.
                    let gap = std::mem::take(&mut self.pending_gap);
                    self.n += 1 + gap;
                    return Ok(Some(Reading {
                        t_s: self.n as f64 * dt,
                        gyro: Vector3::from(si.gyro_rad_s),
                        accel: Vector3::from(si.accel_m_s2),
                        truth: None,
                        speed_m_s: None,
                        temp_c: Some(si.temperature_c),
                        arrived,
                        gap,
                        line: None,
                    }));
                }
                Ok(Some(Message::Text(t))) => (self.notice)(&format!("board says: {t}")),
                Ok(_) => {}
                Err(e) => {
                    (self.notice)(&format!(
                        "{}: connection lost ({e}); reconnecting with back-off",
                        self.path.display()
                    ));
                    let lost_at = Instant::now();
                    if !self.reconnect(stop)? {
                        return Ok(None);
                    }
                    self.pending_gap += (lost_at.elapsed().as_secs_f64() / dt).round() as u64;
                }
            }
        }
    }
    fn name(&self) -> String {
        self.path.display().to_string()
    }
    fn servos(&mut self) -> Option<&mut dyn ServoOut> {
        Some(self)
    }
    fn digital_out(&mut self) -> Option<&mut dyn DigitalOut> {
        Some(self)
    }
}

impl DigitalOut for FirmataSource {
    fn attach_output(&mut self, pin: u8) -> Result<()> {
        self.client
            .set_pin_mode(pin, PinMode::Output)
            .context("pin mode")?;
        self.write_pin(pin, false)
    }
    fn write_pin(&mut self, pin: u8, high: bool) -> Result<()> {
        self.client
            .digital_write(pin, high)
            .context("digital write")
    }
}

impl ServoOut for FirmataSource {
    fn attach(&mut self, pin: u8, min_us: u16, max_us: u16) -> Result<()> {
        self.client
            .servo_config(pin, min_us, max_us)
            .context("servo config")
    }
    fn write_us(&mut self, pin: u8, us: u16) -> Result<()> {
        self.client.servo_write_us(pin, us).context("servo write")
    }
}
