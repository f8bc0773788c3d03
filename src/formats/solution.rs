//! The solution CSV: every field of [`NavSolution`], one row per solution, written by
//! `navd-echo --csv` (what a subscriber received from the daemon) and by `navd-replay
//! --out-format solution` (what the same input gives offline).
//!
//! One header line ([`SOLUTION_COLUMNS`]); integers in decimal, floating-point numbers as the
//! shortest decimal that reads back to the same `f64` (`NaN`, `inf`), so two files can be
//! compared number for number. Units are those of the ABI (radians, SI), in the column names.
//!
//! Version 2 (with `NavSolution_v2`) appends the validity word `valid` and the covariance
//! upper triangles (`cov_pos_*_m2`, `cov_vel_*_m2ps2`, `cov_att_*_rad2`, in the order nn, ne,
//! nd, ee, ed, dd) to the 46 columns of version 1, which keep their places. The reader also
//! takes version 1 files ([`SOLUTION_COLUMNS_V1`]): `valid` is then derived from the flags
//! (every group for an `ALIGNED` solution that is not `INVALID`, none otherwise: version 1
//! wrote zeros while aligning) and the covariances are `NaN`.

use std::io::{Read, Write};
use std::path::Path;

use super::error::{LineError, ReadError, WriteError};
use super::fixed::{push_shortest, push_u64};
use crate::ipc::abi::{NavSolution, SOLUTION_LAYOUT_VERSION, solution_flags, solution_valid};

/// Columns of the solution CSV, in file order.
pub const SOLUTION_COLUMNS: [&str; 65] = [
    "seq",
    "flags",
    "phase",
    "t_imu_ns",
    "t_arrival_ns",
    "t_publish_ns",
    "t_imu_send_ns",
    "gps_week",
    "gps_tow_s",
    "lat_rad",
    "lon_rad",
    "h_m",
    "vn_mps",
    "ve_mps",
    "vd_mps",
    "qw",
    "qx",
    "qy",
    "qz",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "w_x_rps",
    "w_y_rps",
    "w_z_rps",
    "f_x_mps2",
    "f_y_mps2",
    "f_z_mps2",
    "bias_acc_x_mps2",
    "bias_acc_y_mps2",
    "bias_acc_z_mps2",
    "bias_gyro_x_rps",
    "bias_gyro_y_rps",
    "bias_gyro_z_rps",
    "sigma_pn_m",
    "sigma_pe_m",
    "sigma_pd_m",
    "sigma_vn_mps",
    "sigma_ve_mps",
    "sigma_vd_mps",
    "sigma_att_n_rad",
    "sigma_att_e_rad",
    "sigma_att_d_rad",
    "coasting_s",
    "rejected_measurements",
    "rejected_imu_samples",
    "valid",
    "cov_pos_nn_m2",
    "cov_pos_ne_m2",
    "cov_pos_nd_m2",
    "cov_pos_ee_m2",
    "cov_pos_ed_m2",
    "cov_pos_dd_m2",
    "cov_vel_nn_m2ps2",
    "cov_vel_ne_m2ps2",
    "cov_vel_nd_m2ps2",
    "cov_vel_ee_m2ps2",
    "cov_vel_ed_m2ps2",
    "cov_vel_dd_m2ps2",
    "cov_att_nn_rad2",
    "cov_att_ne_rad2",
    "cov_att_nd_rad2",
    "cov_att_ee_rad2",
    "cov_att_ed_rad2",
    "cov_att_dd_rad2",
];

/// Columns of version 1 of the file (before `valid` and the covariances): the first 46.
pub const SOLUTION_COLUMNS_V1: &[&str] = SOLUTION_COLUMNS.split_at(46).0;

fn push_i64(buf: &mut Vec<u8>, v: i64) {
    if v < 0 {
        buf.push(b'-');
    }
    push_u64(buf, v.unsigned_abs());
}

/// Appends one row (with its newline) to `buf`.
pub fn push_row(buf: &mut Vec<u8>, s: &NavSolution) {
    let floats: [&[f64]; 12] = [
        &[s.gps_tow_s, s.lat_rad, s.lon_rad, s.h_m],
        &s.v_n_mps,
        &s.q_b_n,
        &s.euler_rad,
        &s.w_ib_b_rps,
        &s.f_b_mps2,
        &s.bias_acc_mps2,
        &s.bias_gyro_rps,
        &s.sigma_pos_n_m,
        &s.sigma_vel_n_mps,
        &s.sigma_att_n_rad,
        &[s.coasting_s],
    ];
    push_u64(buf, s.seq);
    for v in [u64::from(s.flags), u64::from(s.phase)] {
        buf.push(b',');
        push_u64(buf, v);
    }
    for v in [s.t_imu_ns, s.t_arrival_ns, s.t_publish_ns, s.t_imu_send_ns] {
        buf.push(b',');
        push_i64(buf, v);
    }
    buf.push(b',');
    push_i64(buf, i64::from(s.gps_week));
    for x in floats.iter().flat_map(|a| a.iter()) {
        buf.push(b',');
        push_shortest(buf, *x);
    }
    for v in [
        s.rejected_measurements,
        s.rejected_imu_samples,
        u64::from(s.valid),
    ] {
        buf.push(b',');
        push_u64(buf, v);
    }
    for x in s
        .cov_pos_n_m2
        .iter()
        .chain(&s.cov_vel_n_m2ps2)
        .chain(&s.cov_att_n_rad2)
    {
        buf.push(b',');
        push_shortest(buf, *x);
    }
    buf.push(b'\n');
}

/// Writes solution rows to a file.
pub struct SolutionWriter<W: Write> {
    out: W,
    buf: Vec<u8>,
    file: String,
}

impl SolutionWriter<std::io::BufWriter<std::fs::File>> {
    /// Creates `path` and writes the header.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, WriteError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let f = std::fs::File::create(path).map_err(|source| WriteError {
            file: file.clone(),
            source,
        })?;
        Self::new(std::io::BufWriter::with_capacity(1 << 16, f), file)
    }
}

impl<W: Write> SolutionWriter<W> {
    /// Writes the header to `out`; `file` names it in errors.
    pub fn new(mut out: W, file: String) -> Result<Self, WriteError> {
        let header = self::header() + "\n";
        out.write_all(header.as_bytes())
            .map_err(|source| WriteError {
                file: file.clone(),
                source,
            })?;
        Ok(Self {
            out,
            buf: Vec::with_capacity(1024),
            file,
        })
    }

    /// Writes one solution.
    pub fn write(&mut self, s: &NavSolution) -> Result<(), WriteError> {
        self.buf.clear();
        push_row(&mut self.buf, s);
        self.out.write_all(&self.buf).map_err(|source| WriteError {
            file: self.file.clone(),
            source,
        })
    }

    /// Flushes the output.
    pub fn flush(&mut self) -> Result<(), WriteError> {
        self.out.flush().map_err(|source| WriteError {
            file: self.file.clone(),
            source,
        })
    }
}

/// The header line (without newline): [`SOLUTION_COLUMNS`] joined by commas.
pub fn header() -> String {
    SOLUTION_COLUMNS.join(",")
}

/// Parses one data row (without or with its line ending) of the current version. The
/// `layout_version` is not in the file: the solution gets [`SOLUTION_LAYOUT_VERSION`].
pub fn parse_row(line: &str) -> Result<NavSolution, LineError> {
    parse_row_of(line, &SOLUTION_COLUMNS)
}

/// Parses one data row of a version 1 file ([`SOLUTION_COLUMNS_V1`]; see the module
/// documentation for the fields it has not).
pub fn parse_row_v1(line: &str) -> Result<NavSolution, LineError> {
    parse_row_of(line, SOLUTION_COLUMNS_V1)
}

fn parse_row_of(line: &str, columns: &[&'static str]) -> Result<NavSolution, LineError> {
    let cols: Vec<&str> = line.trim_end().split(',').collect();
    if cols.len() != columns.len() {
        return Err(LineError::ColumnCount {
            expected: columns.len(),
            found: cols.len(),
        });
    }
    let bad = |k: usize| LineError::BadNumber {
        column: k + 1,
        name: columns[k],
        text: cols[k].to_string(),
    };
    let u = |k: usize| cols[k].parse::<u64>().map_err(|_| bad(k));
    let i = |k: usize| cols[k].parse::<i64>().map_err(|_| bad(k));
    let f = |k: usize| cols[k].parse::<f64>().map_err(|_| bad(k));
    let f3 = |k: usize| -> Result<[f64; 3], LineError> { Ok([f(k)?, f(k + 1)?, f(k + 2)?]) };
    let f6 = |k: usize| -> Result<[f64; 6], LineError> {
        Ok([f(k)?, f(k + 1)?, f(k + 2)?, f(k + 3)?, f(k + 4)?, f(k + 5)?])
    };
    let small = |k: usize| u32::try_from(u(k)?).map_err(|_| bad(k));
    let mut s = NavSolution {
        layout_version: SOLUTION_LAYOUT_VERSION,
        seq: u(0)?,
        flags: small(1)?,
        phase: small(2)?,
        t_imu_ns: i(3)?,
        t_arrival_ns: i(4)?,
        t_publish_ns: i(5)?,
        t_imu_send_ns: i(6)?,
        gps_week: i32::try_from(i(7)?).map_err(|_| bad(7))?,
        gps_tow_s: f(8)?,
        lat_rad: f(9)?,
        lon_rad: f(10)?,
        h_m: f(11)?,
        v_n_mps: f3(12)?,
        q_b_n: [f(15)?, f(16)?, f(17)?, f(18)?],
        euler_rad: f3(19)?,
        w_ib_b_rps: f3(22)?,
        f_b_mps2: f3(25)?,
        bias_acc_mps2: f3(28)?,
        bias_gyro_rps: f3(31)?,
        sigma_pos_n_m: f3(34)?,
        sigma_vel_n_mps: f3(37)?,
        sigma_att_n_rad: f3(40)?,
        coasting_s: f(43)?,
        rejected_measurements: u(44)?,
        rejected_imu_samples: u(45)?,
        valid: 0,
        reserved0: 0,
        cov_pos_n_m2: [f64::NAN; 6],
        cov_vel_n_m2ps2: [f64::NAN; 6],
        cov_att_n_rad2: [f64::NAN; 6],
    };
    if columns.len() == SOLUTION_COLUMNS.len() {
        s.valid = small(46)?;
        s.cov_pos_n_m2 = f6(47)?;
        s.cov_vel_n_m2ps2 = f6(53)?;
        s.cov_att_n_rad2 = f6(59)?;
    } else if s.flags & solution_flags::ALIGNED != 0 && s.flags & solution_flags::INVALID == 0 {
        s.valid = solution_valid::ALL;
    }
    Ok(s)
}

/// Parses the text of a whole solution CSV (the header, then rows); `file` names it in errors.
pub fn parse_solutions(text: &str, file: &str) -> Result<Vec<NavSolution>, ReadError> {
    let mut lines = text.lines().enumerate();
    let header = header();
    let parse: fn(&str) -> Result<NavSolution, LineError> = match lines.next() {
        Some((_, h)) if h.trim_end() == header => parse_row,
        Some((_, h)) if h.trim_end() == SOLUTION_COLUMNS_V1.join(",") => parse_row_v1,
        Some((_, h)) => {
            return Err(ReadError::Line {
                file: file.to_owned(),
                line: 1,
                reason: LineError::Header {
                    expected: header,
                    found: h.to_string(),
                },
            });
        }
        None => {
            return Err(ReadError::Empty {
                file: file.to_owned(),
                what: "header",
            });
        }
    };
    lines
        .map(|(i, line)| {
            parse(line).map_err(|reason| ReadError::Line {
                file: file.to_owned(),
                line: i as u64 + 1,
                reason,
            })
        })
        .collect()
}

/// Reads a whole solution CSV (tests and comparisons), checking the header and every number.
pub fn read_solutions(path: impl AsRef<Path>) -> Result<Vec<NavSolution>, ReadError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|source| ReadError::Io {
        file: file.clone(),
        source,
    })?;
    read_solutions_from(f, &file)
}

/// [`read_solutions`] of an open input (`file` names it in errors). Text that is not UTF-8 is
/// an I/O error ([`ReadError::Io`]).
pub fn read_solutions_from(
    mut input: impl Read,
    file: &str,
) -> Result<Vec<NavSolution>, ReadError> {
    let mut text = String::new();
    input
        .read_to_string(&mut text)
        .map_err(|source| ReadError::Io {
            file: file.to_owned(),
            source,
        })?;
    parse_solutions(&text, file)
}

/// True when `a` and `b` hold the same bits in every field, except that all `NaN`s are one
/// value (`0.0` differs from `-0.0`). This is equality through the CSV: the shortest
/// round-trip decimal is a bijection on the bits of every non-NaN `f64`.
pub fn same_bits(a: &NavSolution, b: &NavSolution) -> bool {
    let mut ra = Vec::with_capacity(1024);
    let mut rb = Vec::with_capacity(1024);
    push_row(&mut ra, a);
    push_row(&mut rb, b);
    a.layout_version == b.layout_version && ra == rb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_solution_round_trips_exactly_through_the_csv() {
        let s = NavSolution {
            layout_version: SOLUTION_LAYOUT_VERSION,
            flags: 0b1010,
            seq: u64::MAX - 3,
            t_imu_ns: -5,
            t_arrival_ns: i64::MAX,
            t_publish_ns: i64::MIN + 1,
            t_imu_send_ns: 0,
            gps_week: -1,
            phase: 3,
            gps_tow_s: f64::NAN,
            lat_rad: 0.1_f64.next_up(),
            lon_rad: -std::f64::consts::PI,
            h_m: 1e-300,
            v_n_mps: [1.0 / 3.0, -0.0, 5e-324],
            q_b_n: [0.5, -0.5, 0.5, -0.5],
            euler_rad: [1.0, 2.0, 3.0],
            w_ib_b_rps: [7.29e-5, 0.0, -1.0],
            f_b_mps2: [0.0, 0.0, -9.80665],
            bias_acc_mps2: [1e-3, 2e-3, 3e-3],
            bias_gyro_rps: [1e-7, -1e-7, 0.0],
            sigma_pos_n_m: [f64::NAN; 3],
            sigma_vel_n_mps: [0.1; 3],
            sigma_att_n_rad: [1e-4; 3],
            coasting_s: f64::INFINITY,
            rejected_measurements: 12,
            rejected_imu_samples: 0,
            valid: solution_valid::POSITION | solution_valid::ATTITUDE,
            reserved0: 0,
            cov_pos_n_m2: [4.0, 0.5, f64::NAN, 9.0, -0.0, 1e-300],
            cov_vel_n_m2ps2: [0.01; 6],
            cov_att_n_rad2: [f64::INFINITY; 6],
        };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.csv");
        let mut w = SolutionWriter::create(&p).unwrap();
        w.write(&s).unwrap();
        w.flush().unwrap();
        drop(w);
        let back = read_solutions(&p).unwrap();
        assert_eq!(back.len(), 1);
        let b = back[0];
        // NaN != NaN: compare bit patterns of every float, the integers directly.
        let bits = |x: &NavSolution| {
            let mut v = vec![x.gps_tow_s, x.lat_rad, x.lon_rad, x.h_m, x.coasting_s];
            for a in [
                &x.v_n_mps[..],
                &x.q_b_n,
                &x.euler_rad,
                &x.w_ib_b_rps,
                &x.f_b_mps2,
                &x.bias_acc_mps2,
                &x.bias_gyro_rps,
                &x.sigma_pos_n_m,
                &x.sigma_vel_n_mps,
                &x.sigma_att_n_rad,
                &x.cov_pos_n_m2,
                &x.cov_vel_n_m2ps2,
                &x.cov_att_n_rad2,
            ] {
                v.extend_from_slice(a);
            }
            v.iter().map(|f| f.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(bits(&b), bits(&s));
        assert_eq!(
            (
                b.seq,
                b.flags,
                b.phase,
                b.t_imu_ns,
                b.t_arrival_ns,
                b.t_publish_ns
            ),
            (
                s.seq,
                s.flags,
                s.phase,
                s.t_imu_ns,
                s.t_arrival_ns,
                s.t_publish_ns
            )
        );
        assert_eq!((b.gps_week, b.rejected_measurements), (-1, 12));
        assert_eq!(b.valid, s.valid);
    }

    /// A solution with random bits in every field, and often a NaN, an infinity, a negative
    /// zero or a subnormal in the floats.
    fn random_solution(rng: &mut rand_chacha::ChaCha8Rng) -> NavSolution {
        use rand::RngExt;
        let mut s = NavSolution::empty();
        let mut f = || -> f64 {
            match rng.random_range(0..10) {
                0 => f64::NAN,
                1 => f64::NEG_INFINITY,
                2 => -0.0,
                3 => f64::from_bits(rng.random::<u64>() & 0x000f_ffff_ffff_ffff),
                _ => f64::from_bits(rng.random::<u64>()),
            }
        };
        for x in [&mut s.gps_tow_s, &mut s.lat_rad, &mut s.lon_rad, &mut s.h_m] {
            *x = f();
        }
        for a in [
            &mut s.v_n_mps,
            &mut s.euler_rad,
            &mut s.w_ib_b_rps,
            &mut s.f_b_mps2,
            &mut s.bias_acc_mps2,
            &mut s.bias_gyro_rps,
            &mut s.sigma_pos_n_m,
            &mut s.sigma_vel_n_mps,
            &mut s.sigma_att_n_rad,
        ] {
            a.iter_mut().for_each(|x| *x = f());
        }
        for a in [
            &mut s.cov_pos_n_m2,
            &mut s.cov_vel_n_m2ps2,
            &mut s.cov_att_n_rad2,
        ] {
            a.iter_mut().for_each(|x| *x = f());
        }
        s.q_b_n.iter_mut().for_each(|x| *x = f());
        s.coasting_s = f();
        s.flags = rng.random();
        s.seq = rng.random();
        s.t_imu_ns = rng.random();
        s.t_arrival_ns = rng.random();
        s.t_publish_ns = rng.random();
        s.t_imu_send_ns = rng.random();
        s.gps_week = rng.random();
        s.phase = rng.random();
        s.rejected_measurements = rng.random();
        s.rejected_imu_samples = rng.random();
        s.valid = rng.random();
        s
    }

    /// Every field as raw bits, NaN canonical (the text does not keep NaN payloads); written
    /// out field by field, independently of the row writer.
    fn field_bits(s: &NavSolution) -> Vec<u64> {
        let mut v = vec![
            u64::from(s.layout_version),
            u64::from(s.flags),
            s.seq,
            s.t_imu_ns as u64,
            s.t_arrival_ns as u64,
            s.t_publish_ns as u64,
            s.t_imu_send_ns as u64,
            s.gps_week as u64,
            u64::from(s.phase),
            s.rejected_measurements,
            s.rejected_imu_samples,
            u64::from(s.valid),
        ];
        let floats = [s.gps_tow_s, s.lat_rad, s.lon_rad, s.h_m, s.coasting_s]
            .into_iter()
            .chain(s.v_n_mps)
            .chain(s.q_b_n)
            .chain(s.euler_rad)
            .chain(s.w_ib_b_rps)
            .chain(s.f_b_mps2)
            .chain(s.bias_acc_mps2)
            .chain(s.bias_gyro_rps)
            .chain(s.sigma_pos_n_m)
            .chain(s.sigma_vel_n_mps)
            .chain(s.sigma_att_n_rad)
            .chain(s.cov_pos_n_m2)
            .chain(s.cov_vel_n_m2ps2)
            .chain(s.cov_att_n_rad2);
        v.extend(floats.map(|x| if x.is_nan() { f64::NAN } else { x }.to_bits()));
        v
    }

    #[test]
    fn random_rows_read_back_to_the_same_bits() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2000 {
            let s = random_solution(&mut rng);
            // The file has one column per field except layout_version and the padding
            // (66 fields: 12 integers, 54 floats).
            assert_eq!(field_bits(&s).len(), SOLUTION_COLUMNS.len() + 1);
            let mut row = Vec::new();
            push_row(&mut row, &s);
            let text = String::from_utf8(row).unwrap();
            let back = parse_row(&text).unwrap();
            assert_eq!(field_bits(&back), field_bits(&s), "{text}");
            assert!(same_bits(&back, &s));
        }
    }

    #[test]
    fn same_bits_tells_signed_zeros_apart_and_nans_equal() {
        let mut a = NavSolution::empty();
        a.h_m = 0.0;
        let mut b = a;
        assert!(same_bits(&a, &b));
        b.h_m = -0.0;
        assert!(!same_bits(&a, &b));
        b.h_m = 0.0;
        b.layout_version += 1;
        assert!(!same_bits(&a, &b));
        // NaN with another payload is the same NaN through the CSV.
        a.lat_rad = f64::NAN;
        b = a;
        b.lat_rad = f64::from_bits(f64::NAN.to_bits() | 1);
        assert!(same_bits(&a, &b));
    }

    #[test]
    fn a_malformed_row_names_the_column_and_the_line() {
        let mut row = Vec::new();
        push_row(&mut row, &NavSolution::empty());
        let text = String::from_utf8(row).unwrap();
        // gps_tow_s (column 9) is NaN in an empty solution.
        let e = parse_row(&text.replacen("NaN", "x", 1)).unwrap_err();
        assert!(
            matches!(
                e,
                LineError::BadNumber {
                    column: 9,
                    name: "gps_tow_s",
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(
            parse_row("1,2,3").unwrap_err(),
            LineError::ColumnCount {
                expected: 65,
                found: 3
            }
        );
        let file = format!("{}\n{text}{}\n", header(), "1,2");
        let e = parse_solutions(&file, "f.csv").unwrap_err().to_string();
        assert!(e.starts_with("f.csv:3:"), "{e}");
        let e = parse_solutions("seq\n", "f.csv").unwrap_err().to_string();
        assert!(e.starts_with("f.csv:1: header"), "{e}");
    }

    #[test]
    fn a_reader_reads_as_the_file_does_and_refuses_bytes_that_are_not_utf8() {
        let mut text = SOLUTION_COLUMNS.join(",").into_bytes();
        text.push(b'\n');
        let row: Vec<String> = (0..SOLUTION_COLUMNS.len()).map(|k| k.to_string()).collect();
        text.extend_from_slice(row.join(",").as_bytes());
        text.push(b'\n');
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.csv");
        std::fs::write(&p, &text).unwrap();
        let a = read_solutions(&p).unwrap();
        let b = read_solutions_from(&text[..], "mem").unwrap();
        assert_eq!((a.len(), b.len()), (1, 1));
        // Column k holds k: the 65 columns land in the fields in file order.
        assert_eq!(
            (b[0].seq, b[0].gps_week, b[0].rejected_imu_samples),
            (0, 7, 45)
        );
        assert_eq!((b[0].gps_tow_s, b[0].coasting_s), (8.0, 43.0));
        assert_eq!(b[0].valid, 46);
        assert_eq!((b[0].cov_pos_n_m2[0], b[0].cov_att_n_rad2[5]), (47.0, 64.0));
        let n = text.len();
        text[n - 2] = 0xff;
        let e = read_solutions_from(&text[..], "mem.csv").unwrap_err();
        assert!(matches!(e, ReadError::Io { .. }), "{e:?}");
    }

    #[test]
    fn a_version_1_file_still_reads_with_validity_from_the_flags() {
        let aligned = "0,6,3,1,2,3,4,-1,NaN,0.5,1.5,25,1,2,3,1,0,0,0,0,0,0,\
                       0,0,0,0,0,-9.8,0,0,0,0,0,0,1,1,1,0.1,0.1,0.1,0.01,0.01,0.02,0.5,0,0";
        let aligning = "1,65,0,1,2,3,4,-1,NaN,0,0,0,0,0,0,1,0,0,0,0,0,0,\
                        0,0,0,0,0,-9.8,0,0,0,0,0,0,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,inf,0,0";
        let text = format!("{}\n{aligned}\n{aligning}\n", SOLUTION_COLUMNS_V1.join(","));
        let got = parse_solutions(&text, "v1.csv").unwrap();
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].valid, solution_valid::ALL);
        assert_eq!((got[0].lat_rad, got[0].coasting_s), (0.5, 0.5));
        assert!(got[0].cov_pos_n_m2.iter().all(|x| x.is_nan()));
        // ALIGNING|INVALID: version 1 wrote zeros for what it did not know.
        assert_eq!(got[1].valid, 0);
        assert_eq!(got[1].layout_version, SOLUTION_LAYOUT_VERSION);
        // A version 1 row is not a version 2 row.
        assert!(parse_row(aligned).is_err());
    }
}
