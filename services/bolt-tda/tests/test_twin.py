"""bolt-tda on a point cloud sampled from the digital twin (quality-sim), small enough for CI (~25 s).

The benchmark-35 twin (two girders, one 35-bolt web splice each, bolt 17 of the first missing), both web
splices seen from both faces at close range: each region then holds two parallel cover plates (the head side
and the nut side 36 mm behind), the case where the front face and its orientation used to be wrong.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
import pytest

pytest.importorskip("bridgeinspect.quality_sim")

from twin_clouds import TwinConnection, analyse, score, twin_connections  # noqa: E402

from bridgeinspect.bolt_tda.connections import analyse_connection  # noqa: E402

if TYPE_CHECKING:
    from bridgeinspect.quality_sim.twin.bridges import Bridge


@pytest.fixture(scope="module")
def twin() -> tuple[Bridge, list[TwinConnection]]:
    from bridgeinspect.quality_sim.pointclouds import sample_point_cloud
    from bridgeinspect.quality_sim.render.cameras import camera_from_preset, look_at
    from bridgeinspect.quality_sim.twin.bridges import build_bridge, preset

    bridge = build_bridge(preset("benchmark-35"), 7)
    splices = [c for c in bridge.connections if c.kind == "web_splice"]
    poses = []
    for conn in splices:
        n = conn.normal / np.linalg.norm(conn.normal)
        for side, dist in ((1.0, 1.8), (-1.0, 1.2)):  # the head face and the nut face, three views each
            for dx, dz in ((-0.6, -0.4), (0.6, -0.4), (0.0, 0.4)):
                poses.append(look_at(conn.centre + side * dist * n + np.array([dx, 0.0, dz]), conn.centre))
    cam = camera_from_preset("generic", width=320, height=240)
    pc = sample_point_cloud(bridge, cam, poses, density=1 / 0.004**2, noise_m=0.001, outlier_fraction=0.005, seed=7,
                            max_range_m=8.0, min_views=2, element_ids={c.element_id for c in splices})
    conns = twin_connections(bridge, pc.points.astype(float), connection_ids={c.id for c in splices})
    return bridge, conns


def test_twin_web_splices_exact_missing_bolts_no_false_positives(twin) -> None:
    bridge, conns = twin
    assert len(conns) == 2 and sum(len(c.missing_centres) for c in conns) == 1
    for c in conns:
        r = analyse(c)
        tp, fp, seen_found, seen, errs = score(c, r)
        assert fp == 0, [h.position_enu for h in r.missing_bolts]
        assert seen_found == seen == len(c.missing_centres)  # the missing hole is seen, and found
        assert all(e < 0.005 for e in errs)
        # the head-side cover plate is the front face, its normal towards the heads
        assert float(r.plane_normal_enu @ c.box_axes[:, 2]) > 0.99
        assert len(r.present_bolts_enu) == 35 - len(c.missing_centres)


def test_twin_front_face_follows_the_plate_normal_hint(twin) -> None:
    _, conns = twin
    c = next(c for c in conns if len(c.missing_centres))
    n = c.box_axes[:, 2]
    # The hint reversed: the outermost sheet along it is the nut-side cover plate, analysed from that side.
    opts = dataclasses.replace(c.options, plate_normal_hint=tuple(-n))
    r = analyse_connection(c.points, connection_id=c.connection_id, options=opts)
    assert float(r.plane_normal_enu @ n) < -0.99
    assert len(r.missing_bolts) == 1
    d = r.missing_bolts[0].position_enu - c.missing_centres[0]
    assert np.linalg.norm(d - (d @ n) * n) < 0.005  # the same hole, seen through the far plate
    assert -0.045 < d @ n < -0.03  # on the nut-side face
    # Without a hint the dominant plane decides, and the normal points away from the other sheet.
    r0 = analyse_connection(c.points, connection_id=c.connection_id,
                            options=dataclasses.replace(c.options, plate_normal_hint=None))
    assert len(r0.missing_bolts) == 1
    d0 = r0.missing_bolts[0].position_enu - c.missing_centres[0]
    assert np.linalg.norm(d0 - (d0 @ n) * n) < 0.005
