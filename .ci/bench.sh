#!/usr/bin/env bash
# Benchmarks of one service (run by `make bench-<service>`; `make bench-faults` runs the reliability bench):
#   1. tests/bench/bench_runtime.py <service>: the service on the shared runtime against a bare grpcio peer;
#   2. every services/<service>/bench/*.py (gateway/bench/*.py for the gateway) that has a __main__ block.
# Tables and the scripts' own output go to stderr as they come; stdout gets ONE line, the combined JSON object
#   {"service": ..., "runtime": <runtime JSON>, "<script name>": <its last-line JSON or {"error": ...}>, ...}
# A failing service-specific benchmark is reported inside the JSON; the exit status is non-zero only when
# the runtime benchmark failed. Nothing here compares a time with a limit: benchmarks never gate CI on time.
# Optional: BENCH_RUNTIME_TIMEOUT_S (default 300), BENCH_SCRIPT_TIMEOUT_S (default 1800) per script.
set -uo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export PATH="$ROOT/.tools/bin:$PATH" UV_PYTHON_DOWNLOADS=never UV_PYTHON=python3.11 PYTHONUNBUFFERED=1
PY=(uv run --frozen --no-sync python)
export BENCH_RUNTIME_TIMEOUT_S="${BENCH_RUNTIME_TIMEOUT_S:-300}" BENCH_SCRIPT_TIMEOUT_S="${BENCH_SCRIPT_TIMEOUT_S:-1800}"
read -r -a SERVICES <<<"$("${PY[@]}" -m bridgeinspect.core.registry names)"  # the one service registry

service="${1:-}"
# Not a service: the reliability figures of issue #22 (fault suite + load, tests/bench/bench_faults.py), same
# contract (tables on stderr, one JSON object as stdout's last line), within BENCH_FAULTS_TIMEOUT_S (default 2 h).
if [ "$service" = faults ]; then
  exec timeout -k 20 "${BENCH_FAULTS_TIMEOUT_S:-7200}" "${PY[@]}" tests/bench/bench_faults.py
fi
if [[ ! " ${SERVICES[*]} " =~ " ${service} " ]] || [ -z "$service" ]; then
  echo "usage: $0 <service>   (one of: ${SERVICES[*]})" >&2
  exit 2
fi
if [ "$service" = gateway ]; then dir="$ROOT/gateway"; else dir="$ROOT/services/$service"; fi

# Peers a benchmark compares against, installed here rather than in setup.sh so the test command stays lean:
# sfm runs the same images through Debian's COLMAP 3.8 command-line tools.
if [ "$service" = sfm ] && ! command -v colmap >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
  echo "== bench sfm: apt-get install colmap (the peer of bench_sfm.py)" >&2
  { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends colmap; } >&2 \
    || echo "== bench sfm: colmap could not be installed; bench_sfm.py reports the comparison as skipped" >&2
fi

exec 3>&2  # our stderr, for the streams below
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
: >"$tmp/status"

# run_captured NAME TIMEOUT_S STDOUT_SINK COMMAND...: stderr streams to our stderr, stdout to STDOUT_SINK;
# both are kept in $tmp/NAME.out (for its last-line JSON) and $tmp/NAME.err (for an error tail). The tees are
# members of the pipeline, so both have written everything when it returns. Appends "NAME STATUS" to
# $tmp/status and returns STATUS (124/137: timed out).
run_captured() {
  local name=$1 limit=$2 sink=$3 rc
  shift 3
  { { timeout -k 20 "$limit" "$@" 2>&1 1>&4 4>&-
      echo $? >"$tmp/$name.rc"
    } | tee "$tmp/$name.err" >&3; } 4>&1 | tee "$tmp/$name.out" >"$sink"
  rc="$(cat "$tmp/$name.rc" 2>/dev/null || echo 1)"
  echo "$name $rc" >>"$tmp/status"
  return "$rc"
}

echo "== bench $service: runtime (tests/bench/bench_runtime.py)" >&2
run_captured runtime "$BENCH_RUNTIME_TIMEOUT_S" /dev/null "${PY[@]}" tests/bench/bench_runtime.py "$service"
runtime_rc=$?

# Service-specific benchmarks: optional, written by each service's engineers; each prints a JSON last line.
for script in "$dir"/bench/*.py; do
  [ -f "$script" ] || continue
  name="$(basename "$script" .py)"
  case "$name" in __init__|_*|conftest|test_*) continue ;; esac
  grep -Eq "^if __name__ == ['\"]__main__['\"]" "$script" || continue
  case "$name" in runtime|service) name="${name}_script" ;; esac  # keys the combined JSON already uses
  echo "== bench $service: ${script#"$ROOT"/}" >&2
  run_captured "$name" "$BENCH_SCRIPT_TIMEOUT_S" /dev/fd/3 "${PY[@]}" "$script"
done

"${PY[@]}" tests/bench/combine.py "$service" "$tmp"
merge_rc=$?
if [ "$runtime_rc" -ne 0 ]; then
  echo "bench $service: runtime benchmark failed (status $runtime_rc)" >&2
  exit "$runtime_rc"
fi
exit "$merge_rc"
