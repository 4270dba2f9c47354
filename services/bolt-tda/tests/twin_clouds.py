"""Point clouds sampled from the project's digital twin (services/quality-sim) and their ground truth.

Shared by tests/test_twin.py and bench/twin_study.py. Regions are built exactly as the pipeline builds them:
quality-sim's ``connection_regions`` (oriented ``connection_box`` per connection, plate normal, bolt diameter)
through bolt-tda's own ``build_regions`` (box grown by the default 20 mm crop margin) and
``connection_options`` (hole range d + 1 .. d + 4 mm, the plate normal as the front-face hint).

**Seen hole** (the rule the scores use): a missing bolt's hole is seen when its rim is closed on the head-side
face of its connection: in the connection box's frame (origin on that face, normal towards the heads), the
cloud points within 3 mm of the face and 1-12 mm outside the hole's edge fill every one of 12 30-degree
sectors round the hole with at least 2 points; or, the same on the nut-side face (the head-side centre moved
back along the bolt axis by the grip), when only that face is seen: the hole through all the plates is then
seen from behind. A hole with its rim cut by the edge of the views is not counted in the recall (a detection
of it still counts as correct). A detection is correct when it lies within 5 mm (3D) of a missing bolt's hole
centre on the face it was seen from: the head-side centre (``Bolt.centre``), or the nut-side one for a region
analysed from the nut side.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from bridgeinspect.bolt_tda.connections import AnalysisOptions, ConnectionResult, analyse_connection
from bridgeinspect.bolt_tda.requests import build_regions, connection_options
from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2

if TYPE_CHECKING:
    from bridgeinspect.quality_sim.twin.bridges import Bridge

MATCH_M = 0.005
SEEN_FACE_M = 0.003
SEEN_RING_M = (0.001, 0.012)
SEEN_SECTORS = 12
SEEN_MIN_PER_SECTOR = 2


@dataclass
class TwinConnection:
    """One connection's region cloud, options and ground truth (ENU metres)."""

    connection_id: str
    kind: str
    points: np.ndarray
    options: AnalysisOptions
    missing_centres: np.ndarray  # (k, 3) every missing bolt of the connection, head-side face
    seen: np.ndarray  # (k,) whether each missing bolt's hole is seen (module docstring)
    nut_side_centres: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (k, 3) on the nut-side face
    box_axes: np.ndarray = field(default_factory=lambda: np.eye(3))


def hole_seen(points: np.ndarray, centre: np.ndarray, axes: np.ndarray, hole_radius_m: float) -> bool:
    """Whether the hole at ``centre`` (axes: columns u, v, normal towards the heads) is seen (module rule)."""
    local = (points - centre) @ axes
    r = np.hypot(local[:, 0], local[:, 1])
    ring = (np.abs(local[:, 2]) <= SEEN_FACE_M) & (r >= hole_radius_m + SEEN_RING_M[0]) & (r <= hole_radius_m + SEEN_RING_M[1])
    if not ring.any():
        return False
    sector = (np.floor((np.arctan2(local[ring, 1], local[ring, 0]) + np.pi) / (2 * np.pi / SEEN_SECTORS))).astype(int)
    counts = np.bincount(np.clip(sector, 0, SEEN_SECTORS - 1), minlength=SEEN_SECTORS)
    return bool((counts >= SEEN_MIN_PER_SECTOR).all())


def twin_connections(bridge: Bridge, points: np.ndarray, *, connection_ids: set[int] | None = None,
                     base: AnalysisOptions | None = None, min_points: int = 1) -> list[TwinConnection]:
    """The twin's connections as the pipeline analyses them (regions with at least ``min_points`` points)."""
    from bridgeinspect.quality_sim.responses import connection_regions
    from bridgeinspect.quality_sim.twin.connections import BOLT_SIZES, connection_box

    pts = np.asarray(points, float)
    regions_pb = connection_regions(bridge)
    req = bolt_tda_pb2.FindMissingBoltsRequest()
    regions, _ = build_regions(pts, regions_pb, [])
    out = []
    for conn, region in zip(bridge.connections, regions, strict=True):
        if connection_ids is not None and conn.id not in connection_ids:
            continue
        if len(region.points) < min_points:
            continue
        box = connection_box(conn, bridge.bolts)
        miss = [bridge.bolts[i] for i in conn.bolt_ids if not bridge.bolts[i].present]
        centres = np.array([b.centre for b in miss], float).reshape(-1, 3)
        back = np.array([b.centre - b.axis / np.linalg.norm(b.axis) * b.grip for b in miss], float).reshape(-1, 3)
        seen = np.array([hole_seen(region.points, b.centre, box.axes, BOLT_SIZES[b.size].hole_diameter / 2)
                         or hole_seen(region.points, q, box.axes, BOLT_SIZES[b.size].hole_diameter / 2)
                         for b, q in zip(miss, back, strict=True)], bool)
        out.append(TwinConnection(region.connection_id, conn.kind, region.points,
                                  connection_options(base or AnalysisOptions(), req, region.source),
                                  centres, seen, nut_side_centres=back, box_axes=box.axes))
    return out


def score(conn: TwinConnection, result: ConnectionResult) -> tuple[int, int, int, int, list[float]]:
    """Greedy matching within 5 mm: (correct detections, false positives, seen holes found, seen holes,
    position errors in metres)."""
    found = np.array([h.position_enu for h in result.missing_bolts], float).reshape(-1, 3)
    used = np.zeros(len(conn.missing_centres), bool)
    tp = fp = 0
    errs: list[float] = []
    for f in found:
        d = np.linalg.norm(conn.missing_centres - f, axis=1) if len(conn.missing_centres) else np.zeros(0)
        if len(conn.nut_side_centres):
            d = np.minimum(d, np.linalg.norm(conn.nut_side_centres - f, axis=1))
        d[used] = np.inf
        if len(d) and d.min() <= MATCH_M:
            used[int(np.argmin(d))] = True
            tp += 1
            errs.append(float(d.min()))
        else:
            fp += 1
    return tp, fp, int((conn.seen & used).sum()), int(conn.seen.sum()), errs


def analyse(conn: TwinConnection) -> ConnectionResult:
    """One twin connection through the library, with the pipeline's per-connection options."""
    return analyse_connection(conn.points, connection_id=conn.connection_id, options=conn.options)
