//! Fast number formatting for the writers: fixed-point with a given number of decimals, and the
//! shortest representation that reads back to the same `f64` (ryu).
//!
//! [`push_fixed`] scales the value by `10^d`, rounds it to an integer and prints the integer's
//! digits two at a time. The scaling multiplication rounds once (relative error at most 2^-53),
//! so the printed value is within `0.5 * 10^-d` of the value plus one part in 2^53 of its
//! magnitude; for the column widths the writers use (at most 2^53 after scaling) that extra term
//! is below `10^-d / 1000`. Values too large to scale exactly, and NaN or infinities, fall back
//! to the standard library's exact formatting, so every value is written.

use std::io::Write;

/// Powers of ten that are exact in `f64`.
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

/// Integer powers of ten.
const POW10_U64: [u64; 16] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
    10_000_000_000,
    100_000_000_000,
    1_000_000_000_000,
    10_000_000_000_000,
    100_000_000_000_000,
    1_000_000_000_000_000,
];

/// Largest scaled magnitude formatted through the integer path (2^53: every integer up to it
/// is exact in `f64`).
const MAX_SCALED: f64 = 9_007_199_254_740_992.0;

/// Most decimals [`push_fixed`] accepts.
pub const MAX_DECIMALS: usize = 15;

/// "00" to "99".
const DIGIT_PAIRS: &[u8; 200] = b"\
0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// Writes the last `count` decimal digits of `n` into `buf[end - count..end]`, zero-padded.
#[inline]
fn digits_backwards(buf: &mut [u8; 40], end: usize, mut n: u64, count: usize) {
    let stop = end - count;
    let mut i = end;
    while i >= stop + 2 {
        let d = (n % 100) as usize * 2;
        n /= 100;
        i -= 2;
        buf[i] = DIGIT_PAIRS[d];
        buf[i + 1] = DIGIT_PAIRS[d + 1];
    }
    if i > stop {
        buf[i - 1] = b'0' + (n % 10) as u8;
    }
}

/// Appends `x` with exactly `decimals` digits after the point (at most [`MAX_DECIMALS`]);
/// `-0.000` is written without its sign.
///
/// The number is built in a fixed-size stack buffer that is appended whole and then truncated
/// to its length, so that no variable-length copy (a `memmove` call) happens per number.
#[inline]
pub fn push_fixed(out: &mut Vec<u8>, x: f64, decimals: usize) {
    let decimals = decimals.min(MAX_DECIMALS);
    let scaled = x.abs() * POW10[decimals];
    if scaled.is_nan() || scaled >= MAX_SCALED {
        // NaN, infinite, or too large for the integer path: exact standard formatting.
        let _ = write!(out, "{x:.decimals$}");
        return;
    }
    // Round half away from zero; the truncating conversion is one instruction where
    // `f64::round` is a libm call on the baseline x86-64 target.
    let n = (scaled + 0.5) as u64;
    let p = POW10_U64[decimals];
    let (int, frac) = (n / p, n % p);
    let int_digits = int.checked_ilog10().map_or(1, |l| l as usize + 1);
    let mut buf = [0u8; 40];
    let mut len = 0;
    if x < 0.0 && n != 0 {
        buf[0] = b'-';
        len = 1;
    }
    len += int_digits;
    digits_backwards(&mut buf, len, int, int_digits);
    if decimals > 0 {
        buf[len] = b'.';
        len += 1 + decimals;
        digits_backwards(&mut buf, len, frac, decimals);
    }
    let start = out.len();
    out.extend_from_slice(&buf);
    out.truncate(start + len);
}

/// Appends the decimal digits of `n` (no sign, no separators).
#[inline]
pub fn push_u64(out: &mut Vec<u8>, n: u64) {
    let count = n.checked_ilog10().map_or(1, |l| l as usize + 1);
    let mut buf = [0u8; 40];
    digits_backwards(&mut buf, count, n, count);
    out.extend_from_slice(&buf[..count]);
}

/// Appends the shortest decimal that reads back to exactly `x` (ryu; `NaN`, `inf`, `-inf` for
/// the non-finite values).
#[inline]
pub fn push_shortest(out: &mut Vec<u8>, x: f64) {
    if x.is_finite() {
        let mut b = ryu::Buffer::new();
        out.extend_from_slice(b.format_finite(x).as_bytes());
    } else if x.is_nan() {
        out.extend_from_slice(b"NaN");
    } else if x > 0.0 {
        out.extend_from_slice(b"inf");
    } else {
        out.extend_from_slice(b"-inf");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(x: f64, d: usize) -> String {
        let mut v = Vec::new();
        push_fixed(&mut v, x, d);
        String::from_utf8(v).unwrap()
    }

    #[test]
    fn fixed_is_within_half_a_unit_of_the_last_decimal() {
        let values = [
            0.0,
            1.0,
            -1.0,
            0.5e-9,
            45.123456789012345,
            -122.000000000001,
            1e-13,
            9.80665,
            123456.789,
            -0.0049,
            604799.995,
            7.2921150e-5,
            179.999999999999,
        ];
        for &x in &values {
            for d in [0usize, 1, 3, 6, 9, 12] {
                let s = fixed(x, d);
                let frac = s.split('.').nth(1).map_or(0, str::len);
                assert_eq!(frac, d, "{s}");
                let back: f64 = s.parse().unwrap();
                let bound = 0.5 * 10f64.powi(-(d as i32)) + x.abs() * 2.3e-16;
                assert!((back - x).abs() <= bound * (1.0 + 1e-12), "{x} d={d}: {s}");
                // std's formatting is exact; away from decimal ties the digits are the same.
                let std = format!("{x:.d$}");
                assert!(
                    s == std
                        || std.starts_with('-')
                        || (back - x).abs() > 0.49 * 10f64.powi(-(d as i32)),
                    "{s} vs {std}"
                );
            }
        }
    }

    #[test]
    fn fixed_pads_fraction_and_drops_sign_of_zero() {
        assert_eq!(fixed(1.000001, 6), "1.000001");
        assert_eq!(fixed(-0.0000001, 6), "0.000000");
        assert_eq!(fixed(-2.5e-7, 3), "0.000");
        assert_eq!(fixed(10.0, 2), "10.00");
        assert_eq!(fixed(-123.0, 0), "-123");
        assert_eq!(fixed(0.05, 1), "0.1");
    }

    #[test]
    fn fixed_falls_back_for_huge_and_non_finite() {
        assert_eq!(fixed(1e300, 2).parse::<f64>().unwrap(), 1e300);
        assert_eq!(fixed(f64::NAN, 3), "NaN");
        assert_eq!(fixed(f64::INFINITY, 3), "inf");
    }

    #[test]
    fn integers_match_std() {
        for n in [0u64, 1, 9, 10, 99, 100, 12345, 1 << 53, u64::MAX] {
            let mut v = Vec::new();
            push_u64(&mut v, n);
            assert_eq!(String::from_utf8(v).unwrap(), n.to_string());
        }
    }

    #[test]
    fn shortest_reads_back_exactly() {
        for &x in &[0.1, 1.0 / 3.0, -7.2921150e-5 * 0.005, 1e-300, f64::MAX] {
            let mut v = Vec::new();
            push_shortest(&mut v, x);
            let back: f64 = std::str::from_utf8(&v).unwrap().parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits());
        }
    }
}
