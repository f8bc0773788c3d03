//! The simulator as a daemon source, checked against the simulator run directly: the same
//! samples and fixes, times shifted by one constant, fixes handed out at the first epoch at or
//! after their arrival, a rest after the scenario, pacing against the wall clock.

use std::time::{Duration, Instant};

use navd::daemon::source::sim::{
    AtEnd, SimGnssConfig, SimGnssSource, SimImuConfig, SimImuSource, SimOutput, sim_gnss_channel,
};
use navd::daemon::source::{AidSource, ImuInput, ImuPoll, ImuSource};
use navd::gnss::GnssFix;
use navd::imu::SampleKind;
use navd::measurements::Aid;
use navd::sim::{Scenario, Simulator};

/// 2.5 s from rest: accelerate, turn; 100 Hz IMU with errors, 5 Hz GNSS with an offset, a
/// latency and a lever arm; the scenario clock starts at 100 s.
const SCENARIO: &str = r#"
[start]
t_s = 100.0
lat_deg = 30.5
lon_deg = 114.3
h_m = 25.0
yaw_deg = 30.0
[imu]
rate_hz = 100.0
[imu.errors.gyro]
bias_deg_per_h = 5.0
arw_deg_per_sqrt_h = 0.25
[imu.errors.accel]
bias_mg = 2.0
vrw_m_per_s_per_sqrt_h = 0.03
[gnss]
rate_hz = 5.0
offset_s = 0.013
sigma_h_m = 1.5
sigma_v_m = 2.0
sigma_vel_mps = 0.05
lever_arm_b_m = [0.5, 0.0, -1.2]
latency_s = 0.07
[[segment]]
kind = "static"
duration_s = 0.5
[[segment]]
kind = "accelerate"
duration_s = 1.0
speed_mps = 3.0
[[segment]]
kind = "turn"
duration_s = 1.0
angle_deg = 20.0
"#;

struct Fixture {
    _dir: tempfile::TempDir,
    cfg: SimImuConfig,
}

fn fixture(speed: f64, output: SimOutput, at_end: AtEnd) -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short.toml");
    std::fs::write(&path, SCENARIO).unwrap();
    let cfg = SimImuConfig {
        scenario: Some(path),
        speed,
        output,
        at_end,
        ..SimImuConfig::default()
    };
    Fixture { _dir: dir, cfg }
}

/// The simulator run directly: its samples of `kind` and its fixes (delivered and pending).
fn direct(output: SimOutput) -> (Vec<navd::imu::ImuSample>, Vec<GnssFix>, f64) {
    let scenario = Scenario::from_toml(SCENARIO, "short.toml", "short").unwrap();
    let mut sim = Simulator::new(&scenario).unwrap();
    let t0 = sim.t0();
    let mut samples = Vec::new();
    let mut fixes = Vec::new();
    while let Some(e) = sim.next_epoch() {
        match output {
            SimOutput::Increments => samples.extend(e.increment),
            SimOutput::Rates => samples.push(e.rates),
        }
        fixes.extend(e.gnss);
    }
    fixes.extend(sim.drain_pending_gnss());
    (samples, fixes, t0)
}

/// Runs the source to its end, polling the GNSS source at every sample time as the aiding
/// thread does; returns the samples and, per fix, the index of the sample before which it was
/// handed out (`usize::MAX` after the end).
fn run(src: &mut SimImuSource, gnss: &mut SimGnssSource) -> (Vec<ImuInput>, Vec<(usize, Aid)>) {
    let mut samples = Vec::new();
    let mut fixes = Vec::new();
    let mut out = Vec::new();
    loop {
        match src.next(Duration::from_secs(5)).unwrap() {
            ImuPoll::Sample(s) => {
                gnss.poll(s.sample.t, &mut out).unwrap();
                fixes.extend(out.drain(..).map(|a| (samples.len(), a)));
                samples.push(s);
            }
            ImuPoll::Timeout => panic!("no timeout expected at speed 0"),
            ImuPoll::End => break,
        }
    }
    gnss.poll(f64::INFINITY, &mut out).unwrap();
    fixes.extend(out.drain(..).map(|a| (usize::MAX, a)));
    (samples, fixes)
}

#[test]
fn yields_exactly_the_simulators_increments_and_fixes_shifted_by_one_offset() {
    let f = fixture(0.0, SimOutput::Increments, AtEnd::End);
    let (tx, rx) = sim_gnss_channel(1000);
    let mut src = SimImuSource::new(&f.cfg, Some(tx)).unwrap();
    let mut gnss = SimGnssSource::new(rx);
    assert_eq!(src.kind(), SampleKind::Increments);
    assert!(src.can_wait(), "speed 0 waits for queue room");
    let (got, got_fixes) = run(&mut src, &mut gnss);
    assert!(gnss.ended());
    let (want, want_fixes, t0) = direct(SimOutput::Increments);
    let start = src.start_mono_s().unwrap();
    let offset = start - t0;
    assert_eq!(got.len(), want.len());
    assert_eq!(
        got.len(),
        250,
        "2.5 s at 100 Hz: one increment per interval"
    );
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g.sample.gyro, w.gyro, "sample {k}");
        assert_eq!(g.sample.accel, w.accel, "sample {k}");
        assert_eq!(g.sample.kind, SampleKind::Increments);
        assert!((g.sample.t - (w.t + offset)).abs() < 1e-9, "sample {k}");
        // Epoch 0 has no increment: increment k comes from epoch k + 1.
        assert_eq!(g.seq, Some(k as u64 + 1));
        assert!(g.t_send_ns > 0);
    }
    // 5 Hz from 100.013 s to 102.5 s: 13 fixes, every one delivered, none dropped.
    assert_eq!(want_fixes.len(), 13);
    assert_eq!(got_fixes.len(), want_fixes.len());
    assert_eq!(gnss.dropped(), 0);
    for ((at, aid), w) in got_fixes.iter().zip(&want_fixes) {
        let Aid::Gnss(g) = aid else {
            panic!("a GNSS fix")
        };
        assert_eq!((g.pos, g.sigma_pos_n, g.vel), (w.pos, w.sigma_pos_n, w.vel));
        assert!((g.t - (w.t + offset)).abs() < 1e-9);
        assert!((g.t_arrival - (w.t_arrival + offset)).abs() < 1e-9);
        // Handed out before the first sample at or after its arrival (navd-replay's rule).
        let first_due = got.iter().position(|s| s.sample.t >= g.t_arrival - 1e-9);
        assert_eq!(Some(*at).filter(|&i| i != usize::MAX), first_due, "{g:?}");
    }
    assert_eq!(src.stats().samples, 250);
    assert_eq!(src.stats().fixes_sent, 13);
}

#[test]
fn rates_start_at_the_first_epoch() {
    let f = fixture(0.0, SimOutput::Rates, AtEnd::End);
    let mut src = SimImuSource::new(&f.cfg, None).unwrap();
    assert_eq!(src.kind(), SampleKind::Rates);
    let (want, _, t0) = direct(SimOutput::Rates);
    let mut got = Vec::new();
    while let ImuPoll::Sample(s) = src.next(Duration::from_secs(5)).unwrap() {
        got.push(s);
    }
    let offset = src.start_mono_s().unwrap() - t0;
    assert_eq!(got.len(), 251);
    assert!((got[0].sample.t - (t0 + offset)).abs() < 1e-9);
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.sample.gyro, g.sample.accel), (w.gyro, w.accel));
        assert_eq!(g.sample.kind, SampleKind::Rates);
    }
    // Ended sources stay ended.
    assert_eq!(src.next(Duration::ZERO).unwrap(), ImuPoll::End);
}

#[test]
fn after_the_scenario_the_vehicle_comes_to_rest_and_stays() {
    let f = fixture(0.0, SimOutput::Increments, AtEnd::Rest);
    let mut src = SimImuSource::new(&f.cfg, None).unwrap();
    let (want, _, _) = direct(SimOutput::Increments);
    // The scenario's 2.5 s, then 12 s of braking from 3 m/s (a 2 s ramp, at most 1 m/s^2
    // over at least 10 s), then rest: 30 s in all.
    let mut got = Vec::new();
    for _ in 0..3000 {
        match src.next(Duration::from_secs(5)).unwrap() {
            ImuPoll::Sample(s) => got.push(s),
            other => panic!("the source must go on, got {other:?}"),
        }
    }
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.sample.gyro, g.sample.accel), (w.gyro, w.accel));
    }
    // At rest the accelerometers measure gravity only: |dv| = g dt within the 2 mg bias and
    // the noise (well under 1 %), and no turn: |dtheta| is the Earth rate, the gyro bias and
    // the angle random walk (0.25 deg/sqrt(h): 7.3e-6 rad per axis per 10 ms sample), far
    // below the 3.5e-3 rad per sample of the turn.
    let dt = 0.01;
    let g = navd::units::STANDARD_GRAVITY;
    for s in &got[2900..] {
        let dv = s.sample.accel.norm();
        assert!((dv - g * dt).abs() < 0.01 * g * dt, "{dv}");
        assert!(s.sample.gyro.norm() < 1e-4, "{}", s.sample.gyro.norm());
    }
}

#[test]
fn paced_at_ten_times_real_time_and_timeouts_keep_the_sample() {
    // 2.5 s at speed 10: the last increment is due 0.25 s after the start.
    let f = fixture(10.0, SimOutput::Increments, AtEnd::End);
    let mut src = SimImuSource::new(&f.cfg, None).unwrap();
    assert!(!src.can_wait());
    assert_eq!(src.nominal_rate_hz(), 1000.0);
    let started = Instant::now();
    let mut n = 0;
    let mut last_send = 0;
    loop {
        match src.next(Duration::from_secs(5)).unwrap() {
            ImuPoll::Sample(s) => {
                assert!(s.t_send_ns >= last_send);
                last_send = s.t_send_ns;
                n += 1;
            }
            ImuPoll::Timeout => {}
            ImuPoll::End => break,
        }
    }
    assert_eq!(n, 250);
    assert!(started.elapsed() >= Duration::from_millis(249));

    // Slowed down 100 times, the first increment is due 1 s after the start: a zero timeout
    // returns Timeout and the sample is not lost.
    let f = fixture(0.01, SimOutput::Increments, AtEnd::End);
    let mut src = SimImuSource::new(&f.cfg, None).unwrap();
    assert_eq!(src.next(Duration::ZERO).unwrap(), ImuPoll::Timeout);
    match src.next(Duration::from_secs(5)).unwrap() {
        ImuPoll::Sample(s) => assert_eq!(s.seq, Some(1)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_full_channel_drops_and_counts() {
    let f = fixture(0.0, SimOutput::Increments, AtEnd::End);
    let gcfg = SimGnssConfig { queue_capacity: 1 };
    let (tx, rx) = gcfg.channel();
    let mut src = SimImuSource::new(&f.cfg, Some(tx)).unwrap();
    while src.next(Duration::from_secs(5)).unwrap() != ImuPoll::End {}
    let mut gnss = gcfg.build(rx).unwrap();
    let mut out = Vec::new();
    gnss.poll(f64::INFINITY, &mut out).unwrap();
    // The channel holds one fix; the other 12 were dropped and counted.
    assert_eq!(out.len(), 1);
    assert_eq!(src.stats().fixes_dropped, 12);
    assert_eq!(src.stats().fixes_sent, 1);
    assert!(gnss.ended());
}
