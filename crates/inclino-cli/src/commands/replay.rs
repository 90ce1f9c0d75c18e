//! `inclino replay`: a log through a filter, the attitude to CSV.
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use inclino_io::attitude_csv::{AttitudeRow, AttitudeThread};
use inclino_io::output_file::{refuse_if_input, PendingOutput};
use inclino_io::{LogReader, LogUnits};

use super::CalibrationOption;
use crate::filter_choice::FilterChoice;
use inclino_runner::log_run::run_log;

/// Arguments of `inclino replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Input log (canonical CSV, optionally gzipped).
    pub input: PathBuf,
    /// Output CSV (`t_s,qw,qx,qy,qz,roll_deg,pitch_deg`); `-` for standard output.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    pub output: PathBuf,
    #[command(flatten)]
    pub filter: FilterChoice,
    #[command(flatten)]
    pub calibration: CalibrationOption,
    /// Append the filter's health flags and 1σ confidence after the fixed columns.
    #[arg(long)]
    pub with_status: bool,
}

/// The columns `--with-status` appends.
pub const STATUS_COLUMNS: [&str; 6] = [
    "initialising",
    "at_rest",
    "accel_rejected",
    "accel_weight",
    "roll_sigma_deg",
    "pitch_sigma_deg",
];

/// Run `inclino replay`.
pub fn run(args: &ReplayArgs) -> Result<()> {
    let spec = args.filter.spec()?;
    let calibration = args.calibration.load()?;
    // The output has no use for the truth columns.
    let reader = LogReader::open(&args.input)?.without_truth();
    if reader.units() == LogUnits::Raw && args.calibration.calibration.is_none() {
        eprintln!(
            "{}: raw sensor columns but no --calibration; treating them as rad/s and m/s²",
            args.input.display()
        );
    }
    // The output appears only when complete, and never over an input.
    let mut pending = None;
    let sink: Box<dyn Write + Send> = if args.output.as_os_str() == "-" {
        Box::new(std::io::stdout())
    } else {
        let inputs = std::iter::once(args.input.as_path())
            .chain(args.calibration.calibration.as_deref())
            .chain(args.filter.filter_config.as_deref());
        refuse_if_input(&args.output, inputs)?;
        let (file, p) = PendingOutput::create(&args.output)
            .with_context(|| format!("cannot create {}", args.output.display()))?;
        pending = Some(p);
        // The name says the format: `.gz` is gzipped.
        inclino_io::output_file::compressed_if_gz(file, &args.output)
    };
    let extra: &[&str] = if args.with_status {
        &STATUS_COLUMNS
    } else {
        &[]
    };
    // Three stages on their own threads: parsing (read-ahead), the filter (here), formatting.
    let mut out = AttitudeThread::spawn(sink, extra)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    let result = run_log(
        reader.read_ahead(4096),
        &spec,
        &calibration,
        inclino_runner::log_run::RunMode {
            // Only `--with-status` writes it.
            status: args.with_status,
            ..inclino_runner::RunMode::for_choice(&args.filter)
        },
        |step| {
            let q = step.attitude;
            let st = &step.status;
            let flag = |b: bool| if b { 1.0 } else { 0.0 };
            out.push(AttitudeRow {
                t_s: step.record.t_s,
                q: [q.w, q.i, q.j, q.k],
                extra: [
                    flag(st.initialising),
                    flag(st.at_rest),
                    flag(st.accel_rejected),
                    st.accel_weight,
                    st.roll_sigma_rad.to_degrees(),
                    st.pitch_sigma_rad.to_degrees(),
                ],
            })?;
            Ok(())
        },
    );
    // Whatever happened, what was computed is flushed.
    out.finish()
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    // A run that failed part-way keeps what it computed as OUT.partial; the output, if there
    // was one, stays as it was.
    let summary = match (result, pending) {
        (Ok(summary), Some(p)) => {
            p.commit()
                .with_context(|| format!("cannot write {}", args.output.display()))?;
            summary
        }
        (Ok(summary), None) => summary,
        (Err(e), p) => {
            let kept = p.and_then(|p| p.keep_as_partial().ok());
            let e = e.context(format!("{}", args.input.display()));
            return Err(match kept {
                Some(partial) => e.context(format!(
                    "what was computed before the error is in {}",
                    partial.display()
                )),
                None => e,
            });
        }
    };
    eprint!("{}", summary.report(&args.input.display().to_string()));
    Ok(())
}
