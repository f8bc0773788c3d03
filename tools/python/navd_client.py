#!/usr/bin/env python3
"""A Python client of navd's iceoryx2 services: the navigation solution and the status.

Requires the official iceoryx2 Python bindings of the same version as the Rust crate navd is
built with (0.10): ``python3 -m pip install iceoryx2==0.10.0``.

Command line::

    navd_client.py [--prefix navd] [--ipc-config navd.toml] [--count N] [--timeout S]
                   [--csv] [--status]
    navd_client.py --layout        # sizes, alignments and field offsets as JSON

As a module::

    from navd_client import Settings, SolutionClient
    client = SolutionClient(Settings(prefix="navd"))
    s = client.receive(timeout_s=1.0)      # a NavSolution (ctypes copy) or None
    if s is not None:
        print(s.seq, math.degrees(s.lat_rad), s.h_m)

The ctypes structures below mirror ``src/ipc/abi.rs`` field by field (``#[repr(C)]``; layout
version 1 for the IMU and GNSS messages, 2 for the solution, 3 for the status). iceoryx2
matches a service on the payload's type name, size and alignment, so the type names are navd's
(``navd::NavSolution_v2``, ...). The service settings (buffer sizes,
history, port counts, overflow) are those of ``IpcSettings`` in ``src/ipc/settings.rs``: a
process that asks for other values cannot open a service navd created (or makes navd fail to
open one it created).
"""

import argparse
import ctypes
import json
import math
import os
import signal
import sys
import time

LAYOUT_VERSION = 1
# NavSolution has a version of its own (2: valid and the covariance blocks appended).
SOLUTION_LAYOUT_VERSION = 2
# NavStatus too (2: imu_lost_samples appended; 3: noise_scale, align_waiting_for, align_known).
STATUS_LAYOUT_VERSION = 3
DEFAULT_PREFIX = "navd"
# Borrowed samples per subscriber (Rust: SUBSCRIBER_MAX_BORROWED).
SUBSCRIBER_MAX_BORROWED = 2

u32 = ctypes.c_uint32
i32 = ctypes.c_int32
u64 = ctypes.c_uint64
i64 = ctypes.c_int64
f64 = ctypes.c_double


def f64x(n):
    """An array of n f64."""
    return f64 * n


class _Message(ctypes.Structure):
    """Common helpers of the payloads."""

    _type_name = ""

    @classmethod
    def type_name(cls):
        """The iceoryx2 type name (as ``#[type_name]`` in abi.rs)."""
        return cls._type_name


class ImuSampleMsg(_Message):
    """One IMU sample from a driver (``<prefix>/imu``)."""

    _type_name = "navd::ImuSample_v1"
    _fields_ = [
        ("layout_version", u32),
        ("kind", u32),
        ("seq", u64),
        ("t_meas_ns", i64),
        ("t_send_ns", i64),
        ("gps_week", i32),
        ("reserved0", u32),
        ("gps_tow_s", f64),
        ("gyro", f64x(3)),
        ("accel", f64x(3)),
    ]


class GnssFixMsg(_Message):
    """One GNSS fix from a driver (``<prefix>/gnss``)."""

    _type_name = "navd::GnssFix_v1"
    _fields_ = [
        ("layout_version", u32),
        ("has_velocity", u32),
        ("seq", u64),
        ("t_meas_ns", i64),
        ("t_send_ns", i64),
        ("gps_week", i32),
        ("fix_quality", u32),
        ("gps_tow_s", f64),
        ("lat_rad", f64),
        ("lon_rad", f64),
        ("h_m", f64),
        ("sigma_pos_n_m", f64x(3)),
        ("v_n_mps", f64x(3)),
        ("sigma_v_n_mps", f64x(3)),
        ("num_satellites", u32),
        ("reserved0", u32),
    ]


class NavSolution(_Message):
    """The navigation solution of one IMU epoch (``<prefix>/solution``)."""

    _type_name = "navd::NavSolution_v2"
    _fields_ = [
        ("layout_version", u32),
        ("flags", u32),
        ("seq", u64),
        ("t_imu_ns", i64),
        ("t_arrival_ns", i64),
        ("t_publish_ns", i64),
        ("t_imu_send_ns", i64),
        ("gps_week", i32),
        ("phase", u32),
        ("gps_tow_s", f64),
        ("lat_rad", f64),
        ("lon_rad", f64),
        ("h_m", f64),
        ("v_n_mps", f64x(3)),
        ("q_b_n", f64x(4)),
        ("euler_rad", f64x(3)),
        ("w_ib_b_rps", f64x(3)),
        ("f_b_mps2", f64x(3)),
        ("bias_acc_mps2", f64x(3)),
        ("bias_gyro_rps", f64x(3)),
        ("sigma_pos_n_m", f64x(3)),
        ("sigma_vel_n_mps", f64x(3)),
        ("sigma_att_n_rad", f64x(3)),
        ("coasting_s", f64),
        ("rejected_measurements", u64),
        ("rejected_imu_samples", u64),
        # SOLUTION_VALID bits: which groups hold real values (NaN where not).
        ("valid", u32),
        ("reserved0", u32),
        # Covariance upper triangles NN, NE, ND, EE, ED, DD (NED; NaN unknown).
        ("cov_pos_n_m2", f64x(6)),
        ("cov_vel_n_m2ps2", f64x(6)),
        ("cov_att_n_rad2", f64x(6)),
    ]


class LatencyPercentiles(_Message):
    """Latency percentiles over the last status period (ns)."""

    _type_name = "navd::LatencyPercentiles_v1"
    _fields_ = [
        ("count", u64),
        ("p50_ns", u64),
        ("p90_ns", u64),
        ("p99_ns", u64),
        ("p999_ns", u64),
        ("max_ns", u64),
    ]


class NavStatus(_Message):
    """Daemon health, once per second (``<prefix>/status``)."""

    _type_name = "navd::NavStatus_v3"
    _fields_ = [
        ("layout_version", u32),
        ("health", u32),
        ("seq", u64),
        ("t_status_ns", i64),
        ("uptime_s", f64),
        ("imu_rate_hz", f64),
        ("gnss_rate_hz", f64),
        ("solution_rate_hz", f64),
        ("phase", u32),
        ("states", u32),
        ("imu_received", u64),
        ("imu_rejected", u64 * 4),
        ("imu_queue_full", u64),
        ("imu_queue_high_water", u64),
        ("imu_queue_capacity", u64),
        ("record_queue_full", u64),
        ("record_queue_high_water", u64),
        ("corrections_applied", u64),
        ("corrections_late", u64),
        ("solutions_published", u64),
        ("solutions_failed", u64),
        ("gnss_received", u64),
        ("gnss_invalid", u64),
        ("updates_accepted", u64 * 7),
        ("updates_rejected", u64 * 7),
        ("measurements_too_old", u64),
        ("reacquisitions", u64),
        ("gnss_pos_mean_nis", f64),
        ("gnss_vel_mean_nis", f64),
        ("observability", f64x(21)),
        ("mech_latency", LatencyPercentiles),
        ("arrival_to_publish", LatencyPercentiles),
        ("imu_silence_s", f64),
        ("imu_lost_samples", u64),
        # Noise in use / configured: gyro, accel, GNSS position, GNSS velocity.
        ("noise_scale", f64x(4)),
        # ALIGN_WAIT bits (0: aligned) and SOLUTION_VALID bits.
        ("align_waiting_for", u32),
        ("align_known", u32),
    ]


MESSAGES = [ImuSampleMsg, GnssFixMsg, NavSolution, LatencyPercentiles, NavStatus]

# Bits of NavSolution.flags and NavStatus.health, in bit order.
SOLUTION_FLAGS = ["aligning", "aligned", "gnss_aided", "coasting", "stationary", "imu_lost",
                  "invalid"]
HEALTH_FLAGS = ["imu_ok", "gnss_ok", "aligned", "imu_lost", "degraded"]
PHASES = ["levelling", "awaiting_heading", "resetting", "running"]
# Bits of NavSolution.valid and NavStatus.align_known.
SOLUTION_VALID = ["position", "velocity", "attitude", "heading"]
# Bits of NavStatus.align_waiting_for (Rust: filter::status::align_wait).
ALIGN_WAIT = ["gnss_fix", "rest_or_motion", "level_time", "course_speed", "heading",
              "reset_applied"]

# The solution CSV of navd (src/formats/solution.rs, SOLUTION_COLUMNS): every field but
# layout_version and the padding, arrays flattened.
SOLUTION_COLUMNS = [
    "seq", "flags", "phase", "t_imu_ns", "t_arrival_ns", "t_publish_ns", "t_imu_send_ns",
    "gps_week", "gps_tow_s", "lat_rad", "lon_rad", "h_m", "vn_mps", "ve_mps", "vd_mps",
    "qw", "qx", "qy", "qz", "roll_rad", "pitch_rad", "yaw_rad", "w_x_rps", "w_y_rps",
    "w_z_rps", "f_x_mps2", "f_y_mps2", "f_z_mps2", "bias_acc_x_mps2", "bias_acc_y_mps2",
    "bias_acc_z_mps2", "bias_gyro_x_rps", "bias_gyro_y_rps", "bias_gyro_z_rps",
    "sigma_pn_m", "sigma_pe_m", "sigma_pd_m", "sigma_vn_mps", "sigma_ve_mps",
    "sigma_vd_mps", "sigma_att_n_rad", "sigma_att_e_rad", "sigma_att_d_rad", "coasting_s",
    "rejected_measurements", "rejected_imu_samples", "valid",
    "cov_pos_nn_m2", "cov_pos_ne_m2", "cov_pos_nd_m2", "cov_pos_ee_m2", "cov_pos_ed_m2",
    "cov_pos_dd_m2", "cov_vel_nn_m2ps2", "cov_vel_ne_m2ps2", "cov_vel_nd_m2ps2",
    "cov_vel_ee_m2ps2", "cov_vel_ed_m2ps2", "cov_vel_dd_m2ps2", "cov_att_nn_rad2",
    "cov_att_ne_rad2", "cov_att_nd_rad2", "cov_att_ee_rad2", "cov_att_ed_rad2",
    "cov_att_dd_rad2",
]

# The NavSolution fields in CSV order (arrays expand to their elements).
_CSV_FIELDS = [
    "seq", "flags", "phase", "t_imu_ns", "t_arrival_ns", "t_publish_ns", "t_imu_send_ns",
    "gps_week", "gps_tow_s", "lat_rad", "lon_rad", "h_m", "v_n_mps", "q_b_n", "euler_rad",
    "w_ib_b_rps", "f_b_mps2", "bias_acc_mps2", "bias_gyro_rps", "sigma_pos_n_m",
    "sigma_vel_n_mps", "sigma_att_n_rad", "coasting_s", "rejected_measurements",
    "rejected_imu_samples", "valid", "cov_pos_n_m2", "cov_vel_n_m2ps2", "cov_att_n_rad2",
]


def _number(x):
    """A number as the solution CSV writes it: integers in decimal, floats as the shortest
    decimal that reads back to the same double (Python's repr), NaN, inf, -inf."""
    if isinstance(x, int):
        return str(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


def solution_row(s):
    """The CSV row of a NavSolution (without newline)."""
    out = []
    for name in _CSV_FIELDS:
        v = getattr(s, name)
        if isinstance(v, (int, float)):
            out.append(_number(v))
        else:
            out.extend(_number(x) for x in v)
    return ",".join(out)


def flag_words(bits, names):
    """The names of the set bits, separated by '|' ('-' when none), unknown bits in hex."""
    words = [n for i, n in enumerate(names) if bits & (1 << i)]
    rest = bits & ~((1 << len(names)) - 1)
    if rest:
        words.append(hex(rest))
    return "|".join(words) if words else "-"


def phase_name(p):
    """The filter phase in words."""
    return PHASES[p] if p < len(PHASES) else "phase%d" % p


def layout():
    """Size, alignment, type name and (name, offset, size) of every field of every message."""
    out = {}
    for t in MESSAGES:
        fields = [[n, getattr(t, n).offset, getattr(t, n).size] for n, _ in t._fields_]
        out[t.__name__] = {
            "type_name": t.type_name(),
            "size": ctypes.sizeof(t),
            "align": ctypes.alignment(t),
            "fields": fields,
        }
    return out


class ServiceSettings:
    """Properties of one publish-subscribe service (Rust: PubSubSettings)."""

    def __init__(self, subscriber_buffer, history, max_publishers, max_subscribers, max_nodes,
                 overflow="discard_oldest"):
        self.subscriber_buffer = subscriber_buffer
        self.history = history
        self.max_publishers = max_publishers
        self.max_subscribers = max_subscribers
        self.max_nodes = max_nodes
        if overflow not in ("discard_oldest", "discard_newest"):
            raise ValueError("overflow must be discard_oldest or discard_newest: %r" % overflow)
        self.overflow = overflow


def _defaults():
    return {
        "imu": ServiceSettings(256, 0, 2, 8, 20),
        "gnss": ServiceSettings(16, 0, 2, 8, 20),
        "solution": ServiceSettings(64, 1, 2, 16, 20),
        "status": ServiceSettings(4, 1, 2, 16, 20),
    }


class Settings:
    """navd's service settings (Rust: IpcSettings); the defaults unless read from the [ipc]
    table of a TOML file (the one navd is given)."""

    def __init__(self, prefix=DEFAULT_PREFIX, iceoryx2_config=None, cleanup_dead_nodes=True,
                 topics=None):
        self.prefix = prefix
        self.iceoryx2_config = iceoryx2_config
        self.cleanup_dead_nodes = cleanup_dead_nodes
        self.topics = topics or _defaults()

    @classmethod
    def from_toml_file(cls, path):
        """The [ipc] table of a TOML file (Python 3.11+: tomllib)."""
        import tomllib

        with open(path, "rb") as f:
            ipc = tomllib.load(f).get("ipc", {})
        topics = _defaults()
        known = {"prefix", "iceoryx2_config", "cleanup_dead_nodes", *topics}
        unknown = set(ipc) - known
        if unknown:
            raise ValueError("%s: unknown keys in [ipc]: %s" % (path, ", ".join(sorted(unknown))))
        for t in topics:
            if t in ipc:
                topics[t] = ServiceSettings(**ipc[t])
        return cls(ipc.get("prefix", DEFAULT_PREFIX), ipc.get("iceoryx2_config"),
                   ipc.get("cleanup_dead_nodes", True), topics)


class Client:
    """A subscriber of one navd topic, with the listener of its event service."""

    def __init__(self, payload, topic, settings, node_name="navd-py-client"):
        import iceoryx2 as iox2

        self._iox2 = iox2
        self.payload = payload
        if settings.iceoryx2_config:
            config = iox2.config.from_file(iox2.FilePath.new(settings.iceoryx2_config))
        else:
            # iceoryx2's built-in defaults, as navd (never a file found by iceoryx2 itself).
            config = iox2.config.default()
        self.node = (
            iox2.NodeBuilder.new()
            .name(iox2.NodeName.new(node_name))
            .config(config)
            .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
            .create(iox2.ServiceType.Ipc)
        )
        if settings.cleanup_dead_nodes:
            self.node.try_cleanup_dead_nodes()
        s = settings.topics[topic]
        self.service = "%s/%s" % (settings.prefix, topic)
        name = iox2.ServiceName.new(self.service)
        self.pubsub = (
            self.node.service_builder(name)
            .publish_subscribe(payload)
            .subscriber_max_buffer_size(s.subscriber_buffer)
            .history_size(s.history)
            .max_publishers(s.max_publishers)
            .max_subscribers(s.max_subscribers)
            .max_nodes(s.max_nodes)
            .subscriber_max_borrowed_samples(SUBSCRIBER_MAX_BORROWED)
            .enable_safe_overflow(s.overflow == "discard_oldest")
            .open_or_create()
        )
        self.event = (
            self.node.service_builder(name)
            .event()
            .max_notifiers(s.max_publishers)
            .max_listeners(s.max_subscribers)
            .max_nodes(s.max_nodes)
            .open_or_create()
        )
        self.subscriber = self.pubsub.subscriber_builder().buffer_size(s.subscriber_buffer).create()
        self.listener = self.event.listener_builder().create()

    def try_receive(self):
        """The oldest message in the buffer as a ctypes copy, or None; never waits."""
        sample = self.subscriber.receive()
        if sample is None:
            return None
        msg = self.payload.from_buffer_copy(
            ctypes.string_at(sample.payload_ptr, ctypes.sizeof(self.payload)))
        sample.delete()
        return msg

    def receive(self, timeout_s):
        """The next message, sleeping on the event listener at most timeout_s; None if none
        came, or when a signal interrupted the wait (so that the caller can look at its stop
        flag). Waits in slices of at most 0.1 s so that Python's signal handlers run."""
        deadline = time.monotonic() + timeout_s
        while True:
            msg = self.try_receive()
            if msg is not None:
                return msg
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            try:
                self.listener.timed_wait(self._iox2.Duration.from_secs_f64(min(left, 0.1)))
            except self._iox2.ListenerWaitError:
                # InterruptSignal: a signal arrived during the wait.
                return self.try_receive()


class SolutionClient(Client):
    """Receives navd's solutions (``<prefix>/solution``)."""

    def __init__(self, settings, node_name="navd-py-client"):
        super().__init__(NavSolution, "solution", settings, node_name)


class StatusClient(Client):
    """Receives navd's status messages (``<prefix>/status``)."""

    def __init__(self, settings, node_name="navd-py-client"):
        super().__init__(NavStatus, "status", settings, node_name)


def solution_line(s):
    """A compact human-readable line."""
    d = math.degrees
    return ("#%d t %.6f s lat %.8f lon %.8f deg h %.3f m v_n %.3f %.3f %.3f m/s "
            "rpy %.3f %.3f %.3f deg sigma pos %.2f %.2f %.2f m %s %s valid %s" % (
                s.seq, s.t_imu_ns * 1e-9, d(s.lat_rad), d(s.lon_rad), s.h_m, *s.v_n_mps,
                *(d(x) for x in s.euler_rad), *s.sigma_pos_n_m,
                flag_words(s.flags, SOLUTION_FLAGS), phase_name(s.phase),
                flag_words(s.valid, SOLUTION_VALID)))


def status_line(s):
    """A compact human-readable status line."""
    return ("status #%d up %.1f s health %s %s rates imu %.1f gnss %.2f solution %.1f Hz "
            "queue full %d lost %d solutions %d failed %d arrival->publish p99 %.1f us "
            "waiting for %s known %s noise %.2f %.2f %.2f %.2f" % (
                s.seq, s.uptime_s, flag_words(s.health, HEALTH_FLAGS), phase_name(s.phase),
                s.imu_rate_hz, s.gnss_rate_hz, s.solution_rate_hz, s.imu_queue_full,
                s.imu_lost_samples,
                s.solutions_published, s.solutions_failed, s.arrival_to_publish.p99_ns * 1e-3,
                flag_words(s.align_waiting_for, ALIGN_WAIT),
                flag_words(s.align_known, SOLUTION_VALID), *s.noise_scale))


def main(argv=None):
    p = argparse.ArgumentParser(description="Print navd's solutions (and status) from iceoryx2")
    p.add_argument("--prefix", help="service-name prefix (default navd or the file's)")
    p.add_argument("--ipc-config", help="TOML file whose [ipc] table holds the settings")
    p.add_argument("--count", type=int, help="exit after this many solutions")
    p.add_argument("--timeout", type=float, default=None,
                   help="exit with status 1 when nothing arrives for this long (s)")
    p.add_argument("--csv", action="store_true",
                   help="print every solution as a row of navd's solution CSV")
    p.add_argument("--status", action="store_true", help="also print the status messages")
    p.add_argument("--layout", action="store_true",
                   help="print the message layouts as JSON and exit")
    args = p.parse_args(argv)

    if args.layout:
        json.dump(layout(), sys.stdout, indent=1)
        print()
        return 0
    settings = Settings.from_toml_file(args.ipc_config) if args.ipc_config else Settings()
    if args.prefix:
        settings.prefix = args.prefix
    # SIGINT and SIGTERM set a flag that the loop looks at between two waits.
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))

    solutions = SolutionClient(settings)
    status = StatusClient(settings) if args.status else None
    if args.csv:
        print(",".join(SOLUTION_COLUMNS))
    n = 0
    last = time.monotonic()
    code = 0

    def emit(s):
        """Prints one solution; False when stdout is closed (`| head`: a normal end)."""
        try:
            print(solution_row(s) if args.csv else solution_line(s))
            return True
        except BrokenPipeError:
            # Point stdout at /dev/null so that Python's final flush does not fail again.
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return False

    def more():
        return args.count is None or n < args.count

    try:
        while more() and not stop:
            got = False
            while status is not None:
                st = status.try_receive()
                if st is None:
                    break
                got = True
                print(status_line(st), file=sys.stderr if args.csv else sys.stdout)
            s = solutions.receive(0.1)
            if s is not None:
                got = True
                n += 1
                if not emit(s):
                    break
            now = time.monotonic()
            if got:
                last = now
            elif args.timeout is not None and now - last >= args.timeout:
                print("navd_client.py: nothing arrived for %g s on %s" % (
                    args.timeout, solutions.service), file=sys.stderr)
                code = 1
                break
        # Stopped by a signal: what is already in the buffer arrived before it.
        while stop and more():
            s = solutions.try_receive()
            if s is None:
                break
            n += 1
            if not emit(s):
                break
    except KeyboardInterrupt:
        pass
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        pass
    print("navd_client.py: %d solutions from %s" % (n, solutions.service), file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
