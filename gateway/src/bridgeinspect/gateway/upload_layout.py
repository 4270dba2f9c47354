"""Where an upload's bytes go and how they are cut: the purposes (folder, artifact role, extensions, media
types), the file-name rule, the final and chunk keys, and each chunk's size, declared checksum and the headers
signed into its presigned URL."""

from __future__ import annotations

import base64
import unicodedata

from bridgeinspect.core.errors import bad_field
from bridgeinspect.gateway.tenancy import SERVICE
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

MiB = 1024 * 1024
DEFAULT_CHUNK = 8 * MiB
MIN_CHUNK = 5 * MiB  # S3 compose needs every part but the last to be at least 5 MiB
MAX_CHUNK = 64 * MiB
PURPOSES = {
    gw.UPLOAD_PURPOSE_IMAGE: ("images", "image", {".jpg", ".jpeg", ".png", ".tif", ".tiff"},
                              {"image/jpeg", "image/png", "image/tiff"}),
    gw.UPLOAD_PURPOSE_MESH: ("meshes", "mesh", {".ply", ".obj", ".gltf", ".glb"},
                             {"application/vnd.ply", "model/obj", "model/gltf+json", "model/gltf-binary",
                              "application/octet-stream"}),
    gw.UPLOAD_PURPOSE_POINT_CLOUD: ("clouds", "point_cloud", {".ply", ".las", ".laz", ".pcd", ".xyz"},
                                    {"application/vnd.ply", "application/vnd.las", "application/octet-stream",
                                     "text/plain"}),
    gw.UPLOAD_PURPOSE_FLIGHT_LOG: ("flight-logs", "flight_log", {".json", ".csv", ".kml", ".txt"},
                                   {"application/json", "text/csv", "application/vnd.google-earth.kml+xml",
                                    "text/plain"}),
}


def file_name_problem(name: str) -> str | None:
    """Why a file name is refused, or None: a plain base name, no traversal, no control characters."""
    if not name:
        return "is required"
    if len(name.encode()) > 255:
        return "must be at most 255 bytes"
    if "/" in name or "\\" in name:
        return "must be a base name without path separators"
    if name in (".", "..") or ".." in name:
        return "must not contain '..'"
    if name.startswith("."):
        return "must not start with a dot"
    if any(unicodedata.category(c).startswith("C") for c in name):
        return "must not contain control characters"
    return None


def purpose_of(upload: gw.Upload) -> gw.UploadPurpose:
    return upload.purpose or gw.UPLOAD_PURPOSE_IMAGE


def final_key(inspection: str, upload: gw.Upload) -> str:
    folder = PURPOSES[purpose_of(upload)][0]
    return f"{inspection}/{folder}/{upload.file_name}"


def chunk_key(upload_name: str, index: int) -> str:
    return f"{upload_name}/chunks/{index:06d}"


def chunk_size(upload: gw.Upload, index: int) -> int:
    last = upload.chunk_count - 1
    if index < last:
        return upload.chunk_size_bytes
    return upload.size_bytes - upload.chunk_size_bytes * last


def chunk_sha256(upload: gw.Upload, index: int) -> str:
    """The chunk's declared SHA-256 (hex), or "" when the client did not declare it."""
    if upload.chunk_sha256:
        return upload.chunk_sha256[index]
    return upload.sha256 if upload.chunk_count == 1 else ""


def put_headers(upload: gw.Upload, index: int) -> dict[str, str]:
    """Headers signed into a chunk's presigned URL: its exact length and, when known, its checksum."""
    headers = {"Content-Length": str(chunk_size(upload, index))}
    sha = chunk_sha256(upload, index)
    if sha:
        headers["x-amz-checksum-sha256"] = base64.b64encode(bytes.fromhex(sha)).decode()
    return headers


def check_chunk_length(upload: gw.Upload, index: int, length: int) -> None:
    """INVALID_ARGUMENT unless `index` is a chunk of the upload and `length` its exact size."""
    if not 0 <= index < upload.chunk_count:
        raise bad_field("index", f"must be in [0, {upload.chunk_count - 1}]", service=SERVICE)
    expected = chunk_size(upload, index)
    if length != expected:
        raise bad_field("body", f"chunk {index} must be exactly {expected} bytes, got {length}", service=SERVICE)
