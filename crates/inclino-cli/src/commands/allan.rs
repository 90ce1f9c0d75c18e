//! `inclino allan`: overlapping Allan deviation of each sensor axis of a (static) log.
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use inclino_core::STANDARD_GRAVITY_M_S2 as G;
use inclino_io::plot::{LineChart, Series};
use inclino_io::LogReader;
use inclino_sim::allan::{allan_deviation, noise_terms};
use serde_json::json;

/// Arguments of `inclino allan`.
#[derive(Debug, Args)]
pub struct AllanArgs {
    /// A log recorded at rest (SI columns).
    pub input: PathBuf,
    /// Write the Allan deviation curves as an SVG chart.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run `inclino allan`.
pub fn run(args: &AllanArgs) -> Result<()> {
    let reader = LogReader::open(&args.input)?;
    let mut cols: [Vec<f64>; 6] = Default::default();
    let (mut t_first, mut t_last) = (f64::NAN, f64::NAN);
    for row in reader {
        let r = row?;
        if !(r.gyro.iter().chain(r.accel.iter()).all(|v| v.is_finite()) && r.t_s.is_finite()) {
            continue;
        }
        if t_first.is_nan() {
            t_first = r.t_s;
        }
        t_last = r.t_s;
        for i in 0..3 {
            cols[i].push(r.gyro[i].to_degrees());
            cols[3 + i].push(r.accel[i] / G * 1e6);
        }
    }
    let n = cols[0].len();
    if n < 100 {
        bail!(
            "{}: {n} usable rows; the Allan deviation needs a long static log (minutes to hours)",
            args.input.display()
        );
    }
    let dt = (t_last - t_first) / (n - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        bail!("{}: time stamps do not increase", args.input.display());
    }
    let names = ["gx", "gy", "gz", "ax", "ay", "az"];
    let mut axes = Vec::new();
    let mut series = Vec::new();
    for (i, y) in cols.iter().enumerate() {
        let c = allan_deviation(y, dt, 10);
        let t = noise_terms(&c).context("no Allan curve")?;
        let gyro = i < 3;
        axes.push(if gyro {
            json!({"axis": names[i], "noise_density_deg_s_rt_hz": t.noise_density, "bias_instability_deg_s": t.bias_instability,
                   "bias_instability_deg_h": t.bias_instability * 3600.0, "bias_instability_tau_s": t.bias_instability_tau_s})
        } else {
            json!({"axis": names[i], "noise_density_ug_rt_hz": t.noise_density, "bias_instability_ug": t.bias_instability,
                   "bias_instability_tau_s": t.bias_instability_tau_s})
        });
        series.push((names[i], c));
    }
    if let Some(p) = &args.plot {
        LineChart {
            title: format!("Allan deviation of {}", args.input.display()),
            x_label: "cluster time τ (s)".into(),
            y_label: "Allan deviation: gyro (°/s), accelerometer (µg) ÷ 10⁴".into(),
            log_x: true,
            log_y: true,
            markers: false,
            series: series
                .iter()
                .map(|(name, c)| Series {
                    name: format!(
                        "{name} {}",
                        if name.starts_with('g') {
                            "(°/s)"
                        } else {
                            "(µg × 1e-4)"
                        }
                    ),
                    points: c
                        .tau_s
                        .iter()
                        .zip(&c.adev)
                        .map(|(&t, &a)| (t, if name.starts_with('a') { a * 1e-4 } else { a }))
                        .collect(),
                })
                .collect(),
        }
        .write(p, 900, 600)?;
    }
    if args.json {
        let out = json!({"file": args.input.display().to_string(), "rate_hz": 1.0 / dt, "duration_s": t_last - t_first, "axes": axes});
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{}: {n} samples at {:.3} Hz, {:.1} s\n",
            args.input.display(),
            1.0 / dt,
            t_last - t_first
        );
        println!("| axis | noise density | bias instability | at τ (s) |\n|---|---:|---:|---:|");
        for a in &axes {
            if let Some(nd) = a["noise_density_deg_s_rt_hz"].as_f64() {
                println!(
                    "| {} | {:.5} °/s/√Hz | {:.5} °/s ({:.1} °/h) | {:.1} |",
                    a["axis"].as_str().unwrap_or(""),
                    nd,
                    a["bias_instability_deg_s"].as_f64().unwrap_or(f64::NAN),
                    a["bias_instability_deg_h"].as_f64().unwrap_or(f64::NAN),
                    a["bias_instability_tau_s"].as_f64().unwrap_or(f64::NAN)
                );
            } else {
                println!(
                    "| {} | {:.1} µg/√Hz | {:.1} µg | {:.1} |",
                    a["axis"].as_str().unwrap_or(""),
                    a["noise_density_ug_rt_hz"].as_f64().unwrap_or(f64::NAN),
                    a["bias_instability_ug"].as_f64().unwrap_or(f64::NAN),
                    a["bias_instability_tau_s"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
        println!("\nnoise density = σ(τ = 1 s) on the −½ slope; bias instability = min σ / 0.664");
    }
    Ok(())
}
