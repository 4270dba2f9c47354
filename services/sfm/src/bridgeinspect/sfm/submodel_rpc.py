"""MapSubmodel, both sides (issue #21): the handler that maps one sub-model of a coordinator's stored COLMAP
database on this replica, and the coordinator's `GrpcPeer` that hands sub-models to the sfm replicas behind
BRIDGEINSPECT_SFM_SUBMODEL_TARGET (the schedule itself is `submodels.map_with_peers`, free of gRPC).

The request carries references only: the database the coordinator stored once under its own operation's
prefix, the sub-model's image names, and the mapper options it resolved; the response names one
sparse_model.tar per reconstruction, under this operation's prefix.
"""

from __future__ import annotations

import logging
import shutil
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import grpc
import pycolmap
from google.longrunning import operations_grpc_pb2 as lro_grpc
from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError, from_rpc_error, from_status
from bridgeinspect.core.operation_context import OperationCancelled
from bridgeinspect.core.operations import OperationContext
from bridgeinspect.core.storage import ArtifactNotFound, IntegrityError
from bridgeinspect.core.validation import Violations
from bridgeinspect.sfm.v1 import sfm_pb2 as pb
from bridgeinspect.sfm.v1 import sfm_pb2_grpc

from . import export
from .mapping import MapperSettings, Refinement, map_images
from .requests import SERVICE
from .settings import SfmSettings
from .sparse import SparseOptions, SubmodelMapping
from .submodels import DispatchResult, PeerUnavailable, RemoteState, SubmodelJob, SubmodelPlan, map_with_peers

DATABASE_NAME = "submodels/database.db"  # under the coordinator's operation prefix, deleted when mapping is done
CALL_TIMEOUT_S = 30.0
DATABASE_CHECK_S = 2.0  # how often a mapping replica checks that its coordinator still wants the sub-model
# Peers come and go (an autoscaler, a restart): a lost replica is tried again within seconds, not gRPC's default
# of up to two minutes, so that sub-models spread over it again soon after it is back.
PEER_CHANNEL_OPTIONS = (("grpc.initial_reconnect_backoff_ms", 500), ("grpc.max_reconnect_backoff_ms", 5000))
R = TypeVar("R")
log = logging.getLogger(__name__)
REQUEST_IDS = uuid.UUID("6f1d0c1e-9a52-4b7e-8f0a-21c0a5b0e021")  # uuid5 namespace: one request_id per attempt


def check_map_submodel(request: pb.MapSubmodelRequest, v: Violations) -> None:
    """The service rules, each bad field added to `v` (the contract's rules are the servicer's)."""
    v.check(len(request.image_names) >= 2, "image_names", "at least 2 images are required")
    seen: set[str] = set()
    for i, name in enumerate(request.image_names):
        v.check(bool(name), f"image_names[{i}]", "must not be empty")
        if name in seen:
            v.add(f"image_names[{i}]", f"duplicates {name!r}")
        seen.add(name)
    if request.HasField("database"):
        v.check(bool(request.database.key), "database.key", "is required")
    v.check(request.submodel_index >= 0, "submodel_index", "must not be negative")
    o = request.options
    for name in ("seed", "min_model_size", "min_num_matches", "init_min_inliers", "abs_pose_min_inliers"):
        v.check(getattr(o, name) >= 0, f"options.{name}", "must not be negative")
    v.check(0 <= o.abs_pose_min_inlier_ratio <= 1, "options.abs_pose_min_inlier_ratio", "must be in [0, 1]")
    v.check(o.mapper in (pb.MAPPER_KIND_UNSPECIFIED, pb.MAPPER_KIND_INCREMENTAL), "options.mapper",
            "MapSubmodel runs the incremental mapper only (the global mapper maps in the coordinator)")
    for i, cid in enumerate(o.constant_camera_ids):
        v.check(cid > 0, f"options.constant_camera_ids[{i}]", "must be a COLMAP camera id (positive)")


def mapping_message(s: MapperSettings) -> pb.SubmodelMappingOptions:
    """The coordinator's resolved mapper settings as the request's options."""
    o = s.options
    return pb.SubmodelMappingOptions(
        mapper=pb.MAPPER_KIND_INCREMENTAL, seed=o.seed, min_model_size=o.min_model_size,
        min_num_matches=o.mapper_min_matches, init_min_inliers=o.init_min_inliers,
        abs_pose_min_inliers=o.abs_pose_min_inliers, abs_pose_min_inlier_ratio=o.abs_pose_min_inlier_ratio,
        ignore_two_view_tracks=not o.two_view_tracks, use_prior_position=s.use_prior,
        refine_focal_length=s.refine.focal, refine_extra_params=s.refine.extra,
        constant_camera_ids=sorted(s.refine.constant))


def mapper_settings(o: pb.SubmodelMappingOptions) -> MapperSettings:
    """The request's options as mapper settings, zero fields at SparseOptions' defaults (applied here once)."""
    d = SparseOptions()
    options = SparseOptions(
        seed=o.seed, min_model_size=o.min_model_size or d.min_model_size,
        mapper_min_matches=o.min_num_matches or d.mapper_min_matches,
        init_min_inliers=o.init_min_inliers or d.init_min_inliers,
        abs_pose_min_inliers=o.abs_pose_min_inliers or d.abs_pose_min_inliers,
        abs_pose_min_inlier_ratio=o.abs_pose_min_inlier_ratio or d.abs_pose_min_inlier_ratio,
        two_view_tracks=not o.ignore_two_view_tracks)
    refine = Refinement(o.refine_focal_length, o.refine_extra_params, frozenset(o.constant_camera_ids))
    return MapperSettings(options, refine, o.use_prior_position, extract_colors=False)


def map_submodel(ctx: OperationContext, req: pb.MapSubmodelRequest) -> pb.MapSubmodelResponse:
    """The MapSubmodel operation; its scratch folder is removed whatever the outcome."""
    try:
        return _map_submodel(ctx, req)
    finally:
        shutil.rmtree(ctx.work_dir(), ignore_errors=True)


def _map_submodel(ctx: OperationContext, req: pb.MapSubmodelRequest) -> pb.MapSubmodelResponse:
    meta: pb.MapSubmodelMetadata = ctx.metadata
    names = list(req.image_names)
    meta.images_total, meta.submodel_index = len(names), req.submodel_index
    work = ctx.work_dir()
    database = work / "database.db"
    ctx.progress("fetching", 1, f"fetching the COLMAP database {req.database.key}")
    try:
        ctx.store.download(req.database, database)
    except ArtifactNotFound:
        if req.coordinator_operation:  # its coordinator deleted it: the sub-model is no longer wanted
            raise OperationCancelled(ctx.name) from None
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "DATABASE_NOT_FOUND",
                           f"database: artifact {req.database.key!r} not found in the store", service=SERVICE) from None
    except IntegrityError as exc:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "DATABASE_INTEGRITY",
                           f"database: {exc}", service=SERVICE) from None
    try:
        db = pycolmap.Database.open(database)
        known = {im.name for im in db.read_all_images()}
        db.close()
    except Exception as exc:  # not an SQLite file, or not COLMAP's schema
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "DATABASE_UNREADABLE",
                           f"database: {req.database.key!r} is not a COLMAP database: {exc}", service=SERVICE) from None
    missing = [n for n in names if n not in known]
    if missing:
        shown = ", ".join(repr(n) for n in missing[:5]) + (f" and {len(missing) - 5} more" if len(missing) > 5 else "")
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "IMAGES_NOT_IN_DATABASE",
                           f"image_names: {shown} not in the database", service=SERVICE)

    last_check = [time.monotonic()]

    def progress(stage: str, done: int, total: int, message: str) -> None:
        meta.images_registered = done
        ctx.progress("mapping", 5 + 85 * done / max(total, 1), message, done=done, total=total)
        # The coordinator deletes the database when it needs no more sub-models (merged, cancelled, failed, or
        # it died and its Reconstruct was failed as interrupted): stop then. This also catches a cancel that
        # reached another replica, which the runtime may not pass on (see the README, Scaling).
        if time.monotonic() - last_check[0] >= DATABASE_CHECK_S:
            last_check[0] = time.monotonic()
            if ctx.store.stat(req.database.key) is None:
                raise OperationCancelled(ctx.name)

    (work / "images").mkdir(exist_ok=True)  # no pixels here: the mapper reads none without colour extraction
    recs = map_images(database, work / "images", work / "sparse", mapper_settings(req.options), names, progress)
    response = pb.MapSubmodelResponse(submodel_index=req.submodel_index)
    for k, rec in enumerate(recs):
        ctx.progress("mapping", 90 + 9 * k / len(recs), f"storing reconstruction {k + 1} of {len(recs)}")
        tar = export.sparse_model_tar(rec, work / "out" / f"model_{k}", work / "out" / f"sparse_{k}.tar")
        ref = ctx.put_file(tar, f"models/{k:02d}/sparse_model.tar", role="sparse_model", media_type="application/x-tar")
        response.reconstructions.add(sparse_model=ref, registered_image_count=rec.num_reg_images(),
                                     sparse_point_count=rec.num_points3D())
    return response


class GrpcPeer:
    """submodels.Peer over gRPC: MapSubmodel on the replicas behind one (balanced) channel, followed through
    the shared Operations service (any replica answers for any operation: they share the store)."""

    def __init__(self, channel: grpc.Channel, ctx: OperationContext) -> None:
        self.sfm = sfm_pb2_grpc.SfmServiceStub(channel)
        self.ops = lro_grpc.OperationsStub(channel)
        self.ctx = ctx
        self.database: common_pb2.ArtifactRef | None = None
        self.options = pb.SubmodelMappingOptions()
        self.jobs: dict[str, SubmodelJob] = {}

    def prepare(self, database: Path, settings: MapperSettings) -> None:
        self.options = mapping_message(settings)
        # Stored without an ArtifactEvent: an intermediate of this operation, not one of its results.
        self.database = self.ctx.store.put_file(database, self.ctx.artifact_key(DATABASE_NAME),
                                                media_type="application/vnd.sqlite3", role="colmap_database")

    def start(self, job: SubmodelJob, attempt: int) -> str:
        request_id = uuid.uuid5(REQUEST_IDS, f"{self.ctx.name}/{job.index}/{attempt}")
        req = pb.MapSubmodelRequest(inspection=self.ctx.inspection, request_id=str(request_id),
                                    database=self.database, image_names=job.image_names, submodel_index=job.index,
                                    options=self.options, coordinator_operation=self.ctx.name)
        op = self._call(self.sfm.MapSubmodel, req)
        self.jobs[op.name] = job
        return op.name

    def poll(self, handle: str) -> RemoteState:
        op = self._call(self.ops.GetOperation, lro.GetOperationRequest(name=handle))
        meta = pb.MapSubmodelMetadata()
        op.metadata.Unpack(meta)
        error = ""
        if op.HasField("error"):
            e = from_status(op.error)
            error = f"{e.reason} on {meta.info.instance_id or 'a replica'}: {e.message}"
        return RemoteState(done=op.done, queued=meta.info.state == common_pb2.OPERATION_STATE_PENDING,
                           registered=meta.images_registered, error=error, instance=meta.info.instance_id)

    def fetch(self, handle: str) -> list[pycolmap.Reconstruction]:
        op = self._call(self.ops.GetOperation, lro.GetOperationRequest(name=handle))
        resp = pb.MapSubmodelResponse()
        op.response.Unpack(resp)
        folder = self.ctx.work_dir() / "submodels" / handle.split("/", 1)[1]
        out = []
        try:
            for k, r in enumerate(resp.reconstructions):
                tar = self.ctx.store.download(r.sparse_model, folder / f"{k:02d}.tar")
                out.append(export.read_sparse_model_tar(tar, folder / f"{k:02d}"))
        except (ArtifactNotFound, IntegrityError, OSError) as exc:
            raise PeerUnavailable(f"{handle}: {exc}") from None
        # Read once and now in this operation's work folder: the replica's tars would otherwise stay in the
        # bucket for good (a tenant's storage for nothing). Its operation record stays, for the audit of where
        # each sub-model ran; its response then names deleted tars, as the contract says.
        for r in resp.reconstructions:
            try:
                self.ctx.store.delete(r.sparse_model.key)
            except Exception:  # the merge must not fail for it
                log.warning("could not delete %s", r.sparse_model.key, exc_info=True)
        return out

    def cancel(self, handle: str) -> None:
        self._call(self.ops.CancelOperation, lro.CancelOperationRequest(name=handle))

    def finish(self) -> None:
        if self.database is not None:
            try:
                self.ctx.store.delete(self.database.key)
            except Exception:  # the merge must not fail for it; a failed operation's prefix goes anyway
                log.warning("could not delete %s", self.database.key, exc_info=True)
            self.database = None

    def _call(self, method: Callable[..., R], request: object) -> R:
        try:
            return method(request, timeout=CALL_TIMEOUT_S)
        except grpc.RpcError as err:
            e = from_rpc_error(err)
            raise PeerUnavailable(f"{e.code.name} {e.reason}: {e.message}") from None


def peer_mapping(settings: SfmSettings, open_channel: Callable[[str], grpc.Channel]
                 ) -> Callable[[OperationContext], SubmodelMapping] | None:
    """The coordinator's dispatch strategy per operation, or None (in-process) when no target is set. One
    channel, shared by every operation of this process, starts connecting at once: round robin connects to
    every replica the target resolves to, and a sub-model dispatched before a replica is ready would miss it."""
    target = settings.sfm_submodel_target
    if not target:
        return None
    channel = open_channel(target)
    grpc.channel_ready_future(channel)  # leaves IDLE now; nothing waits on it

    def for_operation(ctx: OperationContext) -> SubmodelMapping:
        def strategy(plan: SubmodelPlan) -> DispatchResult:
            return map_with_peers(plan, GrpcPeer(channel, ctx), attempts=settings.sfm_submodel_attempts,
                                  poll_s=settings.sfm_submodel_poll_s,
                                  steal_after_s=settings.sfm_submodel_steal_after_s,
                                  lost_after_s=settings.sfm_submodel_lost_after_s)

        return strategy

    return for_operation
