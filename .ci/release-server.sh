# Sourced by .ci/schemathesis.sh and bench/load.sh (from the repository root):
# start_release_server starts target/release/swivel (or $SWIVEL_BIN) on a free loopback port,
# sets SWIVEL_URL to its base URL, and stops it when the calling script exits.
start_release_server() {
    local log
    log=$(mktemp)
    "${SWIVEL_BIN:-target/release/swivel}" serve --addr 127.0.0.1:0 >"$log" 2>/dev/null &
    SWIVEL_PID=$!
    # shellcheck disable=SC2064 # expand $log now
    trap "kill \"\$SWIVEL_PID\" 2>/dev/null || true; rm -f '$log'" EXIT
    for _ in $(seq 100); do
        grep -q '^listening on ' "$log" && break
        sleep 0.1
    done
    SWIVEL_URL=$(sed -n 's/^listening on //p' "$log")
    [ -n "$SWIVEL_URL" ] || { echo "the server did not start" >&2; exit 1; }
}
