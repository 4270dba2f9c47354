"""Artifacts of an inspection: every complete object stored under it, listed from its artifact index
(artifact_index.py) and served by presigned URL."""

from __future__ import annotations

import base64
import re
import unicodedata
from datetime import timedelta

from google.protobuf import timestamp_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import bad_field, not_found
from bridgeinspect.gateway import artifact_index, records
from bridgeinspect.gateway.resources import GatewayContext, get_inspection_doc
from bridgeinspect.gateway.tenancy import SERVICE, require_in_tenant
from bridgeinspect.gateway.v1 import gateway_pb2 as gw


def artifact_id(relative_key: str) -> str:
    """A resource id for an object key below its inspection (reversible, [a-z0-9] only)."""
    return "a" + base64.b32encode(relative_key.encode()).decode().lower().rstrip("=")


MAX_KEY_BYTES = 1024  # S3's limit on an object key
ARTIFACT_ID = re.compile(r"^a[a-z2-7]{1,1700}$")


def key_problem(rel: str) -> str | None:
    """Why a relative object key is not one this API lists, or None: plain segments, no traversal."""
    if not rel or len(rel.encode()) > MAX_KEY_BYTES:
        return f"keys are 1-{MAX_KEY_BYTES} bytes"
    if "\\" in rel or any(unicodedata.category(c).startswith("C") for c in rel):
        return "keys hold no backslash or control character"
    if any(seg in ("", ".", "..") for seg in rel.split("/")):
        return "keys have no empty, '.' or '..' segment (and no leading '/')"
    return None


def relative_key(artifact: str) -> str:
    """The object key below the inspection that an artifact id stands for; INVALID_ARGUMENT for any id this API
    would not have issued (not canonical base32, or decoding to a key with traversal or odd characters)."""
    refused = bad_field("name", "not an artifact id this API returned", service=SERVICE)
    if not ARTIFACT_ID.fullmatch(artifact):
        raise refused
    body = artifact[1:].upper()
    body += "=" * (-len(body) % 8)
    try:
        rel = base64.b32decode(body).decode()
    except (ValueError, UnicodeDecodeError):
        raise refused from None
    if artifact_id(rel) != artifact or key_problem(rel) is not None:
        raise refused
    return rel


def _artifact(inspection: str, ref: common_pb2.ArtifactRef) -> gw.Artifact:
    rel = ref.key[len(inspection) + 1:]
    parts = rel.split("/")
    service = parts[0] if len(parts) > 2 else ("gateway" if parts[0] in ("images", "meshes", "clouds",
                                                                         "flight-logs") else "")
    art = gw.Artifact(name=f"{inspection}/artifacts/{artifact_id(rel)}", ref=ref, role=ref.role,
                      display_name=parts[-1], service=service)
    if len(parts) > 2 and service not in ("images", "gateway"):
        art.operation = f"operations/{parts[1]}"
    return art


def list_artifacts(ctx: GatewayContext, tenant: str, req: gw.ListArtifactsRequest) -> gw.ListArtifactsResponse:
    inspection = get_inspection_doc(ctx, tenant, req.parent)
    if req.page_size < 0:
        raise bad_field("page_size", "must not be negative", service=SERVICE)
    field, _, value = req.filter.partition("=")
    field, value = field.strip(), value.strip().strip('"')
    if req.filter and field not in ("role", "service"):
        raise bad_field("filter", 'supported: role="..." or service="..."', service=SERVICE)
    index = artifact_index.entries(ctx.store, inspection.name)
    items = {k: _artifact(inspection.name, artifact_index.to_ref(ctx.store, k, e)) for k, e in index.items()}
    # Filtered before paging, so every page is full and total_size counts what matches.
    keys = sorted(k for k, a in items.items() if not req.filter or getattr(a, field) == value)
    try:
        chunk, token = records.page(keys, req.page_size, req.page_token, default=100)
    except ValueError as exc:
        raise bad_field("page_token", str(exc), service=SERVICE) from None
    return gw.ListArtifactsResponse(artifacts=[items[k] for k in chunk], next_page_token=token,
                                    total_size=len(keys))


def get_artifact(ctx: GatewayContext, tenant: str, req: gw.GetArtifactRequest) -> gw.GetArtifactResponse:
    require_in_tenant(tenant, req.name, what="artifact")
    inspection, sep, artifact = req.name.partition("/artifacts/")
    if not sep or "/" in artifact or not artifact.startswith("a"):
        raise bad_field("name", "must be {inspection}/artifacts/{artifact}", service=SERVICE)
    get_inspection_doc(ctx, tenant, inspection)
    rel = relative_key(artifact)
    key = f"{inspection}/{rel}"
    ref = ctx.store.stat(key) if artifact_index.visible(key, inspection) else None
    if ref is None:
        raise not_found("artifact", req.name, service=SERVICE)
    art = _artifact(inspection, ref)
    seconds = req.url_ttl.seconds if req.HasField("url_ttl") and req.url_ttl.seconds else ctx.settings.url_ttl_s
    seconds = min(max(seconds, 10), 3600)
    url = ctx.store.presigned_get(key, timedelta(seconds=seconds))
    expire = timestamp_pb2.Timestamp()
    expire.GetCurrentTime()
    expire.FromSeconds(expire.seconds + seconds)
    return gw.GetArtifactResponse(artifact=art, download_url=url, download_url_expire_time=expire)
