//! The parser of every numeric option: a finite number, or a one-line error that says so.
//! (Ranges are each option's own: its command checks them and names the limit.)

/// Parse a finite `f64` (refuses `NaN`, `inf` and what is not a number).
pub fn finite(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("must be a finite number, got `{text}`"))
    }
}

#[cfg(test)]
mod tests {
    use super::finite;

    #[test]
    fn only_finite_numbers_pass() {
        assert_eq!(finite("-0.1"), Ok(-0.1));
        assert_eq!(finite(" 2e3 "), Ok(2000.0));
        for bad in [
            "NaN", "nan", "inf", "-inf", "infinity", "1e999", "", "0,5", "x",
        ] {
            assert!(finite(bad).is_err(), "{bad}");
        }
    }
}
