//! NMEA 0183 logs through the file reader: without a configured date (epochs wait for the
//! first RMC) and with one.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::gnss::{GnssFormat, GnssReadOptions, NaiveDate, NmeaOptions};

fuzz_target!(|data: &[u8]| {
    navd_fuzz::read_gnss(data, GnssFormat::Nmea, &GnssReadOptions::default());
    let dated = GnssReadOptions {
        nmea: NmeaOptions {
            date: NaiveDate::from_ymd_opt(2024, 2, 29),
            ..NmeaOptions::default()
        },
        ..GnssReadOptions::default()
    };
    navd_fuzz::read_gnss(data, GnssFormat::Nmea, &dated);
});
