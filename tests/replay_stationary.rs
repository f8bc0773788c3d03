//! Physics of the free-inertial replay: a vehicle at rest, error-free IMU data, one hour at
//! 200 Hz at 45 deg N. The truth is zero motion; the replay (file in, file out, every
//! mechanization) must stay within 1 cm of the start position.

mod common;

use std::path::Path;

use common::AtRest;
use navd::formats::{
    ImuFormat, ImuFormatChoice, ImuReader, ImuWriter, NavFormat, NavReader, NavRecord, NavWriter,
    NonFinitePolicy,
};
use navd::mech::MechKind;
use navd::replay::{FreeInertial, InputEvent, Replay, ReplayOptions, Threaded, ThreadedSink};

const DT: f64 = 0.005;
const ROWS: u64 = 720_000; // one hour

fn rest(t0: f64) -> AtRest {
    AtRest::new(45.0, 7.0, 300.0, [1.5, -2.0, 30.0], t0)
}

fn write_imu(path: &Path, r: &AtRest, format: ImuFormat) {
    let mut w = ImuWriter::create(path, format).unwrap();
    let samples: Box<dyn Iterator<Item = _>> = match format {
        ImuFormat::CsvRates => Box::new(r.rate_samples(DT, ROWS)),
        _ => Box::new(r.increments(DT, ROWS)),
    };
    for s in samples {
        w.write(&s).unwrap();
    }
    w.flush().unwrap();
}

/// Replays `imu` into a nav file, reads it back and returns the worst horizontal and vertical
/// distance (m) of any row from the true (fixed) position.
fn replay_and_measure(
    imu: &Path,
    out: &Path,
    r: &AtRest,
    kind: MechKind,
    threads: u8,
) -> (f64, f64) {
    let reader = ImuReader::open(imu, ImuFormatChoice::Auto, NonFinitePolicy::Pass).unwrap();
    let writer = NavWriter::create(out, NavFormat::Csv).unwrap();
    let nav = FreeInertial::new(kind, &r.state(r.t0));
    let events = reader.map(|x| x.map(InputEvent::from));
    let opts = ReplayOptions::default();
    let summary = match threads {
        1 => Replay::new(nav, writer, opts).run(events),
        2 => Replay::new(nav, writer, opts).run(Threaded::spawn(events).unwrap()),
        _ => Replay::new(nav, ThreadedSink::spawn(writer).unwrap(), opts)
            .run(Threaded::spawn(events).unwrap()),
    }
    .unwrap();
    assert_eq!(summary.epochs, ROWS);
    assert_eq!(summary.rejects.total(), 0);

    let rows: Vec<NavRecord> = NavReader::open(out, Some(NavFormat::Csv))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(rows.len() as u64, ROWS + 1);
    let (mut horiz, mut vert) = (0.0f64, 0.0f64);
    for (k, rec) in rows.iter().enumerate() {
        let est = rec.row.to_state();
        // Row k is at t0 + k dt (the initial row first).
        assert!(
            (est.t - (r.t0 + k as f64 * DT)).abs() < 1e-9,
            "row {k}: t = {}",
            est.t
        );
        let e = est.error_to(&r.state(est.t));
        horiz = horiz.max(e.dr_n.xy().norm());
        vert = vert.max(e.dr_n.z.abs());
    }
    (horiz, vert)
}

fn check(format: ImuFormat, kind: MechKind, t0: f64, threads: u8) {
    let dir = tempfile::tempdir().unwrap();
    let r = rest(t0);
    let imu = dir.path().join("imu");
    write_imu(&imu, &r, format);
    let (h, v) = replay_and_measure(&imu, &dir.path().join("nav.csv"), &r, kind, threads);
    eprintln!("{format:?} {kind:?}: worst horizontal {h:.3e} m, vertical {v:.3e} m over 1 h");
    assert!(h < 0.01, "{format:?} {kind:?}: horizontal drift {h} m");
    assert!(v < 0.01, "{format:?} {kind:?}: vertical drift {v} m");
}

#[test]
fn ned_at_rest_for_an_hour_stays_within_1_cm() {
    check(ImuFormat::CsvIncrements, MechKind::Ned, 0.0, 3);
}

#[test]
fn ecef_at_rest_for_an_hour_stays_within_1_cm() {
    check(ImuFormat::CsvIncrements, MechKind::Ecef, 0.0, 2);
}

#[test]
fn tangent_at_rest_for_an_hour_stays_within_1_cm() {
    check(ImuFormat::CsvIncrements, MechKind::Tangent, 0.0, 1);
}

#[test]
fn kfgins_input_at_rest_for_an_hour_stays_within_1_cm() {
    check(ImuFormat::KfGins, MechKind::Ned, 1234.5, 1);
}

#[test]
fn rates_input_at_rest_for_an_hour_stays_within_1_cm() {
    check(ImuFormat::CsvRates, MechKind::Ned, 100.0, 3);
}
