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

/// A time for people: `40 s`, `12 min`, `3.5 h`, `2.1 days`, `987 years`.
pub fn duration(seconds: f64) -> String {
    match seconds {
        s if !s.is_finite() => "an unbounded time".to_string(),
        s if s < 90.0 => format!("{s:.0} s"),
        s if s < 5400.0 => format!("{:.0} min", s / 60.0),
        s if s < 172_800.0 => format!("{:.1} h", s / 3600.0),
        s if s < 365.0 * 86_400.0 => format!("{:.1} days", s / 86_400.0),
        s => format!("{} years", number((s / (365.25 * 86_400.0)).round())),
    }
}

#[cfg(test)]
mod tests {
    use super::{duration, fixed, number};

    #[test]
    fn durations_for_people() {
        assert_eq!(duration(42.4), "42 s");
        assert_eq!(duration(720.0), "12 min");
        assert_eq!(duration(12_600.0), "3.5 h");
        assert_eq!(duration(181_440.0), "2.1 days");
        assert_eq!(duration(3.1536e10), "999 years");
        assert_eq!(duration(3.1557600e16), "1e9 years");
    }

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
