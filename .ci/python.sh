#!/usr/bin/env bash
# The Python side: the hand-written client (clients/python) installed into a fresh virtual
# environment from PyPI and tested against the release server (no mocks); and a client
# generated from the committed OpenAPI document by openapi-python-client, checked to hold
# every operation of the document and to call the server (clients/openapi-check/check.py).
# Versions are pinned so every machine decides the same; pip's cache makes reruns quick.
set -euo pipefail
cd "$(dirname "$0")/.."

cache="${XDG_CACHE_HOME:-$HOME/.cache}/swivel-ci"
# Made anew each run (the release server's trap owns EXIT).
work="$cache/python-run"
rm -rf "$work"
mkdir -p "$work"

cargo build --release --quiet

echo "-- swivel-client in a fresh venv"
python3 -m venv "$work/client"
"$work/client/bin/pip" install --quiet ./clients/python 'pytest==9.2.0'
(cd clients/python && SWIVEL_BIN="$PWD/../../target/release/swivel" "$work/client/bin/python" -m pytest -q -p no:cacheprovider)

echo "-- a generated client (openapi-python-client) has every operation"
gen="$cache/openapi-python-client"
if [ ! -x "$gen/bin/openapi-python-client" ]; then
    python3 -m venv "$gen"
    "$gen/bin/pip" install --quiet 'openapi-python-client==0.29.1'
fi
"$gen/bin/openapi-python-client" generate --path openapi/openapi.json --output-path "$work/generated" \
    --meta none >"$work/generate.log" 2>&1 \
    || { cat "$work/generate.log"; echo "openapi-python-client failed on openapi/openapi.json"; exit 1; }
. .ci/release-server.sh
start_release_server
"$gen/bin/python" clients/openapi-check/check.py openapi/openapi.json "$work/generated" "$SWIVEL_URL"
