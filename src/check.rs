//! Range checks for configuration values, so that each config type lists what its fields may
//! be in one place (its `validate`), and every refusal names the field, the allowed range and
//! the value found.

use std::fmt::Display;

use anyhow::{Result, bail};

/// `value` must be at least `min`.
pub fn at_least<T: PartialOrd + Display>(field: &str, value: T, min: T) -> Result<()> {
    if value >= min {
        Ok(())
    } else {
        bail!("{field} must be at least {min}, got {value}")
    }
}

/// `value` must be finite and inside the interval written as `range`, where `[` and `]`
/// include the bound, `(` and `)` exclude it, and `inf` is no bound: "(0, 1]", "[0, inf)".
pub fn within(field: &str, value: f64, range: &str) -> Result<()> {
    let (lo_closed, hi_closed) = (range.starts_with('['), range.ends_with(']'));
    let inner = range.trim_matches(|c| matches!(c, '[' | ']' | '(' | ')'));
    let (lo, hi) = inner.split_once(',').expect("a range of two bounds");
    let bound = |s: &str| s.trim().parse::<f64>().expect("a numeric bound or inf");
    let (lo, hi) = (bound(lo), bound(hi));
    let above = if lo_closed { value >= lo } else { value > lo };
    let below = if hi_closed { value <= hi } else { value < hi };
    if value.is_finite() && above && below {
        Ok(())
    } else {
        bail!("{field} must be in {range}, got {value}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_name_the_field_and_include_or_exclude_their_bounds() {
        assert!(within("ratio", 1.0, "(0, 1]").is_ok());
        let e = within("ratio", 1.5, "(0, 1]").unwrap_err().to_string();
        assert_eq!(e, "ratio must be in (0, 1], got 1.5");
        assert!(within("ratio", 0.0, "(0, 1]").is_err());
        assert!(within("lr", 1e-3, "(0, inf)").is_ok());
        assert!(within("lr", f64::NAN, "(0, inf)").is_err());
        assert!(within("lr", f64::INFINITY, "(0, inf)").is_err());
        assert_eq!(
            at_least("epochs", 0, 1).unwrap_err().to_string(),
            "epochs must be at least 1, got 0"
        );
    }
}
