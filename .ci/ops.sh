#!/usr/bin/env bash
# Operations checks (issue 26), from the repository root after the release build:
#  1. every manifest in deploy/ validated with kubernetes-validate --strict;
#  2. /metrics of the release server, after some traffic, parsed in both formats by the
#     Python prometheus_client parsers: Prometheus text 0.0.4 (the default, and for
#     Accept: text/plain) and OpenMetrics 1.0 (when asked), with the families' types checked.
# Both tools come from PyPI into a cached venv.
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${XDG_CACHE_HOME:-$HOME/.cache}/swivel-ci/ops"
if [ ! -x "$venv/bin/kubernetes-validate" ] || ! "$venv/bin/python" -c 'import prometheus_client' 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet 'kubernetes-validate==1.37.0' 'prometheus-client==0.27.0'
fi

echo "-- kubernetes-validate --strict deploy/*.yaml"
"$venv/bin/kubernetes-validate" --strict deploy/*.yaml

echo "-- /metrics through the prometheus_client parsers"
cargo build --release --quiet --bin swivel
. .ci/release-server.sh
start_release_server
"$venv/bin/python" - "$SWIVEL_URL" <<'PY'
import sys, urllib.request
from prometheus_client.parser import text_string_to_metric_families as prometheus_text
from prometheus_client.openmetrics.parser import text_string_to_metric_families as openmetrics

base = sys.argv[1]

# Some traffic first, so that the labelled families have samples.
for path in ["/healthz", "/v1/robots"]:
    urllib.request.urlopen(base + path).read()
fk = urllib.request.Request(base + "/v1/fk", data=b'{"joints": [0.3, 0.5, 0, 1.2, 0, 0.8, 0]}',
                            headers={"content-type": "application/json"})
urllib.request.urlopen(fk).read()

def scrape(accept):
    req = urllib.request.Request(base + "/metrics")
    if accept:
        req.add_header("Accept", accept)
    with urllib.request.urlopen(req) as r:
        return r.headers["Content-Type"], r.read().decode()

want = {
    "swivel_http_requests": "counter",
    "swivel_http_requests_shed": "counter",
    "swivel_http_request_duration_seconds": "histogram",
    "swivel_blocking_queue_depth": "gauge",
    "swivel_memory_budget_bytes_in_use": "gauge",
    "process_cpu_seconds": "counter",
    "process_resident_memory_bytes": "gauge",
    "process_open_fds": "gauge",
    "process_start_time_seconds": "gauge",
}
checked = 0
for accept, parse, fmt in [(None, prometheus_text, "text/plain; version=0.0.4"),
                           ("text/plain", prometheus_text, "text/plain; version=0.0.4"),
                           ("application/openmetrics-text; version=1.0.0", openmetrics,
                            "application/openmetrics-text; version=1.0.0")]:
    ctype, text = scrape(accept)
    assert ctype.startswith(fmt), (accept, ctype)
    families = {f.name: f for f in parse(text)}
    build = "swivel_build" if parse is openmetrics else "swivel_build_info"
    kinds = dict(want, **{build: "info" if parse is openmetrics else "gauge"})
    for name, kind in kinds.items():
        assert name in families, (accept, name, sorted(families))
        assert families[name].type == kind, (accept, name, families[name].type, kind)
    fk = [s for s in families["swivel_http_requests"].samples
          if s.labels.get("route") == "/v1/fk" and s.name.endswith("_total")]
    assert fk and fk[0].labels["status"] == "200" and fk[0].value >= 1, (accept, fk)
    # No family of the text format parsed as untyped: every sample found its TYPE line.
    untyped = [f.name for f in families.values() if f.type in ("untyped", "unknown")]
    assert not untyped, (accept, untyped)
    checked += 1
print(f"/metrics parsed by prometheus_client in {checked} negotiations (Prometheus text, OpenMetrics): every family typed")
PY
