"""SimulateCapture's plan_share (issue #15): spans along the bridge axis and missions of a flight plan, on plain
arrays and on the planner's plan of the project-1 twin (three 12 m spans), and the request rules."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from test_evaluate_plan_service import INSPECTION, SPEC, twin_plan

from bridgeinspect.common.v1 import domain_pb2
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.validation import Violations
from bridgeinspect.quality_sim import operations, planshare, requests
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb


def test_spans_are_open_at_the_bridge_ends_and_widen_by_the_margin() -> None:
    edges = planshare.span_edges([12.0, 12.0, 12.0])
    assert edges.tolist() == [0.0, 12.0, 24.0, 36.0]
    u = np.array([-3.0, 0.0, 11.9, 12.5, 23.0, 30.0, 38.0])
    assert planshare.over_spans(u, edges, [1]).tolist() == [True, True, True, False, False, False, False]
    assert planshare.over_spans(u, edges, [3]).tolist() == [False, False, False, False, False, True, True]
    assert planshare.over_spans(u, edges, [2], margin_m=1.0).tolist() == [False, False, True, True, True, False, False]
    m = planshare.share_mask(u, ["a", "b", "a", "b", "a", "b", "a"], edges, spans=[1, 3], mission_ids=["a"])
    assert m.tolist() == [True, False, True, False, False, False, True]
    assert planshare.share_mask(u, ["a"] * 7, edges, spans=[], mission_ids=[]).all()


def test_one_span_of_the_planned_flight() -> None:
    _, fp = twin_plan()
    bridge = requests.twin_from(pb.TwinSource(spec=SPEC))
    photos = [w for w in fp.waypoints if w.take_photo]
    shares = [operations.plan_share(fp, bridge, pb.PlanShare(span_numbers=[s])) for s in (1, 2, 3)]
    counts = [sum(w.take_photo for w in s.waypoints) for s in shares]
    # Every photo waypoint in exactly one span (none lies on a pier line at this spacing), every mission in each.
    assert sum(counts) == len(photos) and all(c > 0 for c in counts)
    for s in shares:
        assert {w.mission_id for w in s.waypoints if w.take_photo} == {w.mission_id for w in photos}
        assert len(s.waypoints) == len(fp.waypoints)  # the path is kept; only the photos outside are off
    along = bridge.to_bridge_frame(np.array([[w.position_enu.x, w.position_enu.y, w.position_enu.z]
                                             for w in shares[1].waypoints if w.take_photo]))[:, 0]
    assert along.min() >= 12.0 and along.max() <= 24.0
    top = operations.plan_share(fp, bridge, pb.PlanShare(span_numbers=[1], mission_ids=["top-1"]))
    got = Counter(w.mission_id for w in top.waypoints if w.take_photo)
    assert set(got) == {"top-1"} and 0 < got["top-1"] < counts[0]
    by_surface = operations.plan_share(fp, bridge, pb.PlanShare(span_numbers=[1], surfaces=[domain_pb2.CAPTURE_SURFACE_TOP]))
    assert [w.take_photo for w in by_surface.waypoints] == [w.take_photo for w in top.waypoints]


def test_a_share_the_twin_or_plan_lacks_is_invalid() -> None:
    _, fp = twin_plan()
    bridge = requests.twin_from(pb.TwinSource(spec=SPEC))
    with pytest.raises(ServiceError, match="span_numbers"):
        operations.plan_share(fp, bridge, pb.PlanShare(span_numbers=[4]))
    with pytest.raises(ServiceError, match="mission_ids"):
        operations.plan_share(fp, bridge, pb.PlanShare(mission_ids=["top-9"]))


@pytest.mark.parametrize(("req", "field"), [
    (pb.SimulateCaptureRequest(options=pb.SimulateCaptureOptions(plan_share=pb.PlanShare(span_numbers=[1]))),
     "options.plan_share"),
    (pb.SimulateCaptureRequest(flight_plan={}, options=pb.SimulateCaptureOptions(plan_share=pb.PlanShare(span_numbers=[0]))),
     "options.plan_share.span_numbers"),
    (pb.SimulateCaptureRequest(flight_plan={}, options=pb.SimulateCaptureOptions(plan_share=pb.PlanShare(span_margin_m=-1))),
     "options.plan_share.span_margin_m"),
    (pb.SimulateCaptureRequest(flight_plan={}, options=pb.SimulateCaptureOptions(plan_share=pb.PlanShare(surfaces=[0]))),
     "options.plan_share.surfaces"),
])
def test_plan_share_rules_name_the_field(req: pb.SimulateCaptureRequest, field: str) -> None:
    req.inspection = INSPECTION
    req.twin.spec.CopyFrom(SPEC)
    v = Violations(service="quality-sim")
    requests.check_simulate_capture(req, v)
    assert field in [x.field for x in v.items]
