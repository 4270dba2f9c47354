"""Contract of the reporter service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from bridgeinspect.reporter.v1 import reporter_pb2
from tests.contract import harness

PENDING = {"BuildReport": "reports"}


def test_reporter_contract(start_service, channel_to) -> None:
    proc = start_service("reporter", "reporter")
    harness.run_contract(proc, channel_to(proc), reporter_pb2, "bridgeinspect.reporter.v1.ReporterService", PENDING)
