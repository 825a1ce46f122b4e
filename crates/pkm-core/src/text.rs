//! Numbers for people.

/// `v` in fixed point with `decimals` decimals, without a negative zero: a value that rounds to
/// zero reads `0.0000`, not `-0.0000`.
pub fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// `v` for a message: as typed for ordinary magnitudes, in scientific notation when huge or
/// tiny (a 300-digit number never reaches a person).
pub fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::{fixed, number};

    #[test]
    fn numbers_for_messages() {
        assert_eq!(number(142.5), "142.5");
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(-2.5e-7), "-2.5e-7");
        assert_eq!(number(f64::NAN), "NaN");
    }

    #[test]
    fn no_negative_zero() {
        assert_eq!(fixed(-0.0, 4), "0.0000");
        assert_eq!(fixed(-0.00001, 4), "0.0000");
        assert_eq!(fixed(-0.00006, 4), "-0.0001");
        assert_eq!(fixed(1.5, 1), "1.5");
        assert_eq!(fixed(-2.0, 0), "-2");
    }
}
