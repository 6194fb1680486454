#!/usr/bin/env bash
# Load figures of issue 26 against the release server on loopback, with wrk (apt install wrk):
#  1. /v1/fk throughput with the default logging (RUST_LOG=info, JSON lines to a file) against
#     RUST_LOG=warn, interleaved runs (this machine's speed drifts), the median of each;
#  2. goodput of 100-waypoint line plans at 16 and 32 connections: plans completed per second
#     (2xx answers) and the 503s.
# Every run is bounded in time (SECONDS_PER_RUN, default 5 s); the whole takes about a minute.
#
#   bash bench/ops_load.sh
#   SECONDS_PER_RUN=10 RUNS=5 bash bench/ops_load.sh
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_RUN=${SECONDS_PER_RUN:-5}
RUNS=${RUNS:-5}
command -v wrk >/dev/null || { echo "wrk not found: apt-get install wrk" >&2; exit 1; }
cargo build --release --quiet --bin swivel

work=$(mktemp -d)
pid=
stop() { if [ -n "$pid" ]; then kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; fi; pid=; }
trap 'stop; rm -rf "$work"' EXIT

# start RUST_LOG: the server on a free port, its JSON log to a file as in production.
start() {
    RUST_LOG=$1 SWIVEL_LOG_FORMAT=json target/release/swivel serve --addr 127.0.0.1:0 --drain 0 \
        >"$work/out" 2>"$work/log" &
    pid=$!
    for _ in $(seq 100); do grep -q '^listening on ' "$work/out" && break; sleep 0.1; done
    base=$(sed -n 's/^listening on //p' "$work/out")
}

I='[[1,0,0],[0,1,0],[0,0,1]]'
printf 'wrk.method = "POST"\nwrk.headers["content-type"] = "application/json"\nwrk.body = %s\n' \
    "'{\"joints\": [0.3, 0.5, 0, 1.2, 0, 0.8, 0]}'" >"$work/fk.lua"
printf 'wrk.method = "POST"\nwrk.headers["content-type"] = "application/json"\nwrk.body = %s\n' \
    "'{\"start\": {\"position\": [0.2,-0.6,0.3], \"rotation\": $I}, \"goal\": {\"position\": [-0.2,-0.6,0.3], \"rotation\": $I}, \"waypoints\": 100}'" \
    >"$work/line.lua"

# run SCRIPT PATH CONNECTIONS -> "requests/s non2xx_per_s"
run() {
    local out
    out=$(wrk -t 2 -c "$3" -d "${SECONDS_PER_RUN}s" -s "$work/$1.lua" "$base$2")
    python3 -c '
import re, sys
out = sys.stdin.read()
total = int(re.search(r"(\d+) requests in", out).group(1))
secs = float(re.search(r"requests in ([\d.]+)(m?s)", out).group(1))
unit = re.search(r"requests in [\d.]+(m?s)", out).group(1)
secs = secs / 1000 if unit == "ms" else secs
bad = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
bad = int(bad.group(1)) if bad else 0
print("%.0f %.0f" % ((total - bad) / secs, bad / secs))' <<<"$out"
}

echo "/v1/fk, c=16, ${SECONDS_PER_RUN} s a run, interleaved (2xx/s):"
info=(); warn=()
for _ in $(seq "$RUNS"); do
    start info; read -r ok _ < <(run fk /v1/fk 16); info+=("$ok"); lines=$(wc -l <"$work/log"); stop
    start warn; read -r ok _ < <(run fk /v1/fk 16); warn+=("$ok"); stop
done
python3 -c "
import statistics as s
i, w = s.median([$(IFS=,; echo "${info[*]}")]), s.median([$(IFS=,; echo "${warn[*]}")])
print('  RUST_LOG=info %s, warn %s: medians %.0f and %.0f, info/warn %.2f' % ('${info[*]}', '${warn[*]}', i, w, i / w))"
echo "  the last info run wrote $lines log lines"

echo "100-waypoint lines, interleaved (goodput: plans completed/s, and 503/s):"
start info
g16=(); g32=(); refused=0
for _ in $(seq "$RUNS"); do
    for c in 16 32; do
        read -r ok bad < <(run line /v1/trajectories/line "$c")
        echo "  c=$c: $ok plans/s, $bad refused/s"
        if [ "$c" = 16 ]; then g16+=("$ok"); else g32+=("$ok"); fi
        refused=$((refused + bad))
    done
done
stop
python3 -c "
import statistics as s
a, b = s.median([$(IFS=,; echo "${g16[*]}")]), s.median([$(IFS=,; echo "${g32[*]}")])
print('  medians: c=16 %.0f, c=32 %.0f plans/s (32/16 %.2f); refused per second, summed over runs: $refused' % (a, b, b / a))"
