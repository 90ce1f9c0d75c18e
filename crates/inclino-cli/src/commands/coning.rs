//! `inclino coning`: the accuracy study of strapdown algorithms under coning (seed document 2),
//! and `inclino coning drift`: one run of one algorithm.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use inclino_plot::{LineChart, Series};
use inclino_sim::coning::Coning;
use inclino_sim::coning_study::{
    drift_run, effective_coefficient, study, Algorithm, AlgorithmResult, StudyGrid, ROUNDOFF_FLOORS,
};
use serde_json::json;

/// Arguments of `inclino coning`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct ConingArgs {
    #[command(subcommand)]
    pub command: Option<ConingCommand>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write SVG plots into this folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Only these algorithms (comma-separated names); default: all.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    pub algorithms: Vec<String>,
}

/// `inclino coning` subcommands.
#[derive(Debug, Subcommand)]
pub enum ConingCommand {
    /// One run of one algorithm from the exact start; prints the final attitude error.
    Drift(DriftArgs),
}

/// Arguments of `inclino coning drift`.
#[derive(Debug, Args)]
pub struct DriftArgs {
    /// Algorithm name (increment algorithm or rate integrator).
    #[arg(long, value_name = "NAME")]
    pub alg: String,
    /// Cone half-angle, degrees (0 < A < 90).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub amplitude_deg: f64,
    /// Coning frequency, Hz.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub freq_hz: f64,
    /// Gyro sample rate, Hz (an N-sample algorithm updates every N/R).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub rate_hz: f64,
    /// Length of the run, s (whole updates only).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = crate::number_arg::finite)]
    pub duration: f64,
    /// Do not re-normalise the quaternion / re-orthonormalise the DCM after each update.
    #[arg(long)]
    pub no_normalise: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

fn parse_algorithm(name: &str) -> Result<Algorithm> {
    Algorithm::from_name(name).with_context(|| {
        format!(
            "unknown algorithm `{name}`; valid algorithms: {}",
            Algorithm::names().join(", ")
        )
    })
}

fn positive(name: &str, v: f64) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{name} must be a positive number, got {v}");
    }
    Ok(())
}

fn run_drift(a: &DriftArgs) -> Result<()> {
    let alg = parse_algorithm(&a.alg)?;
    if !(a.amplitude_deg.is_finite() && a.amplitude_deg > 0.0 && a.amplitude_deg < 90.0) {
        bail!(
            "--amplitude-deg must be between 0 and 90 degrees (exclusive), got {}",
            a.amplitude_deg
        );
    }
    positive("--freq-hz", a.freq_hz)?;
    positive("--rate-hz", a.rate_hz)?;
    positive("--duration", a.duration)?;
    // rv1 runs about 6 M steps a second on a 2-core machine: well under a minute of work.
    const MOST_STEPS: f64 = 1e8;
    if a.rate_hz * a.duration > MOST_STEPS {
        bail!(
            "--rate-hz × --duration is {:.3e} steps: at most {MOST_STEPS:.0e}; lower the rate or shorten the run",
            a.rate_hz * a.duration
        );
    }
    let coning = Coning::new(a.amplitude_deg.to_radians(), a.freq_hz);
    let r = drift_run(alg, &coning, a.rate_hz, a.duration, !a.no_normalise);
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "{}: {} updates to t = {} s; reference-frame error [{:.6e}, {:.6e}, {:.6e}] rad, |error| = {:.6e} rad, orthogonality error {:.3e}",
            alg.name(),
            r.updates,
            r.end_time_s,
            r.error_rad[0],
            r.error_rad[1],
            r.error_rad[2],
            r.error_norm_rad,
            r.orthogonality_error
        );
    }
    Ok(())
}

fn results(algs: &[Algorithm], grid: &StudyGrid) -> Vec<AlgorithmResult> {
    let mut out: Vec<Option<AlgorithmResult>> = vec![None; algs.len()];
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|s| {
        for (w, chunk) in out
            .chunks_mut(algs.len().div_ceil(workers).max(1))
            .enumerate()
        {
            let base = w * algs.len().div_ceil(workers).max(1);
            s.spawn(move || {
                for (i, slot) in chunk.iter_mut().enumerate() {
                    *slot = Some(study(algs[base + i], grid));
                }
            });
        }
    });
    out.into_iter().flatten().collect()
}

fn fmt_opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "–".into())
}

fn table(rs: &[AlgorithmResult]) -> String {
    let mut s = String::from(
        "| algorithm | N | order n2 | ± | c2 | published c2 | c2 − published | c4 | n4 | Ω exponent | M used |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
    );
    for r in rs {
        let dev = r
            .published_coefficient
            .map(|p| (r.coefficient - p) / p * 100.0);
        s += &format!(
            "| {} | {} | {:.4} | {} | {:.7e} | {} | {} | {:.5e} | {:.3} | {:.5} | {} |\n",
            r.name,
            r.samples_per_update,
            r.order,
            fmt_opt(
                r.sin2_fit.as_ref().map(|p| p.exponent_uncertainty),
                |v| format!("{v:.0e}")
            ),
            r.coefficient,
            fmt_opt(r.published_coefficient, |v| format!("{v:.7e}")),
            fmt_opt(dev, |v| format!("{v:+.4} %")),
            r.c4,
            r.n4,
            r.omega_exponent,
            r.sin2_fit
                .as_ref()
                .map(|p| format!("{:?}", p.m_used))
                .unwrap_or_default(),
        );
    }
    s
}

fn plots(dir: &Path, rs: &[AlgorithmResult]) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut written = Vec::new();
    // Drift vs ΩT, log-log: the slope is the order. One chart per family.
    let families: [(&str, &[&str]); 4] = [
        ("one_and_two_sample", &["rv1", "rv1p", "rv2", "rv2p"]),
        (
            "three_and_four_sample",
            &["rv3p", "rv3", "rv3y", "rv4p", "rv4"],
        ),
        (
            "rv2_extensions",
            &["rv2", "rv2dc", "rv2s3", "rv2x3", "rv2x4"],
        ),
        (
            "rate_integrators",
            &[
                "eul", "expr", "qeul", "heun", "cn", "expt", "exptc", "qrk4", "crk4",
            ],
        ),
    ];
    for (file, names) in families {
        let series: Vec<Series> = rs
            .iter()
            .filter(|r| names.contains(&r.name))
            .map(|r| Series {
                name: format!("{} (n2 = {:.2})", r.name, r.order),
                points: r
                    .sin2_series
                    .iter()
                    .copied()
                    .filter(|p| p.1.abs() > ROUNDOFF_FLOORS[1])
                    .collect(),
            })
            .collect();
        if series.is_empty() {
            continue;
        }
        let p = dir.join(format!("drift_vs_omega_t_{file}.svg"));
        LineChart {
            title: format!("Coning drift, small amplitude: {}", names.join(", ")),
            x_label: "ΩT, update interval × coning frequency (rad)".into(),
            y_label: "|ε_x| / (Ω sin²a)  (dimensionless)".into(),
            log_x: true,
            log_y: true,
            markers: true,
            series,
        }
        .write(&p, 900, 600)?;
        written.push(p);
    }
    // c_eff vs amplitude for the rv2 family at M = 24.
    let m = 24;
    let amps = [0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 60.0];
    let series: Vec<Series> = ["rv2", "rv2dc", "rv2s3", "rv2x3", "rv2x4"]
        .iter()
        .filter_map(|n| Algorithm::from_name(n))
        .map(|alg| Series {
            name: alg.name().into(),
            points: amps
                .iter()
                .map(|&a: &f64| {
                    (
                        a,
                        effective_coefficient(alg, a.to_radians(), m, 4.0) * 960.0,
                    )
                })
                .collect(),
        })
        .collect();
    let p = dir.join("c_eff_vs_amplitude_rv2_family.svg");
    LineChart {
        title: format!("Effective coefficient of the rv2 family vs cone half-angle (M = {m})"),
        x_label: "cone half-angle a (deg)".into(),
        y_label: "c_eff × 960  (c_eff = ε_x / (Ω sin²a (ΩT)⁴))".into(),
        log_x: false,
        log_y: false,
        markers: true,
        series,
    }
    .write(&p, 900, 600)?;
    written.push(p);
    Ok(written)
}

/// Run `inclino coning`.
pub fn run(args: &ConingArgs) -> Result<()> {
    if let Some(ConingCommand::Drift(d)) = &args.command {
        return run_drift(d);
    }
    let algs: Vec<Algorithm> = if args.algorithms.is_empty() {
        Algorithm::all()
    } else {
        args.algorithms
            .iter()
            .map(|n| parse_algorithm(n))
            .collect::<Result<_>>()?
    };
    let grid = StudyGrid::default();
    let rs = results(&algs, &grid);
    let written = match &args.plot {
        Some(dir) => plots(dir, &rs)?,
        None => Vec::new(),
    };
    if args.json {
        let algorithms: Vec<_> = rs
            .iter()
            .map(|r| {
                json!({
                    "name": r.name, "samples_per_update": r.samples_per_update,
                    "order": r.order, "coefficient": r.coefficient, "c4": r.c4, "n4": r.n4,
                    "omega_exponent": r.omega_exponent,
                    "expected_order": r.expected_order, "published_coefficient": r.published_coefficient,
                    "sin2_fit": r.sin2_fit, "sin4_fit": r.sin4_fit,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({"grid": grid, "algorithms": algorithms}))?
        );
    } else {
        println!(
            "Coning drift model: ε_x/Ω = c2 sin²a (ΩT)^n2 + c4 sin⁴a (ΩT)^n4 + …  (T = update interval, reference-frame error)\n"
        );
        println!(
            "Grid: sin²a term from a = {:?}°, sin⁴a term from a = {:?}°, M (updates per period) from {:?}; Ω exponent from f = {:?} Hz at M = 24, a = 5°.\n",
            grid.small_amplitudes_deg, grid.large_amplitudes_deg, grid.m_values, grid.check_freqs_hz
        );
        print!("{}", table(&rs));
        println!("\n± = difference of the last two Richardson levels of the order (fit residual).");
        for p in written {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}
