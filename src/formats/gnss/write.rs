//! Writing GNSS fixes: our `gnss.csv` and the KF-GINS GNSS text, the formats the readers of
//! this module read back exactly (latitude and longitude with 12 decimals, about 0.1 um; every
//! other value as the shortest decimal that reads back to the same `f64`).

use std::fs::File;
use std::io::Write;
use std::path::Path;

use crate::formats::error::WriteError;
use crate::formats::fixed::{push_fixed, push_shortest};
use crate::formats::out::BufferedOut;
use crate::gnss::GnssFix;

/// Decimals of latitude and longitude.
const LATLON_DECIMALS: usize = 12;

/// Which text a [`GnssWriter`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GnssWriteFormat {
    /// `gnss.csv` (header, arrival time, comma separated).
    Csv,
    /// KF-GINS GNSS text (no header, no arrival time, space separated, 13 columns).
    KfGins,
}

/// Appends one fix as a row of `format` (with the newline). A fix without velocity has `NaN` in
/// the velocity columns.
pub fn push_gnss_row(buf: &mut Vec<u8>, f: &GnssFix, format: GnssWriteFormat) {
    let sep = match format {
        GnssWriteFormat::Csv => b',',
        GnssWriteFormat::KfGins => b' ',
    };
    let num = |buf: &mut Vec<u8>, x: f64| push_shortest(buf, x + 0.0);
    num(buf, f.t);
    if format == GnssWriteFormat::Csv {
        buf.push(sep);
        num(buf, f.t_arrival);
    }
    for x in [f.pos.lat_deg(), f.pos.lon_deg()] {
        buf.push(sep);
        push_fixed(buf, x, LATLON_DECIMALS);
    }
    let (v, sv) = match f.vel {
        Some(v) => (v.v_n.into(), v.sigma_v_n.into()),
        None => ([f64::NAN; 3], [f64::NAN; 3]),
    };
    let rest = [f.pos.h]
        .into_iter()
        .chain(f.sigma_pos_n.iter().copied())
        .chain(v)
        .chain(sv);
    for x in rest {
        buf.push(sep);
        num(buf, x);
    }
    buf.push(b'\n');
}

/// Writes GNSS fixes to a file in one of the [`GnssWriteFormat`]s.
#[derive(Debug)]
pub struct GnssWriter<W: Write> {
    out: BufferedOut<W>,
    format: GnssWriteFormat,
}

impl GnssWriter<File> {
    /// Creates (or truncates) `path` and writes the header if the format has one.
    pub fn create(path: impl AsRef<Path>, format: GnssWriteFormat) -> Result<Self, WriteError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::create(path).map_err(|source| WriteError {
            file: name.clone(),
            source,
        })?;
        Ok(Self::new(f, name, format))
    }
}

impl<W: Write> GnssWriter<W> {
    /// A writer to `inner`, named `file` in errors; writes the header if the format has one.
    pub fn new(inner: W, file: impl Into<String>, format: GnssWriteFormat) -> Self {
        let mut out = BufferedOut::new(inner, file);
        if format == GnssWriteFormat::Csv {
            out.buf()
                .extend_from_slice(super::rows::GNSS_CSV_COLUMNS.join(",").as_bytes());
            out.buf().push(b'\n');
        }
        Self { out, format }
    }

    /// Writes one fix.
    pub fn write(&mut self, f: &GnssFix) -> Result<(), WriteError> {
        push_gnss_row(self.out.buf(), f, self.format);
        self.out.row_done()
    }

    /// Writes out everything buffered and flushes.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        self.out.flush()
    }
}
