//! The search of `inclino tune`: the filter parameters that minimise the mean inclination RMSE
//! over logs with truth, by coordinate descent — each sweep tries 9 values of each parameter in
//! turn across its interval (log-spaced where it spans more than a decade), keeps the best, and
//! halves the interval around it.
use std::collections::BTreeMap;

use anyhow::{bail, Context, Result};
use inclino_core::Calibration;

use crate::filter_choice::FilterChoice;
use crate::loaded::{score_all, LoadedLog};

/// Values tried per parameter and sweep.
pub const POINTS: usize = 9;

/// A parameter and its search interval.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamRange {
    /// The parameter's name.
    pub name: String,
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl ParamRange {
    /// `NAME=LO:HI`, with `0 ≤ LO < HI`.
    pub fn parse(p: &str) -> Result<Self> {
        let (name, r) = p
            .split_once('=')
            .with_context(|| format!("--param wants NAME=LO:HI, got `{p}`"))?;
        let (lo, hi) = r
            .split_once(':')
            .with_context(|| format!("--param {name}: wants LO:HI, got `{r}`"))?;
        let lo: f64 = lo
            .trim()
            .parse()
            .with_context(|| format!("--param {name}: `{lo}` is not a number"))?;
        let hi: f64 = hi
            .trim()
            .parse()
            .with_context(|| format!("--param {name}: `{hi}` is not a number"))?;
        if !(lo.is_finite() && hi.is_finite() && lo < hi && lo >= 0.0) {
            bail!("--param {name}: the interval must be 0 ≤ LO < HI, got {lo}:{hi}");
        }
        Ok(Self {
            name: name.trim().to_string(),
            lo,
            hi,
        })
    }
}

/// `n` values from `lo` to `hi`, log-spaced where the interval spans more than a decade.
fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let log = lo > 0.0 && hi / lo > 10.0;
    (0..n)
        .map(|i| {
            let f = i as f64 / (n - 1) as f64;
            if log {
                (lo.ln() + f * (hi.ln() - lo.ln())).exp()
            } else {
                lo + f * (hi - lo)
            }
        })
        .collect()
}

/// What the search found.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuned {
    /// Each parameter's best value, in the order given.
    pub values: Vec<(String, f64)>,
    /// Mean inclination RMSE with them, degrees.
    pub best_deg: f64,
    /// Mean inclination RMSE at the start (the defaults, clamped into the intervals), degrees.
    pub start_deg: f64,
}

/// Check the intervals against the filter before any log is read: each parameter once, one the
/// filter has, and both ends values it takes. Returns the filter's parameters at their defaults.
pub fn check_ranges(base: &FilterChoice, ranges: &[ParamRange]) -> Result<BTreeMap<String, f64>> {
    let spec = base.spec()?;
    let defaults = spec.params;
    for (i, r) in ranges.iter().enumerate() {
        if ranges[..i].iter().any(|earlier| earlier.name == r.name) {
            bail!(
                "--param {} is given twice; give each parameter one interval",
                r.name
            );
        }
        if !defaults.contains_key(&r.name) {
            bail!(
                "filter `{}` has no parameter `{}`; its parameters: {}",
                spec.name,
                r.name,
                defaults.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
    }
    for r in ranges {
        for end in [r.lo, r.hi] {
            FilterChoice {
                params: vec![format!("{}={end}", r.name)],
                ..base.clone()
            }
            .spec()
            .with_context(|| format!("--param {}={}:{}", r.name, r.lo, r.hi))?;
        }
    }
    Ok(defaults)
}

/// The search: `sweeps` coordinate-descent sweeps from the defaults over `logs`; `step` is called
/// after each evaluation (`1 + sweeps × ranges × POINTS` in all), for a progress bar.
pub fn coordinate_descent(
    logs: &[LoadedLog],
    base: &FilterChoice,
    calibration: &Calibration,
    ranges: &[ParamRange],
    sweeps: usize,
    mut step: impl FnMut(),
) -> Result<Tuned> {
    let defaults = check_ranges(base, ranges)?;
    let mut ranges = ranges.to_vec();
    let mut current: Vec<f64> = ranges
        .iter()
        .map(|r| defaults[&r.name].clamp(r.lo, r.hi))
        .collect();
    let names: Vec<String> = ranges.iter().map(|r| r.name.clone()).collect();
    let opts = |values: &[f64]| FilterChoice {
        params: names
            .iter()
            .zip(values)
            .map(|(n, v)| format!("{n}={v}"))
            .collect(),
        ..base.clone()
    };
    let mean = |values: &[f64]| -> Result<f64> {
        let s = score_all(logs, &opts(values), calibration)?;
        Ok(s.iter().map(|(f, _)| f.inclination_rmse_deg).sum::<f64>() / s.len() as f64)
    };
    let mut best = mean(&current)?;
    let start = best;
    step();
    for _ in 0..sweeps {
        for i in 0..ranges.len() {
            for v in grid(ranges[i].lo, ranges[i].hi, POINTS) {
                let mut trial = current.clone();
                trial[i] = v;
                let m = mean(&trial)?;
                if m < best {
                    best = m;
                    current = trial;
                }
                step();
            }
            let r = &mut ranges[i];
            let width = (r.hi - r.lo) / 4.0;
            let (lo, hi) = (
                (current[i] - width).max(r.lo),
                (current[i] + width).min(r.hi),
            );
            r.lo = lo;
            r.hi = hi.max(lo + 1e-12);
        }
    }
    Ok(Tuned {
        values: names.into_iter().zip(current).collect(),
        best_deg: best,
        start_deg: start,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_parse_and_bad_ones_say_why() {
        let r = ParamRange::parse("tau_acc_s=1:4").unwrap();
        assert_eq!((r.name.as_str(), r.lo, r.hi), ("tau_acc_s", 1.0, 4.0));
        for (bad, why) in [
            ("tau_acc_s", "NAME=LO:HI"),
            ("tau_acc_s=1", "LO:HI"),
            ("tau_acc_s=x:4", "not a number"),
            ("tau_acc_s=4:1", "0 ≤ LO < HI"),
        ] {
            let e = format!("{:#}", ParamRange::parse(bad).unwrap_err());
            assert!(e.contains(why), "{bad}: {e}");
        }
        assert_eq!(grid(0.0, 1.0, 3), vec![0.0, 0.5, 1.0]);
        let g = grid(0.01, 10.0, 4);
        assert!(
            (g[1] - 0.1).abs() < 1e-12 && (g[3] - 10.0).abs() < 1e-9,
            "{g:?}"
        );
    }

    #[test]
    fn ranges_are_checked_against_the_filter() {
        let base = FilterChoice::named("default");
        let r = |p: &str| ParamRange::parse(p).unwrap();
        assert!(check_ranges(&base, &[r("tau_acc_s=1:4")]).is_ok());
        let twice = check_ranges(&base, &[r("tau_acc_s=1:4"), r("tau_acc_s=2:3")]);
        assert!(format!("{:#}", twice.unwrap_err()).contains("given twice"));
        let none = check_ranges(&base, &[r("beta=0:1")]);
        assert!(format!("{:#}", none.unwrap_err()).contains("has no parameter `beta`"));
    }
}
