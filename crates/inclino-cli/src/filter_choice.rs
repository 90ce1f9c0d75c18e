//! `--filter NAME` and its settings → a boxed [`Filter`].
use anyhow::{bail, Result};
use clap::Args;
use inclino_core::poisson::{IntegratorKind, INTEGRATOR_NAMES};
use inclino_core::{Complementary, ComplementaryParams, Filter, Gain};
use serde_json::json;

/// The filter names `--filter` accepts. `accel-only` is the tilt of each accelerometer sample
/// (the complementary filter at k = 1), `gyro-only` pure gyro integration from the initial
/// alignment (k = 0): the two baselines every filter is compared with.
pub const FILTER_NAMES: [&str; 3] = ["complementary", "accel-only", "gyro-only"];

/// Filter selection and settings shared by `replay`, `evaluate` and friends.
#[derive(Debug, Clone, Args)]
pub struct FilterOptions {
    /// Attitude filter to run.
    #[arg(long, default_value = "complementary", value_name = "NAME")]
    pub filter: String,
    /// Complementary gain per step, in [0, 1) (the seed: 0.05). Conflicts with --tau.
    #[arg(long, value_name = "K", conflicts_with = "tau")]
    pub k: Option<f64>,
    /// Complementary time constant in seconds, k = dt/(tau + dt), rate-independent.
    #[arg(long, value_name = "SECONDS")]
    pub tau: Option<f64>,
    /// Poisson integrator of the gyro step: rectangle, trapezoid or exponential.
    #[arg(long, default_value = "exponential", value_name = "NAME")]
    pub integrator: String,
    /// Initial alignment window in seconds (mean of the accelerometer).
    #[arg(long, default_value_t = 0.5, value_name = "SECONDS")]
    pub alignment_s: f64,
}

impl FilterOptions {
    /// Build the filter these options describe, refusing bad names and values.
    pub fn build(&self) -> Result<Box<dyn Filter + Send>> {
        match self.filter.as_str() {
            "complementary" => Ok(Box::new(Complementary::new(self.complementary_params()?))),
            "accel-only" | "gyro-only" => {
                let k = if self.filter == "accel-only" {
                    1.0
                } else {
                    0.0
                };
                let p = ComplementaryParams {
                    gain: Gain::PerStep(k),
                    ..self.complementary_params()?
                };
                Ok(Box::new(Complementary::new(p)))
            }
            other => bail!(
                "unknown filter `{other}`; valid filters: {}",
                FILTER_NAMES.join(", ")
            ),
        }
    }

    fn complementary_params(&self) -> Result<ComplementaryParams> {
        let gain = match (self.k, self.tau) {
            (_, Some(tau)) if !(tau.is_finite() && tau > 0.0) => {
                bail!("--tau must be a positive number of seconds, got {tau}")
            }
            (_, Some(tau_s)) => Gain::TimeConstant { tau_s },
            (Some(k), None) if !(0.0..1.0).contains(&k) => {
                bail!("--k must be in [0, 1), got {k}")
            }
            (Some(k), None) => Gain::PerStep(k),
            (None, None) => ComplementaryParams::default().gain,
        };
        let integrator = IntegratorKind::from_name(&self.integrator).ok_or_else(|| {
            anyhow::anyhow!(
                "unknown integrator `{}`; valid integrators: {}",
                self.integrator,
                INTEGRATOR_NAMES.join(", ")
            )
        })?;
        if !(self.alignment_s.is_finite() && self.alignment_s >= 0.0) {
            bail!(
                "--alignment-s must be a non-negative number of seconds, got {}",
                self.alignment_s
            );
        }
        Ok(ComplementaryParams {
            gain,
            integrator,
            alignment_s: self.alignment_s,
            reorthonormalise: true,
        })
    }

    /// A JSON description of the setting (for reports).
    pub fn describe(&self) -> serde_json::Value {
        let gain = match (self.k, self.tau) {
            (_, Some(t)) => json!({"tau_s": t}),
            (Some(k), None) => json!({"k": k}),
            (None, None) => json!({"k": 0.05}),
        };
        json!({"filter": self.filter, "gain": gain, "integrator": self.integrator, "alignment_s": self.alignment_s})
    }

    /// A short human label of the setting.
    pub fn label(&self) -> String {
        if self.filter != "complementary" {
            return self.filter.clone();
        }
        match (self.k, self.tau) {
            (_, Some(t)) => format!("{} tau={t} s", self.filter),
            (Some(k), None) => format!("{} k={k}", self.filter),
            (None, None) => format!("{} k=0.05", self.filter),
        }
    }
}

impl FilterOptions {
    /// The named filter with default settings.
    pub fn named(name: &str) -> Self {
        Self {
            filter: name.to_string(),
            ..Self::default()
        }
    }

    /// The seed's setting: complementary, k = 0.05 per step.
    pub fn seed() -> Self {
        Self::default()
    }

    /// The project's default filter setting.
    pub fn project_default() -> Self {
        Self {
            tau: Some(5.0),
            ..Self::default()
        }
    }
}

/// Every filter the experiments compare, with a label: the baselines, the seed's setting and
/// every other filter at its defaults.
pub fn experiment_filters() -> Vec<(String, FilterOptions)> {
    vec![
        ("accel-only".into(), FilterOptions::named("accel-only")),
        ("gyro-only".into(), FilterOptions::named("gyro-only")),
        ("seed complementary, k = 0.05".into(), FilterOptions::seed()),
        (
            format!(
                "project default ({})",
                FilterOptions::project_default().label()
            ),
            FilterOptions::project_default(),
        ),
    ]
}

impl Default for FilterOptions {
    fn default() -> Self {
        Self {
            filter: "complementary".into(),
            k: None,
            tau: None,
            integrator: "exponential".into(),
            alignment_s: 0.5,
        }
    }
}
