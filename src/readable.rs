//! Numbers as people read them in messages: at most six significant digits, fixed notation from
//! 1e-4 to below 1e6 and scientific outside it (`240`, `0.00045`, `6.77e-15`, `1e308`, `NaN`).
//! Every error and warning that prints a value goes through [`Readable`], so that a refused
//! `1e308` does not print as 309 digits.

use std::fmt;

/// Significant digits kept.
const DIGITS: usize = 6;

/// `v` formatted readably (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Readable(pub f64);

impl fmt::Display for Readable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v.is_nan() {
            return f.write_str("NaN");
        }
        if v.is_infinite() {
            return f.write_str(if v > 0.0 { "inf" } else { "-inf" });
        }
        if v == 0.0 {
            return f.write_str("0");
        }
        // Rounded once, to DIGITS significant digits; the exponent is that of the rounded value.
        let sci = format!("{:.*e}", DIGITS - 1, v);
        let (mantissa, exponent) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
        let exponent: i32 = exponent.parse().unwrap_or(0);
        let mantissa = trim_zeros(mantissa);
        if (-4..=5).contains(&exponent) {
            let digits = mantissa.chars().filter(char::is_ascii_digit).count() as i32;
            let decimals = (digits - 1 - exponent).max(0) as usize;
            let rounded: f64 = format!("{mantissa}e{exponent}").parse().unwrap_or(v);
            write!(f, "{rounded:.decimals$}")
        } else {
            write!(f, "{mantissa}e{exponent}")
        }
    }
}

/// "1.23400" → "1.234", "1.00000" → "1".
fn trim_zeros(m: &str) -> &str {
    if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.')
    } else {
        m
    }
}

#[cfg(test)]
mod tests {
    use super::Readable;

    fn r(v: f64) -> String {
        Readable(v).to_string()
    }

    #[test]
    fn large_and_small_numbers_are_short() {
        assert_eq!(r(1e308), "1e308");
        assert_eq!(r(-1e308), "-1e308");
        assert_eq!(r(f64::MAX), "1.79769e308");
        assert_eq!(r(1e9), "1e9");
        assert_eq!(r(6.77e-15), "6.77e-15");
        assert_eq!(r(5e-324), "4.94066e-324");
        assert_eq!(r(1e-5), "1e-5");
        assert_eq!(r(1_000_000.0), "1e6");
    }

    #[test]
    fn ordinary_numbers_are_fixed_with_at_most_six_digits() {
        assert_eq!(r(240.0), "240");
        assert_eq!(r(1410.0), "1410");
        assert_eq!(r(33.92), "33.92");
        assert_eq!(r(0.00045), "0.00045");
        assert_eq!(r(1e-4), "0.0001");
        assert_eq!(r(0.1 + 0.2), "0.3");
        assert_eq!(r(123_456.7), "123457");
        assert_eq!(r(999_999.6), "1e6");
        assert_eq!(r(-2.5), "-2.5");
        assert_eq!(r(1.0 / 3.0), "0.333333");
        assert_eq!(r(2.0 / 3.0 * 1e-3), "0.000666667");
    }

    #[test]
    fn special_values() {
        assert_eq!(r(f64::NAN), "NaN");
        assert_eq!(r(f64::INFINITY), "inf");
        assert_eq!(r(f64::NEG_INFINITY), "-inf");
        assert_eq!(r(0.0), "0");
        assert_eq!(r(-0.0), "0");
    }

    #[test]
    fn never_more_than_six_significant_digits() {
        let mut x = 0.123_456_789_123;
        for _ in 0..40 {
            for v in [x, -x] {
                let s = r(v);
                let m = s.split('e').next().unwrap_or("");
                let digits = m
                    .trim_start_matches('-')
                    .trim_start_matches(['0', '.'])
                    .chars()
                    .filter(char::is_ascii_digit)
                    .count();
                assert!(digits <= 6, "{v}: {s}");
                let back: f64 = s.parse().expect(&s);
                assert!((back - v).abs() <= 5e-6 * v.abs(), "{v}: {s}");
            }
            x *= 7.3;
        }
    }
}
