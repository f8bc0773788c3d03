//! Files of scalar aiding measurements for `navd-replay --aid FILE`, CSV with one header line:
//! - altitude (barometer referenced to the ellipsoid, or a known height): `t_s,h_m,sigma_m`;
//! - heading (dual-antenna GNSS, magnetometer corrected for declination):
//!   `t_s,yaw_deg,sigma_deg`.
//!
//! Times in the IMU clock (s); the measurement is available at its time. Every row must give a
//! valid measurement (finite, sigma positive) or reading stops with the file, line and reason.

use std::io::Read;
use std::path::Path;

use super::error::{LineError, ReadError};
use crate::measurements::Aid;

const ALTITUDE: [&str; 3] = ["t_s", "h_m", "sigma_m"];
const HEADING: [&str; 3] = ["t_s", "yaw_deg", "sigma_deg"];

/// Reads every measurement of an aiding file.
pub fn read_aids(path: &Path) -> Result<Vec<Aid>, ReadError> {
    let file = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|source| ReadError::Io {
        file: file.clone(),
        source,
    })?;
    read_aids_from(f, &file)
}

/// [`read_aids`] of an open input (`file` names it in errors). Text that is not UTF-8 is an
/// I/O error ([`ReadError::Io`]).
pub fn read_aids_from(mut input: impl Read, file: &str) -> Result<Vec<Aid>, ReadError> {
    let file = file.to_owned();
    let mut text = String::new();
    input
        .read_to_string(&mut text)
        .map_err(|source| ReadError::Io {
            file: file.clone(),
            source,
        })?;
    let line_err = |line: u64, reason: LineError| ReadError::Line {
        file: file.clone(),
        line,
        reason,
    };
    let mut lines = text.lines().enumerate().filter(|(_, l)| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with('#')
    });
    let (h_idx, head) = lines.next().ok_or(ReadError::Empty {
        file: file.clone(),
        what: "header",
    })?;
    let cols: Vec<&str> = head.split(',').map(str::trim).collect();
    let names = if cols == ALTITUDE {
        ALTITUDE
    } else if cols == HEADING {
        HEADING
    } else {
        return Err(line_err(
            h_idx as u64 + 1,
            LineError::Header {
                expected: format!("{} or {}", ALTITUDE.join(","), HEADING.join(",")),
                found: head.to_owned(),
            },
        ));
    };
    let mut out = Vec::new();
    for (i, line) in lines {
        let n = i as u64 + 1;
        let parts: Vec<&str> = line.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(line_err(
                n,
                LineError::ColumnCount {
                    expected: 3,
                    found: parts.len(),
                },
            ));
        }
        let mut v = [0.0; 3];
        for (k, p) in parts.iter().enumerate() {
            v[k] = p.parse::<f64>().map_err(|_| {
                line_err(
                    n,
                    LineError::BadNumber {
                        column: k + 1,
                        name: names[k],
                        text: p.to_string(),
                    },
                )
            })?;
        }
        let aid = if names == ALTITUDE {
            Aid::Altitude {
                t: v[0],
                t_arrival: v[0],
                h_m: v[1],
                sigma_m: v[2],
            }
        } else {
            Aid::Heading {
                t: v[0],
                t_arrival: v[0],
                yaw_rad: v[1].to_radians(),
                sigma_rad: v[2].to_radians(),
            }
        };
        if !aid.is_valid() {
            return Err(line_err(
                n,
                LineError::InvalidFix(format!("not a usable measurement: {line}")),
            ));
        }
        out.push(aid);
    }
    Ok(out)
}
