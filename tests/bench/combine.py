"""Merge the outputs of one service's benchmarks into one JSON object (used by .ci/bench.sh).

    python tests/bench/combine.py <service> <dir>

<dir> holds `status` (lines "NAME EXIT_STATUS", in run order) and, per NAME, NAME.out (stdout) and NAME.err
(stderr). Prints {"service": ..., "runtime": <runtime JSON>, "<NAME>": <its last-line JSON>, ...}; a
benchmark that failed, timed out or printed no JSON object last appears as {"error": "..."} (with its
JSON under "result" when it printed one) so that it never hides the others' figures.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

TIMEOUT_STATUSES = (124, 137)  # timeout(1): limit reached / killed after the grace


def last_json(path: Path) -> dict[str, Any]:
    lines = [ln for ln in path.read_text(errors="replace").splitlines() if ln.strip()] if path.exists() else []
    if not lines:
        raise ValueError("printed nothing on stdout")
    try:
        value = json.loads(lines[-1])
    except json.JSONDecodeError:
        raise ValueError(f"last line is not JSON: {lines[-1][:200]!r}") from None
    if not isinstance(value, dict):
        raise ValueError(f"last line is JSON but not an object: {lines[-1][:200]!r}")
    return value


def tail(path: Path, n: int = 5, width: int = 600) -> str:
    if not path.exists():
        return ""
    lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines()
             if ln.strip() and set(ln.strip()) - set("^~ ")]  # without traceback underline markers
    return " | ".join(lines[-n:])[-width:]


def entry(name: str, status: int, folder: Path) -> dict[str, Any]:
    """The combined JSON's value for one benchmark."""
    value: dict[str, Any] | None
    try:
        value, problem = last_json(folder / f"{name}.out"), ""
    except ValueError as exc:
        value, problem = None, str(exc)
    if status in TIMEOUT_STATUSES:
        limit = os.environ.get("BENCH_RUNTIME_TIMEOUT_S" if name == "runtime" else "BENCH_SCRIPT_TIMEOUT_S", "?")
        reason = f"timed out after {limit} s"
    elif status != 0:
        reason = f"exit status {status}"
    else:
        reason = ""
    if value is not None and not reason:
        return value
    error = "; ".join(filter(None, [reason, problem]))
    stderr_tail = tail(folder / f"{name}.err")
    if stderr_tail:
        error += f" (stderr: {stderr_tail})"
    if value is None:
        return {"error": error}
    if name == "runtime":  # the runtime JSON keeps its shape; the failure is added beside its figures
        return {**value, "error": error}
    return {"error": error, "result": value}


def combine(service: str, folder: Path) -> dict[str, Any]:
    combined: dict[str, Any] = {"service": service}
    status_file = folder / "status"
    lines = status_file.read_text().splitlines() if status_file.exists() else []
    for line in lines:
        name, _, status = line.rpartition(" ")
        combined[name] = entry(name, int(status), folder)
    if "runtime" not in combined:
        combined["runtime"] = {"error": "the runtime benchmark did not run"}
    return combined


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    print(json.dumps(combine(args[0], Path(args[1])), separators=(",", ":")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
