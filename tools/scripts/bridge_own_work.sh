#!/bin/bash
# navd's own work per sample with and without navd-bridge and ten remote subscribers, in one
# run: navd with its built-in simulator (config/navd.toml) for SECONDS per run, runs alternated
# without and with the bridge (every = 2) and ten eclipse-zenoh client sessions subscribed to
# the solution and the status; prints the stop line's over-the-run own work of each run and
# what each subscriber received. Needs `cargo build --release` and `pip install
# eclipse-zenoh==1.10.2`.
#
#   tools/scripts/bridge_own_work.sh [SECONDS (60)] [PAIRS (2)]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$root/target/release
seconds=${1:-60}
pairs=${2:-2}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
prefix="navd-own-$$"
port=$((17000 + $$ % 1000))
cat > "$dir/bridge.toml" <<TOML
[ipc]
prefix = "$prefix"
[zenoh]
listen = ["tcp/127.0.0.1:$port"]
[solution]
every = 2
[bridge]
log_period_s = 0
TOML
cat > "$dir/subs.py" <<PY
import json, os, sys, time
import zenoh
conf = zenoh.Config()
conf.insert_json5("mode", '"client"')
conf.insert_json5("connect/endpoints", '["tcp/127.0.0.1:$port"]')
conf.insert_json5("scouting/multicast/enabled", "false")
counts = [[0, 0] for _ in range(10)]
keep = []
for k in range(10):
    s = zenoh.open(conf)
    def counter(k, i):
        def cb(sample):
            counts[k][i] += 1
        return cb
    keep += [s, s.declare_subscriber("$prefix/solution", counter(k, 0)),
             s.declare_subscriber("$prefix/status", counter(k, 1))]
time.sleep(float(sys.argv[1]))
print(json.dumps(counts), flush=True)
os._exit(0)  # closing ten sessions can take long; the counts are out
PY
for i in $(seq "$pairs"); do
  for mode in alone bridge; do
    "$bin/navd" --config "$root/config/navd.toml" --prefix "$prefix" > "$dir/navd.log" 2>&1 &
    navd=$!
    sleep 2
    if [ "$mode" = bridge ]; then
      RUST_LOG=warn "$bin/navd-bridge" --config "$dir/bridge.toml" > "$dir/bridge.log" 2>&1 &
      bridge=$!
      sleep 1
      python3 "$dir/subs.py" $((seconds - 5)) > "$dir/subs.txt" &
      subs=$!
    fi
    sleep "$seconds"
    kill -TERM "$navd"; wait "$navd" || true
    line=$(grep 'over the run' "$dir/navd.log" | sed 's/.*own work/own work/; s/; IMU.*//')
    echo "$mode $i: $line"
    if [ "$mode" = bridge ]; then
      wait "$subs" || true
      kill -TERM "$bridge"; wait "$bridge" || true
      echo "  subscribers [solutions, statuses]: $(cat "$dir/subs.txt")"
    fi
  done
done
