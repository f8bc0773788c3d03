//! Scalar aiding files (`navd-replay --aid`): altitude and heading CSV.

use navd::formats::ReadError;
use navd::formats::aiding::{read_aids, read_aids_from};
use navd::measurements::Aid;

fn file(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("aid.csv");
    std::fs::write(&p, text).unwrap();
    (dir, p)
}

#[test]
fn altitude_and_heading_files_read_in_si() {
    let (_d, p) = file("t_s,h_m,sigma_m\n10.0,25.5,0.3\n# comment\n11.0,25.7,0.3\n");
    let a = read_aids(&p).unwrap();
    assert_eq!(a.len(), 2);
    assert_eq!(
        a[1],
        Aid::Altitude {
            t: 11.0,
            t_arrival: 11.0,
            h_m: 25.7,
            sigma_m: 0.3
        }
    );
    let (_d, p) = file("t_s,yaw_deg,sigma_deg\n5.0,90.0,0.5\n");
    match read_aids(&p).unwrap()[0] {
        Aid::Heading {
            yaw_rad, sigma_rad, ..
        } => {
            assert!((yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
            assert!((sigma_rad - 0.5f64.to_radians()).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_files_name_the_line_and_the_reason() {
    for (text, want) in [
        ("t_s,h\n1,2\n", "aid.csv:1: header mismatch"),
        (
            "t_s,h_m,sigma_m\n1,2\n",
            "aid.csv:2: expected 3 columns, found 2",
        ),
        (
            "t_s,h_m,sigma_m\n1,x,3\n",
            "aid.csv:2: column 2 (h_m): `x` is not a number",
        ),
        ("t_s,h_m,sigma_m\n1,2,0\n", "aid.csv:2: invalid fix"),
        ("t_s,yaw_deg,sigma_deg\n1,NaN,1\n", "aid.csv:2: invalid fix"),
    ] {
        let (_d, p) = file(text);
        let e = read_aids(&p).unwrap_err().to_string();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}

#[test]
fn a_reader_reads_as_the_file_does_and_refuses_bytes_that_are_not_utf8() {
    let text = "t_s,h_m,sigma_m\n10.0,25.5,0.3\n11.0,25.7,0.3\n";
    let (_d, p) = file(text);
    let from_file = read_aids(&p).unwrap();
    let from_reader = read_aids_from(text.as_bytes(), "mem").unwrap();
    assert_eq!(from_file, from_reader);
    let e = read_aids_from(&b"t_s,h_m,sigma_m\n1.0,\xff,0.3\n"[..], "mem.csv").unwrap_err();
    assert!(matches!(e, ReadError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("mem.csv"), "{e}");
}
