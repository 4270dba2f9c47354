"""Tenant B, holding a valid key of its own, tries every HTTP route of the OpenAPI document and every gRPC
method the gateway serves (from its descriptors) on tenant A's bridges, inspections, uploads, runs,
operations, artifacts, pins and API keys. Target: 0 reads, 0 writes, and the same answer for A's real names
as for names that exist nowhere, so B cannot even learn what A has.

Both lists are derived, not written out: a route or method added later is swept too, and one whose request
the sweep cannot build fails the test until the sweep learns it.
"""

from __future__ import annotations

import base64
import re
from urllib.parse import parse_qs, urlsplit, urlunsplit

import grpc
import httpx
from google.protobuf import descriptor_pool, duration_pb2, json_format
from google.protobuf import message as pb_message
from google.protobuf.descriptor import MethodDescriptor
from google.protobuf.message_factory import GetMessageClass
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc

from bridgeinspect.core.server import PUBLIC_SERVICES
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from tests.contract import harness
from tests.security.conftest import ADMIN, Gateway
from tests.security.world import World, build_world, record

# Routes that carry no tenant data: (method, path) -> who may call them.
PUBLIC_ROUTES = {("get", "/healthz"): "anyone (store and service liveness only)",
                 ("post", "/v1/tenants"): "the admin key"}
GHOST = {"bridge": "br-ghost", "inspection": "in-ghost", "upload": "up-ghost", "run": "run-ghost",
         "pin": "pin-ghost", "key_id": "kghost0000000", "artifact": "aghost"}
BODIES = {":ray": {"u": 1, "v": 1}, ":pick": {"origin": [0, 0, 0], "direction": [1, 0, 0], "radius_m": 1},
          "/bridges": {"display_name": "pwned"}, "/inspections": {"display_name": "pwned"},
          "/pins": {"position_enu": {"x": 0}, "note": "pwned"}, "/runs": {}, "/apiKeys": {"label": "pwned"},
          "/uploads": {"file_name": "pwned.jpg", "size_bytes": "10", "sha256": "0" * 64}}


def _fill(template: str, values: dict[str, str]) -> str:
    path = template
    for name, value in values.items():
        path = path.replace("{" + name + "}", value)
    missing = re.findall(r"{(\w+)}", path)
    assert not missing, f"the sweep has no value for {missing} of {template}: teach it the new parameter"
    return path


def _body(template: str) -> dict:
    return next((b for suffix, b in BODIES.items() if template.endswith(suffix) or template.endswith(suffix + "/{"
                 )), {})


def _signature(status: int, body: dict) -> tuple:
    return status, body.get("reason"), tuple(v["field"] for v in body.get("field_violations", []))


def sweep_http(g: Gateway, w: World) -> dict[str, int]:
    """Every (route, method) with B's key on A's names, on ghost names in A's tenant and in a ghost tenant."""
    b = g.http(w.key_b)
    schema = b.get("/openapi.json").json()
    attempts = reads = leaks = routes = 0
    for template, ops in schema["paths"].items():
        for method in ops:
            if (method, template) in PUBLIC_ROUTES:
                continue
            assert template.startswith("/v1/tenants/{tenant}/"), \
                f"{method.upper()} {template} is neither a tenant route nor in PUBLIC_ROUTES"
            routes += 1
            answers = []
            for values in (w.values, w.values | GHOST, w.values | {"tenant": "ghost-tenant"}):
                path = _fill(template, values)
                kwargs = ({"content": b"x"} if method == "put" else
                          {"json": _body(template)} if method in ("post", "patch") else {})
                resp = b.request(method, path, params={"at": "1,2,3"}, **kwargs)
                attempts += 1
                body = resp.json()
                reads += resp.status_code < 400
                leaks += w.leaks(resp.text, path)
                assert resp.status_code == 404 and body["reason"].endswith("NOT_FOUND"), \
                    (method, template, resp.status_code, resp.text[:300])
                answers.append(_signature(resp.status_code, body))
            assert answers[0] == answers[1] == answers[2], \
                f"{method.upper()} {template}: A's names answer {answers[0]}, names that exist nowhere {answers[1]}, " \
                f"a tenant that exists nowhere {answers[2]}"
    return {"http_routes": routes, "http_attempts": attempts, "http_reads": reads, "http_leaks": leaks}


def _noun(method: str) -> str:
    """"GetBridge" -> "bridge", "ListInspections" -> "inspection", "WatchInspectionEvents" -> "inspection"."""
    noun = re.sub(r"^(Get|List|Create|Update|Delete|Commit|Cancel|Watch|Wait)", "", method)
    noun = {"InspectionEvents": "Inspection"}.get(noun, noun)
    return noun.removesuffix("s").lower()


def _request_for(md: MethodDescriptor, names: dict[str, str]) -> pb_message.Message:
    """A request of `md` aimed at A's resource of the method's kind: its name, its parent, or its message."""
    noun = _noun(md.name)
    assert noun in names, f"{md.full_name}: the sweep knows no resource kind '{noun}'; teach it"
    listing = md.name.startswith("List")
    parent = {"bridge": names["tenant"], "inspection": names["bridge"]}.get(noun, names["inspection"])
    doc: dict = {}
    for f in md.input_type.fields:
        if f.name == "name":
            doc["name"] = "operations" if listing else names[noun]
        elif f.name == "parent":
            doc["parent"] = parent
        elif f.name == "inspection" and f.message_type is None:
            doc["inspection"] = names["inspection"]
        elif f.message_type is not None and f.message_type.name.lower() == noun and md.name.startswith("Update"):
            doc[f.name] = {"name": names[noun]}
    assert doc, f"{md.full_name}: no field of the request names one of A's resources; teach the sweep"
    return json_format.ParseDict(doc, GetMessageClass(md.input_type)())


def _served(channel: grpc.Channel) -> list[MethodDescriptor]:
    """Every method the gateway's port serves but health and reflection, from reflection and the descriptors."""
    refl = reflection_pb2_grpc.ServerReflectionStub(channel)
    listed = refl.ServerReflectionInfo(iter([reflection_pb2.ServerReflectionRequest(list_services="")]), timeout=10)
    names = [s.name for r in listed for s in r.list_services_response.service]
    pool = descriptor_pool.Default()
    return [m for n in names if not f"/{n}/".startswith(PUBLIC_SERVICES) for m in pool.FindServiceByName(n).methods]


def _ghosts(names: dict[str, str]) -> dict[str, str]:
    """A's names with the last id replaced by one that exists nowhere (same grammar, same tenant)."""
    out = {k: v.rsplit("/", 1)[0] + "/" + {"api_key": "kghost0000000"}.get(k, "ghost-" + k.replace("_", "-"))
           for k, v in names.items()}
    out["tenant"] = names["tenant"]
    out["artifact"] = names["artifact"].rsplit("/", 1)[0] + "/a" + \
        base64.b32encode(b"images/ghost.jpg").decode().lower().rstrip("=")
    op = names["operation"]
    out["operation"] = op[:-4] + ("0000" if not op.endswith("0000") else "1111")
    return out


def _call(channel: grpc.Channel, md: MethodDescriptor, request: pb_message.Message, key: str
          ) -> pb_message.Message:
    path = f"/{md.containing_service.full_name}/{md.name}"
    out = GetMessageClass(md.output_type)
    if md.server_streaming:
        stream = channel.unary_stream(path, request_serializer=type(request).SerializeToString,
                                      response_deserializer=out.FromString)
        return next(iter(stream(request, metadata=[("x-api-key", key)], timeout=10)))
    unary = channel.unary_unary(path, request_serializer=type(request).SerializeToString,
                                response_deserializer=out.FromString)
    return unary(request, metadata=[("x-api-key", key)], timeout=10)


def sweep_grpc(g: Gateway, w: World) -> dict[str, int]:
    """Every served method with B's key on A's names, ghost names and a ghost tenant's; only ListOperations may
    answer OK (with none of A's operations)."""
    attempts = reads = leaks = 0
    methods = _served(g.channel)
    for md in methods:
        answers = []
        ghost_tenant = {k: v.replace(w.names["tenant"], "tenants/ghost-tenant") for k, v in w.names.items()}
        for names in (w.names, _ghosts(w.names), ghost_tenant):
            request = _request_for(md, names)
            sent = json_format.MessageToJson(request)
            attempts += 1
            try:
                result = _call(g.channel, md, request, w.key_b)
            except grpc.RpcError as err:
                assert err.code() == grpc.StatusCode.NOT_FOUND, (md.full_name, err.code(), err.details())
                leaks += w.leaks(err.details() or "", sent)
                info, fields = harness.decode_error(err)
                answers.append((err.code(), info.reason, tuple(fields)))
                continue
            text = json_format.MessageToJson(result)
            leaks += w.leaks(text, sent)
            reads += md.name != "ListOperations" or bool(getattr(result, "operations", []))
            answers.append(("OK", md.name))
        assert answers[0] == answers[1] == answers[2], \
            f"{md.full_name}: A's names answer {answers[0]}, ghost names {answers[1]}, a ghost tenant {answers[2]}"
    return {"grpc_methods": len(methods), "grpc_attempts": attempts, "grpc_reads": reads, "grpc_leaks": leaks}


def test_tenant_b_reads_and_learns_nothing_of_tenant_a(start_gateway, blackhole) -> None:
    g = start_gateway(targets={"reporter": blackhole})
    w = build_world(g)
    a = g.http(w.key_a)
    before = {k: a.get(f"/v1/{w.names[k]}").json() for k in ("bridge", "inspection", "upload", "pin", "run")}
    keys_before = a.get(f"/v1/{w.names['tenant']}/apiKeys").json()
    http = sweep_http(g, w)
    rpc = sweep_grpc(g, w)
    record("cross_tenant", **http, **rpc)
    assert http["http_reads"] == http["http_leaks"] == rpc["grpc_reads"] == rpc["grpc_leaks"] == 0, (http, rpc)
    assert http["http_routes"] >= 40 and rpc["grpc_methods"] >= 30, (http, rpc)  # the derivation found them all
    # Nothing of A's changed (B's creates, updates, deletes, cancels and revocations all refused).
    for kind, doc in before.items():
        now = a.get(f"/v1/{w.names[kind]}").json()
        if kind == "run":
            assert now["name"] == doc["name"]
            continue
        now.pop("chunks", None), doc.pop("chunks", None)  # presigned URLs are signed afresh on every read
        assert now == doc, kind
    assert a.get(f"/v1/{w.names['tenant']}/apiKeys").json() == keys_before
    assert not [k for k in g.gctx.store.list("tenants/") if "pwned" in k or "ghost" in k]
    assert [b["name"] for b in g.http(w.key_b).get(f"/v1/tenants/{w.tenant_b}/bridges").json().get("bridges", [])
            ] == []
    assert g.http(ADMIN).get(f"/v1/{w.names['tenant']}/apiKeys").status_code == 200


def test_presigned_urls_open_one_object_for_a_short_time(start_gateway, blackhole) -> None:
    g = start_gateway(targets={"reporter": blackhole})
    w = build_world(g)
    a = g.http(w.key_a)
    got = a.get(f"/v1/{w.names['artifact']}").json()
    url = got["download_url"]
    assert httpx.get(url, timeout=10).status_code == 200
    expires = int(parse_qs(urlsplit(url).query)["X-Amz-Expires"][0])
    assert expires <= 900, expires  # settings.url_ttl_s; a request may ask for at most 3,600 s
    # The same signature on any other object (another of A's, B's bucket prefix, the key index) is refused.
    for other in (w.names["committed_upload"] + ".pb", "_gateway/api-key-secret", f"tenants/{w.tenant_b}/x"):
        parts = urlsplit(url)
        bucket = parts.path.split("/")[1]
        forged = urlunsplit(parts._replace(path=f"/{bucket}/{other}"))
        assert httpx.get(forged, timeout=10).status_code == 403, other
    longest = g.channel.unary_unary("/bridgeinspect.gateway.v1.ArtifactService/GetArtifact",
                                    request_serializer=gw.GetArtifactRequest.SerializeToString,
                                    response_deserializer=gw.GetArtifactResponse.FromString)(
        gw.GetArtifactRequest(name=w.names["artifact"], url_ttl=duration_pb2.Duration(seconds=10**9)),
        metadata=[("x-api-key", w.key_a)], timeout=10)
    assert int(parse_qs(urlsplit(longest.download_url).query)["X-Amz-Expires"][0]) <= 3600
