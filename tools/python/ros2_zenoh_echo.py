#!/usr/bin/env python3
"""Print the ROS 2 topics of navd-bridge without a ROS 2 installation: a Zenoh client that
reads rmw_zenoh's key expressions and liveliness tokens and decodes the CDR payloads with
rosbags' ROS 2 Jazzy typestore (an implementation independent of navd's).

Requires ``eclipse-zenoh==1.10.2`` and ``rosbags`` (``python3 -m pip install eclipse-zenoh==1.10.2
rosbags==0.11.9``).

Command line::

    ros2_zenoh_echo.py [--connect tcp/127.0.0.1:7447] [--domain 0] [--native navd]
                       [--duration S] [--count N]

Every line on stdout is one JSON object:

- ``{"kind": "token", "key": ..., "alive": true|false}``: a liveliness token under
  ``@ros2_lv/<domain>/`` appeared (or went);
- ``{"kind": "ros2", "key": ..., "type": "sensor_msgs/msg/NavSatFix", "attachment": <hex>,
  "msg": {...}}``: a sample on ``<domain>/**``, decoded (fields by name; NaN as null);
- ``{"kind": "native", "hex": ...}`` (with ``--native PREFIX``): the bytes of a native
  ``NavSolution_v2`` on ``<PREFIX>/solution``, to compare in the same run.

A sample that does not decode is ``{"kind": "error", "key": ..., "error": ...}``. It stops after
``--duration`` seconds, ``--count`` ROS 2 samples, or SIGINT/SIGTERM.
"""

import argparse
import dataclasses
import json
import math
import signal
import sys
import threading
import time

from rosbags.typesys import Stores, get_typestore


def ros_type_of_key(key):
    """``sensor_msgs/msg/NavSatFix`` of ``<domain>/<topic>/sensor_msgs::msg::dds_::NavSatFix_/<hash>``."""
    dds = key.split("/")[-2]
    parts = dds.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_"):
        raise ValueError("no rmw_zenoh type name in %r" % key)
    return "%s/%s/%s" % (parts[0], parts[1], parts[3][:-1])


def plain(value, store):
    """The message as JSON-able values, NaN as None."""
    if dataclasses.is_dataclass(value):
        return {
            name: plain(getattr(value, name), store)
            for name, _ in store.get_msgdef(value.__msgtype__).fields
        }
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v, store) for v in value]
    if isinstance(value, float):
        return None if math.isnan(value) else value
    return value


def main(argv=None):
    import zenoh

    p = argparse.ArgumentParser(description="navd-bridge's ROS 2 topics, decoded with rosbags")
    p.add_argument("--connect", action="append", help="endpoint (default tcp/127.0.0.1:7447)")
    p.add_argument("--domain", type=int, default=0, help="ROS domain id")
    p.add_argument("--native", help="also print the native solutions of this key prefix")
    p.add_argument("--duration", type=float, help="stop after this many seconds")
    p.add_argument("--count", type=int, help="stop after this many ROS 2 samples")
    args = p.parse_args(argv)

    store = get_typestore(Stores.ROS2_JAZZY)
    lock = threading.Lock()
    stop = threading.Event()
    n = [0]

    def emit(obj):
        with lock:
            print(json.dumps(obj), flush=True)

    def on_token(sample):
        emit({"kind": "token", "key": str(sample.key_expr),
              "alive": sample.kind == zenoh.SampleKind.PUT})

    def on_ros2(sample):
        key = str(sample.key_expr)
        try:
            ty = ros_type_of_key(key)
            raw = sample.payload.to_bytes()
            msg = store.deserialize_cdr(raw, ty)
            att = sample.attachment.to_bytes().hex() if sample.attachment is not None else None
            emit({"kind": "ros2", "key": key, "type": ty, "attachment": att,
                  "msg": plain(msg, store)})
        except Exception as e:  # noqa: BLE001 (reported, the test decides)
            emit({"kind": "error", "key": key, "error": repr(e)})
        with lock:
            n[0] += 1
            if args.count is not None and n[0] >= args.count:
                stop.set()

    def on_native(sample):
        emit({"kind": "native", "hex": sample.payload.to_bytes().hex()})

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps(args.connect or ["tcp/127.0.0.1:7447"]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(conf)
    subs = [
        session.liveliness().declare_subscriber(
            "@ros2_lv/%d/**" % args.domain, on_token, history=True),
        session.declare_subscriber("%d/**" % args.domain, on_ros2),
    ]
    if args.native:
        subs.append(session.declare_subscriber(args.native + "/solution", on_native))
    print("ros2_zenoh_echo.py: subscribed (domain %d)" % args.domain, file=sys.stderr,
          flush=True)
    end = time.monotonic() + args.duration if args.duration else None
    while not stop.is_set() and (end is None or time.monotonic() < end):
        stop.wait(0.05)
    for s in subs:
        s.undeclare()
    session.close()
    print("ros2_zenoh_echo.py: %d ROS 2 samples" % n[0], file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
