"""Contract of the bolt-tda service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from tests.contract import harness

PENDING = {"FindMissingBolts": "persistent homology"}


def test_bolt_tda_contract(start_service, channel_to) -> None:
    proc = start_service("bolt-tda", "bolt_tda")
    harness.run_contract(proc, channel_to(proc), bolt_tda_pb2, "bridgeinspect.bolt_tda.v1.BoltTdaService", PENDING)
