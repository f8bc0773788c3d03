//! GNSS input as `GnssFormat::KfGins` (lenient) and auto-detected (strict).
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::gnss::{GnssFormat, GnssReadOptions};

fuzz_target!(|data: &[u8]| {
    navd_fuzz::read_gnss(data, GnssFormat::KfGins, &GnssReadOptions::default());
});
