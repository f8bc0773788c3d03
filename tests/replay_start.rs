//! The start rule of the replay: which records are skipped and where the first increment
//! begins, for increments and rates; the errors when the file does not fit the initial time.

mod common;

use common::AtRest;
use navd::formats::ImuRecord;
use navd::imu::{ImuIncrement, ImuSample};
use navd::mech::NavState;
use navd::replay::{InputEvent, Navigator, Replay, ReplayError, ReplayOptions, ReplaySummary};

const DT: f64 = 0.005;

/// A navigator that records the increments it is given.
struct Recorder {
    state: NavState,
    incs: Vec<ImuIncrement>,
}

impl Navigator for Recorder {
    fn propagate(&mut self, inc: &ImuIncrement) {
        self.incs.push(*inc);
        self.state.t = inc.t;
    }
    fn solution(&self) -> NavState {
        self.state
    }
}

fn events(
    samples: impl IntoIterator<Item = ImuSample>,
) -> Vec<Result<InputEvent, navd::formats::ReadError>> {
    samples
        .into_iter()
        .enumerate()
        .map(|(i, sample)| {
            Ok(InputEvent::Imu(ImuRecord {
                line: i as u64 + 2,
                sample,
            }))
        })
        .collect()
}

fn run(
    t_s: f64,
    samples: impl IntoIterator<Item = ImuSample>,
) -> Result<(ReplaySummary, Vec<ImuIncrement>, Vec<NavState>), ReplayError> {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], t_s);
    let nav = Recorder {
        state: r.state(t_s),
        incs: Vec::new(),
    };
    let mut out = Vec::new();
    let mut replay = Replay::new(
        nav,
        &mut out,
        ReplayOptions {
            source_name: "imu.csv".into(),
            ..Default::default()
        },
    );
    let summary = replay.run(events(samples))?;
    let (nav, _) = replay.into_parts();
    Ok((summary, nav.incs, out))
}

#[test]
fn increments_file_starting_after_t0_begins_at_t0() {
    // The simulator's files: first row at t0 + dt, covering (t0, t0 + dt].
    let t0 = 100.0;
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], t0);
    let (s, incs, out) = run(t0, r.increments(DT, 50)).unwrap();
    assert_eq!(s.epochs, 50);
    assert_eq!(s.skipped_before_start, 0);
    assert!((incs[0].dt - DT).abs() < 1e-12 && incs[0].t == t0 + DT);
    assert!((incs[0].t - incs[0].dt - t0).abs() < 1e-12);
    // The initial state first, then one row per increment.
    assert_eq!(out.len(), 51);
    assert_eq!(out[0].t, t0);
    assert_eq!(out[50].t, t0 + 50.0 * DT);
}

#[test]
fn increments_at_or_before_t_s_are_skipped() {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], 0.0);
    // Rows at 0.005 .. 10.0; start at t_s = 5.0: rows 1..=1000 end at or before it.
    let (s, incs, _) = run(5.0, r.increments(DT, 2000)).unwrap();
    assert_eq!(s.skipped_before_start, 1000);
    assert_eq!(s.epochs, 1000);
    assert!((incs[0].t - 5.005).abs() < 1e-12);
    assert!((incs[0].dt - DT).abs() < 1e-12);
}

#[test]
fn t_s_between_increment_epochs_is_an_error() {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], 0.0);
    let e = run(5.0025, r.increments(DT, 2000)).unwrap_err();
    assert!(
        matches!(e, ReplayError::StartNotOnEpoch { line: 1002, .. }),
        "{e}"
    );
    let m = e.to_string();
    assert!(m.contains("imu.csv:1002") && m.contains("5.0025"), "{m}");
}

#[test]
fn increments_starting_long_after_t_s_is_an_error() {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], 2.0);
    let e = run(0.0, r.increments(DT, 10)).unwrap_err();
    assert!(matches!(e, ReplayError::StartGap { .. }), "{e}");
}

#[test]
fn rates_start_from_the_sample_at_t_s() {
    let t0 = 20.0;
    let r = AtRest::new(45.0, 7.0, 300.0, [10.0, 5.0, 200.0], t0);
    // Rows at 0 .. 40 s; t0 = 20 s is the 4000th row.
    let samples: Vec<ImuSample> = AtRest { t0: 0.0, ..r }.rate_samples(DT, 8000).collect();
    let (s, incs, out) = run(t0, samples.iter().copied()).unwrap();
    assert_eq!(s.skipped_before_start, 4001);
    assert_eq!(s.epochs, 4000);
    assert_eq!(out.len(), 4001);
    // The first interval is (t0, t0 + dt]; constant rates integrate to rate * dt.
    assert!((incs[0].t - (t0 + DT)).abs() < 1e-12 && (incs[0].dt - DT).abs() < 1e-12);
    let (w, f) = r.rates();
    assert!((incs[0].dtheta_b - w * incs[0].dt).norm() < 1e-20);
    assert!((incs[0].dv_b - f * incs[0].dt).norm() < 1e-16);
}

#[test]
fn rates_without_a_sample_at_t_s_are_an_error() {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], 0.0);
    // Between two rows.
    let e = run(1.0025, r.rate_samples(DT, 1000)).unwrap_err();
    assert!(
        matches!(
            e,
            ReplayError::NoRateAtStart {
                prev_t: Some(_),
                ..
            }
        ),
        "{e}"
    );
    // File starting after t_s.
    let e = run(-1.0, r.rate_samples(DT, 1000)).unwrap_err();
    assert!(
        matches!(e, ReplayError::NoRateAtStart { prev_t: None, .. }),
        "{e}"
    );
}

#[test]
fn an_invalid_rate_sample_at_t_s_is_an_error() {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], 0.0);
    let mut samples: Vec<ImuSample> = r.rate_samples(DT, 100).collect();
    samples[0].accel.x = f64::NAN;
    let e = run(0.0, samples).unwrap_err();
    assert!(
        matches!(e, ReplayError::StartSampleRejected { line: 2, .. }),
        "{e}"
    );
}

#[test]
fn no_sample_after_t_s_is_an_error() {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], 0.0);
    let e = run(100.0, r.increments(DT, 10)).unwrap_err();
    assert!(
        matches!(e, ReplayError::NoDataAfterStart { skipped: 10, .. }),
        "{e}"
    );
    let e = run(0.0, std::iter::empty()).unwrap_err();
    assert!(
        matches!(e, ReplayError::NoDataAfterStart { skipped: 0, .. }),
        "{e}"
    );
}

#[test]
fn time_stamps_within_a_microsecond_of_t_s_count_as_t_s() {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 0.0, 0.0], 0.0);
    let mut samples: Vec<ImuSample> = r.increments(DT, 10).collect();
    // A printed time a little off the exact epoch: the first interval still starts at t_s.
    samples[1].t = 0.01 + 4e-7;
    let (s, incs, _) = run(0.01, samples).unwrap();
    assert_eq!(s.skipped_before_start, 2);
    assert!((incs[0].t - incs[0].dt - 0.01).abs() < 1e-15);
    // Same for rates.
    let mut samples: Vec<ImuSample> = r.rate_samples(DT, 10).collect();
    samples[2].t = 0.01 - 4e-7;
    let (s, incs, _) = run(0.01, samples).unwrap();
    assert_eq!(s.skipped_before_start, 3);
    assert!((incs[0].t - incs[0].dt - 0.01).abs() < 1e-15);
    assert_eq!(incs[0].dtheta_b, r.rates().0 * incs[0].dt);
}
