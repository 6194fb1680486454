#!/usr/bin/env bash
# Schemathesis (v4) against the release server, from the committed OpenAPI document:
# every check, positive and negative data, a fixed seed and a fixed number of examples per
# operation, one worker. No clock cuts the run and the one time-based health check (too_slow) is
# off, so every machine runs the same cases and decides the same.
# Settings that JSON Schema cannot carry are in .ci/schemathesis.toml, with the reasons.
set -euo pipefail
cd "$(dirname "$0")/.."

SEED=${SCHEMATHESIS_SEED:-20261213}
EXAMPLES=${SCHEMATHESIS_EXAMPLES:-40}

st=$(command -v schemathesis || true)
if [ -z "$st" ]; then
    venv="${XDG_CACHE_HOME:-$HOME/.cache}/swivel-ci/schemathesis"
    if [ ! -x "$venv/bin/schemathesis" ]; then
        python3 -m venv "$venv"
        "$venv/bin/pip" install --quiet 'schemathesis==4.32.5'
    fi
    st="$venv/bin/schemathesis"
fi

cargo build --release --quiet
. .ci/release-server.sh
start_release_server
url=$SWIVEL_URL

# The WebSocket endpoint is documented in the spec but is not HTTP request/response;
# tests/stream/stream.rs and tests/http/faults.rs test it on a real socket.
"$st" --config-file .ci/schemathesis.toml run openapi/openapi.json --url "$url" \
    --checks all --mode all --seed "$SEED" --max-examples "$EXAMPLES" \
    --workers 1 --suppress-health-check too_slow \
    --exclude-path /v1/trajectories/stream --generation-database none --no-color
