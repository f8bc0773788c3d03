#!/bin/sh
# Prints a markdown table of the runs logged by run-all.sh (tools/fuzz/logs/<target>.log):
# executions, seconds, final coverage (edges) and features, corpus size, crashes.
set -eu
cd "$(dirname "$0")/logs"
echo "| target | executions | seconds | exec/s | cov (edges) | ft | corpus | crashes |"
echo "|---|---:|---:|---:|---:|---:|---|---:|"
for log in *.log; do
    [ "$log" = fuzz-0.log ] && continue
    t=${log%.log}
    done_line=$(grep -E '^Done [0-9]+ runs in' "$log" | tail -1 || true)
    runs=$(echo "$done_line" | awk '{print $2}')
    secs=$(echo "$done_line" | awk '{print $5}')
    last=$(grep -E '^#[0-9]+.*cov: ' "$log" | tail -1 || true)
    cov=$(echo "$last" | sed -n 's/.*cov: \([0-9]*\).*/\1/p')
    ft=$(echo "$last" | sed -n 's/.*ft: \([0-9]*\).*/\1/p')
    corp=$(echo "$last" | sed -n 's/.*corp: \([^ ]*\).*/\1/p')
    crashes=$(grep -c "^SUMMARY: " "$log" || true)
    rate=""
    if [ -n "$runs" ] && [ -n "$secs" ] && [ "$secs" -gt 0 ]; then rate=$((runs / secs)); fi
    echo "| $t | ${runs:-?} | ${secs:-?} | ${rate:-?} | ${cov:-?} | ${ft:-?} | ${corp:-?} | $crashes |"
done
