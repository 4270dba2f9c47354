"""Run the security suite (tests/security) and print its figures, the last line one JSON object.

`uv run --frozen --no-sync python -m tests.security.summary`: cross-tenant routes x attempts, reads and leaks,
fuzzed HTTP requests and gRPC calls with the 5xx / INTERNAL seen, hostile files and traversal attempts, as
recorded by the tests themselves (tests/security/world.py `record`) while they ran.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tests.security.world import COUNTS


def main(argv: list[str]) -> int:
    with tempfile.TemporaryDirectory(prefix="security-") as tmp:
        counts = Path(tmp) / "counts.jsonl"
        started = time.monotonic()
        code = subprocess.call([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "tests/security",
                                *argv], env={**os.environ, COUNTS: str(counts)})
        wall = time.monotonic() - started
        rows = [json.loads(line) for line in counts.read_text().splitlines()] if counts.exists() else []
    totals: dict[str, int] = {}
    for row in rows:
        for key, value in row.items():
            if key != "kind":
                totals[key] = totals.get(key, 0) + int(value)
    load = os.getloadavg()[0]
    print(json.dumps({"tests_passed": code == 0, "wall_s": round(wall, 1), "load_1min": round(load, 2), **totals}))
    return code


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
