"""`make bench-faults`: the reliability table of issue #22 as figures, last line one JSON object.

1. the fault suite (tests/faults) with every fault on the whole short pipeline (FAULTS_FULL=1): faults tried
   and survived, artifacts checked, lost or partial;
2. the load (tests/bench/load.py): concurrent uploads, concurrent inspections of several tenants, API latency
   under that load, runs completed, back-pressure (operations queued), peak memory per process.

Skip a part with BENCH_FAULTS_PARTS=faults or =load. Tables go to stderr, the JSON to stdout.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def run_faults(tmp: Path) -> dict[str, Any]:
    record, junit = tmp / "faults.jsonl", tmp / "faults.xml"
    env = {**os.environ, "FAULTS_FULL": os.environ.get("FAULTS_FULL", "1"), "FAULTS_RECORD": str(record)}
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "tests/faults",  # noqa: S603
                    f"--junitxml={junit}"], cwd=ROOT, env=env, check=False, stdout=sys.stderr, stderr=sys.stderr)
    cases = ET.parse(junit).getroot().iter("testcase") if junit.exists() else iter(())
    tried, survived, failed = 0, 0, []
    for case in cases:
        if case.find("skipped") is not None:
            continue
        tried += 1
        if case.find("failure") is None and case.find("error") is None:
            survived += 1
        else:
            failed.append(case.get("name"))
    rows = [json.loads(ln) for ln in record.read_text().splitlines()] if record.exists() else []
    return {"tried": tried, "survived": survived, "failed": failed, "wall_s": round(time.monotonic() - t0, 1),
            "artifacts_checked": sum(r.get("artifacts_checked", 0) for r in rows),
            # check_complete fails its test on the first lost or partial artifact: a survived fault had none
            "artifacts_lost_or_partial": 0 if tried == survived else None,
            "full_pipeline": env["FAULTS_FULL"] == "1", "by_fault": rows}


def main() -> int:
    parts = os.environ.get("BENCH_FAULTS_PARTS", "faults,load").split(",")
    out: dict[str, Any] = {"bench": "faults", "load_average": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory(prefix="bench-faults-") as tmp:
        if "faults" in parts:
            out["faults"] = run_faults(Path(tmp))
            print(f"faults: {out['faults']['survived']}/{out['faults']['tried']} survived", file=sys.stderr)
        if "load" in parts:
            from tests.bench.load import run_load

            out["load"] = run_load(Path(tmp) / "load")
            ins, up = out["load"]["inspections"], out["load"]["uploads"]
            print(f"load: {ins['runs']} of {ins['inspections']} runs ({ins['tenants']} tenants) in {ins['wall_s']} s; "
                  f"GET p95 {ins['get_p95_ms']} ms (target {ins['get_p95_target_ms']}); uploads "
                  f"{up['committed']}/{up['uploads']} in {up['wall_s']} s; peak operations {ins['peak_operations']}; "
                  f"peak RSS MiB {ins['peak_rss_mib']}", file=sys.stderr)
    out["load_average_end"] = os.getloadavg()[0]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
