"""Artifact store on MinIO (S3): streaming, content-addressed, atomic from a reader's view.

Every object a service writes becomes an :class:`ArtifactRef` (bucket, key, sha256, size, media type).
Writes whose content hash is not known up front go to a temporary key first and are composed into the
final key server-side, so a reader never sees a partial object under its final name; S3 makes each
single PUT or compose visible only once complete. Large files are streamed in parts and never held in
memory.
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import hmac
import io
import json
import mimetypes
import urllib.parse
import uuid
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from datetime import timedelta
from pathlib import Path
from typing import BinaryIO

import urllib3
from minio import Minio
from minio.commonconfig import ComposeSource
from minio.deleteobjects import DeleteObject
from minio.error import S3Error

from bridgeinspect.common.v1 import common_pb2

PART_SIZE = 16 * 1024 * 1024
READ_CHUNK = 1024 * 1024
SHA_META = "x-amz-meta-sha256"
ROLE_META = "x-amz-meta-role"
TMP_PREFIX = "_tmp/"
OUTAGE_S = 60.0  # a store restart (a MinIO pod rescheduled, a node rebooted) is waited out, not failed
BACKOFF_S, BACKOFF_MAX_S = 0.5, 5.0
CAS_PREFIX = "blobs/sha256/"

mimetypes.add_type("application/vnd.ply", ".ply")
mimetypes.add_type("model/gltf-binary", ".glb")
mimetypes.add_type("model/gltf+json", ".gltf")
mimetypes.add_type("application/vnd.google-earth.kml+xml", ".kml")
mimetypes.add_type("application/geo+json", ".geojson")


def media_type_for(name: str, default: str = "application/octet-stream") -> str:
    """Media type guessed from a file name."""
    return mimetypes.guess_type(name)[0] or default


class ArtifactNotFound(KeyError):
    """The object does not exist."""


class IntegrityError(RuntimeError):
    """Downloaded bytes do not match the reference's sha256 or size."""


class _HashingReader(io.RawIOBase):
    """Wraps a stream and hashes and counts what passes through."""

    def __init__(self, stream: BinaryIO) -> None:
        self._stream = stream
        self.sha = hashlib.sha256()
        self.size = 0

    def readable(self) -> bool:
        return True

    def read(self, n: int = -1) -> bytes:
        data = self._stream.read(n)
        self.sha.update(data)
        self.size += len(data)
        return data


def sha256_file(path: Path) -> tuple[str, int]:
    """SHA-256 hex digest and size of a file, read in chunks."""
    sha, size = hashlib.sha256(), 0
    with path.open("rb") as fh:
        while chunk := fh.read(READ_CHUNK):
            sha.update(chunk)
            size += len(chunk)
    return sha.hexdigest(), size


@dataclass(frozen=True)
class StoreConfig:
    endpoint: str
    access_key: str
    secret_key: str
    bucket: str
    secure: bool = False
    region: str = "us-east-1"
    outage_s: float = OUTAGE_S  # how long a call waits for an unreachable or starting store before failing


def outage_retry(outage_s: float) -> urllib3.Retry:
    """Retries that wait out a store outage of about `outage_s` seconds.

    Only failures where the request cannot have taken effect are retried that long: refused connections
    (connect) and 5xx answers (MinIO says 503 while it starts); a connection lost mid-request (read) is
    retried twice. Every S3 call the store makes is idempotent (whole-object PUTs, composes, deletes), and
    the one conditional write, create_exclusive, answers PreconditionFailed to a repeat.
    """
    tries, waited = 0, 0.0
    while waited < outage_s:
        waited += min(BACKOFF_MAX_S, BACKOFF_S * 2 ** tries)
        tries += 1
    return urllib3.Retry(total=None, connect=tries, read=2, status=tries, other=0, redirect=0,
                         backoff_factor=BACKOFF_S, backoff_max=BACKOFF_MAX_S, allowed_methods=None,
                         status_forcelist=[500, 502, 503, 504], raise_on_status=False)


class ArtifactStore:
    """One bucket of the object store, with the operations every service needs."""

    def __init__(self, config: StoreConfig) -> None:
        self.config = config
        self.bucket = config.bucket
        http = urllib3.PoolManager(timeout=urllib3.Timeout(connect=5, read=120), maxsize=32,
                                   retries=outage_retry(config.outage_s))
        self.client = self._client(http)
        # Health checks answer at once during an outage instead of waiting it out.
        self._probe = self._client(urllib3.PoolManager(timeout=urllib3.Timeout(connect=2, read=5), maxsize=2,
                                                       retries=urllib3.Retry(total=0, raise_on_status=False)))

    def _client(self, http: urllib3.PoolManager) -> Minio:
        c = self.config
        return Minio(c.endpoint, access_key=c.access_key, secret_key=c.secret_key, secure=c.secure,
                     region=c.region, http_client=http)

    @classmethod
    def from_settings(cls, settings: object) -> ArtifactStore:
        s = settings
        return cls(
            StoreConfig(
                endpoint=s.s3_endpoint,  # type: ignore[attr-defined]
                access_key=s.s3_access_key,  # type: ignore[attr-defined]
                secret_key=s.s3_secret_key,  # type: ignore[attr-defined]
                bucket=s.s3_bucket,  # type: ignore[attr-defined]
                secure=s.s3_secure,  # type: ignore[attr-defined]
                region=s.s3_region,  # type: ignore[attr-defined]
                outage_s=s.s3_outage_s,  # type: ignore[attr-defined]
            )
        )

    # -- bucket -------------------------------------------------------------------------------------------
    def ensure_bucket(self) -> None:
        """Create the bucket when it does not exist (safe to call from many processes)."""
        if not self.client.bucket_exists(self.bucket):
            with contextlib.suppress(S3Error):
                self.client.make_bucket(self.bucket, location=self.config.region)
        if not self.client.bucket_exists(self.bucket):
            raise RuntimeError(f"bucket {self.bucket!r} could not be created")

    def healthy(self) -> bool:
        try:
            return self._probe.bucket_exists(self.bucket)
        except Exception:
            return False

    # -- writes -------------------------------------------------------------------------------------------
    def _ref(self, key: str, sha: str, size: int, media_type: str, role: str) -> common_pb2.ArtifactRef:
        return common_pb2.ArtifactRef(
            bucket=self.bucket, key=key, sha256=sha, size_bytes=size, media_type=media_type, role=role
        )

    def put_bytes(
        self, data: bytes, key: str | None = None, *, media_type: str = "application/octet-stream", role: str = ""
    ) -> common_pb2.ArtifactRef:
        """Store bytes under `key` (content-addressed under blobs/sha256/ when None)."""
        sha = hashlib.sha256(data).hexdigest()
        key = key or f"{CAS_PREFIX}{sha[:2]}/{sha}"
        self.client.put_object(
            self.bucket, key, io.BytesIO(data), len(data), content_type=media_type,
            metadata={SHA_META: sha, ROLE_META: role},
        )
        return self._ref(key, sha, len(data), media_type, role)

    def create_exclusive(self, data: bytes, key: str, *, media_type: str = "application/json") -> bool:
        """Write `key` only if it does not exist (S3 conditional write, If-None-Match: *); True when written.

        The store decides atomically, so of several processes creating the same key exactly one gets True:
        the claim that lets one replica, and only one, take over an orphaned operation. minio-py has no
        public conditional PUT, so the request goes through its signed low-level call (pinned version; the
        behaviour is tested against the real server).
        """
        sha = hashlib.sha256(data).hexdigest()
        md5 = base64.b64encode(hashlib.md5(data).digest()).decode()  # S3's integrity header is MD5
        headers: dict[str, str | list[str] | tuple[str]] = {
            "If-None-Match": "*", "Content-Type": media_type, SHA_META: sha, "Content-MD5": md5}
        try:
            self.client._execute("PUT", self.bucket, key, body=data, headers=headers)
        except S3Error as exc:
            if exc.code in {"PreconditionFailed", "ConditionalRequestConflict"}:
                return False
            raise
        return True

    def put_json(self, obj: object, key: str, *, role: str = "") -> common_pb2.ArtifactRef:
        data = json.dumps(obj, indent=1, sort_keys=True, default=str).encode()
        return self.put_bytes(data, key, media_type="application/json", role=role)

    def put_file(
        self, path: Path, key: str | None = None, *, media_type: str | None = None, role: str = ""
    ) -> common_pb2.ArtifactRef:
        """Stream a local file (any size) to `key`; content-addressed when key is None (deduplicated)."""
        path = Path(path)
        sha, size = sha256_file(path)
        media_type = media_type or media_type_for(path.name)
        if key is None:
            key = f"{CAS_PREFIX}{sha[:2]}/{sha}"
            existing = self.stat(key)
            if existing is not None and existing.sha256 == sha:
                return self._ref(key, sha, size, media_type, role)
        self.client.fput_object(
            self.bucket, key, str(path), content_type=media_type, metadata={SHA_META: sha, ROLE_META: role},
            part_size=PART_SIZE,
        )
        return self._ref(key, sha, size, media_type, role)

    def put_stream(
        self,
        stream: BinaryIO,
        key: str,
        *,
        media_type: str = "application/octet-stream",
        role: str = "",
        length: int = -1,
        expected_sha256: str = "",
    ) -> common_pb2.ArtifactRef:
        """Stream of unknown hash to `key`: written to a temporary key, verified, then composed into place.

        Nothing appears under `key` unless the whole stream arrived (and matched expected_sha256 if given).
        """
        reader = _HashingReader(stream)
        tmp = f"{TMP_PREFIX}{uuid.uuid4().hex}"
        self.client.put_object(
            self.bucket, tmp, reader, length, content_type=media_type, part_size=PART_SIZE  # type: ignore[arg-type]
        )
        try:
            sha = reader.sha.hexdigest()
            if expected_sha256 and sha != expected_sha256.lower():
                raise IntegrityError(f"sha256 mismatch for {key}: got {sha}, expected {expected_sha256}")
            self.client.compose_object(
                self.bucket, key, [ComposeSource(self.bucket, tmp)], metadata={SHA_META: sha, ROLE_META: role}
            )
        finally:
            self.client.remove_object(self.bucket, tmp)
        return self._ref(key, sha, reader.size, media_type, role)

    def compose(
        self, parts: list[str], key: str, *, media_type: str, role: str = "", expected_sha256: str = ""
    ) -> common_pb2.ArtifactRef:
        """Concatenate stored parts into `key` server-side (each part but the last at least 5 MiB).

        The hash is computed by streaming the parts (the bytes pass this process once, never in memory).
        """
        sha, size = hashlib.sha256(), 0
        for part in parts:
            for chunk in self.iter_chunks(part):
                sha.update(chunk)
                size += len(chunk)
        digest = sha.hexdigest()
        if expected_sha256 and digest != expected_sha256.lower():
            raise IntegrityError(f"sha256 mismatch for {key}: got {digest}, expected {expected_sha256}")
        self.client.compose_object(
            self.bucket, key, [ComposeSource(self.bucket, p) for p in parts],
            metadata={SHA_META: digest, ROLE_META: role, "Content-Type": media_type},
        )
        return self._ref(key, digest, size, media_type, role)

    # -- reads --------------------------------------------------------------------------------------------
    def stat(self, key: str) -> common_pb2.ArtifactRef | None:
        """The reference of a stored object, or None when absent."""
        try:
            st = self.client.stat_object(self.bucket, key)
        except S3Error as exc:
            if exc.code in {"NoSuchKey", "NoSuchObject", "NotFound"}:
                return None
            raise
        meta = {k.lower(): v for k, v in (st.metadata or {}).items()}
        return self._ref(
            key, meta.get(SHA_META, ""), st.size or 0, st.content_type or "application/octet-stream",
            meta.get(ROLE_META, ""),
        )

    def exists(self, key: str) -> bool:
        return self.stat(key) is not None

    def iter_chunks(self, key: str, chunk_size: int = READ_CHUNK) -> Iterator[bytes]:
        """Stream an object's bytes in chunks."""
        try:
            resp = self.client.get_object(self.bucket, key)
        except S3Error as exc:
            if exc.code in {"NoSuchKey", "NoSuchObject"}:
                raise ArtifactNotFound(key) from None
            raise
        try:
            yield from resp.stream(chunk_size)
        finally:
            resp.close()
            resp.release_conn()

    def get_bytes(self, key: str) -> bytes:
        return b"".join(self.iter_chunks(key))

    def get_json(self, key: str) -> object:
        return json.loads(self.get_bytes(key))

    def download(self, ref: common_pb2.ArtifactRef | str, path: Path, *, verify: bool = True) -> Path:
        """Stream an object to a local file (written beside it, then renamed); verify its sha256."""
        key = ref if isinstance(ref, str) else ref.key
        expected = "" if isinstance(ref, str) else ref.sha256
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.part")
        sha = hashlib.sha256()
        try:
            with tmp.open("wb") as fh:
                for chunk in self.iter_chunks(key):
                    sha.update(chunk)
                    fh.write(chunk)
            if verify and expected and sha.hexdigest() != expected:
                raise IntegrityError(f"{key}: sha256 {sha.hexdigest()} != {expected}")
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)
        return path

    def list(self, prefix: str, *, recursive: bool = True, start_after: str | None = None) -> Iterator[str]:
        """Keys under a prefix in lexical order."""
        for obj in self.client.list_objects(self.bucket, prefix=prefix, recursive=recursive,
                                            start_after=start_after):
            if obj.object_name is not None:
                yield obj.object_name

    # -- deletes and URLs ---------------------------------------------------------------------------------
    def delete(self, key: str) -> None:
        self.client.remove_object(self.bucket, key)

    def delete_prefix(self, prefix: str) -> int:
        """Delete every object under a prefix; returns how many were deleted."""
        if not prefix or prefix == "/":
            raise ValueError("refusing to delete the whole bucket")
        keys = list(self.list(prefix))
        errors = list(self.client.remove_objects(self.bucket, [DeleteObject(k) for k in keys]))
        if errors:
            raise RuntimeError(f"could not delete {len(errors)} objects under {prefix}: {errors[0]}")
        return len(keys)

    def presigned_get(self, key: str, expires: timedelta = timedelta(minutes=15)) -> str:
        return self.client.presigned_get_object(self.bucket, key, expires=expires)

    def presigned_put(self, key: str, expires: timedelta = timedelta(minutes=15), *,
                      headers: Mapping[str, str] | None = None) -> str:
        """A presigned PUT URL for one object; `headers` (e.g. Content-Length) are signed with it.

        A signed header must be sent with exactly that value or the store refuses the PUT (403), so a URL for
        a 95-byte chunk cannot store 20 MiB, and one signed with x-amz-checksum-sha256 stores only those bytes.
        """
        url = self.client.presigned_put_object(self.bucket, key, expires=expires)
        if not headers:
            return url
        return sign_headers_into(url, headers, secret_key=self.config.secret_key)


def _uri_encode(value: str) -> str:
    return urllib.parse.quote(value, safe="-_.~")


def sign_headers_into(url: str, headers: Mapping[str, str], *, secret_key: str) -> str:
    """Re-sign a SigV4 presigned URL so that it also signs `headers` (AWS SigV4 query authentication).

    minio-py presigns only the host header; S3 and MinIO verify every header named in X-Amz-SignedHeaders
    against the request (MinIO compares content-length with the request's actual length). The canonical
    request is rebuilt as the SigV4 specification defines it, with the payload left unsigned.
    """
    parts = urllib.parse.urlsplit(url)
    query = [p.split("=", 1) for p in parts.query.split("&") if p and not p.startswith("X-Amz-Signature=")]
    params = {k: urllib.parse.unquote(v) for k, v in query}
    canonical_headers = {"host": parts.netloc, **{k.lower(): " ".join(str(v).split()) for k, v in headers.items()}}
    signed = ";".join(sorted(canonical_headers))
    params["X-Amz-SignedHeaders"] = signed
    canonical_query = "&".join(f"{_uri_encode(k)}={_uri_encode(v)}" for k, v in sorted(params.items()))
    canonical_request = "\n".join([
        "PUT", parts.path or "/", canonical_query,
        "".join(f"{k}:{canonical_headers[k]}\n" for k in sorted(canonical_headers)), signed, "UNSIGNED-PAYLOAD",
    ])
    _, date, region, service, terminal = params["X-Amz-Credential"].split("/")
    scope = f"{date}/{region}/{service}/{terminal}"
    to_sign = "\n".join(["AWS4-HMAC-SHA256", params["X-Amz-Date"], scope,
                         hashlib.sha256(canonical_request.encode()).hexdigest()])
    key = ("AWS4" + secret_key).encode()
    for piece in (date, region, service, terminal):
        key = hmac.new(key, piece.encode(), hashlib.sha256).digest()
    signature = hmac.new(key, to_sign.encode(), hashlib.sha256).hexdigest()
    return urllib.parse.urlunsplit(parts._replace(query=f"{canonical_query}&X-Amz-Signature={signature}"))
