"""sfm's split-merge across replicas (issue #21 item 6): a Reconstruct whose capture splits hands its sub-models
to the sfm replicas behind BRIDGEINSPECT_SFM_SUBMODEL_TARGET (MapSubmodel), follows them and merges what comes
back. Two real replicas on real MinIO and Zenoh; a fake peer (a gRPC server that answers MapSubmodel with
operations that fail, or never finish) for what real replicas do not do on cue."""

from __future__ import annotations

import sys
import threading
import time
import uuid
from collections import Counter
from collections.abc import Iterator
from concurrent import futures
from pathlib import Path

import grpc
import numpy as np
import pytest
from google.longrunning import operations_grpc_pb2, operations_pb2_grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import empty_pb2
from google.rpc import code_pb2, status_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import from_status
from bridgeinspect.core.localstack import free_port
from bridgeinspect.sfm.v1 import sfm_pb2 as pb
from bridgeinspect.sfm.v1 import sfm_pb2_grpc
from tests.contract import harness

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "services" / "sfm" / "tests"))
from synthetic_captures import capture  # noqa: E402

SERVICE_NAME = "bridgeinspect.sfm.v1.SfmService"
INSPECTION = harness.GOOD_INSPECTION
ORIGIN = common_pb2.GeoPoint(latitude_deg=-33.8166, longitude_deg=150.8710, altitude_m=30.0)
FAST = {"BRIDGEINSPECT_SFM_SUBMODEL_POLL_S": "0.3", "BRIDGEINSPECT_TAKEOVER_INTERVAL_S": "1"}


def _ring_request(store, every: int, max_images: int, overlap: int) -> pb.ReconstructRequest:
    """The splice-plate ring (every `every`-th of 33 images) split into sub-models of at most `max_images`."""
    cap = capture("splice-plate", count=33)
    views = [common_pb2.ImageView(image_id=n, image=store.put_file(cap.images / n, f"inputs/{n}", media_type="image/jpeg",
                                                                    role="image")) for n in cap.names[::every]]
    return pb.ReconstructRequest(
        inspection=INSPECTION, request_id=str(uuid.uuid4()), images=views,
        georeference=common_pb2.GeoReference(origin=ORIGIN, heading_deg=90.0),
        options=pb.ReconstructOptions(dense=pb.DENSE_MODE_OFF, threads=1, max_images_per_submodel=max_images,
                                      submodel_overlap_images=overlap))


def _submodel_operations(channel: grpc.Channel) -> list[tuple[lro.Operation, pb.MapSubmodelMetadata]]:
    ops = operations_grpc_pb2.OperationsStub(channel).ListOperations(lro.ListOperationsRequest(page_size=500),
                                                                     timeout=10).operations
    out = []
    for op in ops:
        if op.metadata.Is(pb.MapSubmodelMetadata.DESCRIPTOR):
            meta = pb.MapSubmodelMetadata()
            op.metadata.Unpack(meta)
            out.append((op, meta))
    return out


def test_two_replicas_map_the_submodels_and_the_coordinator_merges_them(start_service, store) -> None:
    ports = [free_port(), free_port()]
    target = f"ipv4:127.0.0.1:{ports[0]},127.0.0.1:{ports[1]}"  # what the headless Service's dns:/// resolves to
    a, _ = (start_service(f"sfm-{x}", "sfm", grpc_port=port, BRIDGEINSPECT_INSTANCE_ID=f"sfm-{x}",
                          BRIDGEINSPECT_SFM_SUBMODEL_TARGET=target, **FAST) for x, port in zip("ab", ports, strict=True))
    channel = grpc.insecure_channel(a.address)
    request = _ring_request(store, 1, 17, 6)
    op = harness.follow(channel, harness.call(channel, SERVICE_NAME, "Reconstruct", request), 600)
    assert op.HasField("response"), op.error
    resp = pb.ReconstructResponse()
    op.response.Unpack(resp)
    q = resp.quality
    assert any(w.startswith("split-merge: 33 images mapped as 2 sub-models") for w in q.warnings), list(q.warnings)
    assert any("mapped across replicas" in w for w in q.warnings), list(q.warnings)
    assert q.model_count == 1 and q.registered_image_count >= 32, list(q.warnings)
    # Both replicas ran a sub-model (round robin over the two), each to success, and nothing ran twice.
    subs = _submodel_operations(channel)
    done = [(o, m) for o, m in subs if m.info.state == common_pb2.OPERATION_STATE_SUCCEEDED]
    assert Counter(m.info.instance_id for _, m in done) == {"sfm-a": 1, "sfm-b": 1}, [
        (m.info.instance_id, common_pb2.OperationState.Name(m.info.state)) for _, m in subs]
    assert sorted(m.submodel_index for _, m in done) == [0, 1]
    for o, m in done:
        r = pb.MapSubmodelResponse()
        o.response.Unpack(r)
        # 16-17 own images and 6 of each neighbour's (the ring's two halves meet at both ends).
        assert m.images_total > 17 and r.reconstructions[0].registered_image_count >= m.images_total - 2
        # Read by the coordinator, then deleted: nothing of the sub-models stays in the bucket.
        assert r.reconstructions[0].sparse_model.key and store.stat(r.reconstructions[0].sparse_model.key) is None
    # The merged cameras against the twin's truth: the shape within centimetres after a similarity.
    from bridgeinspect.sfm.georegistration import alignment_rmse

    cap = capture("splice-plate", count=33)
    est = np.array([[v.pose.centre_enu.x, v.pose.centre_enu.y, v.pose.centre_enu.z] for v in resp.registered_images])
    gt = cap.centres[[cap.names.index(v.image_id) for v in resp.registered_images]]
    assert alignment_rmse(est, gt)[0] < 0.05
    # The database the coordinator stored for its peers is gone; the merged points carry colours again.
    prefix = resp.quality_report_json.key.rsplit("/", 1)[0]
    assert not list(store.list(f"{prefix}/submodels/"))
    assert store.get_bytes(resp.models[0].sparse_ply.key).startswith(b"ply")


def test_a_replica_killed_mid_submodel_is_mapped_again_and_the_merge_finishes(start_service, store) -> None:
    """SIGKILL of the replica mapping a sub-model: the survivor fails that operation as interrupted once the dead
    replica's heartbeat is stale, the coordinator starts the sub-model again (here, or on the survivor), and the
    Reconstruct ends in one model as if nothing had happened."""
    ports = [free_port(), free_port()]
    target = f"ipv4:127.0.0.1:{ports[0]},127.0.0.1:{ports[1]}"
    a, b = (start_service(f"sfm-{x}", "sfm", grpc_port=port, BRIDGEINSPECT_INSTANCE_ID=f"sfm-{x}",
                          BRIDGEINSPECT_SFM_SUBMODEL_TARGET=target, **FAST) for x, port in zip("ab", ports, strict=True))
    channel = grpc.insecure_channel(a.address)
    started = harness.call(channel, SERVICE_NAME, "Reconstruct", _ring_request(store, 1, 17, 6))
    deadline = time.monotonic() + 300
    victim: pb.MapSubmodelMetadata | None = None
    while victim is None and time.monotonic() < deadline:
        victim = next((m for _, m in _submodel_operations(channel) if m.info.instance_id == "sfm-b"
                       and m.info.state == common_pb2.OPERATION_STATE_RUNNING and m.info.progress.stage == "mapping"),
                      None)
        time.sleep(0.2)
    assert victim is not None, "no sub-model was mapping on sfm-b"
    b.kill()

    op = harness.follow(channel, started, 900)
    assert op.HasField("response"), op.error
    resp = pb.ReconstructResponse()
    op.response.Unpack(resp)
    assert resp.quality.model_count == 1 and resp.quality.registered_image_count >= 32, list(resp.quality.warnings)
    subs = _submodel_operations(channel)
    lost = [(o, m) for o, m in subs if m.info.instance_id == "sfm-b" and m.submodel_index == victim.submodel_index]
    assert len(lost) == 1 and lost[0][0].done and lost[0][1].info.state == common_pb2.OPERATION_STATE_FAILED
    assert from_status(lost[0][0].error).reason == "OPERATION_INTERRUPTED", lost[0][0].error
    # Mapped again: by the survivor's MapSubmodel, or by the coordinator itself (then no second operation succeeds).
    again = [m for o, m in subs if m.submodel_index == victim.submodel_index
             and m.info.state == common_pb2.OPERATION_STATE_SUCCEEDED]
    assert all(m.info.instance_id == "sfm-a" for m in again)
    assert any("mapped across replicas" in w for w in resp.quality.warnings), list(resp.quality.warnings)
    cap = capture("splice-plate", count=33)
    est = np.array([[v.pose.centre_enu.x, v.pose.centre_enu.y, v.pose.centre_enu.z] for v in resp.registered_images])
    gt = cap.centres[[cap.names.index(v.image_id) for v in resp.registered_images]]
    from bridgeinspect.sfm.georegistration import alignment_rmse

    assert alignment_rmse(est, gt)[0] < 0.05
    prefix = resp.quality_report_json.key.rsplit("/", 1)[0]
    assert not list(store.list(f"{prefix}/submodels/"))  # the database is gone with the merge


class FakePeer(sfm_pb2_grpc.SfmServiceServicer, operations_pb2_grpc.OperationsServicer):
    """A peer that accepts every MapSubmodel and then fails it ("fail") or keeps it running ("hang")."""

    def __init__(self, mode: str) -> None:
        self.mode = mode
        self.started: list[pb.MapSubmodelRequest] = []
        self.cancelled: list[str] = []
        self.lock = threading.Lock()

    def _operation(self, name: str, index: int) -> lro.Operation:
        meta = pb.MapSubmodelMetadata(submodel_index=index, info=common_pb2.OperationInfo(instance_id="fake"))
        op = lro.Operation(name=name)
        if self.mode == "fail":
            meta.info.state = common_pb2.OPERATION_STATE_FAILED
            op.done = True
            op.error.CopyFrom(status_pb2.Status(code=code_pb2.UNAVAILABLE, message="the replica stopped"))
        else:
            meta.info.state = common_pb2.OPERATION_STATE_RUNNING
        op.metadata.Pack(meta)
        return op

    def MapSubmodel(self, request: pb.MapSubmodelRequest, context: grpc.ServicerContext) -> lro.Operation:
        with self.lock:
            self.started.append(request)
            return self._operation(f"operations/fake-{len(self.started)}", request.submodel_index)

    def GetOperation(self, request: lro.GetOperationRequest, context: grpc.ServicerContext) -> lro.Operation:
        k = int(request.name.rsplit("-", 1)[1])
        return self._operation(request.name, self.started[k - 1].submodel_index)

    def CancelOperation(self, request: lro.CancelOperationRequest, context: grpc.ServicerContext) -> empty_pb2.Empty:
        with self.lock:
            self.cancelled.append(request.name)
        return empty_pb2.Empty()


@pytest.fixture
def fake_peer(request: pytest.FixtureRequest) -> Iterator[tuple[FakePeer, str]]:
    peer = FakePeer(request.param)
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=4))
    sfm_pb2_grpc.add_SfmServiceServicer_to_server(peer, server)
    operations_pb2_grpc.add_OperationsServicer_to_server(peer, server)
    port = server.add_insecure_port("127.0.0.1:0")
    server.start()
    yield peer, f"127.0.0.1:{port}"
    server.stop(0)


@pytest.mark.parametrize("fake_peer", ["fail"], indirect=True)
def test_submodels_a_peer_keeps_failing_are_mapped_by_the_coordinator(start_service, store, fake_peer) -> None:
    peer, address = fake_peer
    proc = start_service("sfm", "sfm", BRIDGEINSPECT_SFM_SUBMODEL_TARGET=address, BRIDGEINSPECT_SFM_SUBMODEL_ATTEMPTS="2",
                         **FAST)
    channel = grpc.insecure_channel(proc.address)
    request = _ring_request(store, 2, 9, 4)
    op = harness.follow(channel, harness.call(channel, SERVICE_NAME, "Reconstruct", request), 600)
    assert op.HasField("response"), op.error
    resp = pb.ReconstructResponse()
    op.response.Unpack(resp)
    # Two sub-models, each started twice on the peer (distinct request ids per attempt), then mapped here.
    assert Counter(r.submodel_index for r in peer.started) == {0: 2, 1: 2}
    assert len({r.request_id for r in peer.started}) == 4 and all(r.database.key for r in peer.started)
    first = peer.started[0]
    assert first.inspection == INSPECTION and first.coordinator_operation == op.name
    assert first.options.min_model_size == 3 and first.options.min_num_matches == 25
    where = next(w for w in resp.quality.warnings if "mapped across replicas" in w)
    assert where.count("local after 2 failed attempt(s)") == 2, where
    assert resp.quality.registered_image_count >= 14 and not list(store.list(f"{first.database.key}"))


@pytest.mark.parametrize("fake_peer", ["hang"], indirect=True)
def test_cancelling_the_reconstruct_cancels_its_submodels_on_the_peers(start_service, store, fake_peer) -> None:
    import time

    peer, address = fake_peer
    proc = start_service("sfm", "sfm", BRIDGEINSPECT_SFM_SUBMODEL_TARGET=address,
                         BRIDGEINSPECT_SFM_SUBMODEL_STEAL_AFTER_S="600", **FAST)
    channel = grpc.insecure_channel(proc.address)
    request = _ring_request(store, 2, 9, 4)
    op = harness.call(channel, SERVICE_NAME, "Reconstruct", request)
    ops = operations_grpc_pb2.OperationsStub(channel)
    deadline = time.monotonic() + 300
    while len(peer.started) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert len(peer.started) == 2, "the coordinator did not hand both sub-models to the peer"
    database = peer.started[0].database.key
    assert store.stat(database) is not None  # stored once for the peers
    ops.CancelOperation(lro.CancelOperationRequest(name=op.name), timeout=5)
    final = harness.follow(channel, op, 60)
    assert final.error.code == code_pb2.CANCELLED
    assert sorted(peer.cancelled) == ["operations/fake-1", "operations/fake-2"]
    assert store.stat(database) is None  # the cancelled operation's prefix is gone, database included


def test_map_submodel_validation(start_service) -> None:
    proc = start_service("sfm", "sfm")
    channel = grpc.insecure_channel(proc.address)
    bad = pb.MapSubmodelRequest(inspection=INSPECTION, image_names=["a.jpg", "a.jpg", ""],
                                database=common_pb2.ArtifactRef(), submodel_index=-1,
                                options=pb.SubmodelMappingOptions(abs_pose_min_inlier_ratio=1.5,
                                                                  mapper=pb.MAPPER_KIND_GLOBAL, min_model_size=-2,
                                                                  constant_camera_ids=[0]))
    _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, harness.call, channel, SERVICE_NAME,
                                        "MapSubmodel", bad)
    assert {"image_names[1]", "image_names[2]", "database.key", "submodel_index", "options.abs_pose_min_inlier_ratio",
            "options.mapper", "options.min_model_size", "options.constant_camera_ids[0]"} <= set(fields), fields
    _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, harness.call, channel, SERVICE_NAME,
                                        "MapSubmodel", pb.MapSubmodelRequest(inspection=INSPECTION))
    assert {"database", "image_names"} <= set(fields), fields
    # A database that is not in the store: the operation fails, naming the field, and leaves nothing behind.
    missing = pb.MapSubmodelRequest(inspection=INSPECTION, image_names=["a.jpg", "b.jpg"],
                                    database=common_pb2.ArtifactRef(key="nowhere/database.db"))
    op = harness.follow(channel, harness.call(channel, SERVICE_NAME, "MapSubmodel", missing), 60)
    assert op.error.code == code_pb2.FAILED_PRECONDITION and "database" in op.error.message
