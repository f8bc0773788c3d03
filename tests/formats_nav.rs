//! Nav file formats: round trips to the written precision, the KF-GINS layout, errors.

use navd::formats::nav::{DECIMALS, KFGINS_NAV_COLUMNS, NAV_CSV_COLUMNS};
use navd::formats::{NavFormat, NavReader, NavRecord, NavRow, NavWriter, ReadError};
use proptest::prelude::*;

fn write(rows: &[NavRow], format: NavFormat) -> String {
    let mut w = NavWriter::new(Vec::new(), "mem", format);
    for r in rows {
        w.write_row(r).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

fn read(text: &str, format: Option<NavFormat>) -> Result<Vec<NavRecord>, ReadError> {
    NavReader::new(text.as_bytes(), "mem.nav", format)?.collect()
}

/// `back` equals `x` to the written precision: within half a unit of the last decimal, plus
/// the rounding of the decimal scaling (one part in 2^52 of the value).
fn assert_within_precision(x: f64, back: f64, decimals: usize, what: &str) {
    let bound = 0.5 * 10f64.powi(-(decimals as i32)) * (1.0 + 1e-9) + x.abs() * 2.3e-16;
    assert!((back - x).abs() <= bound, "{what}: wrote {x}, read {back}");
}

fn row(v: [f64; 10]) -> NavRow {
    NavRow {
        t_s: v[0],
        lat_deg: v[1],
        lon_deg: v[2],
        h_m: v[3],
        v_n_mps: [v[4], v[5], v[6]],
        roll_deg: v[7],
        pitch_deg: v[8],
        yaw_deg: v[9],
    }
}

fn rows_strategy() -> impl Strategy<Value = Vec<NavRow>> {
    let one = (
        0.0..700_000.0f64,
        -90.0..=90.0f64,
        -180.0..=180.0f64,
        -500.0..20_000.0f64,
        proptest::array::uniform3(-300.0..300.0f64),
        -180.0..=180.0f64,
        -90.0..=90.0f64,
        -180.0..=180.0f64,
    )
        .prop_map(|(t, lat, lon, h, v, r, p, y)| row([t, lat, lon, h, v[0], v[1], v[2], r, p, y]));
    proptest::collection::vec(one, 1..30)
}

proptest! {
    #[test]
    fn nav_formats_round_trip_to_the_written_precision(rows in rows_strategy()) {
        for format in [NavFormat::Csv, NavFormat::KfGins] {
            let text = write(&rows, format);
            let back = read(&text, Some(format)).unwrap();
            prop_assert_eq!(back.len(), rows.len());
            for (b, r) in back.iter().zip(&rows) {
                for ((x, y), (d, name)) in r.values().iter().zip(b.row.values()).zip(DECIMALS.iter().zip(NAV_CSV_COLUMNS)) {
                    assert_within_precision(*x, y, *d, name);
                }
            }
            // Writing what was read gives the same text: the written decimals are exact.
            let again: Vec<NavRow> = back.iter().map(|b| b.row).collect();
            prop_assert_eq!(&write(&again, format), &text);
            // Detection finds the format.
            prop_assert_eq!(NavReader::new(text.as_bytes(), "m", None).unwrap().format(), format);
        }
    }
}

#[test]
fn precision_meets_the_contract() {
    // lat/lon to at least 1e-11 deg, heights and velocities to 1e-6, angles to 1e-9 deg.
    assert!(DECIMALS[1] >= 11 && DECIMALS[2] >= 11);
    assert!(DECIMALS[3..7].iter().all(|&d| d >= 6));
    assert!(DECIMALS[7..].iter().all(|&d| d >= 9));
}

#[test]
fn csv_has_the_truth_header_and_kfgins_eleven_columns_with_week_zero() {
    let r = row([12.345, 45.1, -7.2, 310.5, 1.0, -2.0, 0.5, 1.5, -2.5, 179.9]);
    let csv = write(&[r], NavFormat::Csv);
    let first = csv.lines().next().unwrap();
    assert_eq!(
        first,
        "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg"
    );
    let kf = write(&[r, r], NavFormat::KfGins);
    for line in kf.lines() {
        let cols: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(cols.len(), KFGINS_NAV_COLUMNS.len());
        assert_eq!(cols.len(), 11);
        assert_eq!(cols[0], "0");
        assert_eq!(cols[1].parse::<f64>().unwrap(), 12.345);
        assert_eq!(cols[2].parse::<f64>().unwrap(), 45.1);
        assert_eq!(cols[10].parse::<f64>().unwrap(), 179.9);
    }
    let back = read(&kf, None).unwrap();
    assert_eq!(back[0].week, Some(0.0));
    assert_eq!(back[0].row.t_s, 12.345);
}

#[test]
fn kfgins_time_is_week_and_seconds_of_week() {
    let text = "2200 345600.5 45 7 300 0 0 0 0 0 0\n";
    let r = read(text, Some(NavFormat::KfGins)).unwrap();
    assert_eq!(r[0].week, Some(2200.0));
    assert_eq!(r[0].row.t_s, 2200.0 * 604_800.0 + 345_600.5);
}

#[test]
fn state_row_conversion_round_trips() {
    let r = row([1.0, 45.0, 7.0, 300.0, 1.0, 2.0, 3.0, 10.0, -20.0, 120.0]);
    let back = NavRow::from_state(&r.to_state());
    for (x, y) in r.values().iter().zip(back.values()) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
}

#[test]
fn malformed_nav_lines_name_file_line_and_reason() {
    let header = NAV_CSV_COLUMNS.join(",");
    let cases = [
        (
            format!("{header}\n1,2,3,4,5,6,7,8,9\n"),
            Some(NavFormat::Csv),
            ":2:",
            "expected 10 columns, found 9",
        ),
        (
            format!("{header}\n1,2,3,4,5,6,7,8,9,1O\n"),
            None,
            ":2:",
            "column 10 (yaw_deg)",
        ),
        (
            format!("{header}\n1,2,3,nan,5,6,7,8,9,10\n"),
            None,
            ":2:",
            "column 4 (h_m): non-finite",
        ),
        (
            "t_s,lat,lon\n".to_string(),
            Some(NavFormat::Csv),
            ":1:",
            "header mismatch",
        ),
        (
            "0 1 2 3 4 5 6 7 8 9 10 11\n".to_string(),
            Some(NavFormat::KfGins),
            ":1:",
            "expected 11 columns, found 12",
        ),
        (
            "0 1 2 3 4 5 6 7 8 9 x\n".to_string(),
            Some(NavFormat::KfGins),
            ":1:",
            "column 11 (yaw_deg)",
        ),
    ];
    for (text, format, line, reason) in cases {
        let m = read(&text, format).unwrap_err().to_string();
        assert!(
            m.contains("mem.nav") && m.contains(line) && m.contains(reason),
            "{m}"
        );
    }
}
