"""Contract of the planner service: health, reflection, validation, operations, metrics, SIGTERM; and PlanFlight
end to end through the real service process on real MinIO and Zenoh (seed 002 project 1, bad input)."""

from __future__ import annotations

import io
import json
import uuid
import zipfile
from typing import Any

import grpc
import numpy as np
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.planner.v1 import planner_pb2
from tests.contract import harness

SERVICE_NAME = "bridgeinspect.planner.v1.PlannerService"
PENDING: dict[str, str] = {}  # PlanFlight is built (issue 4)
FRAME = LocalFrame(-33.8166, 150.8710, 30.0, 90.0)


def test_planner_contract(start_service, channel_to) -> None:
    proc = start_service("planner", "planner")
    harness.run_contract(proc, channel_to(proc), planner_pb2, SERVICE_NAME, PENDING)


def _poly(uv: list[tuple[float, float]]) -> common_pb2.GeoPolygon:
    llh = FRAME.enu_to_geodetic(np.array([[u, v, 0.0] for u, v in uv]))
    return common_pb2.GeoPolygon(vertices=[common_pb2.GeoPoint(latitude_deg=a, longitude_deg=b, altitude_m=c)
                                           for a, b, c in llh])


def project1(**options: Any) -> planner_pb2.PlanFlightRequest:
    geo = domain_pb2.BridgeGeometry(
        region=_poly([(0, -3), (36, -3), (36, 3), (0, 3)]), deck_top_height_m=6.8, deck_bottom_height_m=4.5,
        piers=[_poly([(x - 0.8, -2.7), (x + 0.8, -2.7), (x + 0.8, 2.7), (x - 0.8, 2.7)]) for x in (12, 24)],
        georeference=common_pb2.GeoReference(origin=common_pb2.GeoPoint(latitude_deg=FRAME.latitude_deg,
                                             longitude_deg=FRAME.longitude_deg, altitude_m=30.0), heading_deg=90.0),
        ground_altitude_m=30.0)
    return planner_pb2.PlanFlightRequest(inspection=harness.GOOD_INSPECTION, request_id=str(uuid.uuid4()),
                                         geometry=geo, options=planner_pb2.PlanFlightOptions(**options))


def _wait(channel: grpc.Channel, op: lro.Operation) -> lro.Operation:
    ops = operations_grpc_pb2.OperationsStub(channel)
    for _ in range(120):
        # Core's wait returns only when the operation changes: a stretch without progress outlives the deadline,
        # so a timed-out wait falls back to reading the operation.
        req = lro.WaitOperationRequest(name=op.name)
        req.timeout.FromSeconds(10)
        try:
            op = ops.WaitOperation(req, timeout=30)
        except grpc.RpcError as err:
            if err.code() != grpc.StatusCode.DEADLINE_EXCEEDED:
                raise
            op = ops.GetOperation(lro.GetOperationRequest(name=op.name), timeout=30)
        if op.done:
            return op
    raise AssertionError("operation did not finish")


def test_plan_flight_project1_end_to_end(start_service, channel_to, store) -> None:
    proc = start_service("planner", "planner")
    channel = channel_to(proc)
    op = _wait(channel, harness.call(channel, SERVICE_NAME, "PlanFlight", project1()))
    assert op.HasField("response"), op.error
    resp = planner_pb2.PlanFlightResponse()
    op.response.Unpack(resp)
    plan = resp.plan
    assert plan.totals.waypoint_count == len(plan.waypoints) > 500
    assert plan.totals.battery_count == len(plan.missions) >= 4
    assert {m.surface for m in plan.missions} == {1, 2, 3, 4}
    usable = 17 * 60
    for m in plan.missions:
        assert m.flight_duration.seconds <= usable and m.line_of_sight_angle_deg <= 45 + 1e-6
    w0 = plan.waypoints[0]
    assert abs(w0.position.latitude_deg - FRAME.latitude_deg) < 1e-3 and w0.gimbal_pitch_deg == -90
    assert abs(w0.height_agl_m - 11.8) < 1e-6  # deck top 6.8 m + top offset 5 m
    top = next(c for c in resp.coverage if c.surface == domain_pb2.CAPTURE_SURFACE_TOP)
    assert abs(top.gsd_mm_per_px - 5000 / 3648) < 1e-6 and abs(top.waypoint_spacing_m - 1.25) < 1e-9
    bottom = next(c for c in resp.coverage if c.surface == 2)
    assert bottom.removed_by_obstacles > 0 and any("gimbal limit" in w for w in resp.warnings)
    doc = json.loads(store.get_bytes(resp.plan_json.key))
    assert len(doc["waypoints"]) == plan.totals.waypoint_count
    gj = json.loads(store.get_bytes(resp.geojson.key))
    assert sum(f["properties"]["kind"] == "waypoint" for f in gj["features"]) == len(plan.waypoints)
    with zipfile.ZipFile(io.BytesIO(store.get_bytes(resp.qgc_plan.key))) as z:
        assert len(z.namelist()) == len(plan.missions)
        items = json.loads(z.read(z.namelist()[0]))["mission"]["items"]
        assert items[0]["command"] == 22 and items[-1]["command"] == 20
    for ref in (resp.kml, resp.litchi_csv, resp.dji_wpml, resp.plan_view_png, resp.plan_3d_png):
        assert ref.size_bytes > 0
    assert store.get_bytes(resp.plan_view_png.key)[:4] == b"\x89PNG"


def test_plan_flight_bad_input_names_field(start_service, channel_to) -> None:
    proc = start_service("planner", "planner")
    channel = channel_to(proc)
    bow = project1()
    bow.geometry.region.CopyFrom(_poly([(0, -3), (36, 3), (36, -3), (0, 3)]))  # self-intersecting
    concave = project1()
    concave.geometry.region.CopyFrom(_poly([(0, -3), (36, -3), (36, 3), (18, 0), (0, 3)]))
    outside = project1()
    outside.geometry.piers[0].CopyFrom(_poly([(50, 0), (51, 0), (51, 1)]))
    cases = [
        (bow, "geometry.region", "self-intersecting"),
        (concave, "geometry.region", "convex"),
        (outside, "geometry.piers[0]", "inside"),
        (project1(front_overlap=0.99), "options.front_overlap", "[0, 0.95]"),
        (project1(side_offset_m=-1), "options.side_offset_m", "positive"),
        (project1(target_gsd_mm_per_px=0.2), "options.target_gsd_mm_per_px", "min_offset_m"),
    ]
    swapped = project1()
    swapped.geometry.deck_bottom_height_m = 9.0
    cases.append((swapped, "geometry.deck_bottom_height_m", "below"))
    nan = project1()
    nan.geometry.region.vertices[1].latitude_deg = float("nan")
    cases.append((nan, "geometry.region.vertices[1]", "finite"))
    for req, field, words in cases:
        info, fields, message = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, harness.call, channel,
                                                     SERVICE_NAME, "PlanFlight", req)
        assert field in fields and words in message, (field, fields, message)
    info, _, _ = harness.expect_error(grpc.StatusCode.FAILED_PRECONDITION, harness.call, channel, SERVICE_NAME,
                                      "PlanFlight", project1(optimize=True))
    assert info.reason == "QUALITY_SIM_NOT_CONFIGURED"


def test_plan_flight_optimize_against_real_quality_sim(start_service, channel_to, store) -> None:
    """Closed-loop repair over gRPC: planner -> a real quality-sim process's EvaluatePlan, on a small bridge
    (16 x 6 m, one pier) against its 20-element block model."""
    import json as _json

    from bridgeinspect.quality_sim.v1 import quality_sim_pb2

    qs = start_service("quality-sim", "quality_sim")
    proc = start_service("planner", "planner", BRIDGEINSPECT_QUALITY_SIM_TARGET=qs.address)
    channel = channel_to(proc)
    req = project1(optimize=True, skip_exports=True, optimize_options=planner_pb2.OptimizeOptions(
        evaluation=quality_sim_pb2.EvaluatePlanOptions(target_element_count=20, ray_grid_columns=96)))
    req.geometry.region.CopyFrom(_poly([(0, -3), (16, -3), (16, 3), (0, 3)]))
    del req.geometry.piers[:]
    req.geometry.piers.append(_poly([(7.2, -2.7), (8.8, -2.7), (8.8, 2.7), (7.2, 2.7)]))
    op = _wait(channel, harness.call(channel, SERVICE_NAME, "PlanFlight", req))
    assert op.HasField("response"), op.error
    resp = planner_pb2.PlanFlightResponse()
    op.response.Unpack(resp)
    o = resp.optimization
    before, after = o.summary_before, o.summary_after
    assert o.stop_reason == planner_pb2.OPTIMIZE_STOP_REASON_ALL_SATISFIED, o.unsatisfied_element_ids
    assert o.iterations >= 1 and before.element_count == after.element_count >= 15 and not o.unsatisfied_element_ids
    vis = lambda s: next(c.count for c in s.metrics[0].classes if c.quality_class == 3)  # noqa: E731
    assert vis(after) >= vis(before)
    for s in (before, after):
        assert [m.metric for m in s.metrics] == [1, 2, 3]
        for m in s.metrics:
            assert sum(c.count for c in m.classes) == m.element_count
    added = [w for w in resp.plan.waypoints if w.added_by_optimizer]
    assert len(added) == o.added_waypoint_count == len(o.changed_waypoint_indices)
    # Coverage repair aims each viewpoint at an element; connectivity repair's tie photos are transitions.
    ties = [w for w in added if not w.target_element_id]
    assert len(ties) == o.tie_photo_count and all(w.transition and w.take_photo for w in ties)
    assert (o.added_flight_time.seconds > 0) == (o.added_waypoint_count > 0)
    # Connectivity measured before and after the tie photos (issue #15); a weak side -> soffit link is tied.
    assert o.connectivity_before and o.connectivity_after
    share = lambda links, a, b: next((x.shared_percent for x in links if (x.group_a, x.group_b) == (a, b)), None)  # noqa: E731
    side_soffit = share(o.connectivity_before, "right-1", "bottom-1")
    assert side_soffit is not None and side_soffit < 20 and o.tie_photo_count > 0
    assert share(o.connectivity_after, "right-1", "bottom-1") > side_soffit
    # Only faces turned away from each other may stay untied (the deck's two sides; its top and soffit).
    assert set(o.unbridged_links) <= {"left-1 -> right-1", "top-1 -> bottom-1"}, o.unbridged_links
    final = _json.loads(store.get_bytes(o.final_evaluation.key))
    inspection = [e for e in final["elements"] if e["in_roi"]]
    assert inspection and all(e["visibility_class_name"] == "satisfactory" for e in inspection), \
        [(e["element_id"], e["observations"]) for e in inspection if e["visibility_class_name"] != "satisfactory"]
    assert final["summary"]["frame_count"] == sum(w.take_photo for w in resp.plan.waypoints)
    print("optimize:", o.stop_reason, o.iterations, "iterations, +", o.added_waypoint_count, "waypoints, +",
          o.added_flight_time.seconds, "s;", "before vis/res/ori satisfactory",
          [next(c.count for c in m.classes if c.quality_class == 3) for m in before.metrics], "after",
          [next(c.count for c in m.classes if c.quality_class == 3) for m in after.metrics], "; ties", o.tie_photo_count,
          [(x.group_a, x.group_b, round(x.shared_percent, 1)) for x in o.connectivity_after if x.kind != 2])
