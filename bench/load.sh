#!/usr/bin/env bash
# Load on loopback against the release server: for each endpoint the maximum throughput at a
# fixed concurrency, then a fixed rate at half of it (latency corrected for coordinated
# omission), then WebSocket sessions with slow readers. Prints requests/s, p50/p99/p99.9 and
# errors (any status but 200, any transport error). Needs oha (HTTP load, `cargo install oha`)
# and python3 (to read oha's JSON). Every run is time-bounded; the whole script takes ~3 min.
#
#   bash bench/load.sh                 # defaults below
#   SECONDS_PER_RUN=5 CONCURRENCY=8 bash bench/load.sh
#   RATIO_ONLY=1 SWIVEL_BIN=/tmp/swivel bash bench/load.sh   # only the ik/healthz ratio, of
#                                      # that binary (no build; e.g. another commit's)
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_RUN=${SECONDS_PER_RUN:-10}
CONCURRENCY=${CONCURRENCY:-16}
WS_SESSIONS=${WS_SESSIONS:-8}
WS_SLOW=${WS_SLOW:-2}
RATIO_ONLY=${RATIO_ONLY:-}

OHA=${OHA:-$(command -v oha || true)}
if [ -z "$OHA" ]; then
    echo "oha not found: cargo install oha --locked (or set OHA=/path/to/oha)" >&2
    exit 1
fi

if [ -z "${SWIVEL_BIN:-}" ]; then
    cargo build --release --quiet --bin swivel --example ws_load
fi
. .ci/release-server.sh
RUST_LOG=${RUST_LOG:-info} start_release_server
base=$SWIVEL_URL

I='[[1,0,0],[0,1,0],[0,0,1]]'
P='{"position": [-0.003, 0.3, 0.5], "rotation": '"$I"'}'
FK='{"joints": [0.3, 0.5, 0, 1.2, 0, 0.8, 0]}'
IK='{"pose": '"$P"', "arm_angle": 0}'
FEASIBLE='{"pose": '"$P"'}'
LINE='{"start": {"position": [0.2,-0.6,0.3], "rotation": '"$I"'}, "goal": {"position": [-0.2,-0.6,0.3], "rotation": '"$I"'}, "waypoints": 100}'

# oha's JSON report -> "rps p50 p99 p99.9 errors" (latencies in ms).
summarise() {
    python3 -c '
import json, sys
r = json.load(sys.stdin)
s = r["summary"]; p = r["latencyPercentiles"]
codes = r.get("statusCodeDistribution", {})
errors = sum(n for c, n in codes.items() if c != "200") + sum(r.get("errorDistribution", {}).values())
ms = lambda k: (p.get(k) or 0) * 1e3
print("%.0f %.3f %.3f %.3f %d" % (s["requestsPerSec"], ms("p50"), ms("p99"), ms("p99.9"), errors))
'
}

# run NAME PATH BODY [RATE]
run() {
    local name=$1 path=$2 body=$3 rate=${4:-}
    local args=(-z "${SECONDS_PER_RUN}s" -w -c "$CONCURRENCY" --no-tui --output-format json)
    if [ -n "$rate" ]; then
        args+=(-q "$rate" --latency-correction)
    fi
    if [ -n "$body" ]; then
        args+=(-m POST -H 'content-type: application/json' -d "$body")
    fi
    "$OHA" "${args[@]}" "$base$path" | summarise
}

declare -A max
failed=0
[ -n "$RATIO_ONLY" ] || printf '%-24s %-10s %10s %9s %9s %9s %7s\n' endpoint load req/s p50_ms p99_ms p99.9_ms errors
[ -n "$RATIO_ONLY" ] || for spec in "healthz|/healthz|" "fk|/v1/fk|$FK" "ik|/v1/ik|$IK" \
            "feasible|/v1/arm-angle/feasible|$FEASIBLE" "line_100|/v1/trajectories/line|$LINE"; do
    IFS='|' read -r name path body <<<"$spec"
    read -r rps p50 p99 p999 errors < <(run "$name" "$path" "$body")
    max[$name]=$rps
    printf '%-24s %-10s %10s %9s %9s %9s %7s\n' "$name" "max c=$CONCURRENCY" "$rps" "$p50" "$p99" "$p999" "$errors"
    [ "$errors" = 0 ] || failed=1
    if [ "$name" != healthz ]; then
        half=$((rps / 2))
        read -r rps p50 p99 p999 errors < <(run "$name" "$path" "$body" "$half")
        printf '%-24s %-10s %10s %9s %9s %9s %7s\n' "$name" "rate $half" "$rps" "$p50" "$p99" "$p999" "$errors"
        [ "$errors" = 0 ] || failed=1
        python3 -c "import sys; sys.exit(0 if $p99 < 5.0 else 1)" || {
            echo "  $name: p99 ${p99} ms at half the maximum throughput (target < 5 ms)"
            failed=1
        }
    fi
done
# The throughput ratio, from interleaved runs (this machine's speed drifts between runs):
# the median of three of each.
h=(); k=()
for _ in 1 2 3; do
    read -r rps _ _ _ errors < <(run healthz /healthz "")
    h+=("$rps")
    [ "$errors" = 0 ] || { echo "  healthz: $errors errors"; failed=1; }
    read -r rps _ _ _ errors < <(run ik /v1/ik "$IK")
    k+=("$rps")
    [ "$errors" = 0 ] || { echo "  ik: $errors errors"; failed=1; }
done
ratio=$(python3 -c "
import statistics as s
h, k = s.median([$(IFS=,; echo "${h[*]}")]), s.median([$(IFS=,; echo "${k[*]}")])
print('%.2f' % (k / h))")
echo "ik / healthz throughput at c=$CONCURRENCY, interleaved: healthz ${h[*]}, ik ${k[*]} req/s: $ratio (target >= 0.80, issue 24)"
python3 -c "import sys; sys.exit(0 if $ratio >= 0.80 else 1)" || failed=1

[ -n "$RATIO_ONLY" ] && exit $failed
target/release/examples/ws_load "${base/http/ws}" "$WS_SESSIONS" "$SECONDS_PER_RUN" "$WS_SLOW" 1000 \
    || failed=1
curl -fsS "$base/metrics" | grep -E '^swivel_(http_requests_shed|http_requests_timed_out|websocket_waypoints_streamed|websocket_sessions)_total' || true
exit $failed
