//! `inclino run`: the instrument. Reads an MPU6050 (through a stock StandardFirmata Arduino, or
//! Linux i2c-dev), or a simulated or logged motion, runs the filter, drives the two servo dials
//! and logs everything.
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::Args;
use inclino_core::angles::EulerZyx;
use inclino_core::metrics::{inclination_error_rad, roll_pitch_errors_rad, ErrorStats};
use inclino_core::nalgebra::{UnitQuaternion, Vector3};
use inclino_core::servo_dial::Dial;
use inclino_io::firmata::{FirmataClient, FirmataI2c, Message};
use inclino_io::gnss_serial::{GnssEvent, GnssSpeedReader};
use inclino_io::pwm_sysfs::PwmChannel;
use inclino_io::{LogReader, LogUnits, LogWriter};
use inclino_mpu6050::{self as mpu6050, Mpu6050, RawSample};
use inclino_sim::scenario::{build, simulate, ScenarioOptions, SimSample};
use inclino_sim::sensor::{Sensor, SensorProfile};

use super::CalibrationOption;
use crate::filter_choice::FilterOptions;
use inclino_runner::log_run::SampleFeed;
use inclino_runner::scoring::SETTLE_S;

/// Arguments of `inclino run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Serial port of an Arduino running StandardFirmata (MPU6050 on A4/A5, servos on the pins).
    #[arg(long, value_name = "PATH", conflicts_with_all = ["i2c", "sim", "replay"])]
    pub port: Option<PathBuf>,
    /// Linux I2C bus with the MPU6050 (a Raspberry Pi: /dev/i2c-1).
    #[arg(long, value_name = "DEV", conflicts_with_all = ["sim", "replay"])]
    pub i2c: Option<PathBuf>,
    /// Simulated scenario (see `inclino simulate`), in real time; the default source.
    #[arg(long, value_name = "SCENARIO", conflicts_with = "replay")]
    pub sim: Option<String>,
    /// Replay a log in real time.
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// Playback speed for --sim/--replay (1 = real time, 0 = as fast as possible).
    #[arg(
        value_parser = crate::number_arg::finite,
        long,
        default_value_t = 1.0,
        value_name = "X",
        allow_negative_numbers = true
    )]
    pub speed: f64,
    /// Sample rate, Hz (Firmata: sampling interval = 1000/rate ms; StandardFirmata 2.4 allows ≤ 100).
    #[arg(long, default_value_t = 100.0, value_name = "HZ", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub rate: f64,
    /// Stop after this many seconds of samples (device time).
    #[arg(long, value_name = "S", value_parser = crate::number_arg::finite, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Log file (CSV): the canonical columns (sensor as read), then roll, pitch, status, gap.
    #[arg(long, value_name = "FILE.csv")]
    pub log: Option<PathBuf>,
    /// One text line per update instead of the live view (automatic when stdout is not a terminal).
    #[arg(long)]
    pub no_tui: bool,
    /// Servo pin of the pitch dial.
    #[arg(long, default_value_t = 9)]
    pub pitch_pin: u8,
    /// Servo pin of the roll dial.
    #[arg(long, default_value_t = 10)]
    pub roll_pin: u8,
    /// Drive the servos from this Linux PWM chip instead (a Raspberry Pi: /sys/class/pwm/pwmchip0
    /// with `dtoverlay=pwm-2chan`: channel 0 = GPIO 18, channel 1 = GPIO 19).
    #[arg(long, value_name = "DIR", conflicts_with = "port")]
    pub pwm_chip: Option<PathBuf>,
    /// PWM channel of the pitch servo (with --pwm-chip).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub pitch_pwm: u32,
    /// PWM channel of the roll servo (with --pwm-chip).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub roll_pwm: u32,
    /// Serial port of a GNSS receiver (NMEA `RMC` or `VTG`, e.g. a NEO-6M on /dev/serial0): its
    /// speed over ground is the speed input, one measurement per fix (use it with
    /// `--motion-profile vehicle --param speed_delay_s=S`, S the fixes' age).
    #[arg(long, value_name = "PATH")]
    pub gnss: Option<PathBuf>,
    /// Baud rate of the GNSS receiver's line.
    #[arg(long, default_value_t = 9600, value_name = "BAUD")]
    pub gnss_baud: u32,
    #[command(flatten)]
    pub dial: super::dial_face::DialOptions,
    #[command(flatten)]
    pub filter: FilterOptions,
    #[command(flatten)]
    pub calibration: CalibrationOption,
}

/// One sample from a source, as read.
struct Reading {
    t_s: f64,
    gyro: Vector3<f64>,
    accel: Vector3<f64>,
    truth: Option<UnitQuaternion<f64>>,
    speed_m_s: Option<f64>,
    /// When the last byte of it arrived (for latency).
    arrived: Instant,
    /// Samples missed just before this one.
    gap: u64,
    /// Its line in a replayed log (for the reports); live sources have none.
    line: Option<u64>,
}

trait Source {
    /// The next reading; `Ok(None)` at the end.
    fn next(&mut self, stop: &AtomicBool) -> Result<Option<Reading>>;
    fn name(&self) -> String;
    fn servos(&mut self) -> Option<&mut dyn ServoOut> {
        None
    }
    /// The accelerometer's full scale per axis, m/s², where the source knows it (an MPU6050 at
    /// its configured range, or the simulated one); a sample there is clipped.
    fn accel_full_scale_m_s2(&self) -> Option<f64> {
        None
    }
}

/// Full scale of an MPU6050 accelerometer range in m/s², less 0.5 % so that a clipped sample
/// still counts after a calibration's small scale and offset corrections.
fn mpu6050_full_scale_m_s2(range: mpu6050::AccelRange) -> f64 {
    0.995 * range.full_scale_g() * inclino_core::STANDARD_GRAVITY_M_S2
}

trait ServoOut {
    fn attach(&mut self, pin: u8, min_us: u16, max_us: u16) -> Result<()>;
    fn write_us(&mut self, pin: u8, us: u16) -> Result<()>;
}

/// The newest speed fix the receiver handed over since the last sample, m/s; its line's losses
/// and returns are reported on the way.
fn gnss_fix(g: &mut GnssSpeedReader, path: &Path) -> Option<f64> {
    let mut newest = None;
    for event in g.poll() {
        match event {
            GnssEvent::Fix { speed_m_s, .. } => newest = Some(speed_m_s),
            GnssEvent::Lost(why) => eprintln!(
                "{}: GNSS line lost ({why}); reconnecting with back-off, no speed meanwhile",
                path.display()
            ),
            GnssEvent::Reconnected => eprintln!("{}: GNSS line back", path.display()),
        }
    }
    newest
}

/// The dials' accuracy against the source's truth (a simulation, or a log with truth columns),
/// from [`SETTLE_S`] after the first sample, as the experiments score it.
#[derive(Default)]
struct TruthScore {
    pitch: ErrorStats,
    roll: ErrorStats,
    inclination: ErrorStats,
}

impl TruthScore {
    fn add(&mut self, since_start_s: f64, truth: &UnitQuaternion<f64>, q: &UnitQuaternion<f64>) {
        if since_start_s >= SETTLE_S {
            let (roll, pitch) = roll_pitch_errors_rad(truth, q);
            self.roll.add(roll.to_degrees());
            self.pitch.add(pitch.to_degrees());
            self.inclination
                .add(inclination_error_rad(truth, q).to_degrees());
        }
    }

    /// The closing line, where there was truth to score against.
    fn summary(&self) -> Option<String> {
        (self.inclination.count() > 0).then(|| {
            format!(
                "against the source's truth (t ≥ {} s, {} samples): pitch RMSE {:.3}° (max {:.3}°), \
                 roll RMSE {:.3}° (max {:.3}°), inclination RMSE {:.3}°",
                SETTLE_S,
                self.inclination.count(),
                self.pitch.rms(),
                self.pitch.max_abs(),
                self.roll.rms(),
                self.roll.max_abs(),
                self.inclination.rms()
            )
        })
    }
}

/// Plays samples at `speed` times their time stamps' pace (0: as fast as possible). Every wait
/// is bounded by one step: a stamp that goes back, jumps ahead by more than
/// [`Pacer::MAX_STEP_S`] or is not a number is not waited for — the clock starts again from it
/// (the filter's own clock reports the gap).
struct Pacer {
    speed: f64,
    /// The longest wait, one step's at this speed.
    most: Duration,
    /// When the anchor stamp was played, and the anchor and last stamps, s.
    anchor: Option<(Instant, f64, f64)>,
}

impl Pacer {
    /// The longest step between stamps that is waited for, s.
    const MAX_STEP_S: f64 = 1.0;

    fn new(speed: f64) -> Self {
        Self {
            speed,
            most: Duration::try_from_secs_f64(Self::MAX_STEP_S / speed)
                .unwrap_or(Duration::from_secs(1)),
            anchor: None,
        }
    }

    fn wait(&mut self, t_s: f64) {
        if !(self.speed > 0.0 && t_s.is_finite()) {
            return;
        }
        let now = Instant::now();
        let Some((at, t0, last)) = self.anchor else {
            self.anchor = Some((now, t_s, t_s));
            return;
        };
        let step = t_s - last;
        if !(0.0..=Self::MAX_STEP_S).contains(&step) {
            self.anchor = Some((now, t_s, t_s));
            return;
        }
        self.anchor = Some((at, t0, t_s));
        let due_s = (t_s - t0) / self.speed;
        let Ok(due) = Duration::try_from_secs_f64(due_s) else {
            return;
        };
        if let Some(wait) = (at + due).checked_duration_since(now) {
            // (Never more than a step's wait at a time.)
            std::thread::sleep(wait.min(self.most));
        }
    }
}

struct SimSource {
    samples: std::vec::IntoIter<SimSample>,
    pacer: Pacer,
    name: String,
}

impl Source for SimSource {
    fn accel_full_scale_m_s2(&self) -> Option<f64> {
        // The simulated sensor is an MPU6050 at its default range.
        Some(mpu6050_full_scale_m_s2(mpu6050::AccelRange::default()))
    }
    fn next(&mut self, _stop: &AtomicBool) -> Result<Option<Reading>> {
        let Some(s) = self.samples.next() else {
            return Ok(None);
        };
        self.pacer.wait(s.t_s);
        Ok(Some(Reading {
            t_s: s.t_s,
            gyro: s.output.gyro,
            accel: s.output.accel,
            truth: Some(s.truth),
            speed_m_s: s.speed_m_s,
            arrived: Instant::now(),
            gap: 0,
            line: None,
        }))
    }
    fn name(&self) -> String {
        self.name.clone()
    }
}

struct ReplaySource {
    reader: LogReader,
    pacer: Pacer,
    name: String,
}

impl Source for ReplaySource {
    fn next(&mut self, _stop: &AtomicBool) -> Result<Option<Reading>> {
        let Some(r) = self.reader.next() else {
            return Ok(None);
        };
        let r = r?;
        self.pacer.wait(r.t_s);
        Ok(Some(Reading {
            t_s: r.t_s,
            gyro: r.gyro,
            accel: r.accel,
            truth: r.truth,
            speed_m_s: r.speed_m_s,
            arrived: Instant::now(),
            gap: 0,
            line: Some(r.line),
        }))
    }
    fn name(&self) -> String {
        self.name.clone()
    }
}

struct FirmataSource {
    path: PathBuf,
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

impl FirmataSource {
    fn connect(path: &std::path::Path, rate_hz: f64) -> Result<Self> {
        let port = open_port(path)?;
        let mut client = FirmataClient::new(port);
        let (major, minor, name) = client
            .handshake(Duration::from_millis(4000))
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        if !name.starts_with("StandardFirmata") {
            eprintln!(
                "{}: firmware `{name}` {major}.{minor} is not StandardFirmata; trying anyway",
                path.display()
            );
        }
        if (major, minor) < (2, 5) && rate_hz > 100.0 {
            eprintln!(
                "{}: StandardFirmata {major}.{minor} reads at most 100 times a second",
                path.display()
            );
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
            eprintln!("WHO_AM_I answered 0x{:02X}, not 0x68: a clone or a related chip (MPU6500/9250?); continuing", id.who_am_i);
        }
        let interval_ms = (1000.0 / rate_hz).round().clamp(1.0, 16383.0) as u16;
        client.sampling_interval(interval_ms)?;
        client.i2c_read_continuous(0x68, 0x3B, 14)?;
        Ok(Self {
            path: path.to_path_buf(),
            client,
            config,
            interval_ms,
            n: 0,
            pending_gap: 0,
        })
    }

    fn reconnect(&mut self, stop: &AtomicBool) -> Result<bool> {
        let mut wait = Duration::from_millis(500);
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(wait);
            match FirmataSource::connect(&self.path, 1000.0 / f64::from(self.interval_ms)) {
                Ok(fresh) => {
                    eprintln!("{}: reconnected", self.path.display());
                    self.client = fresh.client;
                    return Ok(true);
                }
                Err(e) => {
                    eprintln!(
                        "{}: reconnect failed ({e:#}); retrying in {:.1} s",
                        self.path.display(),
                        wait.as_secs_f64()
                    );
                    wait = (wait * 2).min(Duration::from_secs(5));
                }
            }
        }
        Ok(false)
    }
}

/// The two servos on PWM sysfs channels, addressed by the dial pins `run` uses.
struct PwmServos {
    channels: Vec<(u8, PwmChannel)>,
}

impl PwmServos {
    fn open(args: &RunArgs, chip: &Path, zero_us: u16) -> Result<Self> {
        let mut channels = Vec::new();
        for (pin, ch) in [
            (args.pitch_pin, args.pitch_pwm),
            (args.roll_pin, args.roll_pwm),
        ] {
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
                        arrived,
                        gap,
                        line: None,
                    }));
                }
                Ok(Some(Message::Text(t))) => eprintln!("board says: {t}"),
                Ok(_) => {}
                Err(e) => {
                    eprintln!(
                        "{}: connection lost ({e}); reconnecting with back-off",
                        self.path.display()
                    );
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

#[cfg(target_os = "linux")]
struct LinuxI2cSource {
    dev: Mpu6050<linux_i2c::I2cdev>,
    pacer: Pacer,
    dt: f64,
    n: u64,
}

#[cfg(target_os = "linux")]
mod linux_i2c {
    pub use inclino_io::i2c_dev::I2cdev;
}

#[cfg(target_os = "linux")]
impl Source for LinuxI2cSource {
    fn accel_full_scale_m_s2(&self) -> Option<f64> {
        Some(mpu6050_full_scale_m_s2(
            mpu6050::Config::default().accel_range,
        ))
    }
    fn next(&mut self, stop: &AtomicBool) -> Result<Option<Reading>> {
        if stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
        self.n += 1;
        self.pacer.wait(self.n as f64 * self.dt);
        let s = self.dev.read().map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(Some(Reading {
            t_s: self.n as f64 * self.dt,
            gyro: Vector3::from(s.gyro_rad_s),
            accel: Vector3::from(s.accel_m_s2),
            truth: None,
            speed_m_s: None,
            arrived: Instant::now(),
            gap: 0,
            line: None,
        }))
    }
    fn name(&self) -> String {
        "i2c".into()
    }
}

fn source(args: &RunArgs) -> Result<Box<dyn Source>> {
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate must be a positive number of Hz, got {}", args.rate);
    }
    if let Some(p) = &args.port {
        return Ok(Box::new(FirmataSource::connect(p, args.rate)?));
    }
    if let Some(dev) = &args.i2c {
        #[cfg(target_os = "linux")]
        {
            let mut m = inclino_io::i2c_dev::open_mpu6050(&dev.to_string_lossy())
                .map_err(|e| anyhow::anyhow!(e))?;
            let id = m
                .init(mpu6050::Config::default())
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            if !id.genuine {
                eprintln!(
                    "WHO_AM_I answered 0x{:02X}, not 0x68: a clone; continuing",
                    id.who_am_i
                );
            }
            return Ok(Box::new(LinuxI2cSource {
                dev: m,
                pacer: Pacer::new(1.0),
                dt: 1.0 / args.rate,
                n: 0,
            }));
        }
        #[cfg(not(target_os = "linux"))]
        bail!("--i2c {} needs Linux i2c-dev", dev.display());
    }
    if let Some(f) = &args.replay {
        let reader = LogReader::open(f)?;
        return Ok(Box::new(ReplaySource {
            reader,
            pacer: Pacer::new(args.speed),
            name: f.display().to_string(),
        }));
    }
    let scenario = args.sim.clone().unwrap_or_else(|| "vehicle".into());
    let o = ScenarioOptions {
        duration_s: args.duration.map(|d| d.max(60.0)),
        ..Default::default()
    };
    let tr = build(&scenario, &o)?;
    let mut sensor = Sensor::new(
        SensorProfile::builtin("mpu6050-calibrated").unwrap_or_else(SensorProfile::ideal),
        args.rate,
        1,
        None,
        false,
    );
    let mut samples = Vec::new();
    simulate(tr.as_ref(), &mut sensor, args.rate, |s| -> Result<(), ()> {
        samples.push(*s);
        Ok(())
    })
    .ok();
    Ok(Box::new(SimSource {
        samples: samples.into_iter(),
        pacer: Pacer::new(args.speed),
        name: format!("simulated {scenario}"),
    }))
}

/// Where the servo pulses go: the PWM chip when one was given, else the source's own servos
/// (the Firmata board's), if any.
fn servo_out<'a>(
    pwm: &'a mut Option<PwmServos>,
    src: &'a mut dyn Source,
) -> Option<&'a mut dyn ServoOut> {
    match pwm {
        Some(p) => Some(p),
        None => src.servos(),
    }
}

/// Run `inclino run`.
pub fn run(args: &RunArgs) -> Result<()> {
    // The live log is written in place (what a power cut leaves must be readable), but never
    // over an input.
    if let Some(log) = &args.log {
        let inputs = args
            .replay
            .iter()
            .map(PathBuf::as_path)
            .chain(args.calibration.calibration.as_deref())
            .chain(args.filter.filter_config.as_deref());
        inclino_io::output_file::refuse_if_input(log, inputs)?;
    }
    if !(args.speed == 0.0 || (0.01..=1e6).contains(&args.speed)) {
        bail!(
            "--speed must be 0 (as fast as possible) or between 0.01 and 1e6 times real time, got {}",
            args.speed
        );
    }
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be a positive number of seconds, got {d}");
        }
    }
    if args.filter.offline {
        bail!(
            "--offline needs the whole log: use it with `inclino replay` or `evaluate`, not `run`"
        );
    }
    let mut spec = args.filter.choice().spec()?;
    let calibration = args.calibration.load()?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let s = stop.clone();
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::Relaxed));
    }
    let mut src = source(args)?;
    // A sensor that knows its range flags clipped samples, unless a full scale was given.
    if let (Some(fs), Some(v)) = (
        src.accel_full_scale_m_s2(),
        spec.params.get_mut("accel_saturation_m_s2"),
    ) {
        if v.is_infinite() {
            *v = fs;
        }
    }
    let mut gnss = match &args.gnss {
        Some(path) => {
            if !spec.takes_speed() {
                bail!(
                    "--gnss: `{}` has no speed input (drop --gnss, or use one of: {})",
                    spec.name,
                    inclino_runner::filter_choice::speed_aided_filters().join(", ")
                );
            }
            if spec.name != "vehicle" {
                eprintln!(
                    "--gnss: `{}` takes each fix as the speed of now and holds it until the next; \
                     `--motion-profile vehicle --param speed_delay_s=S` uses fixes as they are \
                     (measurements S seconds old)",
                    spec.name
                );
            }
            Some((GnssSpeedReader::open(path, args.gnss_baud)?, path.as_path()))
        }
        None => None,
    };
    let mut feed = SampleFeed::new(spec.build(), &calibration);
    let mode = inclino_runner::RunMode::for_choice(&args.filter.choice());
    let dial_params = args.dial.params()?;
    let pitch_params = args.dial.params_for(super::dial_face::Axis::Pitch)?;
    let roll_params = args.dial.params_for(super::dial_face::Axis::Roll)?;
    let (mut pitch_dial, mut roll_dial) = (Dial::new(pitch_params), Dial::new(roll_params));
    let mut pwm = match &args.pwm_chip {
        Some(chip) => Some(PwmServos::open(
            args,
            chip,
            dial_params.pulse_us(dial_params.zero_deg).round() as u16,
        )?),
        None => None,
    };
    if let Some(servos) = servo_out(&mut pwm, src.as_mut()) {
        // Attach both servos with the dial's pulse limits, pointers at zero tilt.
        for pin in [args.pitch_pin, args.roll_pin] {
            servos.attach(pin, dial_params.min_us as u16, dial_params.max_us as u16)?;
            servos.write_us(
                pin,
                dial_params.pulse_us(dial_params.zero_deg).round() as u16,
            )?;
        }
    }
    let lines = args.no_tui || !std::io::stdout().is_terminal();
    let mut view = if lines {
        None
    } else {
        Some(crate::live_view::LiveView::start([
            pitch_params,
            roll_params,
        ]))
    };
    let mut rate_window: std::collections::VecDeque<f64> = std::collections::VecDeque::new();
    let mut log = match &args.log {
        Some(p) => Some(
            LogWriter::create(
                p,
                LogUnits::Si,
                true,
                &[
                    "speed_m_s",
                    "roll_deg",
                    "pitch_deg",
                    "initialising",
                    "at_rest",
                    "accel_rejected",
                    "roll_sigma_deg",
                    "pitch_sigma_deg",
                    "gap_samples",
                ],
            )
            .with_context(|| format!("cannot create {}", p.display()))?,
        ),
        None => None,
    };
    let src_name = src.name();
    let mut last_flush = Instant::now();
    let (mut n, mut gaps, mut gap_samples) = (0u64, 0u64, 0u64);
    let mut latencies: Vec<f64> = Vec::new();
    let mut t_first: Option<f64> = None;
    let mut t_last = 0.0;
    let mut score = TruthScore::default();
    let result = (|| -> Result<()> {
        while let Some(r) = src.next(&stop)? {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            let line = r.line.unwrap_or(feed.summary().rows + 1);
            // The GNSS receiver's newest fix where there is one; else the source's speed unless
            // --no-speed, else a constant --speed-m-s.
            let speed = match gnss.as_mut() {
                Some((g, path)) => gnss_fix(g, path),
                None if mode.ignore_speed_column => mode.speed_m_s,
                None => r.speed_m_s.or(mode.speed_m_s),
            };
            // The one time policy (skips, gaps, resumptions), the calibration and the filter.
            let Some(dt) = feed.feed(r.t_s, &r.gyro, &r.accel, speed, line) else {
                continue;
            };
            if r.gap > 0 {
                gaps += 1;
                gap_samples += r.gap;
            }
            let filter = feed.filter();
            let q = filter.attitude();
            let e = EulerZyx::from_quaternion(&q);
            let st = filter.status();
            let (pp, pm) = pitch_dial.update(e.pitch_rad, dt);
            let (rp, rm) = roll_dial.update(e.roll_rad, dt);
            if let Some(servos) = servo_out(&mut pwm, src.as_mut()) {
                if pm {
                    servos.write_us(args.pitch_pin, dial_params.pulse_us(pp).round() as u16)?;
                }
                if rm {
                    servos.write_us(args.roll_pin, dial_params.pulse_us(rp).round() as u16)?;
                }
                if pm || rm {
                    latencies.push(r.arrived.elapsed().as_secs_f64() * 1e3);
                }
            }
            n += 1;
            let t0 = *t_first.get_or_insert(r.t_s);
            t_last = r.t_s;
            if let Some(truth) = &r.truth {
                score.add(r.t_s - t0, truth, &q);
            }
            if let Some(w) = log.as_mut() {
                let flag = |b: bool| if b { 1.0 } else { 0.0 };
                let truth = r.truth.map(|t| [t.w, t.i, t.j, t.k]);
                w.row(
                    r.t_s,
                    r.gyro.into(),
                    r.accel.into(),
                    truth,
                    &[
                        // With a receiver: its fix on the row where it arrived (NaN between).
                        if gnss.is_some() { speed } else { r.speed_m_s }.unwrap_or(f64::NAN),
                        e.roll_rad.to_degrees(),
                        e.pitch_rad.to_degrees(),
                        flag(st.initialising),
                        flag(st.at_rest),
                        flag(st.accel_rejected),
                        st.roll_sigma_rad.to_degrees(),
                        st.pitch_sigma_rad.to_degrees(),
                        r.gap as f64,
                    ],
                )?;
                if last_flush.elapsed() >= Duration::from_millis(500) {
                    w.flush()?;
                    last_flush = Instant::now();
                }
            }
            rate_window.push_back(r.t_s);
            while rate_window.front().is_some_and(|&t0| r.t_s - t0 > 1.0) {
                rate_window.pop_front();
            }
            if let Some(v) = view.as_mut() {
                let span = rate_window.back().copied().unwrap_or(0.0)
                    - rate_window.front().copied().unwrap_or(0.0);
                let state = crate::live_view::ViewState {
                    source: &src_name,
                    pitch_deg: e.pitch_rad.to_degrees(),
                    roll_deg: e.roll_rad.to_degrees(),
                    pitch_pointer: pp,
                    roll_pointer: rp,
                    rate_hz: if span > 0.0 {
                        (rate_window.len() - 1) as f64 / span
                    } else {
                        0.0
                    },
                    initialising: st.initialising,
                    at_rest: st.at_rest,
                    accel_rejected: st.accel_rejected,
                    sigma_deg: (
                        st.pitch_sigma_rad.to_degrees(),
                        st.roll_sigma_rad.to_degrees(),
                    ),
                    t_s: r.t_s,
                    speed_estimate_m_s: filter.speed_aided().and_then(|s| s.speed_estimate_m_s()),
                };
                if v.frame(&state)? {
                    break;
                }
            }
            if lines {
                use std::io::Write as _;
                // A reader that goes away (`| head`) ends the run as Ctrl-C does: the log is
                // closed, not cut.
                let written = writeln!(
                    std::io::stdout(),
                    "t={:.3} roll={:+.2}° pitch={:+.2}° dials={:.1}°/{:.1}°{}{}{}",
                    r.t_s,
                    e.roll_rad.to_degrees(),
                    e.pitch_rad.to_degrees(),
                    pp,
                    rp,
                    if st.at_rest { " rest" } else { "" },
                    if st.accel_rejected {
                        " acc-rejected"
                    } else {
                        ""
                    },
                    filter
                        .speed_aided()
                        .and_then(|s| s.speed_estimate_m_s())
                        .map(|v| format!(" speed≈{v:.1}m/s"))
                        .unwrap_or_default()
                );
                if written.is_err() {
                    break;
                }
            }
            if let Some(d) = args.duration {
                if r.t_s - t_first.unwrap_or(r.t_s) >= d {
                    break;
                }
            }
        }
        Ok(())
    })();
    drop(view.take());
    if let Some(w) = log.take() {
        w.finish().context("cannot finish the log")?;
    }
    let span = t_last - t_first.unwrap_or(t_last);
    let rate = if span > 0.0 {
        (n.saturating_sub(1)) as f64 / span
    } else {
        0.0
    };
    let summary = feed.summary();
    eprint!("{}", summary.report(&src_name));
    if summary.rows == 0 && args.replay.is_some() && result.is_ok() {
        anyhow::bail!("{src_name}: no data rows (the file has a header only)");
    }
    eprintln!("{}: {n} samples, {:.1} samples/s in device time, {gaps} dropouts ({gap_samples} samples missed)", src.name(), rate);
    if let Some(line) = score.summary() {
        eprintln!("{line}");
    }
    if let Some((g, path)) = &gnss {
        let c = g.counts();
        eprintln!(
            "{}: {} speed fixes, {} lines rejected",
            path.display(),
            c.fixes,
            c.rejected
        );
    }
    if !latencies.is_empty() {
        latencies.sort_by(f64::total_cmp);
        let pct = |p: f64| {
            latencies
                [((p * (latencies.len() - 1) as f64).round() as usize).min(latencies.len() - 1)]
        };
        eprintln!(
            "host latency, reply → servo command: median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
            pct(0.5),
            pct(0.99),
            pct(1.0)
        );
    }
    result
}
