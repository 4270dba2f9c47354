"""Shared helpers for tests that send synthetic bolted connections to bolt-tda."""

from __future__ import annotations

import uuid
from pathlib import Path

import grpc
import numpy as np
from google.longrunning import operations_proto_pb2 as lro
from scipy.spatial.transform import Rotation

from bridgeinspect.bolt_tda.pointcloud_io import write_ply
from bridgeinspect.bolt_tda.synthetic import SyntheticConnection, benchmark_connection
from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as pb
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.storage import ArtifactStore
from tests.contract import harness

SERVICE = "bridgeinspect.bolt_tda.v1.BoltTdaService"


def plate_box(conn: SyntheticConnection, offset: np.ndarray | None = None, depth_m: float = 0.04) -> common_pb2.BoundingBox3D:
    """The plate's oriented box in ENU from a synthetic connection's pose, optionally shifted."""
    w, h, _ = conn.plate_size_m
    x, y, z, qw = Rotation.from_matrix(conn.plate_rotation).as_quat()
    c = conn.plate_origin + (offset if offset is not None else 0.0)
    return common_pb2.BoundingBox3D(
        centre=common_pb2.Vector3(x=c[0], y=c[1], z=c[2]),
        half_extents_m=common_pb2.Vector3(x=w / 2, y=h / 2, z=depth_m),
        rotation=common_pb2.Quaternion(w=qw, x=x, y=y, z=z),
    )


def upload_copies(store: ArtifactStore, tmp_path: Path, copies: int, name: str,
                  ) -> tuple[common_pb2.ArtifactRef, list[domain_pb2.ConnectionRegion]]:
    """`copies` benchmark connections 2 m apart in one stored PLY, with their regions (c-00, c-01, ...)."""
    conn = benchmark_connection()
    clouds, regions = [], []
    for i in range(copies):
        offset = np.array([2.0 * i, 0.0, 0.0])
        clouds.append(conn.points + offset)
        regions.append(domain_pb2.ConnectionRegion(connection_id=f"c-{i:02d}", region=plate_box(conn, offset)))
    path = tmp_path / f"{name}.ply"
    write_ply(path, np.concatenate(clouds))
    return store.put_file(path, f"inputs/{name}.ply", media_type="application/vnd.ply", role="point_cloud"), regions


def start_find(channel: grpc.Channel, ref: common_pb2.ArtifactRef, regions: list[domain_pb2.ConnectionRegion],
               ) -> lro.Operation:
    """FindMissingBolts on one worker process (so an operation takes long enough to be caught running)."""
    return harness.call(channel, SERVICE, "FindMissingBolts", pb.FindMissingBoltsRequest(
        inspection=harness.GOOD_INSPECTION, request_id=str(uuid.uuid4()), point_cloud=ref, connections=regions,
        options=pb.FindMissingBoltsOptions(workers=1)))
