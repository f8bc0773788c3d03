//! KF-GINS IMU text (whitespace rows, no header), and format auto-detection.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::ImuFormatChoice;

fuzz_target!(|data: &[u8]| {
    navd_fuzz::read_imu(data, ImuFormatChoice::KfGins);
    navd_fuzz::read_imu(data, ImuFormatChoice::Auto);
});
