//! GNSS input as `GnssFormat::Csv` (lenient) and auto-detected (strict).
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::gnss::{GnssFormat, GnssReadOptions};

fuzz_target!(|data: &[u8]| {
    navd_fuzz::read_gnss(data, GnssFormat::Csv, &GnssReadOptions::default());
});
