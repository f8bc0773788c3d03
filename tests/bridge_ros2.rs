//! navd-bridge's ROS 2 topics as real processes on the loopback: the test plays navd (it
//! publishes solutions and status over iceoryx2), the bridge runs with `[ros2]` enabled, and
//! a Python Zenoh client (`tools/python/ros2_zenoh_echo.py`: the official `eclipse-zenoh`
//! package, payloads decoded by rosbags' ROS 2 Jazzy typestore, an implementation independent
//! of navd's) receives the liveliness tokens, the ROS 2 samples and, in the same run, the
//! native solutions. Then inbound: a Python ROS 2 "GNSS driver" puts `NavSatFix` messages
//! (serialised by rosbags) on the rmw_zenoh key of its topic.
//!
//! Skipped, with a message, when python3 or its `eclipse-zenoh` package is missing (`.ci/run`
//! installs the pinned versions and rosbags); the configuration test always runs.

mod bridge_common;
mod daemon_common;

use std::collections::BTreeMap;
use std::process::Command;
use std::time::{Duration, Instant};

use bridge_common::{Proc, bridge_config, free_port, python_zenoh_ready, start_bridge};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use navd::bridge::ros2_out::AnchorFile;
use navd::bridge::wire::Wire;
use navd::earth::Geodetic;
use navd::ipc::abi::{NavSolution, NavStatus, health_flags, solution_flags, solution_valid};
use navd::ipc::{GnssSubscriber, IpcSettings, NavdNode, SolutionPublisher, StatusPublisher};
use navd::ros2::convert::{EnuAnchor, utc_stamp_from_gps};
use navd::ros2::rmw_zenoh::{Attachment, gid_of_token};
use serde_json::Value;

const FIX_HASH: &str = "RIHS01_62223ab3fe210a15976021da7afddc9e200dc9ec75231c1b6a557fc598a65404";
const ODOM_HASH: &str = "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0";
const IMU_HASH: &str = "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b";
const DIAG_HASH: &str = "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e";
/// Reliable, volatile, keep last 1.
const QOS: &str = "::,1:,:,:,,";

fn py_dir() -> &'static str {
    concat!(env!("CARGO_MANIFEST_DIR"), "/tools/python")
}

/// The solution of `seq` of a vehicle driving north-east at 5 m/s from 30.5 N 114.3 E at
/// 50 Hz (GPS week 2300, 100 s + seq / 50), yaw 53 deg, pitch 5 deg, roll 2 deg; the first
/// five before the alignment (no heading, not aligned).
fn solution(seq: u64) -> NavSolution {
    let t = seq as f64 * 0.02;
    let (vn, ve, vd) = (3.0, 4.0, -0.5);
    let r = 6_378_137.0;
    let lat0 = 30.5f64.to_radians();
    let q =
        UnitQuaternion::from_euler_angles(2f64.to_radians(), 5f64.to_radians(), 53f64.to_radians());
    let mut s = NavSolution::empty();
    s.seq = seq;
    s.flags = solution_flags::ALIGNED | solution_flags::GNSS_AIDED;
    s.valid = solution_valid::ALL;
    s.t_imu_ns = 1_000_000_000 + seq as i64 * 20_000_000;
    s.gps_week = 2300;
    s.gps_tow_s = 100.0 + t;
    s.lat_rad = lat0 + vn * t / r;
    s.lon_rad = 114.3f64.to_radians() + ve * t / (r * lat0.cos());
    s.h_m = 25.0 - vd * t;
    s.v_n_mps = [vn, ve, vd];
    s.q_b_n = [q.w, q.i, q.j, q.k];
    s.euler_rad = [2f64.to_radians(), 5f64.to_radians(), 53f64.to_radians()];
    s.w_ib_b_rps = [0.01, -0.02, 0.03];
    s.f_b_mps2 = [0.1, 0.2, -9.8];
    s.sigma_pos_n_m = [1.0, 1.5, 2.0];
    s.sigma_vel_n_mps = [0.1; 3];
    s.sigma_att_n_rad = [0.01; 3];
    s.cov_pos_n_m2 = [1.0, 0.1, 0.0, 2.25, 0.0, 4.0];
    s.cov_vel_n_m2ps2 = [0.01, 0.0, 0.0, 0.01, 0.0, 0.01];
    s.cov_att_n_rad2 = [1e-4, 0.0, 0.0, 1e-4, 0.0, 1e-4];
    if seq < 5 {
        s.flags = solution_flags::ALIGNING;
        s.valid = solution_valid::POSITION | solution_valid::VELOCITY;
    }
    s
}

fn status(seq: u64) -> NavStatus {
    // SAFETY: NavStatus is plain old data (integers and floats); all zeros is a valid value.
    let mut s: NavStatus = unsafe { std::mem::zeroed() };
    s.layout_version = navd::ipc::abi::STATUS_LAYOUT_VERSION;
    s.seq = seq;
    s.health = health_flags::IMU_OK | health_flags::GNSS_OK | health_flags::ALIGNED;
    s.uptime_s = seq as f64;
    s
}

/// The echo client's lines.
fn lines(p: &Proc) -> Vec<Value> {
    p.stdout()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Equal within a few units in the last place (serde_json reads a decimal float to the
/// nearest double or next to it; Python wrote the shortest decimal of the exact value).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-15 * a.abs().max(b.abs())
}

fn close3(a: &Vector3<f64>, b: [f64; 3]) -> bool {
    (0..3).all(|i| close(a[i], b[i]))
}

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::new(f(&v["x"]), f(&v["y"]), f(&v["z"]))
}

fn rot(q: &Value) -> Matrix3<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        f(&q["w"]),
        f(&q["x"]),
        f(&q["y"]),
        f(&q["z"]),
    ))
    .to_rotation_matrix()
    .into_inner()
}

/// The body (FLU) to ENU rotation of a solution, computed here: `C_n^enu C_b^n C_flu^b`.
fn c_flu_enu(s: &NavSolution) -> Matrix3<f64> {
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        s.q_b_n[0], s.q_b_n[1], s.q_b_n[2], s.q_b_n[3],
    ));
    let ned_enu = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    let flu_frd = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    ned_enu * q.to_rotation_matrix().into_inner() * flu_frd
}

fn stamp_key(m: &Value) -> (i64, u64) {
    let st = &m["header"]["stamp"];
    (st["sec"].as_i64().unwrap(), st["nanosec"].as_u64().unwrap())
}

/// Publishes `seqs` at 50 Hz, a status every 10th.
fn drive(sol: &SolutionPublisher, st: &StatusPublisher, seqs: std::ops::Range<u64>) {
    for seq in seqs {
        sol.publish(&solution(seq)).unwrap();
        if seq % 10 == 0 {
            st.publish(&status(seq / 10)).unwrap();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let end = Instant::now() + limit;
    while !ok() {
        assert!(Instant::now() < end, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn ros2_topics_follow_rmw_zenoh_and_match_the_native_solution_across_a_restart() {
    let test = "ros2_topics_follow_rmw_zenoh_and_match_the_native_solution_across_a_restart";
    if !python_zenoh_ready(test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let prefix = daemon_common::unique_prefix("bridge-ros2");
    let settings = IpcSettings::with_prefix(&prefix);
    let node = NavdNode::new(&settings, "test-navd").unwrap();
    let sol = SolutionPublisher::new(&node).unwrap();
    let st = StatusPublisher::new(&node).unwrap();
    let port = free_port();
    let anchor_file = dir.path().join("state/odom_anchor.toml");
    let cfg = bridge_config(
        &prefix,
        port,
        &format!(
            "[ros2]\nenabled = true\ndomain_id = 7\nnamespace = \"/car\"\n\
             anchor_file = \"{}\"\n[ros2.imu]\nevery = 2\n[bridge]\nlog_period_s = 0.0\n",
            anchor_file.display()
        ),
    );
    let mut bridge = start_bridge(dir.path(), "bridge1", &cfg);
    let mut cmd = Command::new("python3");
    cmd.arg(format!("{}/ros2_zenoh_echo.py", py_dir()))
        .args(["--connect", &format!("tcp/127.0.0.1:{port}")])
        .args(["--domain", "7", "--native", &prefix]);
    let mut echo = Proc::spawn(cmd, dir.path(), "echo");
    echo.wait_stderr("subscribed", Duration::from_secs(20));
    // The five tokens of the first bridge (node and four publishers).
    wait_for("the tokens", Duration::from_secs(10), || {
        lines(&echo).iter().filter(|l| l["kind"] == "token").count() >= 5
    });
    wait_for("the bridge's subscription", Duration::from_secs(10), || {
        sol.subscriber_count() >= 1 && st.subscriber_count() >= 1
    });
    std::thread::sleep(Duration::from_millis(300));
    drive(&sol, &st, 0..40);
    std::thread::sleep(Duration::from_millis(300));
    assert!(anchor_file.exists(), "{}", bridge.stderr());
    let saved = std::fs::read(&anchor_file).unwrap();

    // Restart: the tokens go and come back (a new Zenoh id), the anchor is read back.
    bridge.signal(libc::SIGTERM);
    let code = bridge.wait(Duration::from_secs(10));
    assert_eq!(code.map(|s| s.code()), Some(Some(0)), "{}", bridge.stderr());
    let log1 = bridge.stderr();
    let mut bridge2 = start_bridge(dir.path(), "bridge2", &cfg);
    wait_for(
        "the second bridge's tokens",
        Duration::from_secs(20),
        || {
            let l = lines(&echo);
            let alive = l
                .iter()
                .filter(|l| l["kind"] == "token" && l["alive"] == true)
                .count();
            alive >= 10
        },
    );
    wait_for(
        "the second bridge's subscription",
        Duration::from_secs(10),
        || sol.subscriber_count() >= 1 && st.subscriber_count() >= 1,
    );
    std::thread::sleep(Duration::from_millis(300));
    drive(&sol, &st, 40..60);
    std::thread::sleep(Duration::from_millis(400));
    echo.signal(libc::SIGTERM);
    assert_eq!(
        echo.wait(Duration::from_secs(10)).map(|s| s.code()),
        Some(Some(0)),
        "{}",
        echo.stderr()
    );
    bridge2.signal(libc::SIGTERM);
    let code = bridge2.wait(Duration::from_secs(10));
    assert_eq!(
        code.map(|s| s.code()),
        Some(Some(0)),
        "{}",
        bridge2.stderr()
    );
    let log2 = bridge2.stderr();
    assert_eq!(
        std::fs::read(&anchor_file).unwrap(),
        saved,
        "the anchor file changed"
    );
    assert!(
        log2.contains(&format!("from {}", anchor_file.display())),
        "{log2}"
    );

    let out = lines(&echo);
    assert!(
        !out.iter().any(|l| l["kind"] == "error"),
        "{}",
        echo.stdout()
    );
    // --- Liveliness tokens ---
    let tokens: Vec<(&str, bool)> = out
        .iter()
        .filter(|l| l["kind"] == "token")
        .map(|l| (l["key"].as_str().unwrap(), l["alive"] == true))
        .collect();
    let nodes: Vec<&str> = tokens
        .iter()
        .filter(|(k, a)| *a && k.contains("/NN/"))
        .map(|(k, _)| *k)
        .collect();
    assert_eq!(nodes.len(), 2, "{tokens:?}");
    let mut zids = Vec::new();
    for n in &nodes {
        // @ros2_lv/<domain>/<zid>/<node id>/<node id>/NN/<enclave>/<namespace>/<name>
        let p: Vec<&str> = n.split('/').collect();
        assert_eq!(p.len(), 9, "{n}");
        assert_eq!(
            (p[0], p[1], p[3], p[4], p[5]),
            ("@ros2_lv", "7", "0", "0", "NN")
        );
        assert!(p[2].chars().all(|c| c.is_ascii_hexdigit()), "{n}");
        assert_eq!((p[6], p[7], p[8]), ("%", "%car", "navd_bridge"));
        zids.push(p[2].to_owned());
    }
    assert_ne!(zids[0], zids[1], "the restarted bridge has a new Zenoh id");
    let mut publisher_tokens: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (topic, ty, hash) in [
        (
            "%car%navd%fix",
            "sensor_msgs::msg::dds_::NavSatFix_",
            FIX_HASH,
        ),
        (
            "%car%navd%odom",
            "nav_msgs::msg::dds_::Odometry_",
            ODOM_HASH,
        ),
        ("%car%navd%imu", "sensor_msgs::msg::dds_::Imu_", IMU_HASH),
        (
            "%diagnostics",
            "diagnostic_msgs::msg::dds_::DiagnosticArray_",
            DIAG_HASH,
        ),
    ] {
        let suffix = format!("/MP/%/%car/navd_bridge/{topic}/{ty}/{hash}/{QOS}");
        let found: Vec<String> = tokens
            .iter()
            .filter(|(k, a)| *a && k.ends_with(&suffix))
            .map(|(k, _)| k.to_string())
            .collect();
        assert_eq!(found.len(), 2, "no `{suffix}` twice in {tokens:?}");
        for (k, z) in found.iter().zip(&zids) {
            assert!(k.starts_with(&format!("@ros2_lv/7/{z}/0/")), "{k}");
        }
        publisher_tokens.insert(topic.to_owned(), found);
    }
    // The first bridge's tokens were all undeclared when it stopped (the second's are
    // undeclared by its stop too, but the echo client had stopped before).
    for (k, alive) in &tokens {
        if *alive && k.contains(&zids[0]) {
            assert!(
                tokens.iter().any(|(d, a)| !*a && d == k),
                "`{k}` was not undeclared"
            );
        }
    }

    // --- Native solutions of the same run, by their UTC stamp ---
    let native: BTreeMap<(i64, u64), NavSolution> = out
        .iter()
        .filter(|l| l["kind"] == "native")
        .map(|l| {
            let b: Vec<u8> = (0..l["hex"].as_str().unwrap().len() / 2)
                .map(|i| u8::from_str_radix(&l["hex"].as_str().unwrap()[2 * i..2 * i + 2], 16))
                .collect::<Result<_, _>>()
                .unwrap();
            let s = NavSolution::from_bytes(&b).unwrap();
            let t = utc_stamp_from_gps(s.gps_week, s.gps_tow_s, 18).unwrap();
            ((i64::from(t.sec), u64::from(t.nanosec)), s)
        })
        .collect();
    assert_eq!(native.len(), 60, "every native solution arrived");
    let anchor_saved = AnchorFile::read(&anchor_file).unwrap();
    // The first aligned solution (seq 5) is the anchor.
    let first_aligned = solution(5);
    assert_eq!(
        (anchor_saved.lat_rad, anchor_saved.lon_rad, anchor_saved.h_m),
        (
            first_aligned.lat_rad,
            first_aligned.lon_rad,
            first_aligned.h_m
        )
    );
    let anchor = EnuAnchor::new(anchor_saved.geodetic()).unwrap();

    // --- ROS 2 samples ---
    let mut by_topic: BTreeMap<&str, Vec<&Value>> = BTreeMap::new();
    for l in out.iter().filter(|l| l["kind"] == "ros2") {
        let key = l["key"].as_str().unwrap();
        let topic = match key {
            k if k == format!("7/car/navd/fix/sensor_msgs::msg::dds_::NavSatFix_/{FIX_HASH}") => {
                "%car%navd%fix"
            }
            k if k == format!("7/car/navd/odom/nav_msgs::msg::dds_::Odometry_/{ODOM_HASH}") => {
                "%car%navd%odom"
            }
            k if k == format!("7/car/navd/imu/sensor_msgs::msg::dds_::Imu_/{IMU_HASH}") => {
                "%car%navd%imu"
            }
            k if k
                == format!(
                    "7/diagnostics/diagnostic_msgs::msg::dds_::DiagnosticArray_/{DIAG_HASH}"
                ) =>
            {
                "%diagnostics"
            }
            other => panic!("unexpected key `{other}`"),
        };
        by_topic.entry(topic).or_default().push(l);
    }
    // Attachments: 33 bytes, the GID of the publisher's token, sequence numbers 1, 2, 3, ...
    // per publisher (each bridge's publishers start at 1).
    for (topic, samples) in &by_topic {
        let toks = &publisher_tokens[*topic];
        let mut next: BTreeMap<[u8; 16], i64> = toks.iter().map(|t| (gid_of_token(t), 1)).collect();
        for s in samples {
            let hex = s["attachment"].as_str().expect("an attachment");
            assert_eq!(hex.len(), 66, "{topic}: not 33 bytes");
            let b: Vec<u8> = (0..33)
                .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap())
                .collect();
            let a = Attachment::from_bytes(&b).unwrap();
            let n = next
                .get_mut(&a.gid)
                .unwrap_or_else(|| panic!("{topic}: a GID of no token"));
            assert_eq!(
                a.sequence_number,
                *n,
                "{topic} (gid of bridge {}), stamp {:?}",
                if a.gid == gid_of_token(&toks[0]) {
                    1
                } else {
                    2
                },
                stamp_key(&s["msg"])
            );
            *n += 1;
            assert!(a.source_timestamp_ns > 1_700_000_000_000_000_000);
        }
        assert!(
            next.values().all(|n| *n > 1),
            "{topic}: both bridges published"
        );
    }
    let native_of = |m: &Value| -> &NavSolution {
        native
            .get(&stamp_key(m))
            .unwrap_or_else(|| panic!("no native solution at {:?}", stamp_key(m)))
    };
    // NavSatFix: every solution, position in degrees, ENU covariance.
    // (A subscriber that joins gets the latest solution and status again, iceoryx2's history
    // of 1: the second bridge may republish seq 39.)
    let seqs = |topic: &str| -> std::collections::BTreeSet<u64> {
        by_topic[topic]
            .iter()
            .map(|s| native_of(&s["msg"]).seq)
            .collect()
    };
    assert_eq!(seqs("%car%navd%fix"), (0..60).collect());
    assert_eq!(seqs("%car%navd%odom"), (5..60).collect());
    assert_eq!(seqs("%car%navd%imu"), (0..60).step_by(2).collect());
    let fixes = &by_topic["%car%navd%fix"];
    for s in fixes {
        let m = &s["msg"];
        let n = native_of(m);
        assert_eq!(m["header"]["frame_id"], "base_link");
        assert_eq!(m["status"]["status"], 0);
        assert!((f(&m["latitude"]) - n.lat_rad.to_degrees()).abs() < 1e-12);
        assert!((f(&m["longitude"]) - n.lon_rad.to_degrees()).abs() < 1e-12);
        assert!(close(f(&m["altitude"]), n.h_m));
        // NN 1, NE 0.1, EE 2.25, DD 4 -> ENU: EE, EN; NE, NN; UU.
        let c: Vec<f64> = m["position_covariance"]
            .as_array()
            .unwrap()
            .iter()
            .map(f)
            .collect();
        assert_eq!(c, [2.25, 0.1, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 4.0]);
        assert_eq!(m["position_covariance_type"], 3);
    }
    // Odometry: from the first aligned solution on, in the anchor's ENU frame; the first
    // sample at the origin; the second bridge's continue from where the first left.
    let odoms = &by_topic["%car%navd%odom"];
    for (i, s) in odoms.iter().enumerate() {
        let m = &s["msg"];
        let n = native_of(m);
        assert_eq!(m["header"]["frame_id"], "odom");
        assert_eq!(m["child_frame_id"], "base_link");
        let p = vec3(&m["pose"]["pose"]["position"]);
        let want = anchor.enu_of(&Geodetic {
            lat: n.lat_rad,
            lon: n.lon_rad,
            h: n.h_m,
        });
        assert!((p - want).norm() < 1e-6, "odom {i}: {p:?} vs {want:?}");
        if i == 0 {
            assert_eq!(n.seq, 5);
            assert!(
                p.norm() < 1e-6,
                "the first odometry is at the anchor: {p:?}"
            );
        }
        if n.seq == 40 {
            // The first of the second bridge: 35 samples (0.7 s) from the anchor at 5 m/s.
            assert!((p.xy().norm() - 3.5).abs() < 0.01, "{p:?}");
        }
        // Orientation: body FLU in ENU (the anchor's axes, within the meridian convergence
        // over a few metres).
        let r = rot(&m["pose"]["pose"]["orientation"]);
        assert!((r - c_flu_enu(n)).abs().max() < 1e-6);
        // The twist in the body, rotated back to ENU: (v_E, v_N, -v_D).
        let v_enu = r * vec3(&m["twist"]["twist"]["linear"]);
        let v = n.v_n_mps;
        assert!(
            (v_enu - Vector3::new(v[1], v[0], -v[2])).norm() < 1e-4,
            "{v_enu:?}"
        );
    }
    // Imu: every second solution (every = 2); orientation in the local ENU axes; no
    // orientation before the heading is known.
    let imus = &by_topic["%car%navd%imu"];
    for s in imus {
        let m = &s["msg"];
        let n = native_of(m);
        assert_eq!(n.seq % 2, 0);
        let w = vec3(&m["angular_velocity"]);
        assert!(close3(
            &w,
            [n.w_ib_b_rps[0], -n.w_ib_b_rps[1], -n.w_ib_b_rps[2]]
        ));
        if n.seq < 5 {
            assert_eq!(f(&m["orientation_covariance"][0]), -1.0);
        } else {
            assert!((rot(&m["orientation"]) - c_flu_enu(n)).abs().max() < 1e-9);
        }
    }
    // Diagnostics: one per status.
    let diags = &by_topic["%diagnostics"];
    assert!((6..=7).contains(&diags.len()), "{diags:?}");
    for d in diags {
        let s = &d["msg"]["status"][0];
        assert_eq!(s["name"], "navd: navigation");
        assert_eq!(s["hardware_id"], "navd");
        assert_eq!(s["level"], 0);
    }
    // The bridge's counters name the ROS 2 topics.
    let published = |log: &str, topic: &str| -> u64 {
        let at = log
            .find(&format!("ROS 2 {topic} "))
            .unwrap_or_else(|| panic!("no {topic} in\n{log}"));
        let rest = &log[at + topic.len() + 7..];
        assert!(
            rest.split(',')
                .next()
                .unwrap()
                .contains("published 0 put errors"),
            "{rest}"
        );
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    assert_eq!(published(&log1, "/car/navd/fix"), 40);
    assert_eq!(published(&log1, "/car/navd/odom"), 35);
    assert!((20..=21).contains(&published(&log2, "/car/navd/fix")));
    assert!((20..=21).contains(&published(&log2, "/car/navd/odom")));
    assert!(
        log1.contains("odometry anchored at the first aligned position"),
        "{log1}"
    );
}

/// The ROS 2 GNSS driver: NavSatFix messages serialised by rosbags on the rmw_zenoh key.
const DRIVER: &str = r#"
import sys, time, struct
import numpy as np
import zenoh
from rosbags.typesys import Stores, get_typestore
port, key, sec, nanosec = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
ts = get_typestore(Stores.ROS2_JAZZY)
T = ts.types
def fix(status=0, cov_type=2, lat=45.0):
    m = T["sensor_msgs/msg/NavSatFix"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id="gps"),
        status=T["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=lat, longitude=5.7295779513082321, altitude=300.0,
        position_covariance=np.array([0.36, 0, 0, 0, 0.25, 0, 0, 0, 1.0], dtype=np.float64),
        position_covariance_type=cov_type)
    return bytes(ts.serialize_cdr(m, "sensor_msgs/msg/NavSatFix"))
conf = zenoh.Config()
conf.insert_json5("mode", '"client"')
conf.insert_json5("connect/endpoints", '["tcp/127.0.0.1:%s"]' % port)
conf.insert_json5("scouting/multicast/enabled", "false")
s = zenoh.open(conf)
pub = s.declare_publisher(key)
time.sleep(0.5)
att = struct.pack("<qqB", 41, time.time_ns(), 16) + bytes(range(16))
pub.put(b"\x01garbage", attachment=att)
pub.put(fix()[:40], attachment=att)
pub.put(fix(status=-1), attachment=att)
pub.put(fix(cov_type=0), attachment=att)
pub.put(fix(lat=float("nan")), attachment=att)
pub.put(fix(), attachment=att)
time.sleep(0.5)
s.close()
print("sent", file=sys.stderr)
"#;

#[test]
fn an_inbound_ros2_navsatfix_is_restamped_and_bad_ones_are_counted() {
    let test = "an_inbound_ros2_navsatfix_is_restamped_and_bad_ones_are_counted";
    if !python_zenoh_ready(test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let prefix = daemon_common::unique_prefix("bridge-ros2-in");
    let settings = IpcSettings::with_prefix(&prefix);
    let node = NavdNode::new(&settings, "test-navd").unwrap();
    let gnss = GnssSubscriber::new(&node).unwrap();
    let solutions = SolutionPublisher::new(&node).unwrap();
    let port = free_port();
    let mut bridge = start_bridge(
        dir.path(),
        "bridge",
        &bridge_config(
            &prefix,
            port,
            "[ros2]\ndomain_id = 3\n[gnss_in]\nenabled = true\nencoding = \"ros2\"\n\
             topic = \"/gnss/fix\"\nmax_offset_s = 120.0\n[bridge]\nlog_period_s = 1.0\n",
        ),
    );
    // navd's solution: GPS week 2300, 100.0 s, at 7 s in navd's IMU clock.
    let mut s = solution(10);
    s.gps_week = 2300;
    s.gps_tow_s = 100.0;
    s.t_imu_ns = 7_000_000_000;
    wait_for("the bridge's subscription", Duration::from_secs(10), || {
        solutions.subscriber_count() >= 1
    });
    solutions.publish(&s).unwrap();
    std::thread::sleep(Duration::from_millis(200));

    // The fix at GPS 2300 / 100.25 s, stamped in UTC (18 leap seconds).
    let t = utc_stamp_from_gps(2300, 100.25, 18).unwrap();
    let key = format!("3/gnss/fix/sensor_msgs::msg::dds_::NavSatFix_/{FIX_HASH}");
    let mut cmd = Command::new("python3");
    cmd.args([
        "-c",
        DRIVER,
        &port.to_string(),
        &key,
        &t.sec.to_string(),
        &t.nanosec.to_string(),
    ]);
    let mut driver = Proc::spawn(cmd, dir.path(), "driver");
    let code = driver.wait(Duration::from_secs(30));
    assert_eq!(code.map(|s| s.code()), Some(Some(0)), "{}", driver.stderr());

    let got = gnss
        .receive_blocking(Duration::from_secs(10))
        .unwrap()
        .unwrap_or_else(|| panic!("no fix forwarded:\n{}", bridge.stderr()));
    assert_eq!(got.t_meas_ns, 7_250_000_000);
    assert_eq!(got.seq, 41, "the attachment's sequence number");
    assert_eq!(got.gps_week, 2300);
    assert!((got.gps_tow_s - 100.25).abs() < 1e-9);
    assert!((got.lat_rad - 45f64.to_radians()).abs() < 1e-15);
    assert!((got.lon_rad - 0.1).abs() < 1e-15);
    assert_eq!(got.h_m, 300.0);
    // ENU variances E 0.36, N 0.25, U 1 -> sigmas N 0.5, E 0.6, D 1.
    for (a, b) in got.sigma_pos_n_m.iter().zip([0.5, 0.6, 1.0]) {
        assert!((a - b).abs() < 1e-12, "{:?}", got.sigma_pos_n_m);
    }
    assert_eq!((got.has_velocity, got.fix_quality), (0, 1));
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        gnss.try_receive().unwrap().is_none(),
        "a bad sample was forwarded"
    );

    bridge.wait_stderr("forwarded 1 rejected 5", Duration::from_secs(10));
    let log = bridge.stderr();
    for reason in [
        "not a sensor_msgs/msg/NavSatFix: not a CDR little-endian payload",
        "not a sensor_msgs/msg/NavSatFix: CDR",
        "NavSatFix status -1 (no fix)",
        "position_covariance_type UNKNOWN",
        "lat_rad NaN is not within",
    ] {
        assert!(log.contains(reason), "no `{reason}` in:\n{log}");
    }
    // The node and its subscription are in the ROS 2 graph.
    assert!(log.contains("announced by 2 liveliness token(s)"), "{log}");
}

#[test]
fn a_bad_ros2_key_is_an_error_naming_the_file_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let bad_s = bad.display().to_string();
    for (text, want) in [
        (
            "[ros2]\nenabled = true\n\n[ros2.odom]\nevry = 2\n",
            format!("{bad_s}:5: ros2.odom.evry: unknown field `evry`"),
        ),
        (
            "[ros2]\ndomain_id = 300\n",
            format!("{bad_s}:2: ros2.domain_id: 300 is not within 0..=232"),
        ),
    ] {
        std::fs::write(&bad, text).unwrap();
        for args in [vec!["--check-config", &bad_s], vec!["--config", &bad_s]] {
            let out = Command::new(env!("CARGO_BIN_EXE_navd-bridge"))
                .args(&args)
                .env_remove("NOTIFY_SOCKET")
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(1));
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(err.contains(&want), "{err}");
        }
    }
}

#[test]
fn the_real_navd_aligning_reaches_ros2_stamped_by_the_bridge() {
    let test = "the_real_navd_aligning_reaches_ros2_stamped_by_the_bridge";
    if !python_zenoh_ready(test) {
        return;
    }
    // navd with its simulator (200 Hz, at rest, levelling: a position, no heading, no GPS
    // time in the simulator's solutions).
    let dir = tempfile::tempdir().unwrap();
    let prefix = daemon_common::unique_prefix("bridge-ros2-navd");
    let mut navd = daemon_common::Navd::start(
        dir.path(),
        &format!("[ipc]\nprefix = \"{prefix}\"\n[daemon]\nimu_silence_periods = 20\n"),
        &[],
    );
    let port = free_port();
    let mut bridge = start_bridge(
        dir.path(),
        "bridge",
        &bridge_config(
            &prefix,
            port,
            &format!(
                "[solution]\nevery = 10\n[ros2]\nenabled = true\nanchor_file = \"{}\"\n\
                 [ros2.fix]\nevery = 10\n[ros2.imu]\nevery = 10\n[ros2.odom]\nevery = 10\n\
                 [bridge]\nlog_period_s = 0.0\n",
                dir.path().join("anchor.toml").display()
            ),
        ),
    );
    let t0 = navd::bridge::ros2_out::unix_now_ns();
    let mut cmd = Command::new("python3");
    cmd.arg(format!("{}/ros2_zenoh_echo.py", py_dir()))
        .args(["--connect", &format!("tcp/127.0.0.1:{port}")])
        .args(["--domain", "0", "--native", &prefix, "--duration", "3"]);
    let mut echo = Proc::spawn(cmd, dir.path(), "echo");
    let code = echo.wait(Duration::from_secs(30));
    assert_eq!(code.map(|s| s.code()), Some(Some(0)), "{}", echo.stderr());
    let t1 = navd::bridge::ros2_out::unix_now_ns();
    bridge.signal(libc::SIGTERM);
    let code = bridge.wait(Duration::from_secs(10));
    assert_eq!(code.map(|s| s.code()), Some(Some(0)), "{}", bridge.stderr());
    assert!(navd.wait(Duration::ZERO).is_none(), "navd stopped");
    let log = bridge.stderr();
    assert!(!log.contains("ERROR"), "{log}");

    let out = lines(&echo);
    let native: Vec<NavSolution> = out
        .iter()
        .filter(|l| l["kind"] == "native")
        .map(|l| {
            let h = l["hex"].as_str().unwrap();
            let b: Vec<u8> = (0..h.len() / 2)
                .map(|i| u8::from_str_radix(&h[2 * i..2 * i + 2], 16).unwrap())
                .collect();
            NavSolution::from_bytes(&b).unwrap()
        })
        .collect();
    assert!(native.len() >= 20, "{} native solutions", native.len());
    assert!(native.iter().all(|n| n.seq % 10 == 0 && n.gps_week < 0));
    let ros = |topic: &str| -> Vec<&Value> {
        out.iter()
            .filter(|l| l["kind"] == "ros2" && l["key"].as_str().unwrap().starts_with(topic))
            .map(|l| &l["msg"])
            .collect()
    };
    let in_run = |m: &Value| {
        let (sec, ns) = stamp_key(m);
        let t = sec * 1_000_000_000 + ns as i64;
        assert!(
            t >= t0 - 1_000_000_000 && t <= t1,
            "stamp {t} not within the run"
        );
    };
    // Each fix is one of the native solutions (the same decimation), degrees of its radians
    // (the first and the last may fall outside the native subscription's time).
    let fixes = ros("0/navd/fix/sensor_msgs::msg::dds_::NavSatFix_/");
    assert!(fixes.len() >= 20, "{} fixes", fixes.len());
    let mut matched = 0;
    let mut no_fix = 0;
    for m in &fixes {
        in_run(m);
        if m["status"]["status"] == -1 {
            // Before navd's first GNSS fix: no position (NaN, written null by the echo).
            assert!(m["latitude"].is_null());
            no_fix += 1;
            continue;
        }
        assert_eq!(m["status"]["status"], 0);
        matched += native.iter().any(|n| {
            close(f(&m["latitude"]), n.lat_rad.to_degrees())
                && close(f(&m["longitude"]), n.lon_rad.to_degrees())
                && close(f(&m["altitude"]), n.h_m)
        }) as usize;
    }
    assert!(
        matched + no_fix + 2 >= fixes.len() && matched >= 10,
        "{matched} of {} fixes ({no_fix} without a fix)",
        fixes.len()
    );
    // Imu: the FLU rates of a native solution; no orientation without a heading.
    let imus = ros("0/navd/imu/sensor_msgs::msg::dds_::Imu_/");
    assert!(imus.len() >= 20);
    let mut unknown = 0;
    let mut matched = 0;
    for m in &imus {
        in_run(m);
        assert_eq!(f(&m["orientation_covariance"][0]), -1.0);
        if f(&m["angular_velocity_covariance"][0]) == -1.0 {
            // navd had no rate for it (NaN): "no estimate".
            unknown += 1;
            continue;
        }
        let w = vec3(&m["angular_velocity"]);
        matched += native
            .iter()
            .any(|n| close3(&w, [n.w_ib_b_rps[0], -n.w_ib_b_rps[1], -n.w_ib_b_rps[2]]))
            as usize;
    }
    assert!(
        matched + unknown + 2 >= imus.len() && matched >= 10,
        "{matched} of {} imu ({unknown} without rates)",
        imus.len()
    );
    // No odometry before the heading (counted), no anchor yet; diagnostics say aligning.
    assert!(ros("0/navd/odom/").is_empty());
    assert!(!dir.path().join("anchor.toml").exists());
    // The counters at the stop: no odometry (not encoded), every fix stamped by the bridge.
    let counted = |topic: &str, what: &str| -> u64 {
        let line = log
            .lines()
            .find(|l| l.contains("navd-bridge stopping"))
            .unwrap();
        let at = line
            .find(&format!("ROS 2 {topic} "))
            .unwrap_or_else(|| panic!("no {topic} in {line}"));
        let part = line[at..].split(',').next().unwrap();
        let first = what.split(' ').next().unwrap();
        let words: Vec<&str> = part.split(' ').collect();
        let i = words.iter().position(|w| *w == first);
        i.map_or(0, |i| words[i - 1].parse().unwrap())
    };
    assert_eq!(counted("/navd/odom", "published"), 0);
    assert!(counted("/navd/odom", "not encoded") >= 20, "{log}");
    assert!(counted("/navd/fix", "published") >= 20, "{log}");
    assert_eq!(
        counted("/navd/fix", "stamped by the bridge"),
        counted("/navd/fix", "published"),
        "{log}"
    );
    let diags = ros("0/diagnostics/");
    assert!(!diags.is_empty());
    assert_eq!(diags[0]["status"][0]["level"], 1, "WARN while aligning");
    assert!(
        diags[0]["status"][0]["message"]
            .as_str()
            .unwrap()
            .contains("aligning")
    );
}
