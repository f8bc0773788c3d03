//! Bad IMU rows (non-finite values, time going backwards, repeated time, out of range, a long
//! gap) are rejected and counted by reason; the replay goes on and its output stays finite.

mod common;

use common::AtRest;
use navd::formats::{
    ImuFormatChoice, ImuReader, NavFormat, NavReader, NavRecord, NavWriter, NonFinitePolicy,
};
use navd::mech::MechKind;
use navd::replay::{FreeInertial, InputEvent, Replay, ReplayOptions};

const DT: f64 = 0.005;

fn row(t: &str, v: [String; 6]) -> String {
    format!("{t},{}\n", v.join(","))
}

#[test]
fn bad_rows_are_rejected_counted_and_the_output_stays_finite() {
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 1.0, 60.0], 0.0);
    let (w, f) = r.rates();
    let vals = || {
        [
            (w.x * DT).to_string(),
            (w.y * DT).to_string(),
            (w.z * DT).to_string(),
            (f.x * DT).to_string(),
            (f.y * DT).to_string(),
            (f.z * DT).to_string(),
        ]
    };
    let t = |k: u64| (k as f64 * DT).to_string();
    let mut text =
        String::from("t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps\n");
    let mut rows = 0u64;
    for k in 1..=2000u64 {
        if (1001..=1300).contains(&k) {
            continue; // a 1.5 s gap: the row after it is rejected and restarts the increments
        }
        let mut v = vals();
        let mut tk = t(k);
        match k {
            100 => v[3] = "NaN".into(),
            200 => tk = "nan".into(),
            300 => v[0] = "inf".into(),
            600 => v[2] = (50.0 * DT).to_string(), // 50 rad/s: beyond the 2000 deg/s limit
            _ => {}
        }
        text += &row(&tk, v.clone());
        rows += 1;
        if k == 400 {
            text += &row(&tk, v); // repeated time
            rows += 1;
        }
        if k == 500 {
            text += &row(&t(400), vals()); // time going backwards
            rows += 1;
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let imu = dir.path().join("bad.csv");
    std::fs::write(&imu, text).unwrap();
    let out = dir.path().join("nav.csv");

    for kind in [MechKind::Ned, MechKind::Ecef, MechKind::Tangent] {
        let reader = ImuReader::open(&imu, ImuFormatChoice::Auto, NonFinitePolicy::Pass).unwrap();
        let writer = NavWriter::create(&out, NavFormat::Csv).unwrap();
        let mut replay = Replay::new(
            FreeInertial::new(kind, &r.state(0.0)),
            writer,
            ReplayOptions::default(),
        );
        let s = replay.run(reader.map(|x| x.map(InputEvent::from))).unwrap();
        drop(replay);
        let rj = s.rejects;
        assert_eq!(rj.non_finite, 3, "{rj:?}");
        assert_eq!(rj.time_not_increasing, 2, "{rj:?}");
        assert_eq!(rj.out_of_range, 1, "{rj:?}");
        assert_eq!(rj.gap_too_long, 1, "{rj:?}");
        assert_eq!(s.epochs, rows - rj.total());
        assert_eq!(s.last_t, 2000.0 * DT);

        // The output parses with non-finite values refused, has one row per epoch plus the
        // initial one, and its times increase.
        let back: Vec<NavRecord> = NavReader::open(&out, Some(NavFormat::Csv))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(back.len() as u64, s.epochs + 1);
        assert!(back.windows(2).all(|p| p[1].row.t_s > p[0].row.t_s));
        assert!(
            back.iter()
                .all(|b| b.row.values().iter().all(|x| x.is_finite()))
        );
    }
}

#[test]
fn rejected_increments_with_valid_times_do_not_disturb_a_vehicle_at_rest() {
    // At rest, losing an interval loses nothing: the solution must stay at rest. (Merging the
    // lost interval into the next increment's dt would integrate gravity over two intervals
    // against one of specific force: a g dt = 4.9 cm/s velocity error per bad row.) A row
    // whose *time* is bad cannot end an interval, so its interval is merged into the next one;
    // that case is not tested here.
    let r = AtRest::new(45.0, 7.0, 300.0, [0.0, 1.0, 60.0], 0.0);
    let mut samples: Vec<_> = r.increments(DT, 4000).collect();
    samples[100].accel.x = f64::NAN;
    samples[200].gyro.z = f64::INFINITY;
    samples[300].gyro.y = 50.0 * DT; // 50 rad/s: out of range
    // Extra records with a time that does not advance: a stale one (time going backwards) and
    // a duplicate (repeated time). Their rejection loses no interval.
    let stale = samples[300];
    samples.insert(501, stale);
    let dup = samples[400];
    samples.insert(401, dup);
    let events = || {
        samples.iter().enumerate().map(|(i, s)| {
            Ok(InputEvent::Imu(navd::formats::ImuRecord {
                line: i as u64 + 2,
                sample: *s,
            }))
        })
    };
    for kind in [MechKind::Ned, MechKind::Ecef, MechKind::Tangent] {
        let mut out = Vec::new();
        let mut replay = Replay::new(
            FreeInertial::new(kind, &r.state(0.0)),
            &mut out,
            ReplayOptions::default(),
        );
        let s = replay.run(events()).unwrap();
        assert_eq!(s.rejects.total(), 5, "{:?}", s.rejects);
        for st in &out {
            let e = st.error_to(&r.state(st.t));
            assert!(
                st.v_n.norm() < 1e-6,
                "{kind:?} t={}: v_n = {}",
                st.t,
                st.v_n
            );
            assert!(
                e.dr_n.norm() < 1e-3,
                "{kind:?} t={}: dr_n = {}",
                st.t,
                e.dr_n
            );
        }
    }
}
