#!/bin/sh
# Runs every fuzz target (or those named) one after another, each for SECONDS (default 300),
# at the lowest CPU priority with one job, with the target's dictionary tools/fuzz/dict/<target>.dict
# when there is one, and keeps each run's libFuzzer log in tools/fuzz/logs/<target>.log. Run
# from anywhere; needs cargo-fuzz and a nightly toolchain.
#   tools/fuzz/run-all.sh [-t SECONDS] [TARGET...]
set -eu
fuzz_dir=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$fuzz_dir/../.." && pwd)
seconds=300
if [ "${1:-}" = "-t" ]; then
    seconds=$2
    shift 2
fi
targets=${*:-$(cd "$fuzz_dir" && cargo +nightly fuzz list --fuzz-dir "$fuzz_dir")}
mkdir -p "$fuzz_dir/logs"
cd "$root"
nice -n 19 cargo +nightly fuzz build --fuzz-dir tools/fuzz
for t in $targets; do
    log="$fuzz_dir/logs/$t.log"
    dict=""
    if [ -f "$fuzz_dir/dict/$t.dict" ]; then
        dict="-dict=$fuzz_dir/dict/$t.dict"
    fi
    echo "== $t ($seconds s): nice -n 19 cargo +nightly fuzz run --fuzz-dir tools/fuzz $t -- -max_total_time=$seconds -jobs=1 -print_final_stats=1 ${dict:+-dict=tools/fuzz/dict/$t.dict}" | tee "$log"
    # With -jobs, libFuzzer writes the job's output to fuzz-0.log in the working directory:
    # run in logs/ so that nothing lands in the repository.
    (cd "$fuzz_dir/logs" && nice -n 19 cargo +nightly fuzz run --fuzz-dir "$fuzz_dir" "$t" \
        -- -max_total_time="$seconds" -jobs=1 -print_final_stats=1 $dict >>"$log" 2>&1) || true
    if [ -f "$fuzz_dir/logs/fuzz-0.log" ]; then
        cat "$fuzz_dir/logs/fuzz-0.log" >>"$log"
        rm -f "$fuzz_dir/logs/fuzz-0.log"
    fi
    grep -E "^Done|stat::number_of_executed_units|cov: .*ft:|SUMMARY|panicked|deadly signal" "$log" | tail -6
done
