//! Fast number formatting for the output files.
//!
//! Two forms:
//! - [`Row::num`]: the shortest decimal that reads back to the same `f64` (Ryu), for values
//!   whose relative precision matters at any magnitude (IMU increments, velocities, sigmas);
//! - [`Row::fixed`]: a fixed number of decimals, for angles whose absolute resolution the file
//!   contract fixes (latitude and longitude with 12 decimals, about 0.1 um; Euler angles with
//!   9). Rounded through an integer, which is exact while `|x| 10^d < 2^53`; larger values fall
//!   back to the standard formatter.

/// One output line under construction.
#[derive(Default)]
pub struct Row {
    buf: Vec<u8>,
    ryu: ryu::Buffer,
}

/// Powers of ten up to 10^15.
const POW10: [u64; 16] = [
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

impl std::fmt::Debug for Row {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Row")
            .field("buf", &String::from_utf8_lossy(&self.buf))
            .finish()
    }
}

impl Row {
    /// An empty row.
    pub fn new() -> Self {
        Self::default()
    }

    /// The bytes of the row so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Empties the row.
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// Appends a separator byte.
    #[inline]
    pub fn sep(&mut self, b: u8) {
        self.buf.push(b);
    }

    /// Appends text.
    pub fn text(&mut self, s: &str) {
        self.buf.extend_from_slice(s.as_bytes());
    }

    /// Appends the shortest round-trip decimal of `x` (`NaN`, `inf`, `-inf` when not finite).
    #[inline]
    pub fn num(&mut self, x: f64) {
        // Adding +0 turns a negative zero into a positive one (and changes nothing else).
        let s = self.ryu.format(x + 0.0);
        self.buf.extend_from_slice(s.as_bytes());
    }

    /// Appends `x` with exactly `decimals` digits after the point (`decimals <= 15`).
    #[inline]
    pub fn fixed(&mut self, x: f64, decimals: usize) {
        let d = decimals.min(15);
        let scale = POW10[d] as f64;
        let scaled = (x.abs() * scale).round();
        if !scaled.is_finite() || scaled >= 9.0e15 {
            use std::io::Write;
            let _ = write!(self.buf, "{x:.d$}");
            return;
        }
        let m = scaled as u64;
        if x.is_sign_negative() && m != 0 {
            self.buf.push(b'-');
        }
        self.uint(m / POW10[d]);
        if d > 0 {
            self.buf.push(b'.');
            let frac = m % POW10[d];
            let mut digits = [b'0'; 15];
            let mut f = frac;
            for i in (0..d).rev() {
                digits[i] = b'0' + (f % 10) as u8;
                f /= 10;
            }
            self.buf.extend_from_slice(&digits[..d]);
        }
    }

    fn uint(&mut self, mut v: u64) {
        let mut digits = [0u8; 20];
        let mut i = digits.len();
        loop {
            i -= 1;
            digits[i] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        self.buf.extend_from_slice(&digits[i..]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixed(x: f64, d: usize) -> String {
        let mut r = Row::new();
        r.fixed(x, d);
        String::from_utf8(r.as_bytes().to_vec()).unwrap()
    }

    #[test]
    fn fixed_matches_the_standard_formatter() {
        for &x in &[
            0.0,
            -0.0,
            1.5,
            -2.25,
            30.123_456_789_012_3,
            -114.987_654_321_098_7,
            179.999_999_999_999_9,
            1e-13,
            -4e-13,
            123_456.789,
        ] {
            for d in [0, 3, 9, 12] {
                let s = fixed(x, d);
                let std = format!("{:.d$}", x);
                // Same digits, except that we never print a negative zero.
                let std = if std
                    .trim_start_matches('-')
                    .bytes()
                    .all(|b| b == b'0' || b == b'.')
                {
                    std.trim_start_matches('-').to_string()
                } else {
                    std
                };
                assert_eq!(
                    s.parse::<f64>().unwrap(),
                    std.parse::<f64>().unwrap(),
                    "{x} {d}"
                );
                assert_eq!(s.len(), std.len(), "{x} {d}: {s} vs {std}");
            }
        }
        assert_eq!(fixed(1e300, 2), format!("{:.2}", 1e300));
    }

    #[test]
    fn num_round_trips() {
        let mut r = Row::new();
        for &x in &[1.234e-9, -0.005, 9.780_325_335_9, 1e300, 7.292_115e-5] {
            r.clear();
            r.num(x);
            let s = std::str::from_utf8(r.as_bytes()).unwrap();
            assert_eq!(s.parse::<f64>().unwrap(), x);
        }
    }
}
