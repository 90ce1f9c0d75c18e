//! `inclino allan`: overlapping Allan deviation of each sensor axis of a (static) log.
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use inclino_core::STANDARD_GRAVITY_M_S2 as G;
use inclino_io::LogReader;
use inclino_plot::{LineChart, Series};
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
    let name = args.input.display();
    // Every usable row: finite, within a sensor's range, its time after the previous row's.
    let mut rows: Vec<(u64, f64, [f64; 6])> = Vec::new();
    let (mut skipped, mut first_skipped) = (0u64, None);
    for row in reader {
        let r = row?;
        let sample = inclino_core::ImuSample::new(r.gyro, r.accel);
        let after = rows.last().is_none_or(|&(_, t, _)| r.t_s > t);
        if !(r.t_s.is_finite() && after && sample.is_finite() && sample.is_plausible()) {
            skipped += 1;
            first_skipped.get_or_insert(r.line);
            continue;
        }
        let mut v = [0.0; 6];
        for i in 0..3 {
            v[i] = r.gyro[i].to_degrees();
            v[3 + i] = r.accel[i] / G * 1e6;
        }
        rows.push((r.line, r.t_s, v));
    }
    if let Some(line) = first_skipped {
        eprintln!(
            "inclino: warning: {name}: {skipped} rows skipped (time not after the previous row's, or sensor values not finite or beyond range; the first on line {line})"
        );
    }
    let rows = unbroken_part(&rows, &name.to_string());
    let n = rows.len();
    if n < 100 {
        bail!(
            "{name}: {n} usable rows in one unbroken run; the Allan deviation needs a long static log (minutes to hours)"
        );
    }
    let (t_first, t_last) = (rows[0].1, rows[n - 1].1);
    let dt = (t_last - t_first) / (n - 1) as f64;
    let mut cols: [Vec<f64>; 6] = Default::default();
    for (_, _, v) in rows {
        for (c, x) in cols.iter_mut().zip(v) {
            c.push(*x);
        }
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

/// The longest run of rows without a break in the sampling (a step over 1.5 times the median
/// step: samples lost, or a pause), which the Allan deviation needs; a warning names the break.
fn unbroken_part<'a>(rows: &'a [(u64, f64, [f64; 6])], name: &str) -> &'a [(u64, f64, [f64; 6])] {
    if rows.len() < 3 {
        return rows;
    }
    let mut steps: Vec<f64> = rows.windows(2).map(|w| w[1].1 - w[0].1).collect();
    let median = {
        let mid = steps.len() / 2;
        *steps.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    let mut breaks = vec![0];
    for (i, w) in rows.windows(2).enumerate() {
        if w[1].1 - w[0].1 > 1.5 * median {
            breaks.push(i + 1);
        }
    }
    breaks.push(rows.len());
    if breaks.len() == 2 {
        return rows;
    }
    let (a, b) = breaks
        .windows(2)
        .map(|w| (w[0], w[1]))
        .max_by_key(|&(a, b)| b - a)
        .unwrap_or((0, rows.len()));
    let first_break = breaks[1];
    eprintln!(
        "inclino: warning: {name}:{}: the sampling breaks here (a step of {:.3} s where the log steps {median:.4} s; {} breaks in all); the Allan deviation uses the longest unbroken part, lines {}–{} ({:.1} s)",
        rows[first_break].0,
        rows[first_break].1 - rows[first_break - 1].1,
        breaks.len() - 2,
        rows[a].0,
        rows[b - 1].0,
        rows[b - 1].1 - rows[a].1
    );
    &rows[a..b]
}
