"""The whole stack on loopback: MinIO, Zenoh, seven services and the gateway, driven over HTTP."""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, ROOT / "deploy" / "local" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_stack_demo_end_to_end(tmp_path: Path) -> None:
    stack_mod = _load("stack")
    demo = _load("demo")
    stack = stack_mod.Stack(tmp_path / "data", fixed_ports=False, admin_key="e2e-admin-key")
    stack.up()
    try:
        endpoints = stack.endpoints()
        assert set(endpoints) >= {"minio", "zenoh-router", "gateway", "planner", "quality-sim", "sfm",
                                  "detector", "mapper", "bolt-tda", "reporter"}
        if not os.environ.get("BRIDGEINSPECT_API_KEY_SECRET"):  # the stack made the gateway's HMAC secret
            assert (tmp_path / "data" / "api_key_secret").stat().st_mode & 0o777 == 0o600
        from bridgeinspect.core.localstack import grpc_serving

        for proc in [*stack.services, stack.gateway]:
            assert grpc_serving(proc.address), proc.name
            import urllib.request

            with urllib.request.urlopen(f"http://127.0.0.1:{proc.metrics_port}/metrics", timeout=5) as r:
                assert b"bridgeinspect_" in r.read()
        stages = ["PIPELINE_STAGE_GENERATE_TWIN", "PIPELINE_STAGE_SIMULATE_CAPTURE",
                  "PIPELINE_STAGE_SAMPLE_POINT_CLOUD", "PIPELINE_STAGE_DETECT", "PIPELINE_STAGE_LOCATE_OBJECTS",
                  "PIPELINE_STAGE_MAP_DETECTIONS", "PIPELINE_STAGE_FIND_MISSING_BOLTS",
                  "PIPELINE_STAGE_BUILD_REPORT"]
        code = demo.run_demo(http=f"http://127.0.0.1:{stack.gateway.http_port}", admin_key="e2e-admin-key",
                             out=tmp_path / "out", photos=2, capture_size=(320, 240), stages=stages,
                             sample_spacing_mm=4.0)
        summary = json.loads((tmp_path / "out" / "summary.json").read_text())
        assert code == 0, summary
        assert summary["state"] == "OPERATION_STATE_SUCCEEDED"
        assert len(summary["uploads"]) == 2
        # The inspection counts its uploads and the run's simulated capture apart (the viewer shows both).
        assert summary["images"]["uploaded"] == 2, summary["images"]
        assert summary["images"]["simulated"] > 0, summary["images"]
        # Events arrived over SSE from Zenoh: the uploads' and the run's.
        assert summary["events_received"].get("upload_event", 0) >= 2
        assert summary["events_received"].get("run_event", 0) >= len(summary["stages"])
        states = {s["stage"]: s["state"] for s in summary["stages"]}
        for stage in stages:
            assert states[stage] == "OPERATION_STATE_SUCCEEDED", summary["stages"]
        # The detector's boxes and the mapper's were scored against the capture's labels, per class.
        assert {row["class"] for row in summary["detections_vs_truth"]} >= {"bolt"}, summary["detections_vs_truth"]
        assert summary["report_pdf"], summary
        # bolt-tda, run by the pipeline on the cloud sampled from the capture, finds the twin's missing bolts
        # of the photographed span where its ground truth puts them (the capture covers span 0 only).
        truth, found = summary["twin_missing_bolts_enu"], summary["missing_bolts_enu"]
        assert truth and found, summary
        import numpy as np

        recovered = [t for t in truth if min(np.linalg.norm(np.subtract(t, f)) for f in found) < 0.005]
        assert len(recovered) >= 2, (truth, found)  # the two web-splice holes the capture sees
    finally:
        stack.down()
