"""The per-tenant storage quota (max_tenant_storage_bytes) on a real MinIO: bytes counted at write, refused
before anything is written (429 with a problem body naming the quota / RESOURCE_EXHAUSTED with a QuotaFailure),
the count kept across a gateway restart, recounted from the store when its document is missing, and correct
after deletes."""

from __future__ import annotations

import hashlib

import grpc
import pytest
from google.rpc import error_details_pb2, status_pb2

from bridgeinspect.gateway import storage_usage
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.gateway.v1 import gateway_pb2_grpc as gw_grpc
from tests.contract.gateway_helpers import jpeg_bytes
from tests.security.conftest import Gateway

QUOTA = "max_tenant_storage_bytes"


def _inspection(g: Gateway, key: str, tenant: str, inspection: str = "in-1") -> str:
    c = g.http(key)
    if c.get(f"/v1/tenants/{tenant}/bridges/br").status_code == 404:
        assert c.post(f"/v1/tenants/{tenant}/bridges", params={"bridge_id": "br"},
                      json={"display_name": "B"}).status_code == 201
    resp = c.post(f"/v1/tenants/{tenant}/bridges/br/inspections", params={"inspection_id": inspection},
                  json={"display_name": "I"})
    assert resp.status_code == 201, resp.text
    return str(resp.json()["name"])


def _create(g: Gateway, key: str, inspection: str, name: str, data: bytes):  # noqa: ANN202 - httpx.Response
    return g.http(key).post(f"/v1/{inspection}/uploads", json={
        "file_name": name, "size_bytes": str(len(data)), "sha256": hashlib.sha256(data).hexdigest(),
        "media_type": "image/jpeg"})


def _upload(g: Gateway, key: str, inspection: str, name: str, data: bytes) -> None:
    c = g.http(key)
    created = _create(g, key, inspection, name, data)
    assert created.status_code == 201, created.text
    upload = created.json()["name"]
    assert c.put(f"/v1/{upload}/chunks/0", content=data).status_code == 200
    assert c.post(f"/v1/{upload}:commit").status_code == 200


def test_storage_quota_counts_refuses_survives_restart_and_follows_deletes(start_gateway) -> None:
    images = [jpeg_bytes(320, 240, seed=s) for s in range(3)]
    limit = len(images[0]) + len(images[1]) + len(images[2]) // 2  # room for two images, not three
    g = start_gateway(max_tenant_storage_bytes=limit)
    key, other = g.new_tenant("acme"), g.new_tenant("other")
    inspection = _inspection(g, key, "acme")
    _upload(g, key, inspection, "a.jpg", images[0])
    _upload(g, key, inspection, "b.jpg", images[1])
    store = g.gctx.store
    assert storage_usage.used_bytes(store, "acme") == len(images[0]) + len(images[1])

    # Refused before anything is written: no upload document, nothing in flight, the count unchanged.
    uploads_before = sorted(store.list(f"{inspection}/uploads/"))
    refused = _create(g, key, inspection, "c.jpg", images[2])
    assert refused.status_code == 429, refused.text
    body = refused.json()
    assert body["reason"] == "STORAGE_QUOTA_EXCEEDED" and body["metadata"]["limit"] == QUOTA
    assert body["quota_violations"][0]["subject"] == f"tenant:{QUOTA}" and QUOTA in body["detail"]
    assert sorted(store.list(f"{inspection}/uploads/")) == uploads_before
    assert storage_usage.used_bytes(store, "acme") == len(images[0]) + len(images[1])

    # gRPC: RESOURCE_EXHAUSTED carrying a QuotaFailure that names the quota.
    stub = gw_grpc.UploadServiceStub(g.channel)
    with pytest.raises(grpc.RpcError) as err:
        stub.CreateUpload(gw.CreateUploadRequest(parent=inspection, upload=gw.Upload(
            file_name="c.jpg", size_bytes=len(images[2]), sha256=hashlib.sha256(images[2]).hexdigest(),
            media_type="image/jpeg")), metadata=[("x-api-key", key)], timeout=10)
    assert err.value.code() == grpc.StatusCode.RESOURCE_EXHAUSTED
    status = next(status_pb2.Status.FromString(v) for k, v in err.value.trailing_metadata()
                  if k == "grpc-status-details-bin")
    failures = [d for d in status.details if d.Is(error_details_pb2.QuotaFailure.DESCRIPTOR)]
    assert len(failures) == 1
    failure = error_details_pb2.QuotaFailure()
    failures[0].Unpack(failure)
    assert failure.violations[0].subject == f"tenant:{QUOTA}"

    # A run is refused too once the tenant is at its quota (its artifacts would pass it).
    full = start_gateway(max_tenant_storage_bytes=len(images[0]) + len(images[1]))
    run = full.http(key).post(f"/v1/{inspection}/runs", json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}})
    assert run.status_code == 429 and run.json()["reason"] == "STORAGE_QUOTA_EXCEEDED", run.text

    # Another tenant is not affected.
    mine = _inspection(g, other, "other")
    _upload(g, other, mine, "c.jpg", images[2])

    # A restarted gateway (a fresh process state on the same store) reads the same count and refuses alike;
    # without its document the count is recomputed from the store to the same figure.
    again = start_gateway(max_tenant_storage_bytes=limit)
    assert _create(again, key, inspection, "c.jpg", images[2]).status_code == 429
    store.delete(f"{storage_usage.USAGE}acme.json")
    assert storage_usage.used_bytes(store, "acme") == len(images[0]) + len(images[1])

    # Deleting the inspection frees its bytes; the next upload fits.
    assert again.http(key).delete(f"/v1/{inspection}").status_code == 204
    assert storage_usage.used_bytes(store, "acme") == 0
    second = _inspection(again, key, "acme", "in-2")
    _upload(again, key, second, "c.jpg", images[2])
    assert storage_usage.used_bytes(store, "acme") == len(images[2])
    assert storage_usage.used_bytes(store, "other") == len(images[2])


def test_a_count_left_high_by_a_crash_is_corrected_before_it_refuses(start_gateway) -> None:
    data = jpeg_bytes(160, 120, seed=9)
    g = start_gateway(max_tenant_storage_bytes=10 * len(data))
    key = g.new_tenant("acme")
    inspection = _inspection(g, key, "acme")
    _upload(g, key, inspection, "a.jpg", data)
    # As if a gateway deleted an inspection and died before updating the count.
    store = g.gctx.store
    store.put_json({"inspections": {inspection: len(data), "tenants/acme/bridges/br/inspections/gone": 10**12}},
                   f"{storage_usage.USAGE}acme.json")
    assert _create(g, key, inspection, "b.jpg", data).status_code == 201
    assert storage_usage.used_bytes(store, "acme") == len(data)
