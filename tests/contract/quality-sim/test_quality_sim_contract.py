"""Contract of the quality-sim service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.quality_sim.v1 import quality_sim_pb2
from tests.contract import harness

PENDING: dict[str, str] = {}  # EvaluatePlan is built (issue 4)


def test_quality_sim_contract(start_service, channel_to) -> None:
    proc = start_service("quality-sim", "quality_sim")
    harness.run_contract(proc, channel_to(proc), quality_sim_pb2, "bridgeinspect.quality_sim.v1.QualitySimService", PENDING)


def _follow(channel, op, timeout_s: float = 180) -> lro.Operation:
    return harness.follow(channel, op, timeout_s)


def test_simulate_capture_renders_jpegs_with_gps_and_labels(start_service, channel_to, store) -> None:
    """A tiny capture (3 images, 320x240) of the seed-000 splice plate through the real service process."""
    import uuid

    from bridgeinspect.common.v1 import common_pb2, domain_pb2
    from bridgeinspect.quality_sim.datasets import splice_plate_poses
    from bridgeinspect.quality_sim.render.exif import read_exif
    from bridgeinspect.quality_sim.requests import bridge_params
    from bridgeinspect.quality_sim.responses import pose_message
    from bridgeinspect.quality_sim.twin.bridges import build_bridge

    spec = quality_sim_pb2.TwinSpec(preset=quality_sim_pb2.TWIN_PRESET_SEED000_SPLICE_PLATE, seed=0)
    bridge = build_bridge(bridge_params(spec), 0)
    poses = splice_plate_poses(bridge, count=12)[4:7]
    vl = domain_pb2.ViewpointList(camera=common_pb2.Camera(preset="generic"))
    for k, p in enumerate(poses):
        vl.viewpoints.add(viewpoint_id=f"vp{k}", pose=pose_message(p, bridge))
    req = quality_sim_pb2.SimulateCaptureRequest(
        inspection=harness.GOOD_INSPECTION, request_id=str(uuid.uuid4()), twin=quality_sim_pb2.TwinSource(spec=spec), viewpoint_list=vl,
        options=quality_sim_pb2.SimulateCaptureOptions(width_px=320, height_px=240),
    )  # fmt: skip
    proc = start_service("quality-sim", "quality_sim")
    channel = channel_to(proc)
    op = _follow(channel, harness.call(channel, "bridgeinspect.quality_sim.v1.QualitySimService", "SimulateCapture", req))
    assert op.HasField("response"), op.error
    resp = quality_sim_pb2.SimulateCaptureResponse()
    op.response.Unpack(resp)
    assert len(resp.images) == 3 and resp.frames_per_second > 0
    for k, im in enumerate(resp.images):
        data = store.get_bytes(im.view.image.key)
        assert data[:2] == b"\xff\xd8" and im.view.image.media_type == "image/jpeg"
        ex = read_exif(data)
        assert abs(ex.latitude - im.view.recorded_position.latitude_deg) < 1e-6 and abs(ex.longitude - im.view.recorded_position.longitude_deg) < 1e-6
        assert im.viewpoint_id == f"vp{k}"
        bolts = [lab for lab in im.labels if lab.object_class == common_pb2.OBJECT_CLASS_BOLT]
        assert len(bolts) >= 20 and all(0 <= b.box.x_min_px < b.box.x_max_px <= 320 for b in bolts)
    assert any(c.object_class == common_pb2.OBJECT_CLASS_BOLT and c.instances >= 60 for c in resp.label_counts)
    assert store.get_bytes(resp.cameras_ground_truth.key)[:1] == b"{"


def test_evaluate_plan_through_the_process(start_service, channel_to, store) -> None:
    """A small plan (every 6th photo of PlanFlight's plan over the project-1 twin) against a 12-element block model
    through the real process: Table 4 counts equal the library's, every artifact is in the store, bad thresholds
    are INVALID_ARGUMENT naming the field."""
    import uuid

    import grpc

    from bridgeinspect.common.v1 import domain_pb2
    from bridgeinspect.core.geodesy import LocalFrame
    from bridgeinspect.planner import requests as planner_requests
    from bridgeinspect.planner import responses
    from bridgeinspect.planner.plan import make_plan
    from bridgeinspect.planner.v1 import planner_pb2
    from bridgeinspect.quality_sim import evaluation as ev
    from bridgeinspect.quality_sim import requests, viewpoints
    from bridgeinspect.quality_sim.responses import twin_geometry

    spec = quality_sim_pb2.TwinSpec(preset=quality_sim_pb2.TWIN_PRESET_SEED002_PROJECT_1)
    geo = twin_geometry(requests.twin_from(quality_sim_pb2.TwinSource(spec=spec)))
    params, frame, region, ops, home = planner_requests.checked(planner_pb2.PlanFlightRequest(geometry=geo))
    full = responses.flight_plan(make_plan(region, params, frame, operators=ops, home=home), geo)
    plan = domain_pb2.FlightPlan()
    plan.CopyFrom(full)
    del plan.waypoints[:]
    plan.waypoints.extend([w for w in full.waypoints if w.take_photo][::6])
    req = quality_sim_pb2.EvaluatePlanRequest(
        inspection=harness.GOOD_INSPECTION, request_id=str(uuid.uuid4()), flight_plan=plan,
        prior_model=quality_sim_pb2.PriorModel(block_model_geometry=geo),
        options=quality_sim_pb2.EvaluatePlanOptions(target_element_count=12, ray_grid_columns=96),
    )  # fmt: skip
    proc = start_service("quality-sim", "quality_sim")
    channel = channel_to(proc)
    name = "bridgeinspect.quality_sim.v1.QualitySimService"
    bad = quality_sim_pb2.EvaluatePlanRequest()
    bad.CopyFrom(req)
    bad.request_id = str(uuid.uuid4())
    bad.options.thresholds.orientation_satisfactory_max_deg = 60  # above the acceptable 45
    _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, harness.call, channel, name, "EvaluatePlan", bad)
    assert "options.thresholds.orientation_satisfactory_max_deg" in fields
    op = _follow(channel, harness.call(channel, name, "EvaluatePlan", req))
    assert op.HasField("response"), op.error
    resp = quality_sim_pb2.EvaluatePlanResponse()
    op.response.Unpack(resp)
    meta = quality_sim_pb2.EvaluatePlanMetadata()
    op.metadata.Unpack(meta)
    frames_n = len(plan.waypoints)
    assert resp.summary.frame_count == frames_n == meta.frames_total == meta.frames_done
    # the same evaluation with the library, in this process
    model = ev.split_target_count(viewpoints.block_model_of(geo, LocalFrame.from_geo_reference(plan.georeference)), 12)
    frames = viewpoints.frames_of_poses([viewpoints.waypoint_pose(w) for w in plan.waypoints], [str(w.index) for w in plan.waypoints])
    lib = ev.evaluate(model, frames, viewpoints.intrinsics_of(plan.camera), ray_grid_columns=96,
                      roi_enu=viewpoints.polygon_enu(geo.region, LocalFrame.from_geo_reference(plan.georeference)))
    assert resp.summary.element_count == len(resp.elements) == len(model.element_ids) and 10 <= len(resp.elements) <= 14
    names = {quality_sim_pb2.QUALITY_CLASS_NOT_MET: "not_met", quality_sim_pb2.QUALITY_CLASS_ACCEPTABLE: "acceptable",
             quality_sim_pb2.QUALITY_CLASS_SATISFACTORY: "satisfactory"}  # fmt: skip
    for m, metric in zip(resp.summary.metrics, ev.METRICS, strict=True):
        assert m.element_count == lib.summary[metric]["element_count"]
        assert {names[c.quality_class]: c.count for c in m.classes} == {k: lib.summary[metric][k]["count"] for k in names.values()}
    assert [e.observations for e in resp.elements] == [e.observations for e in lib.elements]
    ground = [e for e in resp.elements if e.component_type == domain_pb2.COMPONENT_TYPE_GROUND]
    assert ground and all(not e.in_region_of_interest and e.resolution_class == quality_sim_pb2.QUALITY_CLASS_NOT_EVALUATED for e in ground)
    assert len(resp.renders) == 3
    for r in resp.renders:
        assert store.get_bytes(r.render_png.key)[:4] == b"\x89PNG"
        assert store.get_bytes(r.mesh_ply.key)[:3] == b"ply"
        assert r.mesh_gltf.size_bytes > 0
    doc = __import__("json").loads(store.get_bytes(resp.evaluation_json.key))
    assert doc["summary"]["frame_count"] == frames_n and len(doc["elements"]) == len(resp.elements)
    assert store.get_bytes(resp.elements_csv.key).startswith(b"element_id,")
    assert resp.rays_cast == lib.rays_cast


def _bad_request_fields(status) -> list[str]:
    from google.rpc import error_details_pb2

    fields: list[str] = []
    for detail in status.details:
        if detail.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            bad = error_details_pb2.BadRequest()
            detail.Unpack(bad)
            fields += [v.field for v in bad.field_violations]
    return fields


def test_twin_given_as_an_earlier_ground_truth(start_service, channel_to, store) -> None:
    """GenerateTwin's ground-truth document stands for the twin in SimulateCapture; a document whose
    fingerprint no longer matches what its spec builds, or one without a spec, fails naming twin.ground_truth."""
    import json
    import uuid

    from bridgeinspect.common.v1 import common_pb2, domain_pb2
    from bridgeinspect.quality_sim.datasets import splice_plate_poses
    from bridgeinspect.quality_sim.requests import bridge_params
    from bridgeinspect.quality_sim.responses import pose_message
    from bridgeinspect.quality_sim.twin.bridges import build_bridge

    svc = "bridgeinspect.quality_sim.v1.QualitySimService"
    spec = quality_sim_pb2.TwinSpec(preset=quality_sim_pb2.TWIN_PRESET_SEED000_SPLICE_PLATE, seed=3)
    proc = start_service("quality-sim", "quality_sim")
    channel = channel_to(proc)
    op = _follow(channel, harness.call(channel, svc, "GenerateTwin", quality_sim_pb2.GenerateTwinRequest(
        inspection=harness.GOOD_INSPECTION, request_id=str(uuid.uuid4()), spec=spec)))  # fmt: skip
    assert op.HasField("response"), op.error
    twin = quality_sim_pb2.GenerateTwinResponse()
    op.response.Unpack(twin)
    doc = json.loads(store.get_bytes(twin.ground_truth.key))
    assert int(doc["twin_spec"]["seed"]) == 3 and len(doc["fingerprint"]) == 64

    bridge = build_bridge(bridge_params(spec), 3)
    vl = domain_pb2.ViewpointList(camera=common_pb2.Camera(preset="generic"))
    vl.viewpoints.add(viewpoint_id="vp0", pose=pose_message(splice_plate_poses(bridge, count=12)[5], bridge))

    def capture(source: quality_sim_pb2.TwinSource) -> lro.Operation:
        req = quality_sim_pb2.SimulateCaptureRequest(
            inspection=harness.GOOD_INSPECTION, request_id=str(uuid.uuid4()), twin=source, viewpoint_list=vl,
            options=quality_sim_pb2.SimulateCaptureOptions(width_px=160, height_px=120))  # fmt: skip
        return _follow(channel, harness.call(channel, svc, "SimulateCapture", req))

    by_doc = capture(quality_sim_pb2.TwinSource(ground_truth=twin.ground_truth))
    by_spec = capture(quality_sim_pb2.TwinSource(spec=spec))
    assert by_doc.HasField("response") and by_spec.HasField("response"), (by_doc.error, by_spec.error)
    a, b = quality_sim_pb2.SimulateCaptureResponse(), quality_sim_pb2.SimulateCaptureResponse()
    by_doc.response.Unpack(a)
    by_spec.response.Unpack(b)
    assert a.images[0].view.image.sha256 == b.images[0].view.image.sha256  # the same twin, the same photo

    stale = store.put_json({**doc, "fingerprint": "0" * 64}, "tenants/t1/stale_ground_truth.json")
    no_spec = store.put_json({k: v for k, v in doc.items() if k != "twin_spec"}, "tenants/t1/no_spec_ground_truth.json")
    for ref in (stale, no_spec):
        op = capture(quality_sim_pb2.TwinSource(ground_truth=ref))
        assert op.HasField("error") and op.error.code == 3, op
        assert "twin.ground_truth" in _bad_request_fields(op.error), op.error
