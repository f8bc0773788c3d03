//! RTKLIB solution files (`.pos`, written by rtkpost, rnx2rtkp and rtknavi).
//!
//! Facts from the RTKLIB manual (solution file format) and its output:
//! - header lines start with `%`; the last one that starts with a time label names the
//!   columns, e.g. `%  GPST  latitude(deg) longitude(deg) height(m) Q ns sdn(m) sde(m) sdu(m)
//!   sdne(m) sdeu(m) sdun(m) age(s) ratio`, optionally followed by `vn(m/s) ve(m/s) vu(m/s)
//!   sdvn sdve sdvu sdvne sdveu sdvun`;
//! - the time label is `GPST`, `UTC` or `JST`; a row's time is two fields, either
//!   `YYYY/MM/DD HH:MM:SS.SSS` or `week tow` (GPS week and seconds of week);
//! - positions are `latitude(deg) longitude(deg) height(m)`, `latitude(d'")
//!   longitude(d'") height(m)` (three fields `d m s` each, the sign on the degrees), or
//!   `x-ecef(m) y-ecef(m) z-ecef(m)` with `sdx sdy sdz sdxy sdyz sdzx` and velocities
//!   `vx vy vz` (m/s, ECEF); an `e/n/u-baseline` file has no absolute position and is refused;
//! - `Q` is the solution quality: 1 fix, 2 float, 3 SBAS, 4 DGPS, 5 single, 6 PPP, 7 dead
//!   reckoning (0 none);
//! - standard deviations are the square roots of the covariance diagonal; the cross terms
//!   (`sdne`, `sdxy`, ...) are `sign(c) sqrt(|c|)` of the covariances `c`;
//! - the comment line `% (lat/lon/height=WGS84/ellipsoidal, ...)` says the datum and whether
//!   heights are ellipsoidal or geodetic (above the geoid).
//!
//! What the reader makes of them:
//! - quality 0 (none) and 7 (dead reckoning: not an independent measurement) are not fixes:
//!   they are skipped and counted; any other value than 0-7 is a malformed line;
//! - `u` is up: `v_D = -vu`; NED sigmas are `sdn sde sdu` (the covariance terms of geodetic
//!   files are ignored); for ECEF files the position and velocity covariances (cross terms
//!   included) are rotated to NED, `P_n = C_e^n P_e C_n^e`, and the sigmas are the square roots of
//!   its diagonal;
//! - a standard deviation written as 0 means "not estimated": the configured default sigma of
//!   that axis is used; a negative one is malformed;
//! - velocity columns that are all zero, sigmas included, mean that velocity was not estimated:
//!   the fix has no velocity;
//! - geodetic (geoid) heights and the Tokyo datum are refused at the header, since the reader
//!   has no geoid model or datum shift.

use nalgebra::{Matrix3, Vector3};

use super::fix::{RawFix, RawTime};
use super::time::{GpsTime, JST_MINUS_UTC_S};
use crate::earth::{Geodetic, c_e_n, ecef_to_geodetic};
use crate::formats::error::LineError;
use crate::formats::text::{Separator, columns, parse_f64};
use crate::gnss::GnssVelocity;

/// Most fields a row may have.
const MAX_FIELDS: usize = 64;

/// The time scale of an RTKLIB file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeScale {
    /// GPS time.
    Gpst,
    /// UTC (GPST minus the leap seconds).
    Utc,
    /// Japan Standard Time, UTC + 9 h.
    Jst,
}

/// Where the position is in a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Position {
    /// Decimal degrees: field indices of latitude, longitude, height.
    Degrees([usize; 3]),
    /// Degrees, minutes, seconds (three fields each for latitude and longitude).
    Dms([usize; 3]),
    /// ECEF x, y, z (m).
    Ecef([usize; 3]),
}

/// The column layout of an RTKLIB file, from its column header line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    scale: TimeScale,
    position: Position,
    quality: Option<usize>,
    sd: Option<[usize; 3]>,
    sd_cross: Option<[usize; 3]>,
    vel: Option<[usize; 3]>,
    sdv: Option<[usize; 3]>,
    sdv_cross: Option<[usize; 3]>,
    fields: usize,
}

/// What one row holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Row {
    /// A fix.
    Fix(RawFix),
    /// Quality 0 or 7: no usable solution.
    NoSolution,
}

/// Defaults and conventions a row needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowRules {
    /// GPS minus UTC (s).
    pub leap_seconds: i64,
    /// Sigmas used where the file writes 0 (m).
    pub default_sigma_pos_n: Vector3<f64>,
    /// Velocity sigmas used where the file writes 0 (m/s).
    pub default_sigma_v_n: Vector3<f64>,
}

fn name_eq(a: &[u8], b: &str) -> bool {
    a.eq_ignore_ascii_case(b.as_bytes())
}

/// Gathers up to three named fields into a triple.
#[derive(Default)]
struct Triple([Option<usize>; 3]);

impl Triple {
    fn get(&self, what: &str) -> Result<Option<[usize; 3]>, String> {
        match self.0 {
            [Some(a), Some(b), Some(c)] => Ok(Some([a, b, c])),
            [None, None, None] => Ok(None),
            _ => Err(format!("the {what} columns are incomplete")),
        }
    }
}

/// A `%` comment line that states the datum and height type: an error if it is not WGS-84 with
/// ellipsoidal heights (or ECEF).
pub fn check_datum_line(line: &[u8]) -> Result<(), LineError> {
    let s = String::from_utf8_lossy(line);
    let Some(i) = s.find("lat/lon/height=") else {
        return Ok(());
    };
    let spec = &s[i + "lat/lon/height=".len()..];
    let spec = spec.split(',').next().unwrap_or("");
    if spec.to_ascii_lowercase().contains("geodetic") {
        return Err(LineError::UnsupportedHeader(
            "heights are geodetic (above the geoid); only ellipsoidal heights can be read"
                .to_owned(),
        ));
    }
    if spec.to_ascii_lowercase().contains("tokyo") {
        return Err(LineError::UnsupportedHeader(
            "the datum is Tokyo; only WGS84 can be read".to_owned(),
        ));
    }
    Ok(())
}

impl Layout {
    /// The layout named by a `%` line, `None` when the line is not a column header (its first
    /// word after `%` is not a time label), an error when it is one this reader cannot read.
    pub fn from_header(line: &[u8]) -> Option<Result<Layout, LineError>> {
        let body = line.trim_ascii_start().strip_prefix(b"%")?;
        let mut names = columns(body, Separator::Whitespace);
        let label = names.next()?;
        let scale = if name_eq(label, "GPST") {
            TimeScale::Gpst
        } else if name_eq(label, "UTC") {
            TimeScale::Utc
        } else if name_eq(label, "JST") {
            TimeScale::Jst
        } else {
            return None;
        };
        Some(Self::from_names(scale, names).map_err(LineError::UnsupportedHeader))
    }

    fn from_names<'a>(
        scale: TimeScale,
        names: impl Iterator<Item = &'a [u8]>,
    ) -> Result<Layout, String> {
        let (mut deg, mut dms, mut ecef) =
            (Triple::default(), Triple::default(), Triple::default());
        let (mut sd_ned, mut sd_xyz, mut cross_xyz) =
            (Triple::default(), Triple::default(), Triple::default());
        let (mut v_ned, mut v_xyz, mut sdv_ned, mut sdv_xyz, mut crossv_xyz) = (
            Triple::default(),
            Triple::default(),
            Triple::default(),
            Triple::default(),
            Triple::default(),
        );
        let mut quality = None;
        let mut i = 2; // the time takes fields 0 and 1
        for name in names {
            let mut width = 1;
            let n = String::from_utf8_lossy(name).to_ascii_lowercase();
            match n.as_str() {
                "latitude(deg)" => deg.0[0] = Some(i),
                "longitude(deg)" => deg.0[1] = Some(i),
                "height(m)" => {
                    deg.0[2] = Some(i);
                    dms.0[2] = Some(i);
                }
                "latitude(d'\")" => {
                    dms.0[0] = Some(i);
                    width = 3;
                }
                "longitude(d'\")" => {
                    dms.0[1] = Some(i);
                    width = 3;
                }
                "x-ecef(m)" => ecef.0[0] = Some(i),
                "y-ecef(m)" => ecef.0[1] = Some(i),
                "z-ecef(m)" => ecef.0[2] = Some(i),
                "e-baseline(m)" | "n-baseline(m)" | "u-baseline(m)" => {
                    return Err("an e/n/u baseline file has no absolute position".to_owned());
                }
                "q" => quality = Some(i),
                "sdn(m)" => sd_ned.0[0] = Some(i),
                "sde(m)" => sd_ned.0[1] = Some(i),
                "sdu(m)" => sd_ned.0[2] = Some(i),
                "sdx(m)" => sd_xyz.0[0] = Some(i),
                "sdy(m)" => sd_xyz.0[1] = Some(i),
                "sdz(m)" => sd_xyz.0[2] = Some(i),
                "sdxy(m)" => cross_xyz.0[0] = Some(i),
                "sdyz(m)" => cross_xyz.0[1] = Some(i),
                "sdzx(m)" => cross_xyz.0[2] = Some(i),
                "vn(m/s)" => v_ned.0[0] = Some(i),
                "ve(m/s)" => v_ned.0[1] = Some(i),
                "vu(m/s)" => v_ned.0[2] = Some(i),
                "vx(m/s)" => v_xyz.0[0] = Some(i),
                "vy(m/s)" => v_xyz.0[1] = Some(i),
                "vz(m/s)" => v_xyz.0[2] = Some(i),
                "sdvn" => sdv_ned.0[0] = Some(i),
                "sdve" => sdv_ned.0[1] = Some(i),
                "sdvu" => sdv_ned.0[2] = Some(i),
                "sdvx" => sdv_xyz.0[0] = Some(i),
                "sdvy" => sdv_xyz.0[1] = Some(i),
                "sdvz" => sdv_xyz.0[2] = Some(i),
                "sdvxy" => crossv_xyz.0[0] = Some(i),
                "sdvyz" => crossv_xyz.0[1] = Some(i),
                "sdvzx" => crossv_xyz.0[2] = Some(i),
                _ => {} // ns, age, ratio, cross terms of geodetic files, extensions: ignored
            }
            i += width;
        }
        let fields = i;
        if fields > MAX_FIELDS {
            return Err(format!(
                "{fields} fields per row; at most {MAX_FIELDS} are read"
            ));
        }
        let geodetic_v = (v_ned.get("velocity")?, sdv_ned.get("velocity sigma")?);
        let ecef_v = (
            v_xyz.get("ECEF velocity")?,
            sdv_xyz.get("ECEF velocity sigma")?,
        );
        let (position, sd, sd_cross, vel, sdv, sdv_cross) =
            if let Some(p) = ecef.get("x/y/z-ecef")? {
                if geodetic_v.0.is_some() {
                    return Err("NED velocity columns in an ECEF file".to_owned());
                }
                (
                    Position::Ecef(p),
                    sd_xyz.get("sdx/sdy/sdz")?,
                    cross_xyz.get("sdxy/sdyz/sdzx")?,
                    ecef_v.0,
                    ecef_v.1,
                    crossv_xyz.get("sdvxy/sdvyz/sdvzx")?,
                )
            } else {
                let position = if let (Some(lat), Some(lon)) = (deg.0[0], deg.0[1]) {
                    Position::Degrees([lat, lon, deg.0[2].ok_or("no height(m) column")?])
                } else if let (Some(lat), Some(lon)) = (dms.0[0], dms.0[1]) {
                    Position::Dms([lat, lon, dms.0[2].ok_or("no height(m) column")?])
                } else {
                    return Err(
                        "no position columns (latitude(deg) longitude(deg) height(m), \
                     latitude(d'\") ..., or x-ecef(m) y-ecef(m) z-ecef(m))"
                            .to_owned(),
                    );
                };
                if ecef_v.0.is_some() {
                    return Err("ECEF velocity columns in a latitude/longitude file".to_owned());
                }
                (
                    position,
                    sd_ned.get("sdn/sde/sdu")?,
                    None,
                    geodetic_v.0,
                    geodetic_v.1,
                    None,
                )
            };
        Ok(Layout {
            scale,
            position,
            quality,
            sd,
            sd_cross,
            vel,
            sdv,
            sdv_cross,
            fields,
        })
    }

    /// Number of whitespace-separated fields of a row.
    pub fn fields(&self) -> usize {
        self.fields
    }

    /// The time scale.
    pub fn scale(&self) -> TimeScale {
        self.scale
    }

    /// Whether rows carry a velocity.
    pub fn has_velocity(&self) -> bool {
        self.vel.is_some()
    }

    /// Parses one row.
    pub fn row(&self, line: &[u8], rules: &RowRules) -> Result<Row, LineError> {
        let mut f: [&[u8]; MAX_FIELDS] = [&[]; MAX_FIELDS];
        let mut n = 0;
        for c in columns(line, Separator::Whitespace) {
            if n < MAX_FIELDS {
                f[n] = c;
            }
            n += 1;
        }
        if n != self.fields {
            return Err(LineError::ColumnCount {
                expected: self.fields,
                found: n,
            });
        }
        if let Some(q) = self.quality {
            match f[q] {
                b"0" | b"7" => return Ok(Row::NoSolution),
                b"1" | b"2" | b"3" | b"4" | b"5" | b"6" => {}
                t => return Err(bad(q, "Q", t, "is not a solution quality 0-7")),
            }
        }
        let time = self.time(&f, rules)?;
        let num = |i: usize, name: &'static str| number(&f, i, name);
        let (pos, c_e_n_at) = match self.position {
            Position::Degrees([a, b, h]) => {
                let p = Geodetic::from_degrees(
                    num(a, "latitude(deg)")?,
                    num(b, "longitude(deg)")?,
                    num(h, "height(m)")?,
                );
                (p, None)
            }
            Position::Dms([a, b, h]) => {
                let p = Geodetic::from_degrees(
                    dms(&f, a, "latitude(d'\")")?,
                    dms(&f, b, "longitude(d'\")")?,
                    num(h, "height(m)")?,
                );
                (p, None)
            }
            Position::Ecef([x, y, z]) => {
                let r = Vector3::new(
                    num(x, "x-ecef(m)")?,
                    num(y, "y-ecef(m)")?,
                    num(z, "z-ecef(m)")?,
                );
                let p = ecef_to_geodetic(&r);
                (p, Some(c_e_n(p.lat, p.lon)))
            }
        };
        let sigma_pos_n = match (self.sd, c_e_n_at) {
            (None, _) => rules.default_sigma_pos_n,
            (Some(sd), None) => {
                let s = sigmas(&f, sd, ["sdn(m)", "sde(m)", "sdu(m)"])?;
                with_defaults(s, rules.default_sigma_pos_n)
            }
            (Some(sd), Some(c)) => {
                let s = sigmas(&f, sd, ["sdx(m)", "sdy(m)", "sdz(m)"])?;
                let cross = cross_terms(&f, self.sd_cross, ["sdxy(m)", "sdyz(m)", "sdzx(m)"])?;
                rotated_sigmas(&s, &cross, &c, rules.default_sigma_pos_n)
            }
        };
        let vel = match self.vel {
            None => None,
            Some(vi) => {
                let names = VEL_NAMES[usize::from(c_e_n_at.is_some())];
                let v = Vector3::new(
                    num(vi[0], names[0])?,
                    num(vi[1], names[1])?,
                    num(vi[2], names[2])?,
                );
                let sd_names = SDV_NAMES[usize::from(c_e_n_at.is_some())];
                let s = match self.sdv {
                    Some(si) => sigmas(&f, si, sd_names)?,
                    None => Vector3::zeros(),
                };
                let cross = cross_terms(&f, self.sdv_cross, ["sdvxy", "sdvyz", "sdvzx"])?;
                let not_estimated =
                    v.iter().all(|x| *x == 0.0) && s.iter().chain(cross.iter()).all(|x| *x == 0.0);
                if not_estimated {
                    None
                } else {
                    Some(match c_e_n_at {
                        None => GnssVelocity {
                            v_n: Vector3::new(v.x, v.y, -v.z),
                            sigma_v_n: with_defaults(s, rules.default_sigma_v_n),
                        },
                        Some(c) => GnssVelocity {
                            v_n: c * v,
                            sigma_v_n: rotated_sigmas(&s, &cross, &c, rules.default_sigma_v_n),
                        },
                    })
                }
            }
        };
        Ok(Row::Fix(RawFix {
            time: RawTime::Gps(time),
            t_arrival: None,
            pos,
            sigma_pos_n,
            vel,
        }))
    }

    fn time(&self, f: &[&[u8]], rules: &RowRules) -> Result<GpsTime, LineError> {
        let shift = match self.scale {
            TimeScale::Gpst => 0,
            TimeScale::Utc => rules.leap_seconds,
            TimeScale::Jst => rules.leap_seconds - JST_MINUS_UTC_S,
        };
        let t = if f[0].contains(&b'/') {
            let date =
                parse_date(f[0]).ok_or_else(|| bad(0, "date", f[0], "is not a date YYYY/MM/DD"))?;
            let (whole, frac) = parse_hms(f[1])
                .ok_or_else(|| bad(1, "time", f[1], "is not a time HH:MM:SS.SSS"))?;
            GpsTime::from_calendar(date, whole, frac, shift)
        } else {
            let week = std::str::from_utf8(f[0])
                .ok()
                .and_then(|s| s.parse::<u32>().ok())
                .ok_or_else(|| bad(0, "week", f[0], "is not a GPS week number"))?;
            let tow = parse_f64(f[1])
                .filter(|t| (0.0..604_800.0).contains(t))
                .ok_or_else(|| bad(1, "tow", f[1], "is not a time of week in [0, 604800) s"))?;
            GpsTime::from_week_sow(i64::from(week), tow, shift)
        };
        t.ok_or_else(|| bad(0, "time", f[0], "is before the GPS epoch 1980-01-06"))
    }
}

const VEL_NAMES: [[&str; 3]; 2] = [
    ["vn(m/s)", "ve(m/s)", "vu(m/s)"],
    ["vx(m/s)", "vy(m/s)", "vz(m/s)"],
];
const SDV_NAMES: [[&str; 3]; 2] = [["sdvn", "sdve", "sdvu"], ["sdvx", "sdvy", "sdvz"]];

fn bad(i: usize, name: &'static str, text: &[u8], reason: &'static str) -> LineError {
    LineError::BadField {
        column: i + 1,
        name,
        text: String::from_utf8_lossy(text).into_owned(),
        reason,
    }
}

fn number(f: &[&[u8]], i: usize, name: &'static str) -> Result<f64, LineError> {
    let x = parse_f64(f[i]).ok_or_else(|| LineError::BadNumber {
        column: i + 1,
        name,
        text: String::from_utf8_lossy(f[i]).into_owned(),
    })?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(LineError::NonFinite {
            column: i + 1,
            name,
            text: String::from_utf8_lossy(f[i]).into_owned(),
        })
    }
}

/// Degrees, minutes, seconds in fields `i..i+3`; the sign is that of the degrees field (which
/// may be `-0`).
fn dms(f: &[&[u8]], i: usize, name: &'static str) -> Result<f64, LineError> {
    let d = number(f, i, name)?;
    let m = number(f, i + 1, name)?;
    let s = number(f, i + 2, name)?;
    if !(0.0..60.0).contains(&m) || !(0.0..60.0).contains(&s) {
        return Err(bad(i, name, f[i], "has minutes or seconds outside [0, 60)"));
    }
    let a = d.abs() + m / 60.0 + s / 3600.0;
    Ok(if f[i].starts_with(b"-") { -a } else { a })
}

fn sigmas(
    f: &[&[u8]],
    idx: [usize; 3],
    names: [&'static str; 3],
) -> Result<Vector3<f64>, LineError> {
    let mut out = Vector3::zeros();
    for k in 0..3 {
        let x = number(f, idx[k], names[k])?;
        if x < 0.0 {
            return Err(bad(
                idx[k],
                names[k],
                f[idx[k]],
                "is a negative standard deviation",
            ));
        }
        out[k] = x;
    }
    Ok(out)
}

fn cross_terms(
    f: &[&[u8]],
    idx: Option<[usize; 3]>,
    names: [&'static str; 3],
) -> Result<Vector3<f64>, LineError> {
    let Some(idx) = idx else {
        return Ok(Vector3::zeros());
    };
    let mut out = Vector3::zeros();
    for k in 0..3 {
        out[k] = number(f, idx[k], names[k])?;
    }
    Ok(out)
}

/// Each zero sigma ("not estimated") replaced by the default of its axis.
fn with_defaults(s: Vector3<f64>, default: Vector3<f64>) -> Vector3<f64> {
    s.zip_map(&default, |x, d| if x == 0.0 { d } else { x })
}

/// NED sigmas of an ECEF covariance given as sigmas `s` (x, y, z) and signed square roots
/// `cross` (xy, yz, zx): `P_n = C_e^n P_e C_n^e`. All-zero sigmas ("not estimated") give the
/// defaults.
fn rotated_sigmas(
    s: &Vector3<f64>,
    cross: &Vector3<f64>,
    c_e_n: &Matrix3<f64>,
    default: Vector3<f64>,
) -> Vector3<f64> {
    if s.iter().all(|x| *x == 0.0) {
        return default;
    }
    let sq = |x: f64| x * x.abs();
    let (xy, yz, zx) = (sq(cross[0]), sq(cross[1]), sq(cross[2]));
    let p_e = Matrix3::new(
        s[0] * s[0],
        xy,
        zx,
        xy,
        s[1] * s[1],
        yz,
        zx,
        yz,
        s[2] * s[2],
    );
    let p_n = c_e_n * p_e * c_e_n.transpose();
    Vector3::new(p_n[(0, 0)], p_n[(1, 1)], p_n[(2, 2)]).map(|v| v.max(0.0).sqrt())
}

/// `YYYY/MM/DD`.
fn parse_date(t: &[u8]) -> Option<chrono::NaiveDate> {
    let s = std::str::from_utf8(t).ok()?;
    let mut it = s.split('/');
    let y = it.next()?.parse::<i32>().ok()?;
    let m = it.next()?.parse::<u32>().ok()?;
    let d = it.next()?.parse::<u32>().ok()?;
    if it.next().is_some() {
        return None;
    }
    chrono::NaiveDate::from_ymd_opt(y, m, d)
}

/// `HH:MM:SS[.SSS]` as whole seconds of the day and the fraction of the second.
fn parse_hms(t: &[u8]) -> Option<(i64, f64)> {
    let s = std::str::from_utf8(t).ok()?;
    let mut it = s.split(':');
    let h = it.next()?.parse::<u8>().ok()?;
    let m = it.next()?.parse::<u8>().ok()?;
    let sec_text = it.next()?;
    if it.next().is_some()
        || h >= 24
        || m >= 60
        || !sec_text.starts_with(|c: char| c.is_ascii_digit())
    {
        return None;
    }
    let sec = parse_f64(sec_text.as_bytes()).filter(|x| (0.0..60.0).contains(x))?;
    let whole = sec.floor();
    Some((
        i64::from(h) * 3600 + i64::from(m) * 60 + whole as i64,
        sec - whole,
    ))
}
