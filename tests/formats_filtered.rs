//! The filtered CSV: writer -> reader round trips to the written precision, the covariance
//! blocks rebuilt from sigmas and correlations, and rejection of bad rows by file and line.

use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};
use navd::earth::Geodetic;
use navd::filter::aiding::{
    AlignStatus, AligningEstimate, FilteredEpoch, NoiseScale, PhaseKind, Status, align_wait, known,
};
use navd::filter::sensors::SensorEstimates;
use navd::formats::filtered::{DECIMALS, FILTERED_COLUMNS, FILTERED_COLUMNS_V1};
use navd::formats::{FilteredReader, FilteredRow, FilteredWriter, NavBlock, NavRow, ReadError};
use navd::mech::NavState;
use proptest::prelude::*;

const TRUTH_HEADER: &str =
    "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg";

fn write(rows: &[FilteredRow]) -> String {
    let mut w = FilteredWriter::new(Vec::new(), "mem");
    for r in rows {
        w.write_row(r).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

fn read(text: &str) -> Result<Vec<FilteredRow>, ReadError> {
    FilteredReader::new(text.as_bytes(), "mem.csv")?
        .map(|r| r.map(|r| r.row))
        .collect()
}

fn phase(code: u8) -> PhaseKind {
    [
        PhaseKind::Levelling,
        PhaseKind::AwaitingHeading,
        PhaseKind::Resetting,
        PhaseKind::Running,
    ][code as usize]
}

/// A sigma: usually a positive number spanning decades, sometimes zero or NaN.
fn sigma(scale: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => (-3.0..3.0f64).prop_map(move |e| scale * 10f64.powf(e)),
        1 => Just(0.0),
        1 => Just(f64::NAN),
    ]
}

fn corr() -> impl Strategy<Value = f64> {
    prop_oneof![8 => -1.0..=1.0f64, 1 => Just(f64::NAN)]
}

fn s3(scale: f64) -> impl Strategy<Value = [f64; 3]> {
    proptest::array::uniform3(sigma(scale))
}

fn c3() -> impl Strategy<Value = [f64; 3]> {
    proptest::array::uniform3(corr())
}

fn v3(r: f64) -> impl Strategy<Value = [f64; 3]> {
    proptest::array::uniform3(-r..r)
}

prop_compose! {
    fn nav_row()(t in 0.0..700_000.0f64, lat in -90.0..=90.0f64, lon in -180.0..=180.0f64,
                 h in -500.0..20_000.0f64, v in v3(300.0), r in -180.0..=180.0f64,
                 p in -90.0..=90.0f64, y in -180.0..=180.0f64) -> NavRow {
        NavRow { t_s: t, lat_deg: lat, lon_deg: lon, h_m: h, v_n_mps: v,
                 roll_deg: r, pitch_deg: p, yaw_deg: y }
    }
}

prop_compose! {
    fn filtered_row()(nav in nav_row(),
                      sig in (s3(1.0), s3(0.1), s3(0.01)),
                      corrs in (c3(), c3(), c3()),
                      bias in (v3(0.5), v3(1e-3), s3(1e-3), s3(1e-6)),
                      sf in (v3(1e-3), v3(1e-3), s3(1e-4), s3(1e-4)),
                      obs in proptest::array::uniform21(prop_oneof![0.0..=1.0f64, Just(f64::NAN)]),
                      status in (0u8..4, any::<bool>(),
                                 prop_oneof![0.0..1e5f64, Just(f64::INFINITY)],
                                 any::<bool>(), 0u64..u64::MAX),
                      noise in proptest::array::uniform4(prop_oneof![0.0..100.0f64, Just(f64::NAN)]),
                      align in (0u32..64, 0u32..16)) -> FilteredRow {
        FilteredRow {
            nav,
            sigma_pos_m: sig.0, sigma_vel_mps: sig.1, sigma_att_deg: sig.2,
            corr_pos: corrs.0, corr_vel: corrs.1, corr_att: corrs.2,
            bias_acc_mps2: bias.0, bias_gyro_rps: bias.1,
            sigma_bias_acc_mps2: bias.2, sigma_bias_gyro_rps: bias.3,
            sf_acc: sf.0, sf_gyro: sf.1, sigma_sf_acc: sf.2, sigma_sf_gyro: sf.3,
            observability: obs,
            phase: phase(status.0), aided: status.1, coasting_s: status.2,
            stationary: status.3, noise, align_waiting_for: align.0, align_known: align.1,
            rejected: status.4,
        }
    }
}

/// `back` equals `x` to the written precision (half a unit of the last decimal plus the
/// rounding of the decimal scaling); NaN and infinities come back as themselves.
fn within_precision(x: f64, back: f64, decimals: usize) -> bool {
    if !x.is_finite() {
        return x.is_nan() && back.is_nan() || x == back;
    }
    let bound = 0.5 * 10f64.powi(-(decimals as i32)) * (1.0 + 1e-9) + x.abs() * 2.3e-16;
    (back - x).abs() <= bound
}

proptest! {
    #[test]
    fn filtered_rows_round_trip_to_the_written_precision(
        rows in proptest::collection::vec(filtered_row(), 1..20)
    ) {
        let text = write(&rows);
        let back = read(&text).unwrap();
        prop_assert_eq!(back.len(), rows.len());
        for (b, r) in back.iter().zip(&rows) {
            let (vr, vb) = (r.values(), b.values());
            for i in 0..vr.len() {
                prop_assert!(within_precision(vr[i], vb[i], DECIMALS[i]),
                    "{}: wrote {}, read {}", FILTERED_COLUMNS[i], vr[i], vb[i]);
            }
            // Integer and status columns are exact.
            prop_assert_eq!(b.rejected, r.rejected);
            prop_assert_eq!((b.phase, b.aided, b.stationary), (r.phase, r.aided, r.stationary));
            prop_assert_eq!(
                (b.align_waiting_for, b.align_known),
                (r.align_waiting_for, r.align_known)
            );
        }
        // Writing what was read gives the same text: the written decimals are exact.
        prop_assert_eq!(&write(&back), &text);
    }
}

#[test]
fn header_starts_with_the_truth_columns() {
    let text = write(&[]);
    let header = text.lines().next().unwrap();
    assert!(header.starts_with(&format!("{TRUTH_HEADER},")));
    assert_eq!(header.split(',').count(), 84);
    assert!(header.ends_with(
        ",phase,aided,coasting_s,stationary,noise_gyro,noise_accel,noise_gnss_pos,\
         noise_gnss_vel,align_waiting_for,align_known,rejected"
    ));
}

/// A symmetric positive-definite 9x9 matrix with strong correlations: A A^T + eps I.
fn spd(seed: u64) -> SMatrix<f64, 9, 9> {
    let mut x = seed;
    let a = SMatrix::<f64, 9, 9>::from_fn(|_, _| {
        // xorshift, uniform in (-1, 1)
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    });
    let scale =
        SMatrix::<f64, 9, 9>::from_diagonal(&nalgebra::SVector::<f64, 9>::from_column_slice(&[
            3.0, 2.0, 5.0, 0.1, 0.2, 0.05, 1e-3, 2e-3, 1e-2,
        ]));
    scale * (a * a.transpose() + SMatrix::identity() * 1e-3) * scale
}

fn epoch(p_nav: SMatrix<f64, 9, 9>) -> FilteredEpoch {
    FilteredEpoch {
        t: 12.5,
        state: NavState {
            t: 12.5,
            pos: Geodetic::from_degrees(30.5, 114.25, 20.0),
            v_n: Vector3::new(10.0, -2.0, 0.1),
            q_b_n: UnitQuaternion::from_euler_angles(0.01, -0.02, 1.5),
        },
        sensors: SensorEstimates {
            b_a: Vector3::new(0.01, -0.02, 0.03),
            b_g: Vector3::new(1e-5, -2e-5, 3e-5),
            s_a: Vector3::new(1e-4, 2e-4, -3e-4),
            s_g: Vector3::new(-1e-4, 5e-5, 0.0),
        },
        p_nav,
        sigma_sensors: [
            1e-3, 2e-3, 3e-3, 1e-6, 2e-6, 3e-6, 1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4,
        ],
        observability: std::array::from_fn(|k| k as f64 / 20.0),
        status: Status {
            phase: PhaseKind::Running,
            aided: true,
            coasting_s: 0.75,
            stationary: false,
            rejected_total: 3,
            align: AlignStatus {
                waiting_for: 0,
                known: known::ALL,
            },
            noise: NoiseScale {
                gyro: 1.5,
                accel: 1.25,
                gnss_pos: 2.0,
                gnss_vel: 1.0,
            },
        },
        nav_valid: true,
        aligning: AligningEstimate::NONE,
    }
}

#[test]
fn blocks_rebuilt_from_sigmas_and_correlations_equal_the_covariance() {
    for seed in 1..20u64 {
        let p = spd(seed * 7919);
        let row = FilteredRow::from_epoch(&epoch(p));
        for (block, at) in [
            (NavBlock::Position, 0),
            (NavBlock::Velocity, 3),
            (NavBlock::Attitude, 6),
        ] {
            let want: Matrix3<f64> = p.fixed_view::<3, 3>(at, at).into();
            let got = row.block_covariance(block);
            let rel = (got - want).norm() / want.norm();
            assert!(rel < 1e-13, "{block:?}: {rel}");
        }
        // Attitude sigmas are in degrees.
        for k in 0..3 {
            let s = p[(6 + k, 6 + k)].sqrt().to_degrees();
            assert!((row.sigma_att_deg[k] - s).abs() <= 1e-15 * s);
        }
        // The rebuilt block survives the file: written, read, rebuilt, still within the
        // written precision of the sigmas (1e-9) and correlations (1e-12).
        let back = read(&write(&[row])).unwrap()[0];
        let (a, b) = (
            row.block_covariance(NavBlock::Position),
            back.block_covariance(NavBlock::Position),
        );
        assert!((a - b).norm() / a.norm() < 1e-9);
    }
}

#[test]
fn from_epoch_copies_sensors_and_status_and_nan_covariance_gives_nan() {
    let mut e = epoch(SMatrix::from_diagonal_element(f64::NAN));
    e.status.coasting_s = f64::INFINITY;
    let row = FilteredRow::from_epoch(&e);
    for v in [
        row.sigma_pos_m,
        row.corr_vel,
        row.sigma_att_deg,
        row.corr_att,
    ] {
        assert!(v.iter().all(|x| x.is_nan()));
    }
    assert_eq!(row.bias_acc_mps2, [0.01, -0.02, 0.03]);
    assert_eq!(row.bias_gyro_rps, [1e-5, -2e-5, 3e-5]);
    assert_eq!(row.sf_acc, [1e-4, 2e-4, -3e-4]);
    assert_eq!(row.sigma_bias_gyro_rps, [1e-6, 2e-6, 3e-6]);
    assert_eq!(row.sigma_sf_gyro, [4e-4, 5e-4, 6e-4]);
    assert_eq!(row.nav, NavRow::from_state(&e.state));
    assert_eq!(
        (row.phase, row.aided, row.stationary, row.rejected),
        (PhaseKind::Running, true, false, 3)
    );
    assert_eq!(row.noise, [1.5, 1.25, 2.0, 1.0]);
    assert_eq!((row.align_waiting_for, row.align_known), (0, known::ALL));
    // An aligning epoch: what it waits for and what it knows survive the file.
    let mut a = e;
    a.status.phase = PhaseKind::Levelling;
    a.status.align = AlignStatus {
        waiting_for: align_wait::GNSS_FIX | align_wait::REST,
        known: known::ATTITUDE,
    };
    a.status.noise.gnss_vel = f64::NAN;
    let back = read(&write(&[FilteredRow::from_epoch(&a)])).unwrap()[0];
    assert_eq!(
        (back.align_waiting_for, back.align_known),
        (align_wait::GNSS_FIX | align_wait::REST, known::ATTITUDE)
    );
    assert_eq!(&back.noise[..3], &[1.5, 1.25, 2.0]);
    assert!(back.noise[3].is_nan());
    // NaN sigmas and the infinite coasting time survive the file.
    let back = read(&write(&[row])).unwrap()[0];
    assert!(back.sigma_pos_m[0].is_nan() && back.corr_att[2].is_nan());
    assert_eq!(back.coasting_s, f64::INFINITY);
    // A diagonal covariance has zero correlations; a zero sigma gives a zero correlation.
    let mut p = SMatrix::<f64, 9, 9>::from_diagonal_element(4.0);
    p[(2, 2)] = 0.0;
    let row = FilteredRow::from_epoch(&epoch(p));
    assert_eq!(row.sigma_pos_m, [2.0, 2.0, 0.0]);
    assert_eq!(row.corr_pos, [0.0, 0.0, 0.0]);
}

/// A written one-row file with column `name` replaced by `text`.
fn with_column(name: &str, text: &str) -> String {
    let file = write(&[FilteredRow::from_epoch(&epoch(spd(3)))]);
    let mut lines = file.lines();
    let header = lines.next().unwrap();
    let i = FILTERED_COLUMNS.iter().position(|c| *c == name).unwrap();
    let mut cols: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    cols[i] = text.to_owned();
    format!("{header}\n# a comment\n{}\n", cols.join(","))
}

#[test]
fn bad_rows_are_named_by_file_line_and_column() {
    let cases = [
        (
            "lat_deg",
            "NaN",
            "column 2 (lat_deg): non-finite value `NaN`",
        ),
        ("h_m", "abc", "column 4 (h_m): `abc` is not a number"),
        ("sigma_pe_m", "-1.0", "column 12 (sigma_pe_m)"),
        ("sigma_att_d_deg", "inf", "column 19 (sigma_att_d_deg)"),
        ("corr_vn_vd", "1.5", "column 24 (corr_vn_vd)"),
        (
            "bias_gyro_z_rps",
            "inf",
            "column 34 (bias_gyro_z_rps): non-finite",
        ),
        ("obs_att_d", "1.5", "column 61 (obs_att_d)"),
        ("phase", "4", "column 74 (phase): `4` is not a phase"),
        ("aided", "0.5", "column 75 (aided)"),
        ("coasting_s", "NaN", "column 76 (coasting_s)"),
        ("stationary", "2", "column 77 (stationary)"),
        ("noise_accel", "-1", "column 79 (noise_accel)"),
        ("align_waiting_for", "64", "column 82 (align_waiting_for)"),
        ("align_known", "1.5", "column 83 (align_known)"),
        ("rejected", "-3", "column 84 (rejected)"),
        ("rejected", "2.5", "column 84 (rejected)"),
    ];
    for (name, text, want) in cases {
        let err = read(&with_column(name, text)).unwrap_err().to_string();
        assert!(err.starts_with("mem.csv:3: "), "{err}");
        assert!(err.contains(want), "{name}={text}: {err}");
    }
    // The unchanged row reads.
    assert!(read(&with_column("phase", "3")).is_ok());
    // Column count and header.
    let file = with_column("phase", "3");
    let short = file.rsplit_once(',').unwrap().0.to_owned();
    let err = read(&short).unwrap_err().to_string();
    assert!(
        err.contains("mem.csv:3: expected 84 columns, found 83"),
        "{err}"
    );
    let err = read(&format!("{TRUTH_HEADER}\n1,2,3,4,5,6,7,8,9,10\n"))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("mem.csv:1: header mismatch"), "{err}");
    assert!(read("").unwrap_err().to_string().contains("no header"));
}

#[test]
fn reading_stops_at_the_first_bad_row() {
    let good = write(&[FilteredRow::from_epoch(&epoch(spd(5)))]);
    let row = good.lines().nth(1).unwrap();
    let text = format!("{good}{row}\nnot,a,row\n{row}\n");
    let mut r = FilteredReader::new(text.as_bytes(), "f").unwrap();
    assert_eq!(r.next().unwrap().unwrap().line, 2);
    assert_eq!(r.next().unwrap().unwrap().line, 3);
    assert!(r.next().unwrap().is_err());
    assert!(r.next().is_none());
}

#[test]
fn a_version_1_file_reads_without_the_noise_and_alignment_columns() {
    // A version 1 file: the 84 columns without the six noise and alignment columns.
    let file = write(&[FilteredRow::from_epoch(&epoch(spd(9)))]);
    let keep = |line: &str| {
        let c: Vec<&str> = line.split(',').collect();
        [&c[..77], &c[83..]].concat().join(",")
    };
    let mut lines = file.lines();
    let header = keep(lines.next().unwrap());
    assert_eq!(header, FILTERED_COLUMNS_V1.join(","));
    let row = keep(lines.next().unwrap());
    let back = read(&format!("{header}\n{row}\n")).unwrap();
    assert_eq!(back.len(), 1);
    assert!(back[0].noise.iter().all(|x| x.is_nan()));
    // Running: every group known, nothing waited for.
    assert_eq!(
        (back[0].align_waiting_for, back[0].align_known),
        (0, known::ALL)
    );
    assert_eq!(back[0].rejected, 3);
    // A version 1 row under a version 2 header is refused, and the other way round.
    let err = read(&format!("{}\n{row}\n", FILTERED_COLUMNS.join(",")))
        .unwrap_err()
        .to_string();
    assert!(err.contains("expected 84 columns, found 78"), "{err}");
}
