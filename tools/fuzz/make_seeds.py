#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets to tools/fuzz/corpus/<target>/seed-*.

Seeds are a few rows of real files: the output of `navd-sim --scenario config/sim/drive15.toml`
(pass its output directory) and of `navd-replay` on its first 200 s (`filtered.csv` with
`config/replay_aided.toml`, `nav_kfgins.txt` with `--out-format kfgins`, written into the same
directory), the example configurations under config/, RTKLIB / NMEA text built here from the
simulated fixes (with correct NMEA checksums) and IPC messages packed as the `#[repr(C)]`
layouts of src/ipc/abi.rs. Every seed is small; the whole seed set stays under 50 KB.

Usage: tools/fuzz/make_seeds.py SIM_OUT_DIR   (run from the repository root)
"""
import math
import struct
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORPUS = ROOT / "tools" / "fuzz" / "corpus"


def head(path, n):
    with open(path, "rb") as f:
        return b"".join(f.readline() for _ in range(n))


def put(target, name, data):
    d = CORPUS / target
    d.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    (d / f"seed-{name}").write_bytes(data)


def toml_seed(path):
    """A configuration without its full-line comments (the keys and trailing comments stay)."""
    keep = [l for l in path.read_text().splitlines() if not l.lstrip().startswith("#")]
    return "\n".join(l for l in keep if l.strip()) + "\n"


def nmea(body):
    c = 0
    for b in body.encode():
        c ^= b
    return f"${body}*{c:02X}\r\n"


def ddmm(x, pos, neg):
    h = pos if x >= 0 else neg
    x = abs(x)
    d = int(x)
    return f"{d * 100 + (x - d) * 60:.5f}", h


def fixes(sim):
    rows = head(sim / "gnss.csv", 6).decode().splitlines()[1:]
    return [[float(v) for v in r.split(",")] for r in rows]


def main():
    sim = pathlib.Path(sys.argv[1])
    put("imu_csv", "rates", head(sim / "imu.csv", 6))
    put("imu_csv", "increments", head(sim / "imu_increments.csv", 6))
    put("imu_csv", "comment-crlf", b"# c\r\n" + head(sim / "imu.csv", 3).replace(b"\n", b"\r\n"))
    put("imu_kfgins", "increments", head(sim / "imu_increments.txt", 5))
    put("imu_kfgins", "extra-columns", b"".join(
        l.rstrip(b"\n") + b" 1 2\n" for l in head(sim / "imu_increments.txt", 3).splitlines(True)))
    put("gnss_csv", "fixes", head(sim / "gnss.csv", 5))
    put("gnss_csv", "no-velocity", head(sim / "gnss.csv", 1) + b"2.0,2.05,30.5,114.3,25.0,1.5,1.5,2.0,NaN,NaN,NaN,NaN,NaN,NaN\n")
    put("gnss_kfgins", "13-columns", head(sim / "gnss_kfgins.txt", 4))
    put("gnss_kfgins", "7-columns", b"".join(
        b" ".join(l.split()[:7]) + b"\n" for l in head(sim / "gnss_kfgins.txt", 3).splitlines()))

    fx = fixes(sim)
    # RTKLIB: geodetic with velocities (GPS week + tow), calendar UTC, ECEF.
    llh = ["% program   : navd fuzz seed", "% (lat/lon/height=WGS84/ellipsoidal,Q=1:fix,2:float,3:sbas,4:dgps,5:single,6:ppp,ns=# of satellites)",
           "%  GPST          latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  sdne(m)  sdeu(m)  sdun(m) age(s)  ratio    vn(m/s)    ve(m/s)    vu(m/s)      sdvn     sdve     sdvu    sdvne    sdveu    sdvun"]
    for i, f in enumerate(fx):
        llh.append(f"2300 {345600 + f[0]:11.3f} {f[2]:14.9f} {f[3]:14.9f} {f[4]:10.4f} {1 + i % 5:3d} {10:3d} "
                   f"{f[5]:8.4f} {f[6]:8.4f} {f[7]:8.4f} 0.0 0.0 0.0 0.00 0.0 {f[8]:10.5f} {f[9]:10.5f} {-f[10]:10.5f} "
                   f"{f[11]:8.5f} {f[12]:8.5f} {f[13]:8.5f} 0 0 0")
    put("gnss_rtklib", "llh-week-vel", "\n".join(llh) + "\n")
    utc = ["% (lat/lon/height=WGS84/ellipsoidal,Q=1:fix,2:float,3:sbas,4:dgps,5:single,6:ppp,ns=# of satellites)",
           "%  UTC                   latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   sdu(m)  sdne(m)  sdeu(m)  sdun(m) age(s)  ratio"]
    for i, f in enumerate(fx[:3]):
        utc.append(f"2024/02/29 23:59:{58 + i:06.3f} {f[2]:14.9f} {f[3]:14.9f} {f[4]:10.4f} {[1, 0, 7][i]:3d} 9 "
                   f"{f[5]:.4f} 0.0000 {f[7]:.4f} 0 0 0 0.0 0.0")
    put("gnss_rtklib", "utc-calendar", "\n".join(utc) + "\n")
    a, e2 = 6378137.0, 6.69437999014e-3
    ecef = ["% (x/y/z-ecef=WGS84,Q=1:fix,2:float,3:sbas,4:dgps,5:single,6:ppp,ns=# of satellites)",
            "%  GPST                  x-ecef(m)      y-ecef(m)      z-ecef(m)   Q  ns   sdx(m)   sdy(m)   sdz(m)  sdxy(m)  sdyz(m)  sdzx(m) age(s)  ratio"]
    for f in fx[:3]:
        la, lo = math.radians(f[2]), math.radians(f[3])
        n = a / math.sqrt(1 - e2 * math.sin(la) ** 2)
        x = (n + f[4]) * math.cos(la) * math.cos(lo)
        y = (n + f[4]) * math.cos(la) * math.sin(lo)
        z = (n * (1 - e2) + f[4]) * math.sin(la)
        ecef.append(f"2024/03/01 00:00:{f[0]:06.3f} {x:14.4f} {y:14.4f} {z:14.4f} 1 8 1.2 1.3 2.1 0.3 -0.2 0.1 0.0 0.0")
    put("gnss_rtklib", "ecef", "\n".join(ecef) + "\n")

    # NMEA: GGA + RMC + GST + VTG epochs around midnight UTC.
    lines = []
    for i, f in enumerate(fx[:4]):
        s = 86398 + i
        s %= 86400
        hh, mm, ss = s // 3600, s % 3600 // 60, s % 60
        t = f"{hh:02d}{mm:02d}{ss:05.2f}"
        date = "290224" if s > 3600 else "010324"
        la, ns = ddmm(f[2], "N", "S")
        lo, ew = ddmm(f[3], "E", "W")
        spd = math.hypot(f[8], f[9]) / 0.514444
        crs = math.degrees(math.atan2(f[9], f[8])) % 360
        lines.append(nmea(f"GNGGA,{t},{la},{ns},{lo},{ew},{[1, 2, 4, 5][i]},12,0.8,{f[4] - 10:.3f},M,10.0,M,,"))
        lines.append(nmea(f"GNRMC,{t},A,{la},{ns},{lo},{ew},{spd:.3f},{crs:.2f},{date},,,A"))
        if i % 2 == 0:
            lines.append(nmea(f"GNGST,{t},1.2,{f[5]:.2f},{f[6]:.2f},0.0,{f[5]:.3f},{f[6]:.3f},{f[7]:.3f}"))
        else:
            lines.append(nmea(f"GNVTG,{crs:.2f},T,,M,{spd:.3f},N,{spd * 1.852:.3f},K,A"))
    nm = "".join(lines)
    put("gnss_nmea", "gga-rmc-gst-vtg", nm)
    put("gnss_nmea", "no-rmc", "".join(l for l in lines if "RMC" not in l))
    put("gnss_nmea", "invalid", nmea("GPGGA,083446.00,,,,,0,00,99.99,,,,,,") + nmea("GPRMC,083446.00,V,,,,,,,290224,,,N") + "$GPGGA,bad*00\r\n")
    gap = "\x1d\n"
    put("nmea_stream", "epochs", nm)
    put("nmea_stream", "epochs-gaps", "".join(l + (gap if k % 3 == 2 else "") for k, l in enumerate(lines)))
    put("nmea_stream", "garbage", b"$GPGGA\xff\xfe,1*00\n\x1d\n" + lines[0].encode())

    put("aiding_csv", "altitude", "t_s,h_m,sigma_m\n# baro\n0.5,25.1,0.5\n1.5,25.3,0.5\n")
    put("aiding_csv", "heading", "t_s,yaw_deg,sigma_deg\n1.0,60.0,0.5\n2.0,-120.5,1.0\n")

    cols = ["seq", "flags", "phase", "t_imu_ns", "t_arrival_ns", "t_publish_ns", "t_imu_send_ns", "gps_week", "gps_tow_s",
            "lat_rad", "lon_rad", "h_m", "vn_mps", "ve_mps", "vd_mps", "qw", "qx", "qy", "qz", "roll_rad", "pitch_rad",
            "yaw_rad", "w_x_rps", "w_y_rps", "w_z_rps", "f_x_mps2", "f_y_mps2", "f_z_mps2", "bias_acc_x_mps2",
            "bias_acc_y_mps2", "bias_acc_z_mps2", "bias_gyro_x_rps", "bias_gyro_y_rps", "bias_gyro_z_rps", "sigma_pn_m",
            "sigma_pe_m", "sigma_pd_m", "sigma_vn_mps", "sigma_ve_mps", "sigma_vd_mps", "sigma_att_n_rad",
            "sigma_att_e_rad", "sigma_att_d_rad", "coasting_s", "rejected_measurements", "rejected_imu_samples"]
    row1 = ["1", "5", "3", "5000000", "5000100", "5000900", "0", "2300", "345600.005", "0.5323254218582705",
            "1.9949113350295186", "25.0", "0.01", "-0.02", "0.0", "0.8660254037844387", "0.0", "0.0", "0.5", "0.0", "0.0",
            "1.0471975511965976", "7.29e-5", "0", "-1e-6", "0.0", "0.0", "-9.79", "1e-3", "-2e-3", "0", "1e-7", "0", "0",
            "1.5", "1.5", "2.0", "0.05", "0.05", "0.1", "1e-3", "1e-3", "5e-3", "0.0", "0", "0"]
    row2 = list(row1)
    row2[0], row2[8], row2[43] = "2", "NaN", "inf"
    # Version 1 of the file (46 columns), still read.
    put("solution_csv", "rows-v1", ",".join(cols) + "\n" + ",".join(row1) + "\n" + ",".join(row2) + "\n")
    # Version 2: the validity word and the covariance upper triangles (nn, ne, nd, ee, ed, dd).
    cols2 = cols + ["valid"] + [f"cov_{b}_{ij}_{u}" for b, u in (("pos", "m2"), ("vel", "m2ps2"), ("att", "rad2"))
                                for ij in ("nn", "ne", "nd", "ee", "ed", "dd")]
    cov = ["2.25", "0.01", "0", "2.25", "0", "4", "0.0025", "0", "0", "0.0025", "0", "0.01",
           "1e-6", "0", "0", "1e-6", "0", "2.5e-5"]
    row1 = row1 + ["15"] + cov
    # Aligning: the fix's position, roll and pitch; no heading (NaN), covariances diagonal.
    row2 = list(row1)
    row2[0], row2[1], row2[2], row2[8], row2[43] = "2", "65", "0", "NaN", "inf"
    for k in (15, 16, 17, 18, 21, 42):
        row2[k] = "NaN"
    row2[46] = "5"
    row2[47 + 12:] = ["1e-6", "0", "NaN", "1e-6", "NaN", "NaN"]
    put("solution_csv", "rows", ",".join(cols2) + "\n" + ",".join(row1) + "\n" + ",".join(row2) + "\n")
    ipc = ["1", "5", "1", "5000000", "5000100", "5000900", "0", "2300", "3"] + row1[8:]
    put("solution_csv", "ipc-row", ",".join(ipc) + "\n")

    put("nav_reader", "truth-csv", head(sim / "truth.csv", 4))
    put("nav_reader", "kfgins-nav", head(sim / "nav_kfgins.txt", 3))
    filt = head(sim / "filtered.csv", 1) + b"".join(open(sim / "filtered.csv", "rb").readlines()[2000:2003])
    put("filtered_reader", "rows", filt)
    imu_msg = bytearray()
    imu_msg += struct.pack("<d", 0.002)
    for k in range(3):
        imu_msg += struct.pack("<IIQqqiId3d3d", 1, k % 2, 7 + k, 10_000_000 * (k + 1), 0, 2300, 0, 345600.0 + 0.01 * k,
                               1e-4, -2e-4, 7e-5, 0.01, -0.02, -0.098)
    gnss_msg = struct.pack("<IIQqqiId3d3d3d3dII", 1, 1, 3, 1_000_000_000, 0, 2300, 1, 345601.0, 0.5323, 1.99491, 25.0,
                           1.5, 1.5, 3.0, 0.1, -0.2, 0.0, 0.05, 0.05, 0.1, 12, 0) + struct.pack("<d", 1.05)
    put("ipc_messages", "imu-gnss", bytes(imu_msg) + gnss_msg)
    for f in ["replay.toml", "replay_aided.toml", "replay_comma2k19.toml"]:
        put("replay_config", f, toml_seed(ROOT / "config" / f))
    put("replay_config", "sim-replay.toml", (sim / "replay.toml").read_bytes())
    for f in ["drive15.toml", "drive15_outage.toml", "static.toml", "drive15_vibration.toml",
              "drive15_vibration_outage.toml"]:
        put("sim_scenario", f, toml_seed(ROOT / "config" / "sim" / f))
    put("ipc_settings", "ipc.toml", "[ipc]\nprefix = \"navd/test\"\ncleanup_dead_nodes = false\n"
        "[ipc.imu]\nsubscriber_buffer = 512\nhistory = 0\nmax_publishers = 1\nmax_subscribers = 4\nmax_nodes = 8\n"
        "overflow = \"discard_oldest\"\n[ipc.solution]\nhistory = 2\n[init]\nt_s = 0\n")
    put("source_configs", "nmea.toml", "device = \"/dev/ttyUSB0\"\nbaud = 115200\nlatency_s = 0.05\nepoch_gap_ms = 100\n"
        "queue_capacity = 8\nleap_seconds = 18\n[nmea]\nuere_m = 2.5\ndate = \"2024-02-29\"\n")
    put("source_configs", "replay-aid.toml", "file = \"gnss.pos\"\nformat = \"rtklib\"\nlatency_s = 0.1\ntime_offset_s = -345600.0\n"
        "leap_seconds = 18\nreference_week = 2300\ndefault_sigma_pos_n_m = [2.0, 2.0, 4.0]\naid_files = [\"baro.csv\"]\n")
    put("source_configs", "replay-imu.toml", "file = \"imu.txt\"\nformat = \"kfgins\"\nspeed = 0\nrate_hz = 200.0\n")
    put("source_configs", "sim-gnss.toml", "queue_capacity = 64\n")
    put("source_configs", "sim.toml", "speed = 2\noutput = \"rates\"\nat_end = \"rest\"\nrest_duration_s = 60\nqueue_capacity = 64\n")


main()
