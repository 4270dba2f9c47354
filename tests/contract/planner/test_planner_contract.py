"""Contract of the planner service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from bridgeinspect.planner.v1 import planner_pb2
from tests.contract import harness

PENDING = {"PlanFlight": "flight planning"}


def test_planner_contract(start_service, channel_to) -> None:
    proc = start_service("planner", "planner")
    harness.run_contract(proc, channel_to(proc), planner_pb2, "bridgeinspect.planner.v1.PlannerService", PENDING)
