//! `inclino`: MEMS-IMU inclinometer and attitude-estimation tools. Thin: parses arguments and
//! wires the library crates together.
mod commands;
mod filter_choice;
mod live_view;
use inclino_runner::number_arg;
mod progress;

use clap::{Parser, Subcommand};

/// Tilt (pitch and roll) from a MEMS IMU on a moving base.
#[derive(Debug, Parser)]
#[command(name = "inclino", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Replay a built-in real recording through the seed's filter and print its accuracy.
    Demo(commands::demo::DemoArgs),
    /// Run a log through a filter and write the attitude as CSV.
    Replay(commands::replay::ReplayArgs),
    /// Score a filter on logs with truth (BROAD inclination metric).
    Evaluate(commands::evaluate::EvaluateArgs),
    /// Accuracy study of strapdown attitude algorithms under coning (order and coefficient).
    Coning(commands::coning::ConingArgs),
    /// Simulate a scenario through the MPU6050 error model into a log.
    Simulate(commands::simulate::SimulateArgs),
    /// Allan deviation of each sensor axis of a static log: noise density and bias instability.
    Allan(commands::allan::AllanArgs),
    /// The seed's experiments: the static drift test and the moving-vehicle test.
    Experiment(commands::experiment::ExperimentArgs),
    /// Inclination RMSE of several filters on several logs (files × filters table).
    Compare(commands::compare::CompareArgs),
    /// Find the filter parameters that minimise the mean inclination RMSE over logs.
    Tune(commands::tune::TuneArgs),
    /// List the filters and their parameters.
    Filters(FiltersArgs),
    /// Estimate a calibration profile (K, U_a0, R, U_ω0) from static poses and rotations.
    Calibrate(commands::calibrate::CalibrateArgs),
    /// Measure how the sensor sits in the vehicle (its roll and pitch) from logs at rest.
    Level(commands::level::LevelArgs),
    /// The instrument: read the IMU (Firmata Arduino, Linux I2C, simulation or a log), drive the dials.
    Run(Box<commands::run::RunArgs>),
    /// Draw a printable dial face (SVG) matching the servo mapping.
    DialFace(commands::dial_face::DialFaceArgs),
}

/// A reader that goes away (`inclino coning | head`) is not an error of ours: `print!` panics on
/// the broken pipe, so end quietly the way a Unix tool killed by SIGPIPE does (status 141).
fn quiet_on_broken_pipe() {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default_hook(info);
    }));
}

/// The error and its causes on one line, `outer: inner`, leaving out a cause that the message
/// before it already ends with (the io errors carry their OS message in their own text too).
fn error_text(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.ends_with(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg
}

/// `inclino filters`.
#[derive(Debug, clap::Args)]
struct FiltersArgs {
    /// Print the parameter tables as Markdown (the ones in docs/filters.md).
    #[arg(long)]
    markdown: bool,
}

/// Help and version as clap prints them; an argument error on one line, as every other error,
/// with status 1.
fn exit_on_arguments(e: clap::Error) -> ! {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        std::process::exit(
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                1
            } else {
                0
            },
        );
    }
    let text = e.render().to_string();
    // The first paragraph (a message, and the list it introduces), on one line.
    let first: Vec<&str> = text
        .lines()
        .map(str::trim)
        .skip_while(|l| l.is_empty())
        .take_while(|l| !l.is_empty())
        .collect();
    let first = first.join(" ");
    let first = first.trim_start_matches("error: ");
    let tip = text
        .lines()
        .map(str::trim)
        .find_map(|l| l.strip_prefix("tip: "))
        .map(|t| format!(" ({t})"))
        .unwrap_or_default();
    eprintln!("inclino: error: {first}{tip}; see `inclino --help` or `inclino COMMAND --help`");
    std::process::exit(1);
}

fn main() {
    quiet_on_broken_pipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => exit_on_arguments(e),
    };
    let result = match &cli.command {
        Command::Demo(a) => commands::demo::run(a),
        Command::Replay(a) => commands::replay::run(a),
        Command::Evaluate(a) => commands::evaluate::run(a),
        Command::Coning(a) => commands::coning::run(a),
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Allan(a) => commands::allan::run(a),
        Command::Experiment(a) => commands::experiment::run(a),
        Command::Compare(a) => commands::compare::run(a),
        Command::Tune(a) => commands::tune::run(a),
        Command::Calibrate(a) => commands::calibrate::run(a),
        Command::Level(a) => commands::level::run(a),
        Command::Run(a) => commands::run::run(a),
        Command::DialFace(a) => commands::dial_face::run(a),
        Command::Filters(a) => {
            if a.markdown {
                print!("{}", filter_choice::filters_markdown());
            } else {
                print!("{}", filter_choice::filters_text());
            }
            Ok(())
        }
    };
    if let Err(e) = result {
        let broken_pipe = e.chain().any(|c| {
            c.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
        });
        if broken_pipe {
            std::process::exit(141);
        }
        eprintln!("inclino: error: {}", error_text(&e));
        std::process::exit(1);
    }
}
