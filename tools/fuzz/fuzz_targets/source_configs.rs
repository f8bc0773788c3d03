//! The daemon sources' TOML tables (`src/daemon/source/`): NMEA (`[gnss] source = "nmea"`),
//! replayed aids and IMU, the simulated IMU and GNSS. Every input is tried as each table; what
//! a table accepts is then checked the way its source checks it, without opening a file or a
//! device: reader options must read fixed GNSS text to valid fixes, an accepted simulator
//! configuration must build its source, an accepted channel size must be creatable.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::daemon::source::ImuSource;
use navd::daemon::source::nmea::NmeaSourceConfig;
use navd::daemon::source::replay::{ReplayAidConfig, ReplayImuConfig};
use navd::daemon::source::sim::{SimGnssConfig, SimImuConfig, SimImuSource};
use navd::formats::gnss::{GnssFormat, GnssReadOptions};

/// RTKLIB rows in GPS week + seconds of week, with velocities.
const RTKLIB: &[u8] = b"%  GPST latitude(deg) longitude(deg) height(m) Q ns sdn(m) sde(m) sdu(m) sdne(m) sdeu(m) sdun(m) age(s) ratio vn(m/s) ve(m/s) vu(m/s) sdvn sdve sdvu sdvne sdveu sdvun
2300 345600.000 30.500013176 114.300007823 23.2941 1 10 1.5 1.5 2.0 0 0 0 0 0 0.03 -0.05 -0.03 0.05 0.05 0.05 0 0 0
2300 604799.500 30.500016157 114.299968977 27.2816 2 10 0 1.5 2.0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
2301 0.500 30.500016157 114.299968977 27.2816 5 10 1.5 1.5 2.0 0 0 0 0 0 0 0 0 0 0 0 0 0 0
";

/// NMEA epochs across midnight UTC (GGA, RMC, GST).
const NMEA: &[u8] = b"$GNGGA,235959.00,3030.00097,N,11417.99814,E,2,12,0.8,17.282,M,10.0,M,,*45
$GNRMC,235959.00,A,3030.00097,N,11417.99814,E,0.101,142.38,290224,,,A*73
$GNGGA,000000.00,3030.00000,N,11418.00149,E,4,12,0.8,18.556,M,10.0,M,,*43
$GNGST,000000.00,1.2,1.50,1.50,0.0,1.500,1.500,2.000*48
";

/// KF-GINS GNSS text, 7 columns (no velocity).
const KFGINS: &[u8] =
    b"345600.0 30.5 114.3 25.0 1.5 1.5 2.0\n345601.0 30.5 114.3 25.0 0.5 0.5 1.0\n";

fn read_with(opts: &GnssReadOptions) {
    navd_fuzz::read_gnss(RTKLIB, GnssFormat::Rtklib, opts);
    navd_fuzz::read_gnss(NMEA, GnssFormat::Nmea, opts);
    navd_fuzz::read_gnss(KFGINS, GnssFormat::KfGins, opts);
}

fuzz_target!(|data: &[u8]| {
    let Some(text) = navd_fuzz::text(data) else {
        return;
    };
    if let Ok(c) = toml::from_str::<NmeaSourceConfig>(text) {
        // What `NmeaSource::new` checks before it opens the device.
        if let Ok(opts) = c.check() {
            read_with(&opts);
        }
    }
    if let Ok(c) = toml::from_str::<ReplayAidConfig>(text)
        && let Ok(opts) = c.read_options()
    {
        read_with(&opts);
    }
    // Opens its file first: only the table is read here.
    let _ = toml::from_str::<ReplayImuConfig>(text);
    if let Ok(c) = toml::from_str::<SimImuConfig>(text) {
        // The built-in scenario (a named file would be a file read).
        let c = SimImuConfig {
            scenario: None,
            ..c
        };
        if let Ok(src) = SimImuSource::new(&c, None) {
            let r = src.nominal_rate_hz();
            assert!(r.is_finite() && r > 0.0, "{r}");
        }
    }
    if let Ok(c) = toml::from_str::<SimGnssConfig>(text) {
        let _ = c.check();
        let (_tx, _rx) = c.channel();
    }
});
