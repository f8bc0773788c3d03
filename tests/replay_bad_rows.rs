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
