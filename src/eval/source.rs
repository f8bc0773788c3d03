//! Reading the two trajectories: a filtered CSV, a nav CSV (`truth.csv` or plain navd-replay
//! output) or KF-GINS nav text, told apart by the first content line.

use std::fs::File;
use std::io::{BufRead, BufReader, Cursor, Read};
use std::path::Path;

use nalgebra::Matrix3;

use crate::filter::aiding::PhaseKind;
use crate::formats::filtered::is_filtered_header;
use crate::formats::{
    FilteredReader, FilteredRow, NavBlock, NavFormat, NavReader, NavRecord, ReadError,
};
use crate::mech::NavState;

/// The kind of a trajectory file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryFormat {
    /// The filtered CSV of the aided replay (with covariance and phase).
    Filtered,
    /// Nav CSV: `truth.csv` or the plain navd-replay output.
    NavCsv,
    /// KF-GINS nav text.
    KfGins,
}

impl TrajectoryFormat {
    /// Name in reports (`filtered`, `nav_csv`, `kfgins`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Filtered => "filtered",
            Self::NavCsv => "nav_csv",
            Self::KfGins => "kfgins",
        }
    }
}

/// Covariance blocks of the position, velocity and attitude errors (SI: m^2, (m/s)^2, rad^2);
/// they hold `NaN` where the file has none (before the filter runs).
pub type NavCovariance = [Matrix3<f64>; 3];

/// One row of a trajectory file, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// 1-based line in the file.
    pub line: u64,
    /// The state (time, position, velocity, attitude).
    pub state: NavState,
    /// Error covariance blocks (filtered files only).
    pub cov: Option<NavCovariance>,
    /// Filter phase (filtered files only).
    pub phase: Option<PhaseKind>,
}

impl Sample {
    fn of_filtered(line: u64, row: &FilteredRow) -> Self {
        Self {
            line,
            state: row.nav.to_state(),
            cov: Some([
                row.block_covariance(NavBlock::Position),
                row.block_covariance(NavBlock::Velocity),
                row.block_covariance(NavBlock::Attitude),
            ]),
            phase: Some(row.phase),
        }
    }

    fn of_nav(r: &NavRecord) -> Self {
        Self {
            line: r.line,
            state: r.row.to_state(),
            cov: None,
            phase: None,
        }
    }
}

/// The input after format detection: the lines read to detect it, then the rest.
type Rewound<R> = std::io::Chain<Cursor<Vec<u8>>, R>;

/// A streaming reader of any trajectory file: an iterator of [`Sample`]s that stops after the
/// first error.
#[derive(Debug)]
pub enum TrajectoryReader<R: BufRead> {
    /// A filtered CSV.
    Filtered(FilteredReader<Rewound<R>>),
    /// A nav CSV or KF-GINS nav text.
    Nav(NavReader<Rewound<R>>),
}

impl TrajectoryReader<BufReader<File>> {
    /// Opens `path` and detects its format.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let f = File::open(path).map_err(|source| ReadError::Io {
            file: name.clone(),
            source,
        })?;
        Self::new(BufReader::with_capacity(1 << 16, f), name)
    }
}

impl<R: BufRead> TrajectoryReader<R> {
    /// A reader of `reader`, named `file` in errors. The first content line (not blank, not a
    /// `#` comment) decides: the filtered CSV header, else whatever [`NavReader`] detects (the
    /// nav CSV header or a KF-GINS row; anything else is an error).
    pub fn new(mut reader: R, file: impl Into<String>) -> Result<Self, ReadError> {
        let file = file.into();
        let mut prefix = Vec::new();
        let filtered = loop {
            let start = prefix.len();
            let n = reader
                .read_until(b'\n', &mut prefix)
                .map_err(|source| ReadError::Io {
                    file: file.clone(),
                    source,
                })?;
            if n == 0 {
                break false;
            }
            let line = prefix[start..].trim_ascii();
            if !line.is_empty() && line[0] != b'#' {
                break is_filtered_header(line);
            }
        };
        let rewound = Cursor::new(prefix).chain(reader);
        Ok(if filtered {
            Self::Filtered(FilteredReader::new(rewound, file)?)
        } else {
            Self::Nav(NavReader::new(rewound, file, None)?)
        })
    }

    /// The detected format.
    pub fn format(&self) -> TrajectoryFormat {
        match self {
            Self::Filtered(_) => TrajectoryFormat::Filtered,
            Self::Nav(r) => match r.format() {
                NavFormat::Csv => TrajectoryFormat::NavCsv,
                NavFormat::KfGins => TrajectoryFormat::KfGins,
            },
        }
    }
}

impl<R: BufRead> Iterator for TrajectoryReader<R> {
    type Item = Result<Sample, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self {
            Self::Filtered(r) => r
                .next()
                .map(|x| x.map(|rec| Sample::of_filtered(rec.line, &rec.row))),
            Self::Nav(r) => r.next().map(|x| x.map(|rec| Sample::of_nav(&rec))),
        }
    }
}
