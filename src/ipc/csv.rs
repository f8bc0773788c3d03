//! The navigation solution as a CSV row (`navd-echo --csv`): every field of
//! [`NavSolution`] in layout order, arrays flattened, integers in decimal, floats as the
//! shortest decimal that reads back to the same bits ([`crate::formats::fixed::push_shortest`];
//! `NaN`, `inf`, `-inf`), so that two recordings can be compared bit for bit.

use super::abi::NavSolution;
use crate::formats::fixed::{push_shortest, push_u64};

/// The columns, in order (the Python client's `--csv` prints the same header).
pub const SOLUTION_CSV_COLUMNS: [&str; 47] = [
    "layout_version",
    "flags",
    "seq",
    "t_imu_ns",
    "t_arrival_ns",
    "t_publish_ns",
    "t_imu_send_ns",
    "gps_week",
    "phase",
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
    "wx_rps",
    "wy_rps",
    "wz_rps",
    "fx_mps2",
    "fy_mps2",
    "fz_mps2",
    "bias_ax_mps2",
    "bias_ay_mps2",
    "bias_az_mps2",
    "bias_gx_rps",
    "bias_gy_rps",
    "bias_gz_rps",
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
];

/// The header line (with `\n`).
pub fn solution_csv_header() -> String {
    let mut h = SOLUTION_CSV_COLUMNS.join(",");
    h.push('\n');
    h
}

fn push_i64(out: &mut Vec<u8>, v: i64) {
    if v < 0 {
        out.push(b'-');
    }
    push_u64(out, v.unsigned_abs());
}

/// Appends the row of `s` (with `\n`).
pub fn push_solution_row(out: &mut Vec<u8>, s: &NavSolution) {
    let ints: [i128; 9] = [
        s.layout_version.into(),
        s.flags.into(),
        s.seq.into(),
        s.t_imu_ns.into(),
        s.t_arrival_ns.into(),
        s.t_publish_ns.into(),
        s.t_imu_send_ns.into(),
        s.gps_week.into(),
        s.phase.into(),
    ];
    for (i, v) in ints.into_iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        // Every value fits i64 except a u64 above i64::MAX (seq), written unsigned.
        match i64::try_from(v) {
            Ok(v) => push_i64(out, v),
            Err(_) => push_u64(out, v as u64),
        }
    }
    let floats = [s.gps_tow_s, s.lat_rad, s.lon_rad, s.h_m]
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
        .chain([s.coasting_s]);
    for x in floats {
        out.push(b',');
        push_shortest(out, x);
    }
    out.push(b',');
    push_u64(out, s.rejected_measurements);
    out.push(b',');
    push_u64(out, s.rejected_imu_samples);
    out.push(b'\n');
}

/// Reads a row written by [`push_solution_row`] (or the Python client) back; the reason on
/// error names the column.
pub fn parse_solution_row(line: &str) -> Result<NavSolution, String> {
    let cols: Vec<&str> = line.trim_end().split(',').collect();
    if cols.len() != SOLUTION_CSV_COLUMNS.len() {
        return Err(format!(
            "{} columns, expected {}",
            cols.len(),
            SOLUTION_CSV_COLUMNS.len()
        ));
    }
    fn int<T: std::str::FromStr>(cols: &[&str], i: usize) -> Result<T, String> {
        cols[i].parse().map_err(|_| {
            format!(
                "{}: `{}` is not an integer",
                SOLUTION_CSV_COLUMNS[i], cols[i]
            )
        })
    }
    let float = |i: usize| -> Result<f64, String> {
        cols[i]
            .parse()
            .map_err(|_| format!("{}: `{}` is not a number", SOLUTION_CSV_COLUMNS[i], cols[i]))
    };
    let arr3 =
        |i: usize| -> Result<[f64; 3], String> { Ok([float(i)?, float(i + 1)?, float(i + 2)?]) };
    Ok(NavSolution {
        layout_version: int(&cols, 0)?,
        flags: int(&cols, 1)?,
        seq: int(&cols, 2)?,
        t_imu_ns: int(&cols, 3)?,
        t_arrival_ns: int(&cols, 4)?,
        t_publish_ns: int(&cols, 5)?,
        t_imu_send_ns: int(&cols, 6)?,
        gps_week: int(&cols, 7)?,
        phase: int(&cols, 8)?,
        gps_tow_s: float(9)?,
        lat_rad: float(10)?,
        lon_rad: float(11)?,
        h_m: float(12)?,
        v_n_mps: arr3(13)?,
        q_b_n: [float(16)?, float(17)?, float(18)?, float(19)?],
        euler_rad: arr3(20)?,
        w_ib_b_rps: arr3(23)?,
        f_b_mps2: arr3(26)?,
        bias_acc_mps2: arr3(29)?,
        bias_gyro_rps: arr3(32)?,
        sigma_pos_n_m: arr3(35)?,
        sigma_vel_n_mps: arr3(38)?,
        sigma_att_n_rad: arr3(41)?,
        coasting_s: float(44)?,
        rejected_measurements: int(&cols, 45)?,
        rejected_imu_samples: int(&cols, 46)?,
    })
}

/// True when `a` and `b` hold the same bits in every field (`NaN`s compare equal to
/// themselves, `0.0` differs from `-0.0`).
pub fn same_bits(a: &NavSolution, b: &NavSolution) -> bool {
    let mut ra = Vec::new();
    let mut rb = Vec::new();
    push_solution_row(&mut ra, a);
    push_solution_row(&mut rb, b);
    // The shortest round-trip decimal is a bijection on the bits of finite values; NaN
    // payloads are not distinguished (the layout has no use for them).
    ra == rb
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_solution(rng: &mut ChaCha8Rng) -> NavSolution {
        let mut s = NavSolution::empty();
        let mut f = || -> f64 {
            match rng.random_range(0..10) {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => -0.0,
                3 => f64::from_bits(rng.random::<u64>() & 0x000f_ffff_ffff_ffff), // subnormal
                _ => f64::from_bits(rng.random::<u64>()),
            }
        };
        s.gps_tow_s = f();
        s.lat_rad = f();
        s.lon_rad = f();
        s.h_m = f();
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
            for x in a.iter_mut() {
                *x = f();
            }
        }
        for x in s.q_b_n.iter_mut() {
            *x = f();
        }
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
        s
    }

    fn bits(s: &NavSolution) -> Vec<u64> {
        let mut v = vec![
            s.layout_version as u64,
            s.flags as u64,
            s.seq,
            s.t_imu_ns as u64,
            s.t_arrival_ns as u64,
            s.t_publish_ns as u64,
            s.t_imu_send_ns as u64,
            s.gps_week as u64,
            s.phase as u64,
        ];
        let fl = [s.gps_tow_s, s.lat_rad, s.lon_rad, s.h_m]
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
            .chain([s.coasting_s]);
        // Canonical NaN: the text form does not keep NaN payloads.
        v.extend(fl.map(|x| {
            if x.is_nan() {
                f64::NAN.to_bits()
            } else {
                x.to_bits()
            }
        }));
        v.push(s.rejected_measurements);
        v.push(s.rejected_imu_samples);
        v
    }

    #[test]
    fn rows_read_back_to_the_same_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let header = solution_csv_header();
        assert_eq!(header.trim_end().split(',').count(), 47);
        for _ in 0..2000 {
            let s = random_solution(&mut rng);
            let mut row = Vec::new();
            push_solution_row(&mut row, &s);
            let text = String::from_utf8(row).unwrap();
            let back = parse_solution_row(&text).unwrap();
            assert_eq!(bits(&back), bits(&s), "{text}");
            assert!(same_bits(&back, &s));
            // The field count of the layout: 9 integers before the floats, 44 - 9 = 35
            // floats, 2 integers after.
            assert_eq!(bits(&s).len(), SOLUTION_CSV_COLUMNS.len());
        }
    }

    #[test]
    fn a_malformed_row_names_the_column() {
        let mut row = Vec::new();
        push_solution_row(&mut row, &NavSolution::empty());
        let text = String::from_utf8(row).unwrap().replacen("NaN", "x", 1);
        let e = parse_solution_row(&text).unwrap_err();
        assert!(e.starts_with("gps_tow_s"), "{e}");
        assert!(
            parse_solution_row("1,2,3")
                .unwrap_err()
                .contains("3 columns")
        );
    }
}
