//! IMU file formats: exact round trips, format detection, equality of the CSV and KF-GINS
//! readers, and error messages for malformed lines.

use nalgebra::Vector3;
use navd::formats::{
    ImuFormat, ImuFormatChoice, ImuReader, ImuRecord, ImuWriter, LineError, NonFinitePolicy,
    ReadError,
};
use navd::imu::{ImuSample, SampleKind};
use proptest::prelude::*;

fn read(text: &str, choice: ImuFormatChoice) -> Result<Vec<ImuRecord>, ReadError> {
    ImuReader::new(text.as_bytes(), "mem.txt", choice, NonFinitePolicy::Error)?.collect()
}

fn write(samples: &[ImuSample], format: ImuFormat) -> String {
    let mut w = ImuWriter::new(Vec::new(), "mem", format).unwrap();
    for s in samples {
        w.write(s).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

/// Awkward values: tiny, huge, negative zero, many digits, subnormal.
fn awkward_samples(kind: SampleKind) -> Vec<ImuSample> {
    let vals = [
        0.1,
        -0.0,
        1.0 / 3.0,
        -2.141408777342583e-7,
        9.80665,
        1e-300,
        -4.9e-324,
        123456789.12345679,
        f64::MAX,
        f64::MIN_POSITIVE,
        -0.04898903317122881,
        7.2921150e-5 * 0.005,
    ];
    (0..vals.len())
        .map(|i| {
            let v = |j: usize| vals[(i + j) % vals.len()];
            ImuSample {
                t: 1000.0 + i as f64 * 0.005 + 1e-9 * i as f64,
                gyro: Vector3::new(v(0), v(1), v(2)),
                accel: Vector3::new(v(3), v(4), v(5)),
                kind,
            }
        })
        .collect()
}

fn assert_bit_equal(a: &ImuSample, b: &ImuSample) {
    let bits = |s: &ImuSample| {
        let mut v = vec![s.t.to_bits()];
        v.extend(s.gyro.iter().chain(s.accel.iter()).map(|x| x.to_bits()));
        v
    };
    assert_eq!(bits(a), bits(b), "{a:?} vs {b:?}");
    assert_eq!(a.kind, b.kind);
}

#[test]
fn every_imu_format_round_trips_bit_for_bit() {
    for format in [
        ImuFormat::CsvRates,
        ImuFormat::CsvIncrements,
        ImuFormat::KfGins,
    ] {
        let samples = awkward_samples(format.kind());
        let text = write(&samples, format);
        for choice in [
            ImuFormatChoice::Auto,
            if format == ImuFormat::KfGins {
                ImuFormatChoice::KfGins
            } else {
                ImuFormatChoice::Csv
            },
        ] {
            let reader =
                ImuReader::new(text.as_bytes(), "m", choice, NonFinitePolicy::Error).unwrap();
            assert_eq!(reader.format(), format);
            let back: Vec<ImuRecord> = reader.collect::<Result<_, _>>().unwrap();
            assert_eq!(back.len(), samples.len());
            for (r, s) in back.iter().zip(&samples) {
                assert_bit_equal(&r.sample, s);
            }
            // Line numbers: the CSV header is line 1.
            let first_line = if format == ImuFormat::KfGins { 1 } else { 2 };
            assert_eq!(back[0].line, first_line);
        }
    }
}

#[test]
fn writer_refuses_the_wrong_kind() {
    let mut w = ImuWriter::new(Vec::new(), "x", ImuFormat::KfGins).unwrap();
    let s = awkward_samples(SampleKind::Rates)[0];
    assert!(w.write(&s).is_err());
}

#[test]
fn csv_header_tells_rates_from_increments() {
    let rates = "t_s,gyro_x_rps,gyro_y_rps,gyro_z_rps,accel_x_mps2,accel_y_mps2,accel_z_mps2\n0,1,2,3,4,5,6\n";
    let incs =
        "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps\n0,1,2,3,4,5,6\n";
    assert_eq!(
        read(rates, ImuFormatChoice::Auto).unwrap()[0].sample.kind,
        SampleKind::Rates
    );
    assert_eq!(
        read(incs, ImuFormatChoice::Csv).unwrap()[0].sample.kind,
        SampleKind::Increments
    );
    // Blanks around header names and values, CRLF line endings and comments are accepted.
    let spaced = "# recorded 2024\r\nt_s, dtheta_x_rad ,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps\r\n 0 ,1,2,3,4,5, 6\r\n\r\n";
    let r = read(spaced, ImuFormatChoice::Auto).unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(r[0].line, 3);
    assert_eq!(r[0].sample.accel, Vector3::new(4.0, 5.0, 6.0));
}

#[test]
fn kfgins_and_csv_readers_give_identical_samples_for_the_same_numbers() {
    // The same numeric tokens in both layouts, written in varied but equivalent styles.
    let rows = [
        [
            "0.005",
            "2.141408777342583e-7",
            "-1.33520712629722E-7",
            "0",
            "-0.0017109848289399202",
            "-8.551128156975121e-4",
            "-0.04898903317122881",
        ],
        [
            "0.01",
            "+2.141408777342583e-07",
            "-0.000000133520712629722",
            "-0.0",
            "-1.7109848289399202e-3",
            ".0008551128156975121",
            "-4.898903317122881e-2",
        ],
        ["1e-2", "1", "2.", "3", "4", "5", "6"],
    ];
    let csv: String = std::iter::once(
        "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps".to_string(),
    )
    .chain(rows.iter().map(|r| r.join(",")))
    .map(|l| l + "\n")
    .collect();
    let kf: String = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let sep = ["   ", "\t", " \t "][i];
            format!("{}{}\n", r.join(sep), if i == 1 { "  " } else { "" })
        })
        .collect();
    let kf = format!("# KF-GINS\n\n{kf}");
    let a = read(&csv, ImuFormatChoice::Auto).unwrap();
    let b = read(&kf, ImuFormatChoice::Auto).unwrap();
    assert_eq!(a.len(), 3);
    assert_eq!(b.len(), 3);
    for (x, y) in a.iter().zip(&b) {
        assert_bit_equal(&x.sample, &y.sample);
    }
    // And the values are the decimal numbers written (checked against std's parser on
    // canonical spellings).
    assert_eq!(a[1].sample.accel.y, 0.0008551128156975121);
    assert_eq!(a[1].sample.gyro.y, -1.33520712629722e-7);
}

proptest! {
    #[test]
    fn kfgins_and_csv_files_of_the_same_samples_read_the_same(
        vals in proptest::collection::vec(proptest::array::uniform7(-1e3f64..1e3), 1..20)
    ) {
        let samples: Vec<ImuSample> = vals
            .iter()
            .map(|v| ImuSample {
                t: v[0],
                gyro: Vector3::new(v[1], v[2], v[3]),
                accel: Vector3::new(v[4], v[5], v[6]),
                kind: SampleKind::Increments,
            })
            .collect();
        let a = read(&write(&samples, ImuFormat::CsvIncrements), ImuFormatChoice::Auto).unwrap();
        let b = read(&write(&samples, ImuFormat::KfGins), ImuFormatChoice::Auto).unwrap();
        prop_assert_eq!(a.len(), samples.len());
        for ((x, y), s) in a.iter().zip(&b).zip(&samples) {
            assert_bit_equal(&x.sample, &y.sample);
            assert_bit_equal(&x.sample, s);
        }
    }
}

#[test]
fn kfgins_extra_trailing_columns_are_ignored_but_must_be_consistent() {
    let ok = "1 0 0 0 0 0 -0.049 99 98\n2 0 0 0 0 0 -0.049 97 96\n";
    let r = read(ok, ImuFormatChoice::KfGins).unwrap();
    assert_eq!(r.len(), 2);
    assert_eq!(r[1].sample.accel.z, -0.049);
    let bad = "1 0 0 0 0 0 -0.049 99\n2 0 0 0 0 0 -0.049\n";
    let e = read(bad, ImuFormatChoice::KfGins).unwrap_err();
    assert!(
        matches!(
            e,
            ReadError::Line {
                line: 2,
                reason: LineError::ColumnCount {
                    expected: 8,
                    found: 7
                },
                ..
            }
        ),
        "{e}"
    );
}

/// Reads `text` from a real file named `name` and returns the error message.
fn error_of(name: &str, text: &str, choice: ImuFormatChoice) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    let r: Result<Vec<ImuRecord>, ReadError> =
        ImuReader::open(&path, choice, NonFinitePolicy::Error).and_then(|rd| rd.collect());
    let msg = r.unwrap_err().to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "no file name in: {msg}"
    );
    msg
}

const INC_HEADER: &str = "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps\n";

#[test]
fn malformed_lines_are_reported_with_file_line_and_reason() {
    // Wrong column count (CSV: too few, too many).
    let m = error_of(
        "a.csv",
        &format!("{INC_HEADER}0.005,1,2,3,4,5,6\n0.01,1,2,3,4,5\n"),
        ImuFormatChoice::Auto,
    );
    assert!(
        m.contains(":3:") && m.contains("expected 7 columns, found 6"),
        "{m}"
    );
    let m = error_of(
        "a.csv",
        &format!("{INC_HEADER}0.005,1,2,3,4,5,6,7\n"),
        ImuFormatChoice::Csv,
    );
    assert!(
        m.contains(":2:") && m.contains("expected 7 columns, found 8"),
        "{m}"
    );
    // KF-GINS: too few.
    let m = error_of("a.txt", "# c\n0.005 1 2 3 4 5\n", ImuFormatChoice::KfGins);
    assert!(
        m.contains(":2:") && m.contains("expected 7 columns, found 6"),
        "{m}"
    );
    // Bad number, with the column named.
    let m = error_of(
        "b.csv",
        &format!("{INC_HEADER}0.005,1,2,x3,4,5,6\n"),
        ImuFormatChoice::Auto,
    );
    assert!(
        m.contains(":2:") && m.contains("column 4 (dtheta_z_rad)") && m.contains("`x3`"),
        "{m}"
    );
    let m = error_of(
        "b.txt",
        "0.005 1 2 3 4 5 6\n\n0.01 1 2 3 4 5e 6\n",
        ImuFormatChoice::Auto,
    );
    assert!(
        m.contains(":3:") && m.contains("column 6 (dv_y)") && m.contains("not a number"),
        "{m}"
    );
    let m = error_of(
        "b.csv",
        &format!("{INC_HEADER}0.005,1,,3,4,5,6\n"),
        ImuFormatChoice::Auto,
    );
    assert!(
        m.contains(":2:") && m.contains("column 3 (dtheta_y_rad)"),
        "{m}"
    );
    // Non-finite values (NaN, infinity, overflow), with the column named.
    for (tok, col) in [
        ("NaN", "column 5 (dv_x_mps)"),
        ("inf", "column 5 (dv_x_mps)"),
        ("1e999", "column 5 (dv_x_mps)"),
    ] {
        let m = error_of(
            "c.csv",
            &format!("{INC_HEADER}0.005,1,2,3,{tok},5,6\n"),
            ImuFormatChoice::Auto,
        );
        assert!(
            m.contains(":2:") && m.contains(col) && m.contains("non-finite"),
            "{m}"
        );
    }
    let m = error_of(
        "c.txt",
        "0.005 1 2 3 4 5 6\n0.01 nan 2 3 4 5 6\n",
        ImuFormatChoice::Auto,
    );
    assert!(
        m.contains(":2:") && m.contains("column 2 (dtheta_x)") && m.contains("non-finite"),
        "{m}"
    );
    // Header mismatch: misspelt column, CSV without header, header given to --imu-format csv.
    let m = error_of(
        "d.csv",
        "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mp\n",
        ImuFormatChoice::Auto,
    );
    assert!(
        m.contains(":1:") && m.contains("header mismatch") && m.contains("dv_z_mp`"),
        "{m}"
    );
    let m = error_of(
        "d.csv",
        "# no header\n0.005,1,2,3,4,5,6\n",
        ImuFormatChoice::Auto,
    );
    assert!(m.contains(":2:") && m.contains("header mismatch"), "{m}");
    let m = error_of("d.txt", "0.005 1 2 3 4 5 6\n", ImuFormatChoice::Csv);
    assert!(m.contains(":1:") && m.contains("header mismatch"), "{m}");
    // Neither format; empty file.
    let m = error_of("e.txt", "hello world\n", ImuFormatChoice::Auto);
    assert!(
        m.contains(":1:") && m.contains("cannot tell the format"),
        "{m}"
    );
    let m = error_of("e.txt", "\n# only a comment\n", ImuFormatChoice::Auto);
    assert!(m.contains("no header or data line"), "{m}");
    // A missing file names the file.
    let e = ImuReader::open(
        "/nonexistent/imu.csv",
        ImuFormatChoice::Auto,
        NonFinitePolicy::Error,
    )
    .unwrap_err();
    assert!(e.to_string().contains("/nonexistent/imu.csv"), "{e}");
}

#[test]
fn reading_stops_after_the_first_error() {
    let text = format!("{INC_HEADER}0.005,1,2,3,4,5,6\n0.01,bad,2,3,4,5,6\n0.015,1,2,3,4,5,6\n");
    let items: Vec<_> = ImuReader::new(
        text.as_bytes(),
        "m",
        ImuFormatChoice::Auto,
        NonFinitePolicy::Error,
    )
    .unwrap()
    .collect();
    assert_eq!(items.len(), 2);
    assert!(items[0].is_ok() && items[1].is_err());
}

#[test]
fn non_finite_values_pass_when_asked() {
    let text = format!("{INC_HEADER}0.005,1,2,3,NaN,5,6\n0.01,1,2,3,-inf,5,6\n");
    let r: Vec<ImuRecord> = ImuReader::new(
        text.as_bytes(),
        "m",
        ImuFormatChoice::Auto,
        NonFinitePolicy::Pass,
    )
    .unwrap()
    .collect::<Result<_, _>>()
    .unwrap();
    assert!(r[0].sample.accel.x.is_nan());
    assert_eq!(r[1].sample.accel.x, f64::NEG_INFINITY);
    // Syntax errors still stop the reader.
    let text = format!("{INC_HEADER}0.005,1,2,3,4,5\n");
    let e = ImuReader::new(
        text.as_bytes(),
        "m",
        ImuFormatChoice::Auto,
        NonFinitePolicy::Pass,
    )
    .unwrap()
    .next()
    .unwrap();
    assert!(e.is_err());
}
