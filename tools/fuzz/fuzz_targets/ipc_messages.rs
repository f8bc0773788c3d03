//! IMU and GNSS messages as other processes put them in shared memory (`navd/imu`,
//! `navd/gnss`): any bit pattern in every field, converted as the daemon's iceoryx2 sources
//! convert them, then checked as the ingest and aiding threads check them: the increment
//! builder's increments are finite with a positive interval, and a fix that passes the file
//! readers' check is valid for the filter.
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::formats::gnss::fix::check;
use navd::imu::{ImuLimits, IncrementBuilder};
use navd::ipc::abi::{GnssFixMsg, ImuSampleMsg};
use navd::measurements::Aid;

/// Fields read little-endian from the input, zeros once it is used up.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut b = [0u8; N];
        let n = N.min(self.0.len());
        b[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
    fn i64(&mut self) -> i64 {
        i64::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take())
    }
    fn f3(&mut self) -> [f64; 3] {
        [self.f64(), self.f64(), self.f64()]
    }
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let latency = b.f64();
    let mut builder = IncrementBuilder::new(ImuLimits::default());
    for _ in 0..3 {
        let m = ImuSampleMsg {
            layout_version: b.u32(),
            kind: b.u32(),
            seq: b.u64(),
            t_meas_ns: b.i64(),
            t_send_ns: b.i64(),
            gps_week: b.i32(),
            reserved0: b.u32(),
            gps_tow_s: b.f64(),
            gyro: b.f3(),
            accel: b.f3(),
        };
        if let Ok(input) = m.to_input(latency)
            && let Ok(Some(inc)) = builder.push(&input.sample)
        {
            assert!(
                inc.dt > 0.0 && inc.dt.is_finite() && inc.t.is_finite(),
                "{inc:?}"
            );
            assert!(
                inc.dtheta_b
                    .iter()
                    .chain(inc.dv_b.iter())
                    .all(|x| x.is_finite())
            );
        }
    }
    let m = GnssFixMsg {
        layout_version: b.u32(),
        has_velocity: b.u32(),
        seq: b.u64(),
        t_meas_ns: b.i64(),
        t_send_ns: b.i64(),
        gps_week: b.i32(),
        fix_quality: b.u32(),
        gps_tow_s: b.f64(),
        lat_rad: b.f64(),
        lon_rad: b.f64(),
        h_m: b.f64(),
        sigma_pos_n_m: b.f3(),
        v_n_mps: b.f3(),
        sigma_v_n_mps: b.f3(),
        num_satellites: b.u32(),
        reserved0: b.u32(),
    };
    let arrival = b.f64();
    if let Ok(fix) = m.to_fix(latency, arrival)
        && check(&fix).is_ok()
    {
        assert!(Aid::Gnss(fix).is_valid(), "{fix:?}");
    }
});
