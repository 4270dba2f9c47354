"""Contract of the quality-sim service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from bridgeinspect.quality_sim.v1 import quality_sim_pb2
from tests.contract import harness

PENDING = {"EvaluatePlan": "quality evaluation"}


def test_quality_sim_contract(start_service, channel_to) -> None:
    proc = start_service("quality-sim", "quality_sim")
    harness.run_contract(proc, channel_to(proc), quality_sim_pb2, "bridgeinspect.quality_sim.v1.QualitySimService", PENDING)
