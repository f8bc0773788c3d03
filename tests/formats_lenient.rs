//! Lenient mode of the IMU and nav readers: malformed lines are skipped and counted, the good
//! lines around them are read as in a clean file, and the strict default is unchanged.

use navd::formats::skip::KEPT_MESSAGES;
use navd::formats::{
    ImuFormatChoice, ImuReader, ImuRecord, LineError, NavFormat, NavReader, NavRecord,
    NonFinitePolicy, ReadError,
};

const IMU_HEADER: &str = "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps";
const NAV_HEADER: &str = "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg";

fn imu(text: &str, choice: ImuFormatChoice, lenient: bool) -> ImuReader<&[u8]> {
    ImuReader::new(text.as_bytes(), "imu.txt", choice, NonFinitePolicy::Error)
        .unwrap()
        .with_lenient(lenient)
}

fn line_of(e: &ReadError) -> u64 {
    match e {
        ReadError::Line { line, .. } => *line,
        other => panic!("not a line error: {other}"),
    }
}

#[test]
fn imu_csv_bad_rows_stop_strict_and_are_skipped_lenient() {
    // Line 3 has a bad number, line 5 a missing column, line 6 a NaN.
    let text = format!(
        "{IMU_HEADER}\n0.01,1,2,3,4,5,6\n0.02,1,x,3,4,5,6\n0.03,1,2,3,4,5,6\n0.04,1,2,3,4,5\n\
         0.05,nan,2,3,4,5,6\n0.06,1,2,3,4,5,6\n"
    );
    // Strict: the first good row, then the error at line 3, then nothing.
    let items: Vec<_> = imu(&text, ImuFormatChoice::Auto, false).collect();
    assert_eq!(items.len(), 2);
    let e = items[1].as_ref().unwrap_err();
    assert_eq!(
        e.to_string(),
        "imu.txt:3: column 3 (dtheta_y_rad): `x` is not a number"
    );
    // Lenient: the good rows only, three skips counted with their lines.
    let mut r = imu(&text, ImuFormatChoice::Auto, true);
    let got: Vec<ImuRecord> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(
        got.iter().map(|s| s.line).collect::<Vec<_>>(),
        vec![2, 4, 7]
    );
    assert_eq!(
        got.iter().map(|s| s.sample.t).collect::<Vec<_>>(),
        vec![0.01, 0.03, 0.06]
    );
    assert_eq!(r.skipped().count(), 3);
    let lines: Vec<u64> = r.skipped().first().iter().map(line_of).collect();
    assert_eq!(lines, vec![3, 5, 6]);
    assert!(matches!(
        r.skipped().first()[1],
        ReadError::Line {
            reason: LineError::ColumnCount {
                expected: 7,
                found: 6
            },
            ..
        }
    ));
    assert!(r.skipped().first()[2].to_string().starts_with("imu.txt:6:"));
}

#[test]
fn imu_kfgins_lenient_skips_short_rows_and_keeps_the_first_messages() {
    let mut text = String::from("0.005 1 2 3 4 5 6\n");
    let bad = KEPT_MESSAGES + 3;
    for i in 0..bad {
        text.push_str(&format!("{} 1 2 3\n", 0.01 + i as f64));
    }
    text.push_str("9.0 1 2 3 4 5 6\n");
    let mut r = imu(&text, ImuFormatChoice::KfGins, true);
    let got: Vec<f64> = r.by_ref().map(|x| x.unwrap().sample.t).collect();
    assert_eq!(got, vec![0.005, 9.0]);
    assert_eq!(r.skipped().count(), bad as u64);
    assert_eq!(r.skipped().first().len(), KEPT_MESSAGES);
    // The kept messages are the first ones, in file order.
    let lines: Vec<u64> = r.skipped().first().iter().map(line_of).collect();
    assert_eq!(lines, (2..2 + KEPT_MESSAGES as u64).collect::<Vec<_>>());
}

#[test]
fn lenient_mode_does_not_forgive_a_wrong_header() {
    let text = "t_s,wrong\n0.01,1,2,3,4,5,6\n";
    let e = ImuReader::new(
        text.as_bytes(),
        "imu.csv",
        ImuFormatChoice::Csv,
        NonFinitePolicy::Error,
    )
    .map(|r| r.with_lenient(true))
    .unwrap_err();
    assert!(
        e.to_string().starts_with("imu.csv:1: header mismatch"),
        "{e}"
    );
}

#[test]
fn a_clean_file_reads_the_same_strict_and_lenient() {
    let text = format!("{IMU_HEADER}\n0.01,1,2,3,4,5,6\n# c\n\n0.02,1,2,3,4,5,6.5\n");
    let a: Vec<ImuRecord> = imu(&text, ImuFormatChoice::Auto, false)
        .map(Result::unwrap)
        .collect();
    let mut r = imu(&text, ImuFormatChoice::Auto, true);
    let b: Vec<ImuRecord> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(a, b);
    assert!(r.skipped().is_empty());
}

#[test]
fn nav_reader_lenient_skips_bad_rows() {
    let good = |t: f64| format!("{t},30,114,20,1,2,3,0.5,-0.5,90");
    let text = format!(
        "{NAV_HEADER}\n{}\n{}\n1.5,30,114\n{}\n",
        good(1.0),
        good(2.0).replace("114", "1x4"),
        good(3.0)
    );
    let strict: Vec<_> = NavReader::new(text.as_bytes(), "nav.csv", Some(NavFormat::Csv))
        .unwrap()
        .collect();
    assert_eq!(strict.len(), 2);
    assert_eq!(
        strict[1].as_ref().unwrap_err().to_string(),
        "nav.csv:3: column 3 (lon_deg): `1x4` is not a number"
    );
    let mut r = NavReader::new(text.as_bytes(), "nav.csv", None)
        .unwrap()
        .with_lenient(true);
    let rows: Vec<NavRecord> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(
        rows.iter().map(|r| (r.line, r.row.t_s)).collect::<Vec<_>>(),
        vec![(2, 1.0), (5, 3.0)]
    );
    assert_eq!(r.skipped().count(), 2);
    let lines: Vec<u64> = r.skipped().first().iter().map(line_of).collect();
    assert_eq!(lines, vec![3, 4]);
}
