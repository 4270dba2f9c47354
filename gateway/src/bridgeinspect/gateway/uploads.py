"""Chunked, resumable uploads (init, upload chunks, commit) straight into the object store.

Each chunk is its own object, written whole or not at all, so a dropped connection costs one chunk; which
chunks exist is read from the store, so a restarted gateway resumes an upload where it stopped. Commit
composes the chunks server-side, checks size, SHA-256 and content (it must decode as an image for image
uploads), and only then writes the final object; on any failure nothing but the upload record remains.
"""

from __future__ import annotations

import hashlib
import logging
import math
import re
import tempfile
import threading
import time
from datetime import timedelta
from pathlib import Path
from typing import IO

import grpc
from google.protobuf import timestamp_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError, bad_field
from bridgeinspect.core.server import Companion
from bridgeinspect.core.storage import IntegrityError
from bridgeinspect.core.validation import check_request
from bridgeinspect.events.v1 import events_pb2
from bridgeinspect.gateway import open_uploads, records, storage_usage
from bridgeinspect.gateway.imaging import EXTENSIONS, MEDIA_TYPES, ImageCheckError, inspect_image, sniff_image
from bridgeinspect.gateway.limits import exhausted
from bridgeinspect.gateway.resources import (
    GatewayContext,
    check_id,
    get_inspection_doc,
    new_id,
    now,
    set_inspection_fields,
)
from bridgeinspect.gateway.tenancy import SERVICE
from bridgeinspect.gateway.upload_layout import (
    DEFAULT_CHUNK,
    MAX_CHUNK,
    MIN_CHUNK,
    PURPOSES,
    chunk_key,
    chunk_sha256,
    chunk_size,
    final_key,
    purpose_of,
    put_headers,
)
from bridgeinspect.gateway.upload_layout import check_chunk_length as check_chunk_length
from bridgeinspect.gateway.upload_layout import file_name_problem as file_name_problem
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

log = logging.getLogger(__name__)
SHA256 = re.compile(r"^[0-9a-f]{64}$")
def _ttl(duration: object, default_s: int) -> timedelta:
    seconds = int(getattr(duration, "seconds", 0) or default_s)
    return timedelta(seconds=min(max(seconds, 10), 3600))


def _inspection_of(upload_name: str) -> str:
    return upload_name.rsplit("/uploads/", 1)[0]


def _stored_chunks(ctx: GatewayContext, upload: gw.Upload) -> dict[int, int]:
    """Index -> size of the chunk objects present now (the authority on what arrived)."""
    out: dict[int, int] = {}
    prefix = f"{upload.name}/chunks/"
    for key in ctx.store.list(prefix):
        try:
            index = int(key[len(prefix):])
        except ValueError:
            continue
        ref = ctx.store.stat(key)
        if ref is not None:
            out[index] = ref.size_bytes
    return out


def refresh(ctx: GatewayContext, upload: gw.Upload, *, with_urls: bool, ttl: timedelta) -> gw.Upload:
    """Fill chunks, chunks_stored and, for missing chunks, presigned PUT URLs."""
    del upload.chunks[:]
    if upload.state != gw.UPLOAD_STATE_RECEIVING:
        upload.chunks_stored = upload.chunk_count if upload.state == gw.UPLOAD_STATE_COMMITTED else 0
        return upload
    stored = _stored_chunks(ctx, upload)
    expire = timestamp_pb2.Timestamp()
    expire.GetCurrentTime()
    expire.FromSeconds(expire.seconds + int(ttl.total_seconds()))
    count = 0
    for index in range(upload.chunk_count):
        size = chunk_size(upload, index)
        chunk = upload.chunks.add(index=index, offset_bytes=index * upload.chunk_size_bytes, size_bytes=size)
        chunk.stored = stored.get(index) == size
        count += chunk.stored
        if not chunk.stored and with_urls:
            headers = put_headers(upload, index)
            chunk.put_url = ctx.store.presigned_put(chunk_key(upload.name, index), ttl, headers=headers)
            chunk.put_url_expire_time.CopyFrom(expire)
            chunk.put_headers.update(headers)
    upload.chunks_stored = count
    return upload


def get_upload_doc(ctx: GatewayContext, tenant: str, name: str) -> gw.Upload:
    return records.get_owned(ctx.store, tenant, gw.Upload, name, what="upload")


def create_upload(ctx: GatewayContext, tenant: str, req: gw.CreateUploadRequest) -> gw.CreateUploadResponse:
    inspection = get_inspection_doc(ctx, tenant, req.parent)
    if inspection.state == gw.INSPECTION_STATE_ARCHIVED:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "INSPECTION_ARCHIVED",
                           f"{inspection.name} is archived", SERVICE)
    spec = req.upload
    v = check_request(req, service=SERVICE)
    problem = file_name_problem(spec.file_name)
    if problem:
        v.add("upload.file_name", problem)
    purpose = purpose_of(spec)
    if purpose not in PURPOSES:
        v.add("upload.purpose", "unknown purpose")
    else:
        _, _, extensions, media_types = PURPOSES[purpose]
        if not problem and Path(spec.file_name).suffix.lower() not in extensions:
            v.add("upload.file_name", f"must end in one of {', '.join(sorted(extensions))} for this purpose")
        if spec.media_type and spec.media_type not in media_types:
            v.add("upload.media_type", f"must be one of {', '.join(sorted(media_types))} for this purpose")
    if not 1 <= spec.size_bytes <= ctx.settings.max_upload_bytes:
        v.add("upload.size_bytes", f"must be in [1, {ctx.settings.max_upload_bytes}]")
    if not SHA256.fullmatch(spec.sha256):
        v.add("upload.sha256", "must be 64 lower-case hexadecimal characters")
    if spec.chunk_size_bytes and not MIN_CHUNK <= spec.chunk_size_bytes <= MAX_CHUNK:
        v.add("upload.chunk_size_bytes", f"must be 0 (8 MiB) or in [{MIN_CHUNK}, {MAX_CHUNK}]")
    if spec.chunk_sha256:
        count = max(1, math.ceil(spec.size_bytes / (spec.chunk_size_bytes or DEFAULT_CHUNK)))
        if len(spec.chunk_sha256) != count:
            v.add("upload.chunk_sha256", f"must have one entry per chunk ({count})")
        for i, sha in enumerate(spec.chunk_sha256[:count]):
            if not SHA256.fullmatch(sha):
                v.add(f"upload.chunk_sha256[{i}]", "must be 64 lower-case hexadecimal characters")
    check_id(v, "upload_id", req.upload_id)
    v.raise_if_any()

    if req.request_id:
        replay_key = f"_gateway/requests/{tenant}/upload/{req.request_id}"
        if ctx.store.exists(replay_key):
            existing = get_upload_doc(ctx, tenant, ctx.store.get_bytes(replay_key).decode())
            return gw.CreateUploadResponse(upload=refresh(ctx, existing, with_urls=True,
                                                          ttl=_ttl(req.url_ttl, ctx.settings.url_ttl_s)))
    upload = gw.Upload()
    upload.CopyFrom(spec)
    upload.purpose = purpose
    upload.name = f"{inspection.name}/uploads/{req.upload_id or new_id()}"
    if records.load(ctx.store, gw.Upload, upload.name) is not None:
        raise ServiceError(grpc.StatusCode.ALREADY_EXISTS, "UPLOAD_EXISTS", f"{upload.name} exists", SERVICE)
    if ctx.store.exists(final_key(inspection.name, upload)):
        raise ServiceError(grpc.StatusCode.ALREADY_EXISTS, "FILE_EXISTS",
                           f"{spec.file_name!r} is already committed to this inspection", SERVICE,
                           {"file_name": spec.file_name})
    upload.chunk_size_bytes = spec.chunk_size_bytes or DEFAULT_CHUNK
    upload.chunk_count = max(1, math.ceil(upload.size_bytes / upload.chunk_size_bytes))
    upload.state = gw.UPLOAD_STATE_RECEIVING
    upload.create_time.CopyFrom(now())
    upload.update_time.CopyFrom(upload.create_time)
    upload.expire_time.FromSeconds(upload.create_time.seconds + ctx.settings.upload_expiry_s)
    open_count, in_flight = open_uploads.in_flight(ctx.store, tenant)
    if open_count >= ctx.settings.max_tenant_uploads_in_flight:
        raise exhausted("TENANT_UPLOADS_IN_FLIGHT", "max_tenant_uploads_in_flight",
                        ctx.settings.max_tenant_uploads_in_flight,
                        f"the tenant has {open_count} uploads still receiving; commit them or let them expire",
                        retry_after_s=60, uploads_in_flight=str(open_count))
    limit = ctx.settings.max_tenant_upload_bytes_in_flight
    if in_flight + upload.size_bytes > limit:
        raise ServiceError(grpc.StatusCode.RESOURCE_EXHAUSTED, "UPLOAD_BYTES_IN_FLIGHT",
                           f"upload.size_bytes: the tenant's uploads still receiving declare {in_flight} bytes; "
                           f"with this one they would pass the limit of {limit} bytes. Commit or let uploads "
                           "expire first", SERVICE, {"field": "upload.size_bytes", "limit_bytes": str(limit),
                                                     "limit": "max_tenant_upload_bytes_in_flight",
                                                     "in_flight_bytes": str(in_flight)})
    storage_usage.check(ctx.store, tenant, ctx.settings.max_tenant_storage_bytes, in_flight + upload.size_bytes,
                        what=f"with uploads still receiving ({in_flight} bytes), this upload's {upload.size_bytes}")
    open_uploads.add(ctx.store, upload)
    records.save(ctx.store, upload)
    if req.request_id:
        ctx.store.put_bytes(upload.name.encode(), f"_gateway/requests/{tenant}/upload/{req.request_id}",
                            media_type="text/plain")
    return gw.CreateUploadResponse(upload=refresh(ctx, upload, with_urls=True,
                                                  ttl=_ttl(req.url_ttl, ctx.settings.url_ttl_s)))


def get_upload(ctx: GatewayContext, tenant: str, req: gw.GetUploadRequest) -> gw.GetUploadResponse:
    upload = get_upload_doc(ctx, tenant, req.name)
    return gw.GetUploadResponse(upload=refresh(ctx, upload, with_urls=True,
                                               ttl=_ttl(req.url_ttl, ctx.settings.url_ttl_s)))


def list_uploads(ctx: GatewayContext, tenant: str, req: gw.ListUploadsRequest) -> gw.ListUploadsResponse:
    get_inspection_doc(ctx, tenant, req.parent)
    items, token, total = records.list_children(ctx.store, gw.Upload, req.parent, "uploads", req.page_size,
                                                req.page_token)
    ttl = timedelta(seconds=ctx.settings.url_ttl_s)
    uploads = [refresh(ctx, u, with_urls=req.include_urls, ttl=ttl) for u in items]
    return gw.ListUploadsResponse(uploads=uploads, next_page_token=token, total_size=total)


def put_chunk(ctx: GatewayContext, tenant: str, name: str, index: int, body: IO[bytes], length: int) -> gw.Upload:
    """Store one chunk received through the HTTP API (the body is spooled to disk, never held in memory)."""
    upload = get_upload_doc(ctx, tenant, name)
    if upload.state != gw.UPLOAD_STATE_RECEIVING:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "UPLOAD_NOT_RECEIVING",
                           f"{name} is {gw.UploadState.Name(upload.state)}", SERVICE)
    check_chunk_length(upload, index, length)
    expected = chunk_size(upload, index)
    if index == 0 and purpose_of(upload) == gw.UPLOAD_PURPOSE_IMAGE:
        head = body.read(32)
        body.seek(0)
        kind = sniff_image(head)
        if kind is None:
            raise ServiceError(grpc.StatusCode.INVALID_ARGUMENT, "NOT_AN_IMAGE",
                               "the body is not a JPEG, PNG or TIFF image; nothing was stored", SERVICE,
                               {"file_name": upload.file_name})
    with tempfile.NamedTemporaryFile(prefix="chunk-", dir=ctx.settings.work_dir if ctx.settings.work_dir.exists()
                                     else None) as tmp:
        copied, sha = 0, hashlib.sha256()
        while data := body.read(1024 * 1024):
            tmp.write(data)
            sha.update(data)
            copied += len(data)
        tmp.flush()
        if copied != expected:
            raise bad_field("body", f"chunk {index} must be exactly {expected} bytes, got {copied}", service=SERVICE)
        declared = chunk_sha256(upload, index)
        if declared and sha.hexdigest() != declared:
            raise ServiceError(grpc.StatusCode.INVALID_ARGUMENT, "SHA256_MISMATCH",
                               f"chunk {index} does not match its declared upload.chunk_sha256[{index}]; "
                               "nothing was stored", SERVICE, {"field": f"upload.chunk_sha256[{index}]"})
        ctx.store.put_file(Path(tmp.name), chunk_key(name, index), media_type="application/octet-stream",
                           role="upload_chunk")
    refreshed = refresh(ctx, upload, with_urls=False, ttl=timedelta(seconds=ctx.settings.url_ttl_s))
    _announce(ctx, refreshed)
    return refreshed


def _announce(ctx: GatewayContext, upload: gw.Upload) -> None:
    if ctx.bus is None:
        return
    event = events_pb2.UploadEvent(upload=upload.name, chunks_received=upload.chunks_stored,
                                   chunk_count=upload.chunk_count,
                                   committed=upload.state == gw.UPLOAD_STATE_COMMITTED, event_time=now())
    if upload.HasField("artifact"):
        event.artifact.CopyFrom(upload.artifact)
    ctx.bus.publish_event(service="gateway", event="upload", inspection=_inspection_of(upload.name),
                          message=event)


def discard_bytes(ctx: GatewayContext, upload_name: str) -> None:
    """Delete an upload's chunks and staging object (its record stays) and drop it from the open index."""
    ctx.store.delete_prefix(f"{upload_name}/chunks/")
    ctx.store.delete_prefix(f"{upload_name}/staging/")
    open_uploads.remove(ctx.store, upload_name)


def _fail(ctx: GatewayContext, upload: gw.Upload, err: ServiceError) -> ServiceError:
    discard_bytes(ctx, upload.name)
    open_uploads.remove(ctx.store, upload.name)
    upload.state = gw.UPLOAD_STATE_FAILED
    upload.error.CopyFrom(err.to_status())
    upload.update_time.CopyFrom(now())
    records.save(ctx.store, upload)
    return err


def commit_upload(ctx: GatewayContext, tenant: str, req: gw.CommitUploadRequest) -> gw.CommitUploadResponse:
    upload = get_upload_doc(ctx, tenant, req.name)
    if upload.state == gw.UPLOAD_STATE_COMMITTED:
        return gw.CommitUploadResponse(upload=refresh(ctx, upload, with_urls=False, ttl=timedelta(0)),
                                       artifact=upload.artifact)
    if upload.state != gw.UPLOAD_STATE_RECEIVING:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "UPLOAD_NOT_RECEIVING",
                           f"{upload.name} is {gw.UploadState.Name(upload.state)}", SERVICE)
    inspection = _inspection_of(upload.name)
    target = final_key(inspection, upload)
    existing = ctx.store.stat(target)
    if existing is not None and upload.sha256 and existing.sha256 == upload.sha256.lower():
        # A commit that stopped after composing the final object (a crash, a lost store connection) finishes
        # now: the bytes are the declared ones, so the upload is that object.
        info = _check_image(ctx, upload, existing) if purpose_of(upload) == gw.UPLOAD_PURPOSE_IMAGE else None
        return _committed(ctx, upload, inspection, existing, info)
    stored = _stored_chunks(ctx, upload)
    missing = [i for i in range(upload.chunk_count) if stored.get(i) != chunk_size(upload, i)]
    if missing:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "CHUNKS_MISSING",
                           f"{len(missing)} chunks missing or short, first {missing[:10]}", SERVICE,
                           {"missing_chunks": ",".join(map(str, missing[:100]))})
    if existing is not None:
        raise ServiceError(grpc.StatusCode.ALREADY_EXISTS, "FILE_EXISTS",
                           f"{upload.file_name!r} is already committed to this inspection", SERVICE)
    purpose_role = PURPOSES[purpose_of(upload)][1]
    # Compose into a private key first: the final name appears only once the content is verified, and the
    # staging object goes whatever happens (a refused image, an unexpected error, a lost store connection).
    staging = f"{upload.name}/staging/{upload.file_name}"
    try:
        try:
            ref = ctx.store.compose([chunk_key(upload.name, i) for i in range(upload.chunk_count)], staging,
                                    media_type=upload.media_type or "application/octet-stream", role=purpose_role,
                                    expected_sha256=upload.sha256)
        except IntegrityError as exc:
            raise _fail(ctx, upload, ServiceError(grpc.StatusCode.INVALID_ARGUMENT, "SHA256_MISMATCH", str(exc),
                                                  SERVICE)) from None
        info = None
        if purpose_of(upload) == gw.UPLOAD_PURPOSE_IMAGE:
            info = _check_image(ctx, upload, ref)
        final = ctx.store.compose([staging], target, media_type=upload.media_type or ref.media_type,
                                  role=purpose_role, expected_sha256=upload.sha256)
    finally:
        ctx.store.delete_prefix(f"{upload.name}/staging/")
    return _committed(ctx, upload, inspection, final, info)


def _committed(ctx: GatewayContext, upload: gw.Upload, inspection: str, final: common_pb2.ArtifactRef,
               info: gw.ImageInfo | None) -> gw.CommitUploadResponse:
    """Index the verified final object, drop the chunks and mark the upload COMMITTED (in that order: a crash
    in between leaves it RECEIVING, and the commit's retry comes back here)."""
    storage_usage.record(ctx.store, inspection, [final])
    discard_bytes(ctx, upload.name)
    upload.state = gw.UPLOAD_STATE_COMMITTED
    upload.artifact.CopyFrom(final)
    if info is not None:
        upload.image_info.CopyFrom(info)
    upload.update_time.CopyFrom(now())
    records.save(ctx.store, upload)
    images = sum(1 for _ in ctx.store.list(f"{inspection}/images/"))
    set_inspection_fields(ctx, inspection, image_count=images)
    _announce(ctx, upload)
    return gw.CommitUploadResponse(upload=refresh(ctx, upload, with_urls=False, ttl=timedelta(0)),
                                   artifact=final)


def _check_image(ctx: GatewayContext, upload: gw.Upload, staged: common_pb2.ArtifactRef) -> gw.ImageInfo:
    """Decode the staged image; refuse (and fail the upload) when it is not one or not what it says it is."""
    with tempfile.TemporaryDirectory(prefix="commit-") as tmp:
        local = ctx.store.download(staged, Path(tmp) / "file")
        try:
            checked = inspect_image(local)
        except ImageCheckError as exc:
            raise _fail(ctx, upload, ServiceError(grpc.StatusCode.INVALID_ARGUMENT, "NOT_AN_IMAGE",
                                                  f"{upload.file_name}: {exc}; nothing was stored", SERVICE,
                                                  {"file_name": upload.file_name})) from None
    problems = []
    if upload.media_type and upload.media_type != MEDIA_TYPES[checked.kind]:
        problems.append(f"upload.media_type is {upload.media_type!r} but the file is {MEDIA_TYPES[checked.kind]}")
    if Path(upload.file_name).suffix.lower() not in EXTENSIONS[checked.kind]:
        problems.append(f"upload.file_name ends in {Path(upload.file_name).suffix!r} but the file is "
                        f"{checked.kind.upper()}")
    if problems:
        raise _fail(ctx, upload, ServiceError(grpc.StatusCode.INVALID_ARGUMENT, "MEDIA_TYPE_MISMATCH",
                                              "; ".join(problems) + "; nothing was stored", SERVICE,
                                              {"file_name": upload.file_name, "decoded": checked.kind}))
    return checked.info


def sweep_expired(ctx: GatewayContext, *, now_s: float | None = None) -> list[str]:
    """Expire open uploads past their expire_time: chunks and staging deleted, state EXPIRED; returns names.

    Safe on any number of replicas at once: every step is idempotent. Entries whose upload is already
    committed or failed, or whose inspection was deleted, lose their leftover bytes too.
    """
    now_s = time.time() if now_s is None else now_s
    swept = []
    for entry in list(open_uploads.entries(ctx.store)):
        if entry.expire_s > now_s:
            continue
        upload = records.load(ctx.store, gw.Upload, entry.upload)
        discard_bytes(ctx, entry.upload)
        if upload is not None and upload.state == gw.UPLOAD_STATE_RECEIVING:
            upload.state = gw.UPLOAD_STATE_EXPIRED
            upload.update_time.CopyFrom(now())
            records.save(ctx.store, upload)
        swept.append(entry.upload)
    return swept


class UploadSweeper(Companion):
    """Runs sweep_expired every `interval_s` seconds on a daemon thread beside the gateway's servers."""

    def __init__(self, ctx: GatewayContext, interval_s: float) -> None:
        self.ctx = ctx
        self.interval_s = interval_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="upload-sweeper", daemon=True)

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            try:
                swept = sweep_expired(self.ctx)
                if swept:
                    log.info("expired uploads", extra={"fields": {"uploads": swept}})
            except Exception:
                log.exception("upload sweep failed; retried at the next interval")

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)
