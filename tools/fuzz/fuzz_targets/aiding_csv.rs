//! Aiding files (`--aid`): barometer/known-height CSV `t_s,h_m,sigma_m` and heading CSV
//! `t_s,yaw_deg,sigma_deg`. Every measurement returned must be usable by the filter.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::aiding::read_aids_from;

fuzz_target!(|data: &[u8]| {
    if let Ok(aids) = read_aids_from(std::io::Cursor::new(data), navd_fuzz::FILE) {
        for a in &aids {
            assert!(a.is_valid(), "{a:?}");
        }
    }
});
