"""Local ENU <-> WGS84 against independent facts."""

from __future__ import annotations

import numpy as np

from bridgeinspect.core.geodesy import LocalFrame, heading_rotation


def test_round_trip_and_known_distances() -> None:
    frame = LocalFrame(-33.8166, 150.8710, 30.0)
    enu = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [0.0, 1000.0, 5.0], [-2500.0, 300.0, -10.0]])
    llh = frame.enu_to_geodetic(enu)
    assert np.allclose(llh[0], [-33.8166, 150.8710, 30.0], atol=1e-9)
    assert np.allclose(frame.geodetic_to_enu(llh), enu, atol=1e-6)
    # 1 km north at this latitude is about 1/110.9 km of a degree of latitude (WGS84 meridian arc).
    assert abs((llh[2, 0] - llh[0, 0]) * 110_900 - 1000.0) < 2.0
    # East moves longitude only; the height of a point 100 m east on the tangent plane rises by ~0.8 mm.
    assert abs(llh[1, 0] - llh[0, 0]) < 1e-6 and 0.0 < llh[1, 2] - 30.0 < 0.002


def test_heading_rotation_points_bridge_axis_along_heading() -> None:
    assert np.allclose(heading_rotation(90.0) @ [1, 0, 0], [1, 0, 0])
    assert np.allclose(heading_rotation(0.0) @ [1, 0, 0], [0, 1, 0])
