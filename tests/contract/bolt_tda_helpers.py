"""Shared helpers for tests that send synthetic bolted connections to bolt-tda."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from bridgeinspect.bolt_tda.synthetic import SyntheticConnection
from bridgeinspect.common.v1 import common_pb2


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
