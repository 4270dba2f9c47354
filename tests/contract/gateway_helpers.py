"""Shared helpers of the gateway's contract tests: a gateway process, tenants, inspections, uploads."""

from __future__ import annotations

import hashlib
import io
import time
import uuid

import httpx
import numpy as np
from PIL import Image

from bridgeinspect.core.localstack import ServiceProcess

ADMIN = "test-admin-key"
MiB = 1024 * 1024


def jpeg_bytes(width: int, height: int, seed: int = 0) -> bytes:
    """A real JPEG (noise compresses badly, so a 3000 x 2000 frame is several MiB)."""
    rng = np.random.default_rng(seed)
    img = Image.fromarray(rng.integers(0, 255, (height, width, 3), dtype=np.uint8))
    buf = io.BytesIO()
    img.save(buf, "JPEG", quality=95)
    return buf.getvalue()


def http_of(proc: ServiceProcess, key: str | None = None) -> httpx.Client:
    headers = {"x-api-key": key} if key else {}
    client = httpx.Client(base_url=f"http://127.0.0.1:{proc.http_port}", headers=headers, timeout=60)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            client.get("/healthz")
            return client
        except httpx.TransportError:
            time.sleep(0.2)
    raise TimeoutError("gateway HTTP not up")


def new_tenant(proc: ServiceProcess) -> tuple[str, str]:
    tenant = f"t-{uuid.uuid4().hex[:8]}"
    resp = http_of(proc, ADMIN).post("/v1/tenants", json={"tenant_id": tenant})
    assert resp.status_code == 201, resp.text
    return tenant, resp.json()["api_key"]


def make_inspection(client: httpx.Client, tenant: str) -> str:
    b = client.post(f"/v1/tenants/{tenant}/bridges", params={"bridge_id": "br-1"},
                    json={"display_name": "Test bridge"})
    assert b.status_code == 201, b.text
    i = client.post(f"/v1/{b.json()['name']}/inspections", params={"inspection_id": "in-1"},
                    json={"display_name": "Test inspection"})
    assert i.status_code == 201, i.text
    return i.json()["name"]


def create_upload(client: httpx.Client, inspection: str, name: str, data: bytes, chunk: int = 5 * MiB,
                  media_type: str = "image/jpeg") -> dict:
    resp = client.post(f"/v1/{inspection}/uploads", json={
        "file_name": name, "size_bytes": str(len(data)), "sha256": hashlib.sha256(data).hexdigest(),
        "media_type": media_type, "chunk_size_bytes": str(chunk)})
    assert resp.status_code == 201, resp.text
    return resp.json()


def put_chunk(client: httpx.Client, upload: dict, index: int, data: bytes) -> httpx.Response:
    chunk = upload["chunks"][index]
    start, size = int(chunk.get("offset_bytes", 0)), int(chunk["size_bytes"])
    return client.put(f"/v1/{upload['name']}/chunks/{index}", content=data[start:start + size])
