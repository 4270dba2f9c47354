"""The gateway's run workers (BRIDGEINSPECT_RUN_WORKERS) against run throughput on this machine (issue #22):
for each worker count a fresh stack runs the same batch of short runs at once; runs per hour, the wait of a run
for a worker (create_time to its first stage's start) and the wall time. Last line one JSON object.

RUN_WORKERS_COUNTS (1,2,4), RUN_WORKERS_RUNS (6), RUN_WORKERS_STAGES (GENERATE_TWIN,PLAN_FLIGHT,EVALUATE_PLAN).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from tests.faults.stack import SHORT_SPEC, TERMINAL, FaultStack, get_json  # noqa: E402


def _seconds(ts: str) -> float:
    from datetime import datetime

    return datetime.fromisoformat(ts.replace("Z", "+00:00")).timestamp()


def one(workers: int, runs: int, stages: list[str], root: Path) -> dict[str, Any]:
    stack = FaultStack(root)
    try:
        stack.up(("quality-sim", "planner"), gateway={"BRIDGEINSPECT_RUN_WORKERS": str(workers)})
        tenant, client = stack.tenant()
        inspections = [stack.twin_inspection(client, tenant, f"w{workers}-{i}") for i in range(runs)]
        spec = {**SHORT_SPEC, "stages": [f"PIPELINE_STAGE_{s}" for s in stages]}
        load0, t0 = os.getloadavg()[0], time.monotonic()
        names = [stack.start_run(client, i, spec) for i in inspections]
        final: dict[str, dict] = {}
        while len(final) < len(names) and time.monotonic() - t0 < 3600:
            for name in names:
                if name not in final:
                    body = get_json(client, f"/v1/{name}")
                    if body.get("state") in TERMINAL:
                        final[name] = body
            time.sleep(1.0)
        wall = time.monotonic() - t0
        waits = sorted(_seconds(b["stages"][0]["start_time"]) - _seconds(b["create_time"])
                       for b in final.values() if b["stages"] and b["stages"][0].get("start_time"))
        ok = sum(b["state"] == "OPERATION_STATE_SUCCEEDED" for b in final.values())
        return {"run_workers": workers, "runs": runs, "succeeded": ok, "wall_s": round(wall, 1),
                "runs_per_hour": round(3600 * ok / wall, 1),
                "queue_wait_s": {"median": round(waits[len(waits) // 2], 1) if waits else None,
                                 "max": round(waits[-1], 1) if waits else None},
                "load_average": [round(load0, 1), round(os.getloadavg()[0], 1)]}
    finally:
        stack.down()


def main() -> int:
    counts = [int(c) for c in os.environ.get("RUN_WORKERS_COUNTS", "1,2,4").split(",")]
    runs = int(os.environ.get("RUN_WORKERS_RUNS", "6"))
    stages = os.environ.get("RUN_WORKERS_STAGES", "GENERATE_TWIN,PLAN_FLIGHT,EVALUATE_PLAN").split(",")
    out: dict[str, Any] = {"bench": "run_workers", "stages": stages, "by_workers": []}
    with tempfile.TemporaryDirectory(prefix="bench-run-workers-") as tmp:
        for n in counts:
            row = one(n, runs, stages, Path(tmp) / f"w{n}")
            print(json.dumps(row), file=sys.stderr)
            out["by_workers"].append(row)
    base = next((r for r in out["by_workers"] if r["run_workers"] == 2), None)
    if base and base["runs_per_hour"]:
        out["runs_per_hour_vs_2"] = {r["run_workers"]: round(r["runs_per_hour"] / base["runs_per_hour"], 2)
                                     for r in out["by_workers"]}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
