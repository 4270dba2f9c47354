"""SegmentComponents end to end through the real mapper process on real MinIO and Zenoh: a small twin's cloud
(quality-sim's benchmark-35 bridge, never trained on) recognised by the region-growing baseline and by seed
001's SC-Transformer with the bundled model (the default method), every artifact written and scored against the
twin's element ids; bad inputs (weights that are no model, supervoxel options other than the model's recipe,
out-of-range weights, an unknown method, an empty cloud, a cloud without normals) fail naming the field and
write nothing."""

from __future__ import annotations

import json
import sys
import uuid
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import grpc
import numpy as np
from google.rpc import code_pb2

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.mapper.surface import read_ply
from bridgeinspect.mapper.v1 import mapper_pb2 as pb
from tests.contract import harness
from tests.contract.mapper.test_mapper_contract import INSPECTION, _op_fields, _start, _written

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "services" / "mapper" / "tests"))
from twin_cloud import cloud_ply, legend, twin_cloud  # noqa: E402

if TYPE_CHECKING:
    from bridgeinspect.quality_sim.twin.bridges import Bridge

RG = pb.SEGMENTATION_METHOD_REGION_GROWING
SC = pb.SEGMENTATION_METHOD_SC_TRANSFORMER
SC_MIOU_BOUND = 0.7  # sc-transformer-v1 measured 0.767 on this cloud; RG at COARSE options 0.479
COARSE = pb.SupervoxelOptions(voxel_size_m=0.04, seed_resolution_m=0.2)


@lru_cache(maxsize=1)
def _cloud() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Bridge]:
    from bridgeinspect.quality_sim.twin.bridges import preset

    pts, nrm, col, eid, bridge = twin_cloud(preset("benchmark-35"), 0, spacing_m=0.07)
    return pts, nrm, col, eid, bridge


def _inputs(store: ArtifactStore) -> tuple[common_pb2.ArtifactRef, common_pb2.ArtifactRef, common_pb2.ArtifactRef]:
    pts, nrm, col, eid, bridge = _cloud()
    cloud = store.put_bytes(cloud_ply(pts, nrm, col), "inputs/cloud.ply", media_type="application/vnd.ply", role="x")
    gt = store.put_bytes(cloud_ply(pts, nrm, col, eid), "inputs/gt.ply", media_type="application/vnd.ply", role="x")
    labels = store.put_bytes(legend(bridge), "inputs/labels.json", media_type="application/json", role="x")
    return cloud, gt, labels


def test_segment_components_region_growing_end_to_end(start_service, channel_to, store) -> None:
    cloud, gt, labels = _inputs(store)
    pts = _cloud()[0]
    req = pb.SegmentComponentsRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()), point_cloud=cloud,
                                      ground_truth=gt, ground_truth_labels=labels,
                                      options=pb.SegmentComponentsOptions(method=RG, supervoxels=COARSE))
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)
    op = harness.follow(channel, _start(channel, "SegmentComponents", req), 300)
    assert op.HasField("response"), op.error
    resp = pb.SegmentComponentsResponse()
    op.response.Unpack(resp)
    meta = pb.SegmentComponentsMetadata()
    op.metadata.Unpack(meta)
    assert meta.points_done == len(pts) and meta.supervoxels == resp.supervoxel_count > 100
    assert resp.method == RG
    types = [i.type for i in resp.instances]
    assert domain_pb2.COMPONENT_TYPE_DECK in types and domain_pb2.COMPONENT_TYPE_GIRDER in types
    assert len({i.instance_id for i in resp.instances}) == len(resp.instances)
    deck = max((i for i in resp.instances if i.type == domain_pb2.COMPONENT_TYPE_DECK), key=lambda i: i.point_count)
    assert abs(2 * max(deck.box.half_extents_m.x, deck.box.half_extents_m.y) - 14.0) < 1.0  # 14 m (and backwall tops)
    assert deck.matched_element_id  # the twin's deck element
    # per-point labels as PLY attributes, in the cloud's order
    ply = read_ply(store.get_bytes(resp.labelled_cloud.key))
    assert ply.vertices.shape[0] == len(pts) and np.allclose(ply.vertices, pts, atol=1e-4)
    cls, inst = ply.vertex_props["component_type"], ply.vertex_props["instance_id"]
    assert set(np.unique(cls)) <= set(domain_pb2.ComponentType.values()) and inst.max() == len(resp.instances) - 1
    assert int((inst == 0).sum()) == resp.instances[0].point_count
    assert np.array_equal(ply.vertex_props["element_id"], inst) and ply.normals is not None  # MapDetections' element_mesh
    sv = read_ply(store.get_bytes(resp.supervoxels.key)).vertex_props["supervoxel_id"]
    assert int(sv.max()) + 1 == resp.supervoxel_count
    doc = json.loads(store.get_bytes(resp.instances_json.key))
    assert [d["instance_id"] for d in doc["instances"]] == [i.instance_id for i in resp.instances]
    assert all(np.all(cls[d["point_indices"]] == resp.instances[k].type) for k, d in enumerate(doc["instances"]))
    # scored against the twin
    ev = resp.evaluation
    ious = {c.type: c.iou for c in ev.class_iou}
    assert ious[domain_pb2.COMPONENT_TYPE_DECK] > 0.7 and 0.0 < ev.miou <= 1.0
    assert 0.0 < ev.instance_precision <= 1.0 and 0.0 < ev.instance_recall <= 1.0 and ev.ground_truth_instances > 5
    edoc = json.loads(store.get_bytes(resp.evaluation_json.key))
    assert edoc["miou"] == ev.miou and edoc["seconds_per_million_points"] > 0
    roles = {"components_cloud", "supervoxels", "components", "components_evaluation"}
    assert len(_written(store, op)) == len(roles)


def test_segment_components_bad_inputs_write_nothing(start_service, channel_to, store) -> None:
    cloud, _, _ = _inputs(store)
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)

    def refused(req: pb.SegmentComponentsRequest, code: grpc.StatusCode = grpc.StatusCode.INVALID_ARGUMENT) -> list[str]:
        _, fields, _ = harness.expect_error(code, _start, channel, "SegmentComponents", req)
        return fields

    for req, field in ((pb.SegmentComponentsRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()),
                                                    point_cloud=cloud, model_weights=cloud), "model_weights"),
                       (pb.SegmentComponentsRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()),
                                                    point_cloud=cloud, options=pb.SegmentComponentsOptions(
                                                        method=SC, supervoxels=COARSE)),
                        "options.supervoxels.voxel_size_m")):
        op = harness.follow(channel, _start(channel, "SegmentComponents", req), 60)  # a PLY is no model
        assert op.error.code == code_pb2.INVALID_ARGUMENT and field in _op_fields(op), op.error
        assert _written(store, op) == []
    req = pb.SegmentComponentsRequest(inspection=INSPECTION, point_cloud=cloud, options=pb.SegmentComponentsOptions(
        method=RG, supervoxels=pb.SupervoxelOptions(weight_spatial=1.5, similarity_threshold=1.0),
        nms_iou_threshold=2.0))
    assert {"options.supervoxels.weight_spatial", "options.supervoxels.similarity_threshold",
            "options.nms_iou_threshold"} <= set(refused(req))
    req = pb.SegmentComponentsRequest(inspection=INSPECTION, point_cloud=cloud,
                                      options=pb.SegmentComponentsOptions(method=9))
    assert refused(req) == ["options.method"]
    req = pb.SegmentComponentsRequest(inspection=INSPECTION, point_cloud=cloud, ground_truth=cloud,
                                      options=pb.SegmentComponentsOptions(method=RG))
    assert refused(req) == ["ground_truth_labels"]

    # What only the stored cloud shows fails the operation, naming the field, and writes nothing.
    pts, _, col, _, _ = _cloud()
    empty = store.put_bytes(cloud_ply(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3), np.uint8)),
                            "inputs/empty.ply", media_type="application/vnd.ply", role="x")
    bare = store.put_bytes(cloud_ply(pts, None, col), "inputs/bare.ply", media_type="application/vnd.ply", role="x")
    for ref, words in ((empty, "no points"), (bare, "no normals")):
        req = pb.SegmentComponentsRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()), point_cloud=ref,
                                          options=pb.SegmentComponentsOptions(method=RG))
        op = harness.follow(channel, _start(channel, "SegmentComponents", req), 60)
        assert op.error.code == code_pb2.INVALID_ARGUMENT and _op_fields(op) == ["point_cloud"], op.error
        assert words in op.error.message and _written(store, op) == []


def test_segment_components_sc_transformer_bundled_model(start_service, channel_to, store) -> None:
    cloud, gt, labels = _inputs(store)
    pts = _cloud()[0]
    req = pb.SegmentComponentsRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()), point_cloud=cloud,
                                      ground_truth=gt, ground_truth_labels=labels)  # UNSPECIFIED: the SC-Transformer
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)
    op = harness.follow(channel, _start(channel, "SegmentComponents", req), 400)
    assert op.HasField("response"), op.error
    resp = pb.SegmentComponentsResponse()
    op.response.Unpack(resp)
    assert resp.method == SC
    ev = resp.evaluation
    ious = {c.type: c.iou for c in ev.class_iou}
    assert ev.miou > SC_MIOU_BOUND, ious
    assert ious[domain_pb2.COMPONENT_TYPE_DECK] > 0.8 and ious[domain_pb2.COMPONENT_TYPE_GIRDER] > 0.7
    assert ev.instance_recall > 0.3 and all(0.5 <= i.confidence <= 1.0 for i in resp.instances)
    ply = read_ply(store.get_bytes(resp.labelled_cloud.key))
    assert ply.vertices.shape[0] == len(pts)
    doc = json.loads(store.get_bytes(resp.instances_json.key))
    assert doc["method"] == "sc_transformer" and doc["model"] == "sc-transformer-v2"
    assert len(_written(store, op)) == 4
