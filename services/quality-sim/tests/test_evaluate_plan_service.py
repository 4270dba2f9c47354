"""EvaluatePlan's gRPC layer without a process: flight-plan waypoints -> camera poses (the planner's convention),
the twin's BridgeGeometry (which PlanFlight accepts), request validation naming fields, and the handler with a
stand-in operation context."""

from __future__ import annotations

import json
from functools import lru_cache

import grpc
import numpy as np
import pytest
from fake_context import Ctx

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.validation import Violations
from bridgeinspect.planner import requests as planner_requests
from bridgeinspect.planner import responses
from bridgeinspect.planner.plan import make_plan
from bridgeinspect.planner.plan import world_to_camera as planner_world_to_camera
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim import evaluation as ev
from bridgeinspect.quality_sim import operations, requests, viewpoints
from bridgeinspect.quality_sim import responses as qs_responses
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb

SPEC = pb.TwinSpec(preset=pb.TWIN_PRESET_SEED002_PROJECT_1)
INSPECTION = "tenants/t1/bridges/b1/inspections/i1"


@lru_cache(maxsize=1)
def twin_plan() -> tuple[object, object]:
    """PlanFlight's plan over the project-1 twin's geometry (pure functions)."""
    geo = qs_responses.twin_geometry(requests.twin_from(pb.TwinSource(spec=SPEC)))
    req = planner_pb2.PlanFlightRequest(inspection=INSPECTION, geometry=geo)
    params, frame, region, ops, home = planner_requests.checked(req)
    plan = make_plan(region, params, frame, operators=ops, home=home)
    return geo, responses.flight_plan(plan, geo)


def test_waypoint_pose_matches_planner_convention() -> None:
    rng = np.random.default_rng(1)
    for h, p in zip(rng.uniform(0, 360, 20), rng.uniform(-90, 90, 20), strict=True):
        assert np.allclose(viewpoints.world_to_camera(h, p), planner_world_to_camera(h, p))
    _, fp = twin_plan()
    w = next(w for w in fp.waypoints if w.take_photo and w.gimbal_pitch_deg == -90)
    pose = viewpoints.waypoint_pose(w)
    assert np.allclose(pose.centre, [w.position_enu.x, w.position_enu.y, w.position_enu.z])
    assert np.allclose(pose.R[2], [0, 0, -1], atol=1e-9)  # nadir: the optical axis points down
    vp = viewpoints.plan_viewpoints(fp)  # SimulateCapture's and SamplePointCloud's poses of a plan
    assert np.allclose(vp.poses[vp.ids.index(str(w.index))].R, pose.R)


def test_twin_geometry_is_table2_and_planner_accepts_it() -> None:
    geo, fp = twin_plan()
    assert geo.deck_top_height_m == pytest.approx(6.8) and geo.deck_bottom_height_m == pytest.approx(4.5)
    frame = LocalFrame.from_geo_reference(geo.georeference)
    region = viewpoints.polygon_enu(geo.region, frame)
    assert np.allclose(region, [[0, -3], [36, -3], [36, 3], [0, 3]], atol=1e-3)  # heading 90: bridge x = east
    piers = [viewpoints.polygon_enu(p, frame) for p in geo.piers]
    assert len(piers) == 2 and np.allclose([p[:, 0].mean() for p in piers], [12, 24], atol=1e-3)
    assert all(np.abs(p[:, 1]).max() < 3 for p in piers)  # inside the region (the planner's rule)
    assert len(fp.waypoints) > 500 and {m.surface for m in fp.missions} == {1, 2, 3, 4}
    assert abs(fp.waypoints[0].height_agl_m - 11.8) < 1e-6  # deck top 6.8 m + 5 m top offset


def _violations(req: pb.EvaluatePlanRequest) -> list[str]:
    v = Violations("quality-sim")
    requests.check_evaluate_plan(req, v)
    return [f"{x.field}: {x.description}" for x in v.items]


def test_evaluate_plan_validation_names_fields() -> None:
    _, fp = twin_plan()
    assert _violations(pb.EvaluatePlanRequest(flight_plan=fp)) == []
    assert any(x.startswith("viewpoints:") for x in _violations(pb.EvaluatePlanRequest()))
    bad = pb.EvaluatePlanRequest(flight_plan=fp)
    t = bad.options.thresholds
    t.visibility_acceptable_min_observations, t.visibility_satisfactory_min_observations = 9, 4
    t.resolution_satisfactory_max_mm_per_px = 12.0  # above the default acceptable 10
    t.orientation_acceptable_max_deg = -1
    bad.options.target_element_count, bad.options.min_visible_pixels, bad.options.ray_grid_columns = -1, -5, -2
    got = "\n".join(_violations(bad))
    for field in ("options.thresholds.orientation_acceptable_max_deg", "options.target_element_count",
                  "options.min_visible_pixels", "options.ray_grid_columns"):
        assert field in got, got
    t.orientation_acceptable_max_deg = 0
    got = "\n".join(_violations(bad))
    assert "options.thresholds.visibility_acceptable_min_observations: must not exceed" in got
    assert "options.thresholds.resolution_satisfactory_max_mm_per_px: must not exceed" in got
    bare = pb.EvaluatePlanRequest(viewpoint_list=pb.EvaluatePlanRequest().viewpoint_list)
    bare.viewpoint_list.SetInParent()
    got = "\n".join(_violations(bare))
    assert "viewpoint_list.viewpoints" in got and "prior_model: required" in got
    geo = pb.EvaluatePlanRequest(flight_plan=fp)
    geo.prior_model.block_model_geometry.CopyFrom(fp.geometry)
    geo.prior_model.block_model_geometry.deck_bottom_height_m = 9
    assert any(x.startswith("prior_model.block_model_geometry.deck_bottom_height_m") for x in _violations(geo))
    mesh = pb.EvaluatePlanRequest(flight_plan=fp, prior_model=pb.PriorModel(mesh=common_pb2.ArtifactRef(key="a/b.stl")))
    assert any(x.startswith("prior_model.mesh.key") for x in _violations(mesh))


def test_evaluate_plan_handler_twin_elements_table4() -> None:
    _, fp = twin_plan()
    req = pb.EvaluatePlanRequest(inspection=INSPECTION, flight_plan=fp, prior_model=pb.PriorModel(twin=pb.TwinSource(spec=SPEC)))
    req.options.element_split = pb.ELEMENT_SPLIT_MODEL_ELEMENTS
    req.options.skip_renders = True
    ctx = Ctx(pb.EvaluatePlanMetadata())
    resp = operations.evaluate_plan(ctx, req)  # type: ignore[arg-type]
    s = resp.summary
    assert s.element_count == len(resp.elements) == 45 and s.region_of_interest_element_count == 42
    assert s.frame_count == sum(w.take_photo for w in fp.waypoints) == ctx.metadata.frames_total == ctx.metadata.frames_done
    vis = {c.quality_class: c.count for c in s.metrics[0].classes}
    assert vis[pb.QUALITY_CLASS_SATISFACTORY] >= 43  # the paper: 43 of 45
    for m in s.metrics:
        assert sum(c.count for c in m.classes) == m.element_count
    outside = {e.element_id for e in resp.elements if not e.in_region_of_interest}
    assert outside == {"ground", "abutment1", "abutment2"}
    deck = next(e for e in resp.elements if e.element_id == "deck")
    assert deck.component_type == domain_pb2.COMPONENT_TYPE_DECK and deck.best_resolution_mm_per_px < 5
    assert {"evaluation.json", "evaluation_elements.csv", "evaluation_elements.ply"} <= set(ctx.files) and not resp.renders
    assert any(stage == "cast" and total == s.frame_count for stage, _, _, total in ctx.progress_calls)
    doc = json.loads(ctx.files["evaluation.json"][1])
    assert doc["summary"]["visibility"]["element_count"] == 45
    # Connectivity (issue #15): one link per consecutive mission pair, per other mission pair seeing common
    # surface (the top with the right side, flown after the left one), and per neighbouring row pair.
    photos = [w for w in fp.waypoints if w.take_photo]
    missions = list(dict.fromkeys(w.mission_id for w in photos))
    rows = sum(len({w.row for w in photos if w.mission_id == m}) - 1 for m in missions)
    links = list(resp.connectivity)
    others = [x for x in links if x.kind == pb.LINK_KIND_OTHER_MISSIONS]
    assert len(links) == len(missions) - 1 + len(others) + rows
    assert 1 <= len(others) <= len(missions) * (len(missions) - 1) // 2 - (len(missions) - 1)
    assert ("top-1", "right-1") in {(x.group_a, x.group_b) for x in others}
    assert [x.kind for x in links[: len(missions) - 1]] == [pb.LINK_KIND_CONSECUTIVE_MISSIONS] * (len(missions) - 1)
    assert all(0 <= x.shared_percent <= 100 and x.shared_area_m2 <= x.smaller_area_m2 + 1e-9 for x in links)
    lines = [x for x in links if x.kind == pb.LINK_KIND_NEIGHBOURING_LINES]
    assert lines and all(x.shared_percent > 10 and x.frame_pairs > 0 for x in lines)  # rows overlap sideways


def test_evaluate_plan_without_geometry_or_prior_is_invalid() -> None:
    _, fp = twin_plan()
    plan = type(fp)()
    plan.CopyFrom(fp)
    plan.ClearField("geometry")
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2

    req = quality_sim_pb2.EvaluatePlanRequest(flight_plan=plan)
    assert any(x.startswith("prior_model: required") for x in _violations(req))
    with pytest.raises(ServiceError) as err:
        operations._prior_model(Ctx(pb.EvaluatePlanMetadata()), req, None, None)  # type: ignore[arg-type]
    assert err.value.code == grpc.StatusCode.INVALID_ARGUMENT


def test_block_model_of_geometry_matches_library() -> None:
    geo, _ = twin_plan()
    m = viewpoints.block_model_of(geo)
    assert m.element_ids == ["deck", "pier-1", "pier-2", "ground"]
    deck = m.vertices[m.faces[m.face_element == 0]].reshape(-1, 3)
    assert deck[:, 2].min() == pytest.approx(4.5) and deck[:, 2].max() == pytest.approx(6.8)
    assert ev.split_target_count(m, 12).element_ids


def test_generate_twin_summary_carries_the_planner_geometry() -> None:
    ctx = Ctx(pb.GenerateTwinMetadata())
    resp = operations.generate_twin(ctx, pb.GenerateTwinRequest(inspection=INSPECTION, spec=SPEC))  # type: ignore[arg-type]
    geo = resp.summary.geometry
    assert geo == twin_plan()[0]
    req = planner_pb2.PlanFlightRequest(inspection=INSPECTION, geometry=geo)
    planner_requests.checked(req)  # PlanFlight's own checks accept it (raises GeometryError naming a field otherwise)
