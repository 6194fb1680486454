#!/usr/bin/env bash
# Memory under load against the release server (issue "Memory bounded in bytes"): 32 WebSocket
# sessions each streaming a 100 000-waypoint plan to a slow reader, plus 16 concurrent
# 100 000-waypoint REST plans, with a 256 MiB memory budget. Prints the resident memory of 1024
# idle sessions first, the server's peak resident memory, how every request ended (whole, 503,
# other), /healthz failures, and the resident memory 5 to 30 s after the load. About 2 minutes.
#
#   bash bench/memory_load.sh
#   BUDGET=512MiB SESSIONS=8 REST=4 WAYPOINTS=20000 bash bench/memory_load.sh
set -euo pipefail
cd "$(dirname "$0")/.."

BUDGET=${BUDGET:-256MiB}
SESSIONS=${SESSIONS:-32}
REST=${REST:-16}
WAYPOINTS=${WAYPOINTS:-100000}
# Idle WebSocket sessions opened (and measured) before the load.
IDLE=${IDLE:-1024}
# 1024 sessions and the load need more descriptors than the usual soft limit of 1024.
ulimit -n 8192 2>/dev/null || true

cargo build --release --quiet --bin swivel --example memory_load
export SWIVEL_MEMORY_BUDGET=$BUDGET
. .ci/release-server.sh
start_release_server
target/release/examples/memory_load "$SWIVEL_URL" "$SWIVEL_PID" "$SESSIONS" "$REST" "$WAYPOINTS" "$IDLE"
