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


def test_frame_along_polygon_centres_on_it_and_heads_along_its_longest_edge() -> None:
    site = LocalFrame(-33.8166, 150.8710, 30.0, 30.0)
    # A 120 m x 12 m outline whose long side runs at heading 30 degrees, centred 40 m east of the site origin.
    half = np.array([[-60.0, -6.0, 0.0], [60.0, -6.0, 0.0], [60.0, 6.0, 0.0], [-60.0, 6.0, 0.0]])
    enu = half @ site.bridge_to_enu().T + [40.0, 0.0, 0.0]
    frame = LocalFrame.along_polygon(site.enu_to_geodetic(enu), 30.0)
    # Either long side may win the tie; north at the centroid turns 0.0002 degrees from north at the site.
    assert min(abs(frame.heading_deg - 30.0), abs(frame.heading_deg - 210.0)) < 1e-3
    assert np.allclose(site.geodetic_to_enu([[frame.latitude_deg, frame.longitude_deg, 30.0]])[0, :2], [40.0, 0.0],
                       atol=1e-3)
    assert np.allclose(frame.bridge_to_enu(), heading_rotation(frame.heading_deg))


def test_frame_from_geo_reference_keeps_origin_and_heading() -> None:
    from bridgeinspect.common.v1 import common_pb2

    ref = common_pb2.GeoReference(origin=common_pb2.GeoPoint(latitude_deg=-33.8, longitude_deg=150.9, altitude_m=12.5),
                                  heading_deg=375.0)
    assert LocalFrame.from_geo_reference(ref) == LocalFrame(-33.8, 150.9, 12.5, 375.0)
    assert LocalFrame.from_geo_point(ref.origin) == LocalFrame(-33.8, 150.9, 12.5, 90.0)
