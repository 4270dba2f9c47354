"""Contract of the mapper service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from bridgeinspect.mapper.v1 import mapper_pb2
from tests.contract import harness

PENDING = {"LocateObjects": "intersection", "MapDetections": "spatial mapping", "RenderOrthoview": "orthoview", "SegmentComponents": "component recognition"}


def test_mapper_contract(start_service, channel_to) -> None:
    proc = start_service("mapper", "mapper")
    harness.run_contract(proc, channel_to(proc), mapper_pb2, "bridgeinspect.mapper.v1.MapperService", PENDING)
