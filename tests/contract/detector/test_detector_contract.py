"""Contract of the detector service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from bridgeinspect.detector.v1 import detector_pb2
from tests.contract import harness

PENDING = {"Detect": "detection", "RegisterModel": "registry", "ListModels": "registry", "GetModel": "registry", "UpdateModel": "registry", "DeleteModel": "registry"}


def test_detector_contract(start_service, channel_to) -> None:
    proc = start_service("detector", "detector")
    harness.run_contract(proc, channel_to(proc), detector_pb2, "bridgeinspect.detector.v1.DetectorService", PENDING)
