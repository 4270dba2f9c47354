"""Contract of the sfm service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from bridgeinspect.sfm.v1 import sfm_pb2
from tests.contract import harness

PENDING = {"Reconstruct": "structure from motion"}


def test_sfm_contract(start_service, channel_to) -> None:
    proc = start_service("sfm", "sfm")
    harness.run_contract(proc, channel_to(proc), sfm_pb2, "bridgeinspect.sfm.v1.SfmService", PENDING)
