//! `navd-convert rtklib-imu` and `navd::formats::rtklib_imu` on the real walk recording
//! (`tests/data/rtklibexplorer-walk0827`, a copy of `../shared/data/rtklibexplorer-walk0827`,
//! BSD 3-Clause, LICENSE and README kept with it) and on crafted files.
//!
//! The facts checked come from the data set's README, the calendar, the tag file's bytes (read
//! here independently of the library) and physics (gravity at rest), never from the
//! converter's own output.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use chrono::NaiveDate;
use nalgebra::Vector3;
use navd::formats::rtklib_imu::tag::{TagFile, TagRecord};
use navd::formats::rtklib_imu::{RtklibImuOptions, SensorAxes, convert};
use navd::formats::{ImuFormatChoice, ImuReader, NonFinitePolicy};
use navd::units::STANDARD_GRAVITY;

const DATA: &str = "tests/data/rtklibexplorer-walk0827";

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(DATA).join(name)
}

/// The walk author's mounting: roll 180, pitch 0, yaw -90 deg.
fn walk_axes() -> SensorAxes {
    SensorAxes::from_rpy_deg([180.0, 0.0, -90.0]).unwrap()
}

/// GPS seconds of week of a GPST calendar time, from the calendar alone.
fn gps_week_sow(date: NaiveDate, sec_of_day: f64) -> (i64, f64) {
    let days = date
        .signed_duration_since(NaiveDate::from_ymd_opt(1980, 1, 6).unwrap())
        .num_days();
    (days / 7, (days % 7) as f64 * 86_400.0 + sec_of_day)
}

/// The full lines of the walk's CSV (7 fields), parsed here: accelerations (g), rates (deg/s)
/// and the counter (ms).
fn walk_rows() -> Vec<([f64; 6], u32)> {
    let text = std::fs::read_to_string(data("imu_1730.csv")).unwrap();
    text.lines()
        .filter(|l| l.split(',').count() == 7 && !l.ends_with(','))
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let mut v = [0.0; 6];
            for k in 0..6 {
                v[k] = f[k].parse().unwrap();
            }
            (v, f[6].parse().unwrap())
        })
        .collect()
}

#[test]
fn the_walk_gives_every_full_row_in_gps_time() {
    let r = convert(
        &data("imu_1730.csv"),
        &data("imu_1730.csv.tag"),
        &RtklibImuOptions::new(walk_axes()),
    )
    .unwrap();
    let rows = walk_rows();
    // README: 20,455 full rows; the cut first and last lines are dropped.
    assert_eq!(rows.len(), 20_455);
    assert_eq!(r.samples.len(), 20_455);
    assert_eq!(r.truncated_lines, 2);
    assert!(r.skipped.is_empty() && r.gaps.is_empty());

    // The tag's start, read from its bytes: uint32 at 64, float64 at 68.
    let tag = std::fs::read(data("imu_1730.csv.tag")).unwrap();
    let time = u32::from_le_bytes(tag[64..68].try_into().unwrap());
    let frac = f64::from_le_bytes(tag[68..76].try_into().unwrap());
    assert_eq!(time, 1_756_402_240);
    assert!((frac - 0.961).abs() < 1e-9);
    // 1756402240.961 s since 1970 in GPST is 2025-08-28 17:30:40.961 GPST (README), a Thursday.
    let (week, sow) = gps_week_sow(
        NaiveDate::from_ymd_opt(2025, 8, 28).unwrap(),
        17.0 * 3600.0 + 30.0 * 60.0 + 40.961,
    );
    // The same from the Unix-like count: the GPS epoch is 3657 days after 1970-01-01.
    let gps_s = i64::from(time) - 3657 * 86_400;
    assert_eq!(
        (gps_s / 604_800, (gps_s % 604_800) as f64 + frac),
        (week, sow)
    );
    assert_eq!(r.gps_week, week);
    assert_eq!(r.start.week, week);
    assert!((r.start.sow - sow).abs() < 1e-9);

    // The first whole line follows the cut one, which was on its way when the log opened; the
    // tag's first record (tick 113 ms, 835 bytes) says it was in the file 113 ms later. The fit
    // moves a time by its residual of a few ms at most.
    let first_tick = u32::from_le_bytes(tag[76..80].try_into().unwrap());
    let first_pos = u32::from_le_bytes(tag[80..84].try_into().unwrap());
    assert_eq!((first_tick, first_pos), (113, 835));
    let dt0 = r.samples[0].t - sow;
    assert!(
        (-0.006..=0.113 + 0.006).contains(&dt0),
        "first sample {dt0} s after the start"
    );
    // The last record is the last write: the last sample came before it.
    let n_rec = (tag.len() - 76) / 8;
    let o = 76 + 8 * (n_rec - 1);
    let last_tick = u32::from_le_bytes(tag[o..o + 4].try_into().unwrap());
    let dt1 = r.samples.last().unwrap().t - sow;
    let end = f64::from(last_tick) * 1e-3;
    assert!(
        (end - 0.1..=end + 0.006).contains(&dt1),
        "last sample {dt1} s, tag end {end} s"
    );

    // Each interval is the counter's own step scaled by one fitted rate, never a nominal one:
    // the steps are 6 to 9 ms (README), the counter's rate within 100 ppm of a millisecond.
    let b = r.fit.seconds_per_tick;
    assert!((b / 1e-3 - 1.0).abs() < 100e-6, "{}", r.fit.drift_ppm());
    let mut steps = std::collections::BTreeSet::new();
    for k in 1..rows.len() {
        let step = rows[k].1 - rows[k - 1].1;
        steps.insert(step);
        let dt = r.samples[k].t - r.samples[k - 1].t;
        assert!(
            (dt - b * f64::from(step)).abs() < 1e-9,
            "line {k}: {dt} s for {step} ms"
        );
    }
    assert_eq!(steps.into_iter().collect::<Vec<_>>(), [6, 7, 8, 9]);
    let n = r.samples.len();
    let mean = (r.samples[n - 1].t - r.samples[0].t) / (n - 1) as f64;
    let ticks = f64::from(rows[n - 1].1 - rows[0].1);
    assert!((mean - b * ticks / (n - 1) as f64).abs() < 1e-12);
    // Tag's clock and counter agree on the length of the log to the clock's accuracy.
    assert!((mean * (n - 1) as f64 / (ticks * 1e-3) - 1.0).abs() < 100e-6);
    // The fit's residuals are the logger's write schedule (writes every ~16 ms): a few ms.
    assert!(r.fit.rms_residual_s < 0.005 && r.fit.max_residual_s < 0.010);

    // Units and axes: body x = -sensor y, body y = -sensor x, body z = -sensor z.
    for k in [0, 1000, 20_000] {
        let (v, _) = rows[k];
        let s = &r.samples[k];
        let f = Vector3::new(-v[1], -v[0], -v[2]) * STANDARD_GRAVITY;
        let w = Vector3::new(-v[4], -v[3], -v[5]) * (std::f64::consts::PI / 180.0);
        assert!((s.accel - f).amax() < 1e-12 && (s.gyro - w).amax() < 1e-15);
    }

    // At rest at the start (the README: +1.01 g on sensor z at rest): over the first second the
    // specific force is gravity's reaction, about 9.8 m/s^2 pointing up (-z, body down axis),
    // steady, with the gyro near its biases (about 0.26 deg/s in norm).
    let t0 = r.samples[0].t;
    let rest: Vec<_> = r.samples.iter().filter(|s| s.t < t0 + 1.0).collect();
    assert!(rest.len() > 140);
    let m = rest.iter().map(|s| s.accel).sum::<Vector3<f64>>() / rest.len() as f64;
    assert!((m.norm() - 9.80).abs() < 0.2, "{m}");
    assert!(m.z / m.norm() < -0.99, "{m}");
    let sd = (rest
        .iter()
        .map(|s| (s.accel - m).norm_squared())
        .sum::<f64>()
        / rest.len() as f64)
        .sqrt();
    assert!(sd < 0.05, "{sd}");
    let w = rest.iter().map(|s| s.gyro).sum::<Vector3<f64>>() / rest.len() as f64;
    assert!(w.norm().to_degrees() < 0.5, "{w}");
}

/// The GPST times of a `.pos` file's solutions as GPS seconds of week, parsed here from its
/// `yyyy/mm/dd hh:mm:ss.sss` columns.
fn pos_times_sow(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('%') && !l.trim().is_empty())
        .map(|l| {
            let mut f = l.split_whitespace();
            let date = NaiveDate::parse_from_str(f.next().unwrap(), "%Y/%m/%d").unwrap();
            let hms: Vec<f64> = f
                .next()
                .unwrap()
                .split(':')
                .map(|x| x.parse().unwrap())
                .collect();
            gps_week_sow(date, hms[0] * 3600.0 + hms[1] * 60.0 + hms[2]).1
        })
        .collect()
}

#[test]
fn the_walk_imu_and_its_pos_share_the_gps_clock() {
    let r = convert(
        &data("imu_1730.csv"),
        &data("imu_1730.csv.tag"),
        &RtklibImuOptions::new(walk_axes()),
    )
    .unwrap();
    // navd's GNSS readers give RTKLIB GPST epochs as GPS seconds of the first fix's week
    // (`navd::formats::gnss`), the clock of the converted IMU.
    let fixes = pos_times_sow(&data("gnss_1730_sf.pos"));
    assert_eq!(fixes.len(), 536);
    let date = NaiveDate::from_ymd_opt(2025, 8, 28).unwrap();
    let (week, g0) = gps_week_sow(date, 17.0 * 3600.0 + 30.0 * 60.0 + 39.749);
    assert_eq!(r.gps_week, week);
    assert!((fixes[0] - g0).abs() < 1e-6);
    let g1 = fixes[535];
    let (i0, i1) = (r.samples[0].t, r.samples.last().unwrap().t);
    // The IMU starts 1.2 s after the first fix and both run for over two minutes together.
    assert!(i0 > g0 && i0 - g0 < 1.3, "{i0} vs {g0}");
    assert!(g1.min(i1) - i0.max(g0) > 130.0);
}

/// A crafted log: `n` lines 5 ms apart from counter 1000, `\n` or `\r\n` line ends; returns the
/// text and the byte offset past each line.
fn crafted_csv(n: u32, crlf: bool) -> (String, Vec<u32>) {
    let eol = if crlf { "\r\n" } else { "\n" };
    let mut text = format!("0.5,0.0,1.0,0.0{eol}"); // cut first line
    let mut ends = Vec::new();
    for k in 0..n {
        text.push_str(&format!("0.0,0.0,-1.0,0.0,0.0,10.0,{}", 1000 + 5 * k));
        text.push_str(eol);
        ends.push(text.len() as u32);
    }
    text.push_str("0.0,0.0,-1.0,0."); // cut last line
    (text, ends)
}

/// A tag whose clock runs 500 ppm faster than the counter: line `k` (counter `1000 + 5k`) is
/// recorded at tick `50 + 1.0005 (5k)`, exact at every 400th line.
fn crafted_tag(ends: &[u32], start_unix_gpst_s: u32) -> TagFile {
    let records = (0..ends.len())
        .step_by(400)
        .map(|k| TagRecord {
            tick_ms: 50 + (5 * k as u32) * 10005 / 10000,
            file_position: ends[k],
        })
        .collect();
    TagFile {
        header: "TIMETAG RTKLIB test".into(),
        tick_f: 123,
        start_unix_gpst_s,
        start_frac_s: 0.5,
        records,
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::File::create(&p).unwrap().write_all(bytes).unwrap();
    p
}

#[test]
fn a_crafted_tag_gives_the_exact_times_across_a_week_rollover() {
    let dir = tempfile::tempdir().unwrap();
    // Opened 1.5 s before the end of GPS week 2000 (Unix-like GPST).
    let start = (315_964_800 + 2001 * 604_800 - 2) as u32;
    let n = 2001;
    for crlf in [false, true] {
        let (text, ends) = crafted_csv(n, crlf);
        let csv = write(dir.path(), "imu.csv", text.as_bytes());
        let tag = write(
            dir.path(),
            "imu.csv.tag",
            &crafted_tag(&ends, start).to_bytes(),
        );
        let r = convert(&csv, &tag, &RtklibImuOptions::new(SensorAxes::identity())).unwrap();
        assert_eq!(r.samples.len(), n as usize);
        assert_eq!(r.truncated_lines, 2);
        assert_eq!(r.gps_week, 2000);
        assert!(
            (r.fit.drift_ppm() - 500.0).abs() < 1e-6,
            "{}",
            r.fit.drift_ppm()
        );
        for (k, s) in r.samples.iter().enumerate() {
            // 604798.5 + 0.050 + 1.0005e-3 * 5k, continuing past 604800.
            let want = 604_798.5 + 0.050 + 1.0005e-3 * 5.0 * k as f64;
            assert!((s.t - want).abs() < 1e-9, "{k}: {} vs {want}", s.t);
            assert_eq!(s.accel, Vector3::new(0.0, 0.0, -STANDARD_GRAVITY));
            assert!((s.gyro.z - 10f64.to_radians()).abs() < 1e-15);
        }
        assert!(r.samples.last().unwrap().t > 604_800.0);
    }
    // The same `\n` log with a tag counting `\r\n` line ends (converted after logging).
    let (text, _) = crafted_csv(n, false);
    let (_, ends_crlf) = crafted_csv(n, true);
    let csv = write(dir.path(), "imu.csv", text.as_bytes());
    let tag = write(
        dir.path(),
        "imu.csv.tag",
        &crafted_tag(&ends_crlf, start).to_bytes(),
    );
    let r = convert(&csv, &tag, &RtklibImuOptions::new(SensorAxes::identity())).unwrap();
    assert!(r.crlf_restored);
    assert!((r.samples[0].t - (604_798.5 + 0.050)).abs() < 1e-9);
    assert!(r.fit.max_residual_s < 1e-9);
}

/// Runs the conversion of `text` with the crafted tag; returns the error message.
fn error_of(text: &str, lenient: bool) -> Result<usize, String> {
    let dir = tempfile::tempdir().unwrap();
    let (_, ends) = crafted_csv(2001, false);
    let csv = write(dir.path(), "imu.csv", text.as_bytes());
    let tag = write(
        dir.path(),
        "imu.csv.tag",
        &crafted_tag(&ends, 1_756_402_240).to_bytes(),
    );
    let opts = RtklibImuOptions {
        lenient,
        ..RtklibImuOptions::new(SensorAxes::identity())
    };
    match convert(&csv, &tag, &opts) {
        Ok(r) => Ok(r.samples.len()),
        Err(e) => Err(e.to_string()),
    }
}

/// The crafted log with line `line` (1-based, line 1 is the cut first line) replaced.
fn with_line(line: usize, new: &str) -> String {
    let (text, _) = crafted_csv(2001, false);
    let mut lines: Vec<&str> = text.split('\n').collect();
    lines[line - 1] = new;
    lines.join("\n")
}

#[test]
fn bad_lines_and_ticks_name_the_file_and_the_line() {
    assert_eq!(
        error_of(&with_line(10, "0.0,0.0,-1.0,0.0,0.0,10.0,1040"), false),
        Ok(2001)
    );
    let cases = [
        (
            with_line(10, "0.0,0.0,-1.0,0.0"),
            "imu.csv:10: expected 7 columns, found 4",
        ),
        (
            with_line(10, "0.0,0.0,-1.0x,0.0,0.0,10.0,1040"),
            "imu.csv:10: column 3 (acc_z_g): `-1.0x` is not a number",
        ),
        (
            with_line(10, "0.0,0.0,-1.0,0.0,0.0,10.0,1040.5"),
            "imu.csv:10: column 7 (t_ms)",
        ),
        (
            with_line(10, "0.0,0.0,-1.0,0.0,0.0,10.0,1035"),
            "imu.csv:10: IMU interval: tick 1035 ms repeats the tick of line 9",
        ),
        (
            with_line(10, "0.0,0.0,-1.0,0.0,0.0,10.0,1020"),
            "imu.csv:10: IMU interval: tick 1020 ms runs back 15 ms",
        ),
        (
            with_line(10, "0.0,0.0,-1.0,0.0,0.0,10.0,9000"),
            "imu.csv:10: IMU interval: tick 9000 ms jumps 7965 ms",
        ),
    ];
    for (text, want) in &cases {
        let e = error_of(text, false).unwrap_err();
        assert!(
            e.contains(want) && e.contains("imu.csv"),
            "{e}\nwanted: {want}"
        );
        // Lenient: that line skipped, the others converted.
        assert_eq!(error_of(text, true), Ok(2000), "{want}");
    }
}

#[test]
fn bad_tag_files_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (text, ends) = crafted_csv(2001, false);
    let csv = write(dir.path(), "imu.csv", text.as_bytes());
    let good = crafted_tag(&ends, 1_756_402_240).to_bytes();
    let opts = RtklibImuOptions::new(SensorAxes::identity());
    let err = |tag: &Path| convert(&csv, tag, &opts).unwrap_err().to_string();

    let missing = dir.path().join("missing.tag");
    let e = err(&missing);
    assert!(
        e.contains("missing.tag") && e.contains("cannot read"),
        "{e}"
    );
    let e = err(&write(dir.path(), "short.tag", &good[..50]));
    assert!(
        e.contains("short.tag") && e.contains("shorter than the 76-byte header"),
        "{e}"
    );
    let e = err(&csv);
    assert!(
        e.contains("imu.csv") && e.contains("not an RTKLIB time-tag file"),
        "{e}"
    );
    let e = err(&write(dir.path(), "empty.tag", &good[..76]));
    assert!(
        e.contains("empty.tag") && e.contains("no tick records"),
        "{e}"
    );
    // A tag of a longer log.
    let mut other = crafted_tag(&ends, 1_756_402_240);
    other.records.last_mut().unwrap().file_position += 1_000_000;
    let e = err(&write(dir.path(), "other.tag", &other.to_bytes()));
    assert!(
        e.contains("other.tag does not date") && e.contains("beyond the end"),
        "{e}"
    );
}

#[test]
fn the_command_line_converts_the_walk_and_refuses_a_reflection() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("walk/imu.csv");
    let exe = env!("CARGO_BIN_EXE_navd-convert");
    let run = |extra: &[&str]| {
        Command::new(exe)
            .arg("rtklib-imu")
            .arg("--csv")
            .arg(data("imu_1730.csv"))
            .args(extra)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap()
    };
    // The tag defaults to the log's name with `.tag`; the example configuration and the matrix
    // give the same rotation.
    let o = run(&["--rpy-deg", "180,0,-90"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = || -> Vec<_> {
        ImuReader::open(&out, ImuFormatChoice::Auto, NonFinitePolicy::Error)
            .unwrap()
            .map(|r| r.unwrap().sample)
            .collect()
    };
    let a = read();
    assert_eq!(a.len(), 20_455);
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/rtklib_imu_walk0827.toml");
    let o = run(&["--config", cfg.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read(), a);
    let o = run(&["--axes", "0,-1,0,-1,0,0,0,0,-1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let b = read();
    for (x, y) in a.iter().zip(&b) {
        assert!(x.t == y.t && (x.accel - y.accel).amax() < 1e-12);
    }
    // Not rotations: a reflection, a matrix that is not orthonormal; and no rotation at all.
    for bad in [
        &["--axes", "0,1,0,1,0,0,0,0,1"][..],
        &["--axes", "1,0,0,0,1,0,0,0,1.1"],
    ] {
        let o = run(bad);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains("not a rotation"), "{e}");
    }
    let cfg = write(
        dir.path(),
        "bad.toml",
        b"[axes]\nmatrix = [[0, 1, 0], [1, 0, 0], [0, 0, 1]]\n",
    );
    let o = run(&["--config", cfg.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("bad.toml:2") && e.contains("reflection"),
        "{e}"
    );
    let o = run(&[]);
    assert!(!o.status.success());
}
