//! Our IMU CSV (`imu.csv` rates, `imu_increments.csv`): header, rows, lenient skipping, and the
//! samples through the increment builder.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::ImuFormatChoice;

fuzz_target!(|data: &[u8]| {
    navd_fuzz::read_imu(data, ImuFormatChoice::Csv);
});
