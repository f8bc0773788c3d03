//! One output line under construction, formatted with [`crate::formats::fixed`]:
//! - [`Row::num`]: the shortest decimal that reads back to the same `f64` (Ryu), for values
//!   whose relative precision matters at any magnitude (IMU increments, velocities, sigmas);
//! - [`Row::fixed`]: a fixed number of decimals, for angles whose absolute resolution the file
//!   contract fixes (latitude and longitude with 12 decimals, about 0.1 um; Euler angles with 9).

use crate::formats::fixed::{push_fixed, push_shortest};

/// One output line under construction.
#[derive(Debug, Default)]
pub struct Row {
    buf: Vec<u8>,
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

    /// The row's buffer, to append to directly.
    pub fn buf(&mut self) -> &mut Vec<u8> {
        &mut self.buf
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

    /// Appends the shortest round-trip decimal of `x` (`NaN`, `inf`, `-inf` when not finite);
    /// a negative zero is written as `0.0`.
    #[inline]
    pub fn num(&mut self, x: f64) {
        // Adding +0 turns a negative zero into a positive one (and changes nothing else).
        push_shortest(&mut self.buf, x + 0.0);
    }

    /// Appends `x` with exactly `decimals` digits after the point.
    #[inline]
    pub fn fixed(&mut self, x: f64, decimals: usize) {
        push_fixed(&mut self.buf, x, decimals);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn num_round_trips_and_drops_negative_zero() {
        for &x in &[0.0, -0.0, 1.0 / 3.0, -2.5e-13, 6.02e23, 9.80665] {
            let mut r = Row::new();
            r.num(x);
            let s = String::from_utf8(r.as_bytes().to_vec()).unwrap();
            assert_eq!(s.parse::<f64>().unwrap(), x + 0.0);
            assert!(!s.starts_with("-0"), "{s}");
        }
    }
}
