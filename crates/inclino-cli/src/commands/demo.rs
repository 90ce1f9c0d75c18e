//! `inclino demo`: the main job on a built-in default, no hardware and no files needed.
//!
//! Replays a real recording (BROAD trial 01, slow rotations, CC BY 4.0, compiled into the binary)
//! through the seed's complementary filter and reports its inclination accuracy against the
//! optical truth, next to the same filter with a rate-independent time constant and the
//! project's default filter.
use anyhow::Result;
use clap::Args;
use inclino_core::Calibration;
use inclino_io::{LogReader, Sidecar};

use super::evaluate::{evaluate_reader, table};
use crate::filter_choice::FilterChoice;

const TRIAL: &[u8] = include_bytes!("../../../../data/broad/01_undisturbed_slow_rotation_A.csv.gz");
const SIDECAR: &str = include_str!("../../../../data/broad/01_undisturbed_slow_rotation_A.json");
const NAME: &str = "BROAD 01_undisturbed_slow_rotation_A (built in)";

/// Arguments of `inclino demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {}

/// Run `inclino demo`.
pub fn run(_args: &DemoArgs) -> Result<()> {
    let sidecar = Sidecar::from_json_str(SIDECAR)?;
    let settings = [
        (
            "seed: complementary, k = 0.05 per step",
            FilterChoice::seed(),
        ),
        (
            "complementary, tau = 3 s",
            FilterChoice {
                tau: Some(3.0),
                ..FilterChoice::seed()
            },
        ),
        (
            "default: the project's filter",
            FilterChoice::project_default(),
        ),
    ];
    println!("{NAME}: 199 s of hand-held rotations at 285.7 Hz, optical truth.\n");
    let mut scores = Vec::new();
    for (label, opts) in settings {
        let reader = LogReader::from_reader(NAME, std::io::Cursor::new(TRIAL))?;
        let (score, _) = evaluate_reader(
            label,
            reader,
            Some(sidecar.clone()),
            &opts,
            &Calibration::default(),
            0.0,
        )?;
        scores.push(score);
    }
    println!("{}", table(&scores).replacen("| file |", "| filter |", 1));
    println!("Inclination error = angle between the true and the estimated up direction, over the trial's movement phases.");
    Ok(())
}
