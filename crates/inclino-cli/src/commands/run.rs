//! `inclino run`: the instrument. Reads an MPU6050 (through a stock StandardFirmata Arduino, or
//! Linux i2c-dev), or a simulated or logged motion, runs the filter, drives the two servo dials
//! and logs everything.
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::Args;
use inclino_core::angles::EulerZyx;
use inclino_core::servo_dial::Dial;
use inclino_io::gnss_serial::GnssSpeedReader;
use inclino_io::{LogReader, LogUnits, LogWriter};
use inclino_mpu6050 as mpu6050;
use inclino_sim::scenario::{build, simulate, ScenarioOptions};
use inclino_sim::sensor::{Sensor, SensorProfile};

use inclino_instrument::firmata_source::FirmataSource;
use inclino_instrument::gnss::gnss_fix;
#[cfg(target_os = "linux")]
use inclino_instrument::i2c_source::LinuxI2cSource;
use inclino_instrument::pacer::Pacer;
use inclino_instrument::played::{ReplaySource, SimSource};
use inclino_instrument::pwm_servos::PwmServos;
use inclino_instrument::source::{Reading, ServoOut, Source};
use inclino_instrument::truth_score::TruthScore;

use super::CalibrationOption;
use crate::filter_choice::FilterChoice;
use crate::live_view::ViewAction;
use inclino_core::tilt_alarm::TiltAlarmParams;
use inclino_live::cab::{Cab, CabOptions};
use inclino_runner::log_run::SampleFeed;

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
    /// Serve the cab display (a phone-sized page, live) on this address; `--web` alone:
    /// 127.0.0.1:8080. Other devices reach it only at an address you name (0.0.0.0:8080 for a
    /// phone on the Raspberry Pi's Wi-Fi); the buttons need the token printed at start.
    #[arg(long, num_args = 0..=1, default_missing_value = "127.0.0.1:8080", value_name = "ADDR")]
    pub web: Option<String>,
    /// Tilt alarm: the roll warning threshold, ° (counted with the 1σ; see docs/hardware.md).
    #[arg(long, value_name = "DEG")]
    pub alarm_roll_deg: Option<f64>,
    /// Tilt alarm: the pitch warning threshold, °.
    #[arg(long, value_name = "DEG")]
    pub alarm_pitch_deg: Option<f64>,
    /// How long the angle must stay over a threshold before the alarm sounds, s.
    #[arg(long, default_value_t = 0.5, value_name = "S")]
    pub alarm_hold_s: f64,
    /// How far below the threshold the angle must come back to clear the alarm, °.
    #[arg(long, default_value_t = 2.0, value_name = "DEG")]
    pub alarm_hysteresis_deg: f64,
    /// A pin of the Firmata board driven high while the alarm sounds (a buzzer or an LED).
    #[arg(long, value_name = "PIN")]
    pub alarm_pin: Option<u8>,
    /// A Linux GPIO line driven high while the alarm sounds, `CHIP:LINE` (a Raspberry Pi 4:
    /// `/dev/gpiochip0:17` for GPIO17, pin 11; a Pi 5: `/dev/gpiochip4:17`).
    #[arg(long, value_name = "CHIP:LINE")]
    pub alarm_gpio: Option<String>,
    /// Live JSON lines (time, roll, pitch, 1σ, flags, alarm): `udp://HOST:PORT` or a serial
    /// port (repeatable).
    #[arg(long = "out", value_name = "URL")]
    pub json_out: Vec<String>,
    /// Live NMEA 0183 `XDR` pitch and roll (OpenCPN, Signal K): `udp://HOST:PORT` or a serial
    /// port, `PATH[@BAUD]` (4800 by default) (repeatable).
    #[arg(long = "nmea-out", value_name = "URL")]
    pub nmea_out: Vec<String>,
    /// Save each "level here" (the page's button, `l` in the live view) into this calibration
    /// profile's `[mount]` (the `--calibration` profile with its mount levelled there; it may be
    /// the same file), so the next run starts level.
    #[arg(long, value_name = "FILE.toml")]
    pub save_level: Option<PathBuf>,
    /// Keep the filter's gyro bias in this file: read at the start (so that a run switched on
    /// while driving starts from the bias of the last one), written every 30 s and at the end
    /// once the filter knows it (after a rest).
    #[arg(long, value_name = "FILE.toml")]
    pub keep_bias: Option<PathBuf>,
    /// Messages a second on each `--out` and `--nmea-out`, Hz.
    #[arg(long, default_value_t = 10.0, value_name = "HZ")]
    pub out_rate: f64,
    #[command(flatten)]
    pub dial: super::dial_face::DialOptions,
    #[command(flatten)]
    pub filter: FilterChoice,
    #[command(flatten)]
    pub calibration: CalibrationOption,
}

fn source(args: &RunArgs) -> Result<Box<dyn Source>> {
    if !(args.rate.is_finite() && args.rate > 0.0) {
        bail!("--rate must be a positive number of Hz, got {}", args.rate);
    }
    if let Some(p) = &args.port {
        return Ok(Box::new(FirmataSource::connect(
            p,
            args.rate,
            Box::new(|m| eprintln!("{m}")),
        )?));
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

/// The options that no source can make sense of, refused before anything is opened.
/// The alarm's Linux GPIO line (`--alarm-gpio`), if any.
struct AlarmGpio {
    #[cfg(target_os = "linux")]
    line: Option<inclino_io::gpio_line::GpioOutput>,
}

impl AlarmGpio {
    /// Drive it; a failure is reported, never the end of the run (the dials go on).
    fn set(&self, high: bool) {
        #[cfg(target_os = "linux")]
        if let Some(line) = &self.line {
            if let Err(e) = line.set(high) {
                eprintln!("alarm: {e}");
            }
        }
        #[cfg(not(target_os = "linux"))]
        let _ = high;
    }
}

fn open_alarm_gpio(args: &RunArgs) -> Result<AlarmGpio> {
    #[cfg(target_os = "linux")]
    {
        let line = match &args.alarm_gpio {
            Some(spec) => {
                let spec =
                    inclino_io::gpio_line::GpioSpec::parse(spec).map_err(anyhow::Error::msg)?;
                Some(inclino_io::gpio_line::GpioOutput::open(&spec).map_err(anyhow::Error::msg)?)
            }
            None => None,
        };
        Ok(AlarmGpio { line })
    }
    #[cfg(not(target_os = "linux"))]
    {
        if args.alarm_gpio.is_some() {
            bail!("--alarm-gpio needs Linux's GPIO character device");
        }
        Ok(AlarmGpio {})
    }
}

/// Write `calibration` with its mount levelled where the filter showed `roll0_deg`,
/// `pitch0_deg` into `path`; a failure is reported, never the end of the run.
fn save_level(
    path: &std::path::Path,
    calibration: &inclino_core::Calibration,
    roll0_deg: f64,
    pitch0_deg: f64,
) {
    let mount = calibration
        .mount
        .levelled_at(roll0_deg.to_radians(), pitch0_deg.to_radians());
    let levelled = inclino_core::Calibration {
        mount,
        ..*calibration
    };
    let body = format!(
        "# inclino run: levelled here (the filter showed roll {roll0_deg:+.2}°, pitch {pitch0_deg:+.2}°)\n{}",
        inclino_io::profile::ProfileFile::from_calibration(&levelled).to_toml()
    );
    match inclino_io::output_file::write_file(path, body) {
        Ok(()) => {
            let a = mount.angles();
            eprintln!(
                "level here: the mount (roll {:+.2}°, pitch {:+.2}°, yaw {:+.2}°) saved into {}",
                a.roll_rad.to_degrees(),
                a.pitch_rad.to_degrees(),
                a.yaw_rad.to_degrees(),
                path.display()
            );
        }
        Err(e) => eprintln!("level here: cannot save into {}: {e:#}", path.display()),
    }
}

/// The cab's outputs: the web display (its address and token printed), the alarm, the live
/// outputs.
fn open_cab(args: &RunArgs) -> Result<Cab> {
    let cab = Cab::open(&CabOptions {
        web: args.web.clone(),
        alarm: TiltAlarmParams {
            roll_deg: args.alarm_roll_deg.unwrap_or(f64::INFINITY),
            pitch_deg: args.alarm_pitch_deg.unwrap_or(f64::INFINITY),
            hysteresis_deg: args.alarm_hysteresis_deg,
            hold_s: args.alarm_hold_s,
            ..Default::default()
        },
        json_out: args.json_out.clone(),
        nmea_out: args.nmea_out.clone(),
        out_rate_hz: args.out_rate,
        ..Default::default()
    })?;
    if let Some(w) = cab.web() {
        eprintln!(
            "cab display: http://{}/  (buttons: http://{}/?token={})",
            w.local_addr(),
            w.local_addr(),
            w.token()
        );
    }
    Ok(cab)
}

fn check_args(args: &RunArgs) -> Result<()> {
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
    for (name, v) in [
        ("--alarm-roll-deg", args.alarm_roll_deg),
        ("--alarm-pitch-deg", args.alarm_pitch_deg),
    ] {
        if let Some(v) = v {
            if !(v > 0.0 && v <= 90.0) {
                bail!("{name} must be a threshold between 0 and 90°, got {v}");
            }
        }
    }
    if !(args.alarm_hold_s.is_finite() && args.alarm_hold_s >= 0.0) {
        bail!(
            "--alarm-hold-s must be 0 or more seconds, got {}",
            args.alarm_hold_s
        );
    }
    if !(args.alarm_hysteresis_deg.is_finite() && args.alarm_hysteresis_deg >= 0.0) {
        bail!(
            "--alarm-hysteresis-deg must be 0 or more degrees, got {}",
            args.alarm_hysteresis_deg
        );
    }
    if let Some(out) = &args.save_level {
        let inputs = args
            .replay
            .iter()
            .map(PathBuf::as_path)
            .chain(args.log.as_deref())
            .chain(args.filter.filter_config.as_deref());
        inclino_io::output_file::refuse_if_input(out, inputs)?;
    }
    if args.alarm_pin.is_some() && args.port.is_none() {
        bail!("--alarm-pin drives a pin of the Firmata board: give the board with --port");
    }
    if let Some(pin) = args.alarm_pin {
        if pin == args.pitch_pin || pin == args.roll_pin {
            bail!(
                "--alarm-pin {pin} is a servo's pin: choose another (the dials use D{} and D{})",
                args.pitch_pin,
                args.roll_pin
            );
        }
    }
    if args.alarm_gpio.is_some() && args.alarm_roll_deg.is_none() && args.alarm_pitch_deg.is_none()
    {
        bail!("--alarm-gpio needs a threshold: --alarm-roll-deg and/or --alarm-pitch-deg");
    }
    if args.alarm_pin.is_some() && args.alarm_roll_deg.is_none() && args.alarm_pitch_deg.is_none() {
        bail!("--alarm-pin needs a threshold: --alarm-roll-deg and/or --alarm-pitch-deg");
    }
    if args.filter.offline {
        bail!(
            "--offline needs the whole log: use it with `inclino replay` or `evaluate`, not `run`"
        );
    }
    Ok(())
}

/// The GNSS receiver of `--gnss`, for a filter that takes a speed.
fn open_gnss<'a>(
    args: &'a RunArgs,
    spec: &inclino_runner::FilterSpec,
) -> Result<Option<(GnssSpeedReader, &'a std::path::Path)>> {
    Ok(match &args.gnss {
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
    })
}

/// The live log of `--log`: the canonical columns, then what the instrument showed.
fn open_log(args: &RunArgs) -> Result<Option<LogWriter>> {
    Ok(match &args.log {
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
                    "temp_c",
                ],
            )
            .with_context(|| format!("cannot create {}", p.display()))?,
        ),
        None => None,
    })
}

/// What a run counted, for its closing report.
#[derive(Default)]
struct Tally {
    /// Samples fed to the filter.
    n: u64,
    /// Dropouts of the source, and the samples they missed.
    gaps: u64,
    gap_samples: u64,
    /// Host latency from a reply's arrival to its servo command, ms.
    latencies: Vec<f64>,
    /// The first and last time stamps, s.
    t_first: Option<f64>,
    t_last: f64,
    /// The dials against the source's truth.
    score: TruthScore,
}

impl Tally {
    /// The closing lines on standard error: rate and dropouts, the score, the GNSS counts, the
    /// latency.
    fn report(&mut self, src_name: &str, gnss: Option<(&GnssSpeedReader, &std::path::Path)>) {
        let span = self.t_last - self.t_first.unwrap_or(self.t_last);
        let rate = if span > 0.0 {
            (self.n.saturating_sub(1)) as f64 / span
        } else {
            0.0
        };
        eprintln!(
            "{src_name}: {} samples, {rate:.1} samples/s in device time, {} dropouts ({} samples missed)",
            self.n, self.gaps, self.gap_samples
        );
        if let Some(line) = self.score.summary() {
            eprintln!("{line}");
        }
        if let Some((g, path)) = gnss {
            let c = g.counts();
            eprintln!(
                "{}: {} speed fixes, {} lines rejected",
                path.display(),
                c.fixes,
                c.rejected
            );
        }
        if !self.latencies.is_empty() {
            self.latencies.sort_by(f64::total_cmp);
            let pct = |p: f64| {
                self.latencies[((p * (self.latencies.len() - 1) as f64).round() as usize)
                    .min(self.latencies.len() - 1)]
            };
            eprintln!(
                "host latency, reply → servo command: median {:.3} ms, p99 {:.3} ms, max {:.3} ms",
                pct(0.5),
                pct(0.99),
                pct(1.0)
            );
        }
    }
}

/// Whether the run goes on after a sample.
enum Flow {
    Go,
    Stop,
}

/// What a run holds while it runs: the filter, the outputs, the views and the tallies.
struct Instrument<'a> {
    args: &'a RunArgs,
    calibration: inclino_core::Calibration,
    feed: SampleFeed,
    mode: inclino_runner::RunMode,
    gnss: Option<(GnssSpeedReader, &'a std::path::Path)>,
    dial_params: inclino_core::servo_dial::DialParams,
    pitch_dial: Dial,
    roll_dial: Dial,
    pwm: Option<PwmServos>,
    cab: Cab,
    alarm_gpio: AlarmGpio,
    view: Option<crate::live_view::LiveView>,
    lines: bool,
    rate_window: std::collections::VecDeque<f64>,
    log: Option<LogWriter>,
    src_name: String,
    last_flush: Instant,
    tally: Tally,
    bell_at_s: f64,
    /// When the gyro bias was last kept (`--keep-bias`), device time, s.
    bias_kept_at_s: Option<f64>,
}

impl Instrument<'_> {
    /// One reading of `src`: the filter, the cab, the dials, the log and the views.
    fn sample(&mut self, src: &mut dyn Source, r: Reading) -> Result<Flow> {
        let line = r.line.unwrap_or(self.feed.summary().rows + 1);
        // The GNSS receiver's newest fix where there is one; else the source's speed unless
        // --no-speed, else a constant --speed-m-s.
        let speed = match self.gnss.as_mut() {
            Some((g, path)) => gnss_fix(g, path, &mut |m| eprintln!("{m}")),
            None if self.mode.ignore_speed_column => self.mode.speed_m_s,
            None => r.speed_m_s.or(self.mode.speed_m_s),
        };
        // The one time policy (skips, gaps, resumptions), the calibration and the filter.
        let Some(dt) = self
            .feed
            .feed_at(r.t_s, &r.gyro, &r.accel, r.temp_c, speed, line)
        else {
            return Ok(Flow::Go);
        };
        if r.gap > 0 {
            self.tally.gaps += 1;
            self.tally.gap_samples += r.gap;
        }
        let filter = self.feed.filter();
        let q = filter.attitude();
        let e = EulerZyx::from_quaternion(&q);
        let st = filter.status();
        let speed_estimate_m_s = filter.speed_aided().and_then(|s| s.speed_estimate_m_s());
        self.rate_window.push_back(r.t_s);
        while self.rate_window.front().is_some_and(|&t0| r.t_s - t0 > 1.0) {
            self.rate_window.pop_front();
        }
        let span = self.rate_window.back().copied().unwrap_or(0.0)
            - self.rate_window.front().copied().unwrap_or(0.0);
        let rate_hz = if span > 0.0 {
            (self.rate_window.len() - 1) as f64 / span
        } else {
            0.0
        };
        // The cab: the "level here" zero, the peaks, the alarm and the live outputs.
        let shown = self.cab.update(
            r.t_s,
            dt,
            e.roll_rad.to_degrees(),
            e.pitch_rad.to_degrees(),
            &st,
            rate_hz,
            self.tally.gaps,
            &self.src_name,
        );
        if shown.alarm_changed {
            if let (Some(pin), Some(out)) = (self.args.alarm_pin, src.digital_out()) {
                out.write_pin(pin, shown.alarm)?;
            }
            self.alarm_gpio.set(shown.alarm);
        }
        if shown.alarm && (shown.alarm_changed || r.t_s - self.bell_at_s >= 2.0) {
            // The terminal bell, every 2 s while the alarm sounds.
            eprint!("\x07");
            self.bell_at_s = r.t_s;
        }
        let (pp, pm) = self.pitch_dial.update(shown.pitch_deg.to_radians(), dt);
        let (rp, rm) = self.roll_dial.update(shown.roll_deg.to_radians(), dt);
        if let Some(servos) = servo_out(&mut self.pwm, &mut *src) {
            if pm {
                servos.write_us(
                    self.args.pitch_pin,
                    self.dial_params.pulse_us(pp).round() as u16,
                )?;
            }
            if rm {
                servos.write_us(
                    self.args.roll_pin,
                    self.dial_params.pulse_us(rp).round() as u16,
                )?;
            }
            if pm || rm {
                self.tally
                    .latencies
                    .push(r.arrived.elapsed().as_secs_f64() * 1e3);
            }
        }
        self.tally.n += 1;
        let t0 = *self.tally.t_first.get_or_insert(r.t_s);
        self.tally.t_last = r.t_s;
        if let Some(truth) = &r.truth {
            self.tally.score.add(r.t_s - t0, truth, &q);
        }
        self.write_log(&r, speed, &e, &st)?;
        if let Flow::Stop = self.show(r.t_s, &shown, (pp, rp), rate_hz, &st, speed_estimate_m_s)? {
            return Ok(Flow::Stop);
        }
        if let (Some((roll0, pitch0)), Some(path)) =
            (self.cab.take_levelled(), &self.args.save_level)
        {
            save_level(path, &self.calibration, roll0, pitch0);
        }
        if let Some(path) = &self.args.keep_bias {
            let since = self.bias_kept_at_s.map_or(f64::INFINITY, |t| r.t_s - t);
            if since >= KEEP_BIAS_EVERY_S && keep_bias(path, self.feed.filter()) {
                self.bias_kept_at_s = Some(r.t_s);
            }
        }
        if let Some(d) = self.args.duration {
            if r.t_s - self.tally.t_first.unwrap_or(r.t_s) >= d {
                return Ok(Flow::Stop);
            }
        }
        Ok(Flow::Go)
    }

    /// The live view's frame (and its keys) or the text line of this reading.
    fn show(
        &mut self,
        t_s: f64,
        shown: &inclino_live::cab::CabFrame,
        (pp, rp): (f64, f64),
        rate_hz: f64,
        st: &inclino_core::FilterStatus,
        speed_estimate_m_s: Option<f64>,
    ) -> Result<Flow> {
        if let Some(v) = self.view.as_mut() {
            let peaks = self.cab.peaks();
            let state = crate::live_view::ViewState {
                source: &self.src_name,
                pitch_deg: shown.pitch_deg,
                roll_deg: shown.roll_deg,
                pitch_pointer: pp,
                roll_pointer: rp,
                rate_hz,
                alarm: shown.alarm,
                peaks_deg: (peaks.roll_deg, peaks.pitch_deg),
                initialising: st.initialising,
                at_rest: st.at_rest,
                accel_rejected: st.accel_rejected,
                sigma_deg: (
                    st.pitch_sigma_rad.to_degrees(),
                    st.roll_sigma_rad.to_degrees(),
                ),
                t_s,
                speed_estimate_m_s,
            };
            match v.frame(&state)? {
                ViewAction::Quit => return Ok(Flow::Stop),
                ViewAction::LevelHere => self.cab.level_here(),
                ViewAction::ResetPeaks => self.cab.reset_peaks(),
                ViewAction::None => {}
            }
        }
        if self.lines {
            use std::io::Write as _;
            // A reader that goes away (`| head`) ends the run as Ctrl-C does: the log is
            // closed, not cut.
            let written = writeln!(
                std::io::stdout(),
                "t={:.3} roll={:+.2}° pitch={:+.2}° dials={:.1}°/{:.1}°{}{}{}{}",
                t_s,
                shown.roll_deg,
                shown.pitch_deg,
                pp,
                rp,
                if shown.alarm { " ALARM" } else { "" },
                if st.at_rest { " rest" } else { "" },
                if st.accel_rejected {
                    " acc-rejected"
                } else {
                    ""
                },
                speed_estimate_m_s
                    .map(|v| format!(" speed≈{v:.1}m/s"))
                    .unwrap_or_default()
            );
            if written.is_err() {
                return Ok(Flow::Stop);
            }
        }
        Ok(Flow::Go)
    }

    /// The live log's row of this reading: the canonical columns, then what the instrument
    /// showed (flushed every 0.5 s).
    fn write_log(
        &mut self,
        r: &Reading,
        speed: Option<f64>,
        e: &EulerZyx,
        st: &inclino_core::FilterStatus,
    ) -> Result<()> {
        let Some(w) = self.log.as_mut() else {
            return Ok(());
        };
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let truth = r.truth.map(|t| [t.w, t.i, t.j, t.k]);
        w.row(
            r.t_s,
            r.gyro.into(),
            r.accel.into(),
            truth,
            &[
                // With a receiver: its fix on the row where it arrived (NaN between).
                if self.gnss.is_some() {
                    speed
                } else {
                    r.speed_m_s
                }
                .unwrap_or(f64::NAN),
                e.roll_rad.to_degrees(),
                e.pitch_rad.to_degrees(),
                flag(st.initialising),
                flag(st.at_rest),
                flag(st.accel_rejected),
                st.roll_sigma_rad.to_degrees(),
                st.pitch_sigma_rad.to_degrees(),
                r.gap as f64,
                r.temp_c.unwrap_or(f64::NAN),
            ],
        )?;
        if self.last_flush.elapsed() >= Duration::from_millis(500) {
            w.flush()?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }
}

/// How often `--keep-bias` writes its file, s of device time.
const KEEP_BIAS_EVERY_S: f64 = 30.0;

/// Start the filter from the gyro bias kept by the last run (`--keep-bias`), if there is one.
fn restore_kept_bias(path: &std::path::Path, feed: &mut SampleFeed, filter: &str) -> Result<()> {
    let Some(kept) = inclino_runner::bias_memory::KeptBias::load(path)? else {
        eprintln!(
            "{}: no kept gyro bias yet (it is written after a rest)",
            path.display()
        );
        return Ok(());
    };
    if kept.restore(feed.filter_mut()) {
        let b = kept.gyro_bias_rad_s.map(f64::to_degrees);
        eprintln!(
            "{}: starting from the kept gyro bias ({:+.3}, {:+.3}, {:+.3}) °/s",
            path.display(),
            b[0],
            b[1],
            b[2]
        );
    } else {
        eprintln!(
            "warning: --keep-bias: the {filter} filter does not estimate a gyro bias; the file is \
             not used"
        );
    }
    Ok(())
}

/// Write the filter's gyro bias to `path` if it knows it; whether it did (tried: a failed write
/// is a warning, and the instrument goes on to try again at the next interval).
fn keep_bias(path: &std::path::Path, filter: &dyn inclino_core::Filter) -> bool {
    let Some(kept) = inclino_runner::bias_memory::KeptBias::of(filter) else {
        return false;
    };
    if let Err(e) = kept.save(path) {
        eprintln!("warning: --keep-bias: {e:#}");
    }
    true
}

/// Run `inclino run`.
pub fn run(args: &RunArgs) -> Result<()> {
    check_args(args)?;
    let mut spec = match args.gnss {
        Some(_) => args
            .filter
            .spec_with(&inclino_runner::filter_choice::GNSS_SPEED_DEFAULTS)?,
        None => args.filter.spec()?,
    };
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
    let gnss = open_gnss(args, &spec)?;
    let mut feed = SampleFeed::new(spec.build(), &calibration);
    if let Some(path) = &args.keep_bias {
        restore_kept_bias(path, &mut feed, &spec.name)?;
    }
    let mode = inclino_runner::RunMode::for_choice(&args.filter);
    let dial_params = args.dial.params()?;
    let pitch_params = args.dial.params_for(super::dial_face::Axis::Pitch)?;
    let roll_params = args.dial.params_for(super::dial_face::Axis::Roll)?;
    let (pitch_dial, roll_dial) = (Dial::new(pitch_params), Dial::new(roll_params));
    let mut pwm = match &args.pwm_chip {
        Some(chip) => Some(PwmServos::open(
            chip,
            [
                (args.pitch_pin, args.pitch_pwm),
                (args.roll_pin, args.roll_pwm),
            ],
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
    let cab = open_cab(args)?;
    let alarm_gpio = open_alarm_gpio(args)?;
    if let (Some(pin), Some(out)) = (args.alarm_pin, src.digital_out()) {
        out.attach_output(pin)?;
    }
    let lines = args.no_tui || !std::io::stdout().is_terminal();
    let view = if lines {
        None
    } else {
        Some(crate::live_view::LiveView::start([
            pitch_params,
            roll_params,
        ]))
    };
    let log = open_log(args)?;
    let src_name = src.name();
    let mut run = Instrument {
        args,
        calibration,
        feed,
        mode,
        gnss,
        dial_params,
        pitch_dial,
        roll_dial,
        pwm,
        cab,
        alarm_gpio,
        view,
        lines,
        rate_window: std::collections::VecDeque::new(),
        log,
        src_name,
        last_flush: Instant::now(),
        tally: Tally::default(),
        bell_at_s: f64::NEG_INFINITY,
        bias_kept_at_s: None,
    };
    let result = (|| -> Result<()> {
        while let Some(r) = src.next(&stop)? {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            if let Flow::Stop = run.sample(src.as_mut(), r)? {
                break;
            }
        }
        Ok(())
    })();
    let Instrument {
        mut view,
        mut log,
        feed,
        src_name,
        mut tally,
        gnss,
        cab,
        ..
    } = run;
    drop(view.take());
    if let Some(path) = &args.keep_bias {
        keep_bias(path, feed.filter());
    }
    if let Some(w) = log.take() {
        w.finish().context("cannot finish the log")?;
    }
    let summary = feed.final_summary(&spec);
    eprint!("{}", summary.report(&src_name));
    // (The instrument says what it made of its speed input, right or wrong.)
    if let Some(k) = summary.speed_scale.filter(|k| !k.suspect) {
        eprintln!("{}", k.line(&src_name));
    }
    if summary.rows == 0 && args.replay.is_some() && result.is_ok() {
        anyhow::bail!("{src_name}: no data rows (the file has a header only)");
    }
    tally.report(&src_name, gnss.as_ref().map(|(g, p)| (g, *p)));
    for line in cab.reports() {
        eprintln!("{line}");
    }
    result
}
