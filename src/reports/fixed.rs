//! `{:.N}` of an `f64`, byte for byte as `format!` writes it, without its slow path: std's
//! fixed-precision formatting falls back to bignum arithmetic (Dragon4) for most values, about
//! 300 ns each, and the CSV export writes seven per line.

use std::fmt::Write;

/// The most decimals [`push_fixed`] computes itself; more go to `format!`.
const MAX_DECIMALS: u32 = 9;

/// Appends `value` with `decimals` digits after the point, exactly as
/// `write!(out, "{value:.decimals$}")` would: the exact binary value rounded half to even.
pub fn push_fixed(out: &mut String, value: f64, decimals: u32) {
    // Writing into a String cannot fail.
    let Some(scaled) = scaled(value.abs(), decimals) else {
        let _ = write!(out, "{value:.prec$}", prec = decimals as usize);
        return;
    };
    if value.is_sign_negative() {
        out.push('-');
    }
    let unit = 10u64.pow(decimals);
    let _ = write!(out, "{}", scaled / unit);
    if decimals > 0 {
        let _ = write!(out, ".{:0width$}", scaled % unit, width = decimals as usize);
    }
}

/// `value · 10^decimals` (value ≥ 0) rounded to a whole number, half to even, in exact
/// integer arithmetic; none for what does not fit (not finite, 2⁶⁰ or more, too many
/// decimals).
fn scaled(value: f64, decimals: u32) -> Option<u64> {
    if !value.is_finite() || value >= (1u64 << 60) as f64 || decimals > MAX_DECIMALS {
        return None;
    }
    let bits = value.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    // value = mantissa · 2^power exactly.
    let (mantissa, power) = if exponent == 0 {
        (fraction, -1074)
    } else {
        (fraction | 1 << 52, exponent - 1075)
    };
    // Below 2⁵³ · 10⁹ < 2⁸³.
    let n = u128::from(mantissa) * u128::from(10u64.pow(decimals));
    let whole = if power >= 0 {
        n << power
    } else {
        let shift = power.unsigned_abs();
        if shift >= 127 {
            // n < 2⁸³ is less than half of 2^shift: rounds to zero.
            0
        } else {
            let (quotient, rest, half) = (n >> shift, n & ((1 << shift) - 1), 1 << (shift - 1));
            quotient + u128::from(rest > half || (rest == half && quotient & 1 == 1))
        }
    };
    u64::try_from(whole).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(value: f64, decimals: u32) -> String {
        let mut out = String::new();
        push_fixed(&mut out, value, decimals);
        out
    }

    #[test]
    fn ties_signs_and_edges_read_as_format_writes_them() {
        let cases = [
            0.0,
            -0.0,
            0.25,
            0.35,
            2.5,
            3.5,
            -2.5,
            0.05,
            0.15,
            1.0 / 3.0,
            155.0,
            0.00004999,
            0.00005,
            0.00015,
            -0.01,
            5e-324,
            1e-300,
            123_456_789.987_654_3,
            1.152_921_504_606_846_9e18,
            1e300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            0.1 + 0.2,
        ];
        for v in cases {
            for d in 0..=MAX_DECIMALS + 1 {
                assert_eq!(
                    fixed(v, d),
                    format!("{v:.prec$}", prec = d as usize),
                    "{v:e} .{d}"
                );
            }
        }
    }

    /// Random bit patterns across the range the exports meet (1e-12 to 1e17) and beyond.
    #[test]
    fn random_values_read_as_format_writes_them() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for i in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let bits = if i % 2 == 0 {
                // Exponents 2⁻⁴⁰ … 2⁵⁷, either sign.
                (state & 0x800F_FFFF_FFFF_FFFF) | ((1023 - 40 + (state >> 52) % 98) << 52)
            } else {
                state
            };
            let v = f64::from_bits(bits);
            let d = (state >> 60) as u32 % 6;
            assert_eq!(
                fixed(v, d),
                format!("{v:.prec$}", prec = d as usize),
                "{v:e} .{d}"
            );
        }
        // Whole milliseconds as seconds, as the exports write them.
        for ms in 0..400_000i64 {
            let s = ms as f64 / 1000.0;
            assert_eq!(fixed(s, 1), format!("{s:.1}"), "{ms} ms");
        }
    }
}
