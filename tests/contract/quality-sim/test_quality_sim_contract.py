"""Contract of the quality-sim service: health, reflection, validation, pending RPCs, operations, metrics, SIGTERM."""

from __future__ import annotations

from bridgeinspect.quality_sim.v1 import quality_sim_pb2
from tests.contract import harness

PENDING = {"EvaluatePlan": "quality evaluation"}


def test_quality_sim_contract(start_service, channel_to) -> None:
    proc = start_service("quality-sim", "quality_sim")
    harness.run_contract(proc, channel_to(proc), quality_sim_pb2, "bridgeinspect.quality_sim.v1.QualitySimService", PENDING)


def _follow(channel, op, timeout_s: float = 180):
    from google.longrunning import operations_grpc_pb2
    from google.longrunning import operations_proto_pb2 as lro

    from bridgeinspect.common.v1 import operations_pb2, operations_pb2_grpc

    last = op
    for update in operations_pb2_grpc.OperationWatchServiceStub(channel).WatchOperation(
            operations_pb2.WatchOperationRequest(name=op.name), timeout=timeout_s):  # fmt: skip
        last = update.operation
        if last.done:
            break
    assert last.done, "operation did not finish"
    return operations_grpc_pb2.OperationsStub(channel).GetOperation(lro.GetOperationRequest(name=op.name), timeout=5)


def test_simulate_capture_renders_jpegs_with_gps_and_labels(start_service, channel_to, store) -> None:
    """A tiny capture (3 images, 320x240) of the seed-000 splice plate through the real service process."""
    import uuid

    from bridgeinspect.common.v1 import common_pb2, domain_pb2
    from bridgeinspect.quality_sim.datasets import splice_plate_poses
    from bridgeinspect.quality_sim.render.exif import read_exif
    from bridgeinspect.quality_sim.service import bridge_params, pose_message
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
