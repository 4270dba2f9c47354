"""API keys (HMAC-stored, rotated, revoked) and per-tenant limits (rate, concurrent runs, uploads in flight)
on an in-process gateway over the real MinIO."""

from __future__ import annotations

import hashlib
import hmac

import grpc
import pytest

from bridgeinspect.core.errors import ServiceError
from bridgeinspect.gateway.limits import RateLimiter
from bridgeinspect.gateway.tenancy import Tenancy
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from tests.contract import harness
from tests.security.conftest import ADMIN, Gateway


def _inspection(g: Gateway, tenant: str, key: str) -> str:
    c = g.http(key)
    assert c.post(f"/v1/tenants/{tenant}/bridges", params={"bridge_id": "br"}, json={"display_name": "B"}
                  ).status_code == 201
    resp = c.post(f"/v1/tenants/{tenant}/bridges/br/inspections", params={"inspection_id": "in"},
                  json={"display_name": "I"})
    assert resp.status_code == 201, resp.text
    return str(resp.json()["name"])


def test_keys_are_stored_as_hmac_under_the_server_secret_and_nowhere_in_clear(start_gateway) -> None:
    g = start_gateway(api_key_secret="s3cret-for-test")
    key = g.new_tenant("acme")
    store = g.gctx.store
    stored = [k for k in store.list("_gateway/")]
    blobs = b"".join(store.get_bytes(k) for k in stored)
    assert key.encode() not in blobs and key not in " ".join(stored)
    assert hashlib.sha256(key.encode()).hexdigest() not in " ".join(stored)  # not the old plain digest either
    expected = hmac.new(b"s3cret-for-test", key.encode(), hashlib.sha256).hexdigest()
    assert f"_gateway/api-keys/{expected}.json" in stored
    assert g.gctx.tenancy.authenticate(key) == "acme"
    # The same bucket read by a gateway with another secret cannot verify the key.
    with pytest.raises(ServiceError) as err:
        Tenancy(store, ADMIN, "another-secret").authenticate(key)
    assert err.value.code == grpc.StatusCode.UNAUTHENTICATED


def test_a_key_stored_under_the_old_sha256_digest_still_works_and_is_migrated(start_gateway) -> None:
    g = start_gateway(api_key_secret="s3cret-for-test")
    g.new_tenant("old")
    legacy = "bik_" + "L" * 43
    sha = hashlib.sha256(legacy.encode()).hexdigest()
    g.gctx.store.put_json({"tenant": "old", "created": 1.0}, f"_gateway/api-keys/{sha}.json")
    assert g.gctx.tenancy.authenticate(legacy) == "old"
    assert not g.gctx.store.exists(f"_gateway/api-keys/{sha}.json")
    assert Tenancy(g.gctx.store, ADMIN, "s3cret-for-test").authenticate(legacy) == "old"
    listed = g.http(legacy).get("/v1/tenants/old/apiKeys").json()["api_keys"]
    assert [k["label"] for k in listed] == ["migrated from SHA-256", "first key"]


def test_rotation_then_revocation_over_http(start_gateway) -> None:
    g = start_gateway()
    old = g.new_tenant("acme")
    other = g.new_tenant("other")
    created = g.http(old).post("/v1/tenants/acme/apiKeys", json={"label": "ci"})
    assert created.status_code == 201, created.text
    new = created.json()["api_key"]
    assert created.json()["name"].startswith("tenants/acme/apiKeys/k")
    for key in (old, new):  # both valid during the rotation
        assert g.http(key).get("/v1/tenants/acme/bridges").status_code == 200
    listed = g.http(new).get("/v1/tenants/acme/apiKeys").json()["api_keys"]
    assert [k["active"] for k in listed] == [True, True]
    assert all("api_key" not in k and "digest" not in k for k in listed)
    old_id = listed[0]["key_id"]
    # Another tenant can neither list, issue nor revoke acme's keys, and learns nothing.
    for method, path in (("GET", ""), ("POST", ""), ("DELETE", f"/{old_id}")):
        resp = g.http(other).request(method, f"/v1/tenants/acme/apiKeys{path}", json={} if method == "POST" else None)
        assert resp.status_code == 404 and resp.json()["reason"] == "NOT_FOUND" or resp.status_code == 404, resp.text
    assert g.http(new).delete(f"/v1/tenants/acme/apiKeys/{old_id}").status_code == 204
    resp = g.http(old).get("/v1/tenants/acme/bridges")
    assert resp.status_code == 401 and resp.json()["reason"] == "API_KEY_INVALID"  # at once on this replica
    with pytest.raises(grpc.RpcError) as err:
        g.channel.unary_unary("/bridgeinspect.gateway.v1.BridgeService/ListBridges",
                              request_serializer=gw.ListBridgesRequest.SerializeToString,
                              response_deserializer=gw.ListBridgesResponse.FromString)(
            gw.ListBridgesRequest(parent="tenants/acme"), metadata=[("x-api-key", old)], timeout=10)
    assert err.value.code() == grpc.StatusCode.UNAUTHENTICATED
    assert g.http(new).get("/v1/tenants/acme/bridges").status_code == 200
    # The last active key stays unless the admin revokes it.
    new_id = created.json()["key_id"]
    resp = g.http(new).delete(f"/v1/tenants/acme/apiKeys/{new_id}")
    assert resp.status_code == 400 and resp.json()["reason"] == "LAST_API_KEY", resp.text
    assert g.http(ADMIN).delete(f"/v1/tenants/acme/apiKeys/{new_id}").status_code == 204
    assert g.http(new).get("/v1/tenants/acme/bridges").status_code == 401
    assert g.http(ADMIN).get("/v1/tenants/nobody/apiKeys").status_code == 404


def test_a_revoked_key_stops_on_another_replica_within_the_cache_time(start_gateway) -> None:
    g = start_gateway()
    old = g.new_tenant("acme")
    replica = Tenancy(g.gctx.store, ADMIN)
    replica.KEY_CACHE_S = 0.0
    assert replica.authenticate(old) == "acme"
    g.gctx.tenancy.create_key("acme")
    old_id = g.gctx.tenancy.list_keys("acme")[0]["key_id"]
    g.gctx.tenancy.revoke_key("acme", old_id)
    with pytest.raises(ServiceError):
        replica.authenticate(old)


def test_rate_limiter_refills_at_its_rate() -> None:
    now = [0.0]
    limit = RateLimiter(rate_per_s=2.0, burst=3, clock=lambda: now[0])
    for _ in range(3):
        limit("a")
    with pytest.raises(ServiceError) as err:
        limit("a")
    assert err.value.code == grpc.StatusCode.RESOURCE_EXHAUSTED and err.value.reason == "RATE_LIMITED"
    assert err.value.metadata["limit"] == "tenant_rate_limit_per_s" and err.value.metadata["retry_after_s"] == "1"
    limit("b")  # another tenant has its own bucket
    now[0] = 0.5
    limit("a")
    with pytest.raises(ServiceError):
        limit("a")
    RateLimiter(rate_per_s=0, burst=1)("a")  # 0 turns it off


def test_rate_limit_answers_429_over_http_and_resource_exhausted_over_grpc(start_gateway) -> None:
    g = start_gateway(tenant_rate_limit_per_s=0.01, tenant_rate_burst=5)
    key = g.new_tenant("acme")
    other = g.new_tenant("other")
    c = g.http(key)
    codes = [c.get("/v1/tenants/acme/bridges").status_code for _ in range(5)]
    resp = c.get("/v1/tenants/acme/bridges")
    assert codes == [200] * 5 and resp.status_code == 429, (codes, resp.text)
    body = resp.json()
    assert body["reason"] == "RATE_LIMITED" and body["metadata"]["limit"] == "tenant_rate_limit_per_s"
    assert "tenant_rate_limit_per_s" in body["detail"] and int(resp.headers["retry-after"]) >= 1
    call = g.channel.unary_unary("/bridgeinspect.gateway.v1.BridgeService/ListBridges",
                                 request_serializer=gw.ListBridgesRequest.SerializeToString,
                                 response_deserializer=gw.ListBridgesResponse.FromString)
    with pytest.raises(grpc.RpcError) as err:
        call(gw.ListBridgesRequest(parent="tenants/acme"), metadata=[("x-api-key", key)], timeout=10)
    assert err.value.code() == grpc.StatusCode.RESOURCE_EXHAUSTED
    info = harness.decode_error(err.value)[0]
    assert info.reason == "RATE_LIMITED" and info.metadata["limit"] == "tenant_rate_limit_per_s"
    assert g.http(other).get("/v1/tenants/other/bridges").status_code == 200  # B is not slowed by A


def test_concurrent_runs_are_capped_per_tenant(start_gateway, blackhole) -> None:
    g = start_gateway(max_tenant_concurrent_runs=2, targets={"reporter": blackhole})
    key = g.new_tenant("acme")
    c = g.http(key)
    assert c.post("/v1/tenants/acme/bridges", params={"bridge_id": "br"}, json={"display_name": "B"}
                  ).status_code == 201
    codes = []
    for i in range(3):
        name = c.post("/v1/tenants/acme/bridges/br/inspections", params={"inspection_id": f"in-{i}"},
                      json={"display_name": "I"}).json()["name"]
        resp = c.post(f"/v1/{name}/runs", json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}})
        codes.append(resp.status_code)
    assert codes == [202, 202, 429], codes
    body = resp.json()
    assert body["reason"] == "TENANT_CONCURRENT_RUNS" and body["metadata"]["limit"] == "max_tenant_concurrent_runs"
    # Cancelling one frees its place.
    first = c.get("/v1/tenants/acme/bridges/br/inspections/in-0/runs").json()["runs"][0]["name"]
    assert c.post(f"/v1/{first}:cancel").status_code == 200
    g.app.runtime.operations.wait(c.get(f"/v1/{first}").json()["operation"], timeout_s=30)
    assert c.post(f"/v1/{name}/runs", json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}}).status_code == 202


def test_uploads_in_flight_are_capped_per_tenant(start_gateway) -> None:
    g = start_gateway(max_tenant_uploads_in_flight=3)
    key = g.new_tenant("acme")
    inspection = _inspection(g, "acme", key)
    codes = [g.http(key).post(f"/v1/{inspection}/uploads", json={
        "file_name": f"a{i}.jpg", "size_bytes": "10", "sha256": "0" * 64, "media_type": "image/jpeg"}).status_code
        for i in range(4)]
    assert codes == [201, 201, 201, 429], codes
