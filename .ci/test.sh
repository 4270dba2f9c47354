#!/usr/bin/env bash
# The project's test command (run by `make test`, which sets everything up first).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export PATH="$ROOT/.tools/bin:$PATH" UV_PYTHON_DOWNLOADS=never UV_PYTHON=python3.11
PY=(uv run --frozen --no-sync python)

echo "== buf lint"
buf lint

echo "== buf breaking (against main)"
if git rev-parse --verify -q main >/dev/null && git cat-file -e main:buf.yaml 2>/dev/null; then
  buf breaking --against "$ROOT/.git#branch=main"
else
  echo "main has no contracts yet; nothing to compare"
fi

echo "== ruff"
"${PY[@]}" -m ruff check --quiet .

echo "== mypy (core, the gateway and the services listed in pyproject's [tool.mypy] files)"
"${PY[@]}" -m mypy

echo "== pytest"
set +e
"${PY[@]}" -m pytest -p no:cacheprovider tests services/*/tests gateway/tests "$@"
code=$?
set -e
if [ "$code" = 5 ]; then
  echo "pytest collected no tests" >&2
  exit 1
fi
exit "$code"
