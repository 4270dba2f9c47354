"""The combined benchmark JSON: a failing service-specific benchmark never hides the runtime figures."""

from __future__ import annotations

import json
from pathlib import Path

from tests.bench import combine, rpc_load


def _write(folder: Path, name: str, status: int, out: str = "", err: str = "") -> None:
    (folder / f"{name}.out").write_text(out)
    (folder / f"{name}.err").write_text(err)
    with (folder / "status").open("a") as fh:
        fh.write(f"{name} {status}\n")


def test_failures_are_reported_beside_the_runtime_figures(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("BENCH_SCRIPT_TIMEOUT_S", "60")
    runtime = {"service": "planner", "runtime": {"startup_s": 1.0}}
    _write(tmp_path, "runtime", 0, "table\n" + json.dumps(runtime) + "\n")
    _write(tmp_path, "bench_good", 0, "some figures\n" + json.dumps({"fps": 3.5}) + "\n\n")
    _write(tmp_path, "bench_crash", 1, "started\n", "Traceback ...\nImportError: no module named x\n")
    _write(tmp_path, "bench_slow", 124, "still working\n")
    _write(tmp_path, "bench_text", 0, "done, no json\n")
    _write(tmp_path, "bench_late_fail", 3, json.dumps({"fps": 1.0}) + "\n", "assertion failed\n")
    got = combine.combine("planner", tmp_path)
    assert list(got) == ["service", "runtime", "bench_good", "bench_crash", "bench_slow", "bench_text",
                         "bench_late_fail"]
    assert got["runtime"] == runtime and got["bench_good"] == {"fps": 3.5}
    assert "exit status 1" in got["bench_crash"]["error"] and "ImportError" in got["bench_crash"]["error"]
    assert "timed out after 60 s" in got["bench_slow"]["error"]
    assert "not JSON" in got["bench_text"]["error"]
    assert got["bench_late_fail"]["result"] == {"fps": 1.0} and "exit status 3" in got["bench_late_fail"]["error"]


def test_a_failed_runtime_keeps_its_shape(tmp_path: Path) -> None:
    _write(tmp_path, "runtime", 1, json.dumps({"service": "sfm", "runtime": {"error": "did not start"}}))
    got = combine.combine("sfm", tmp_path)
    assert got["runtime"]["runtime"] == {"error": "did not start"} and "exit status 1" in got["runtime"]["error"]
    assert combine.combine("sfm", tmp_path / "missing")["runtime"]["error"]


def test_percentiles_and_summary() -> None:
    values = [i / 1000 for i in range(1, 101)]  # 1..100 ms
    assert rpc_load.percentile(values, 50) == 0.05 and rpc_load.percentile(values, 99) == 0.099
    assert rpc_load.percentile([0.002], 95) == 0.002
    s = rpc_load.summarise(values, 2.0)
    assert s["calls"] == 100 and s["p50_ms"] == 50.0 and s["p95_ms"] == 95.0 and s["calls_per_s"] == 50.0


def test_malformed_request_targets_the_first_rpc() -> None:
    method, req = rpc_load.malformed_request("planner")
    assert method == "/bridgeinspect.planner.v1.PlannerService/PlanFlight"
    assert req.inspection == "not/a/resource" and req.request_id == "not-a-uuid"


def test_gateway_malformed_request_stays_in_the_tenant() -> None:
    method, req = rpc_load.malformed_request("gateway", tenant="bench")
    assert method == "/bridgeinspect.gateway.v1.BridgeService/CreateBridge"
    assert req.parent == "tenants/bench" and req.request_id == "not-a-uuid"
