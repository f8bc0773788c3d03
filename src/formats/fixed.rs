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

/// Zero with up to [`MAX_DECIMALS`] decimals.
const ZEROS: &[u8; MAX_DECIMALS + 2] = b"0.000000000000000";

/// "00" to "99".
const DIGIT_PAIRS: &[u8; 200] = b"\
0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// Writes the two digits of `v < 100` at `buf[i..i + 2]`.
#[inline(always)]
fn pair(buf: &mut [u8; 40], i: usize, v: u32) {
    let d = v as usize * 2;
    buf[i] = DIGIT_PAIRS[d];
    buf[i + 1] = DIGIT_PAIRS[d + 1];
}

/// Writes the eight digits of `v < 10^8` at `buf[end - 8..end]`, zero-padded. The digits come
/// from a tree of splits (10^4, then 10^2) rather than a chain of divisions by 100, so the
/// four pairs are computed in parallel.
#[inline(always)]
fn eight_digits(buf: &mut [u8; 40], end: usize, v: u32) {
    let (hi, lo) = (v / 10_000, v % 10_000);
    pair(buf, end - 8, hi / 100);
    pair(buf, end - 6, hi % 100);
    pair(buf, end - 4, lo / 100);
    pair(buf, end - 2, lo % 100);
}

/// Writes the last `count` decimal digits of `n` into `buf[end - count..end]`, zero-padded.
#[inline]
fn digits_backwards(buf: &mut [u8; 40], end: usize, mut n: u64, count: usize) {
    let stop = end - count;
    let mut i = end;
    while i >= stop + 8 {
        eight_digits(buf, i, (n % 100_000_000) as u32);
        n /= 100_000_000;
        i -= 8;
    }
    let mut n = (n % 100_000_000) as u32; // fewer than 8 digits are left
    while i >= stop + 2 {
        pair(buf, i - 2, n % 100);
        n /= 100;
        i -= 2;
    }
    if i > stop {
        buf[i - 1] = b'0' + (n % 10) as u8;
    }
}

/// `(n / 10^d, n % 10^d)`, with the divisor a constant in each arm (a multiplication, where
/// a division by a variable is a slow `div` instruction).
#[inline(always)]
fn split_decimals(n: u64, d: usize) -> (u64, u64) {
    macro_rules! arms {
        ($($k:literal)*) => {
            match d {
                $($k => (n / POW10_U64[$k], n % POW10_U64[$k]),)*
                _ => (n / POW10_U64[d], n % POW10_U64[d]),
            }
        };
    }
    arms!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15)
}

/// Appends `x` with exactly `decimals` digits after the point (at most [`MAX_DECIMALS`]);
/// `-0.000` is written without its sign.
///
/// The output grows by a fixed 40 bytes, the digits are written in place and the output is
/// truncated to the number's length: no variable-length copy (a `memmove` call) per number.
#[inline]
pub fn push_fixed(out: &mut Vec<u8>, x: f64, decimals: usize) {
    let decimals = decimals.min(MAX_DECIMALS);
    if !x.is_finite() {
        // What the standard formatting writes, without its machinery.
        out.extend_from_slice(if x.is_nan() {
            b"NaN"
        } else if x > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    if x == 0.0 {
        // Common in the writers' columns (unestimated states); no digits to compute.
        out.extend_from_slice(&ZEROS[..if decimals == 0 { 1 } else { decimals + 2 }]);
        return;
    }
    let scaled = x.abs() * POW10[decimals];
    if scaled >= MAX_SCALED {
        // Too large for the integer path: exact standard formatting.
        let _ = write!(out, "{x:.decimals$}");
        return;
    }
    // Round half away from zero; the truncating conversion is one instruction where
    // `f64::round` is a libm call on the baseline x86-64 target.
    let n = (scaled + 0.5) as u64;
    let (int, frac) = split_decimals(n, decimals);
    let int_digits = int.checked_ilog10().map_or(1, |l| l as usize + 1);
    // Digits go straight into the output: building them in a stack buffer and copying it
    // reads back bytes just stored, which the CPU cannot forward (a stall per copy).
    let start = out.len();
    out.resize(start + 40, 0);
    let buf: &mut [u8; 40] = (&mut out[start..start + 40])
        .try_into()
        .expect("40 bytes were just added");
    let mut len = 0;
    if x < 0.0 && n != 0 {
        buf[0] = b'-';
        len = 1;
    }
    len += int_digits;
    digits_backwards(buf, len, int, int_digits);
    if decimals > 0 {
        buf[len] = b'.';
        len += 1 + decimals;
        digits_backwards(buf, len, frac, decimals);
    }
    out.truncate(start + len);
}

/// Appends the decimal digits of `n` (no sign, no separators).
#[inline]
pub fn push_u64(out: &mut Vec<u8>, n: u64) {
    let count = n.checked_ilog10().map_or(1, |l| l as usize + 1);
    let start = out.len();
    out.resize(start + 40, 0);
    let buf: &mut [u8; 40] = (&mut out[start..start + 40])
        .try_into()
        .expect("40 bytes were just added");
    digits_backwards(buf, count, n, count);
    out.truncate(start + count);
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
        assert_eq!(fixed(0.0, 0), "0");
        assert_eq!(fixed(-0.0, 3), "0.000");
        assert_eq!(fixed(0.0, 15), "0.000000000000000");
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
        for x in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(fixed(x, 9), format!("{x:.9}"));
        }
    }

    #[test]
    fn digits_match_std_for_every_length() {
        // Every digit count 1..=20 at its boundaries, and pseudo-random values (an LCG), for
        // the integers and for fixed-point values that are exact in binary (k / 2^m).
        let mut ns: Vec<u64> = vec![0, u64::MAX];
        let mut p = 1u64;
        for _ in 0..19 {
            ns.extend([p - 1, p, p + 1]);
            p *= 10;
        }
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..20_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ns.push(state >> (state % 64));
        }
        for &n in &ns {
            let mut v = Vec::new();
            push_u64(&mut v, n);
            assert_eq!(String::from_utf8(v).unwrap(), n.to_string());
            // n / 2^20 with up to 15 decimals: exact in f64 when n < 2^53, and its decimal
            // expansion has 20 digits, so rounding to d < 20 decimals has no ties unless the
            // dropped digits are exactly 5000...; std's exact formatting is the reference.
            let x = (n >> 11) as f64 / 1_048_576.0;
            for d in [0usize, 1, 4, 8, 9, 12, 15] {
                let s = fixed(x, d);
                let std = format!("{x:.d$}");
                let back: f64 = s.parse().unwrap();
                let tie = ((x * 10f64.powi(d as i32)).fract() - 0.5).abs() < 1e-6;
                if x * 10f64.powi(d as i32) < 1e15 && !tie {
                    assert_eq!(s, std, "{x} with {d} decimals");
                } else {
                    assert!((back - x).abs() <= 0.5 * 10f64.powi(-(d as i32)) + x * 3e-16);
                }
            }
        }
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
