//! What the fuzz targets share: each reader driven the way real input reaches it (bytes through
//! a `Cursor`, lines through the live stream parser), and the properties every result must have
//! besides "no panic" (the readers' documented contracts).

use std::io::Cursor;

use navd::formats::gnss::fix::check;
use navd::formats::gnss::{GnssFormat, GnssFormatChoice, GnssReadOptions, GnssReader};
use navd::formats::{ImuFormatChoice, ImuReader, NonFinitePolicy};
use navd::imu::{ImuLimits, IncrementBuilder};
use navd::measurements::Aid;

/// File name used in errors.
pub const FILE: &str = "fuzz-input";

/// Number of physical lines of `data` (a record's line number can be no larger).
pub fn line_count(data: &[u8]) -> u64 {
    data.iter().filter(|&&b| b == b'\n').count() as u64 + 1
}

/// Reads `data` as an IMU file with `choice`: strictly with non-finite values refused, and
/// leniently with them passed on to the increment builder (the replay's path).
pub fn read_imu(data: &[u8], choice: ImuFormatChoice) {
    let lines = line_count(data);
    for (policy, lenient) in [
        (NonFinitePolicy::Error, false),
        (NonFinitePolicy::Pass, true),
    ] {
        let Ok(reader) = ImuReader::new(Cursor::new(data), FILE, choice, policy) else {
            continue;
        };
        let mut reader = reader.with_lenient(lenient);
        let mut builder = IncrementBuilder::new(ImuLimits::default());
        let mut last_line = 0;
        for r in reader.by_ref() {
            let Ok(rec) = r else { continue };
            assert!(
                rec.line > last_line && rec.line <= lines,
                "line {}",
                rec.line
            );
            last_line = rec.line;
            let s = rec.sample;
            if policy == NonFinitePolicy::Error {
                let finite = s.t.is_finite()
                    && s.gyro.iter().all(|x| x.is_finite())
                    && s.accel.iter().all(|x| x.is_finite());
                assert!(finite, "non-finite value passed in strict mode: {s:?}");
            }
            if let Ok(Some(inc)) = builder.push(&s) {
                assert!(inc.dt > 0.0 && inc.dt.is_finite(), "{inc:?}");
                assert!(inc.t.is_finite(), "{inc:?}");
                assert!(
                    inc.dtheta_b
                        .iter()
                        .chain(inc.dv_b.iter())
                        .all(|x| x.is_finite())
                );
            }
        }
        assert!(reader.skipped().count() <= lines);
    }
}

/// Reads `data` as a GNSS file: as `format` leniently, and auto-detected strictly. Every fix
/// returned must pass the validity check the filter relies on.
pub fn read_gnss(data: &[u8], format: GnssFormat, base: &GnssReadOptions) {
    let lines = line_count(data);
    for (choice, lenient) in [
        (GnssFormatChoice::Format(format), true),
        (GnssFormatChoice::Auto, false),
    ] {
        let opts = GnssReadOptions {
            format: choice,
            lenient,
            ..*base
        };
        let Ok(reader) = GnssReader::new(Cursor::new(data), FILE, &opts) else {
            continue;
        };
        let mut n = 0u64;
        let mut reader = reader;
        for r in reader.by_ref() {
            let Ok(rec) = r else { continue };
            assert!(rec.line >= 1 && rec.line <= lines, "line {}", rec.line);
            if let Err(why) = check(&rec.fix) {
                panic!("invalid fix returned: {why}: {:?}", rec.fix);
            }
            assert!(Aid::Gnss(rec.fix).is_valid(), "{:?}", rec.fix);
            n += 1;
        }
        assert_eq!(reader.stats().fixes, n, "{:?}", reader.stats());
    }
}

/// `data` as UTF-8 text (what `read_to_string` gives a configuration loader), if it is.
pub fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// Every number of `s` is finite.
pub fn state_finite(s: &navd::mech::NavState) -> bool {
    [s.t, s.pos.lat, s.pos.lon, s.pos.h]
        .iter()
        .chain(s.v_n.iter())
        .chain(s.q_b_n.coords.iter())
        .all(|x| x.is_finite())
}
