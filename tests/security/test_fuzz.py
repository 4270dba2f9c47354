"""Property-based fuzzing of every HTTP route of the OpenAPI document and every gRPC method the gateway serves,
with the owner's key (so validation, not tenancy, is what answers): never a 5xx or INTERNAL/UNKNOWN, and every
refused argument names its field. Bounded and derandomized: the same examples on every run.

Hypothesis drives the requests directly (not schemathesis): the bodies are protobuf-JSON documents that the
OpenAPI document types as free objects, so they are drawn from the gateway's message descriptors instead.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any
from urllib.parse import quote

import grpc
from google.protobuf.descriptor import MethodDescriptor
from google.protobuf.message_factory import GetMessageClass
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.contract import harness
from tests.security.strategies import fill, hostile_text, json_body, message
from tests.security.test_cross_tenant import PUBLIC_ROUTES, _request_for, _served
from tests.security.world import build_world, record

EXAMPLES = 14
# The SSE stream of a valid inspection never ends by itself; its refusals are covered by the sweep.
SKIPPED_ROUTES = {("get", "/v1/tenants/{tenant}/bridges/{bridge}/inspections/{inspection}/events")}
# The gateway's FAILED_PRECONDITION reasons (also 400): the resource's state refuses, not a field of the request.
STATE_REASONS = {"BRIDGE_HAS_INSPECTIONS", "CHUNKS_MISSING", "INSPECTION_ARCHIVED", "INSPECTION_PROCESSING",
                 "LAST_API_KEY", "MESH_UNREADABLE", "NO_MESH", "RUN_IN_PROGRESS", "STAGE_INPUT_MISSING",
                 "TILES_NOT_READY", "UPLOAD_NOT_RECEIVING", "NOT_AN_IMAGE", "MEDIA_TYPE_MISMATCH"}
FUZZ = settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
                suppress_health_check=list(HealthCheck))


def _names_field(body: dict[str, Any]) -> bool:
    return bool(body.get("field_violations")) or "field" in body.get("metadata", {}) or \
        body.get("reason") in STATE_REASONS


def test_fuzz_every_http_route(start_gateway, blackhole) -> None:
    g = start_gateway(targets={"reporter": blackhole}, tenant_rate_limit_per_s=0)
    w = build_world(g)
    a = g.http(w.key_a)
    schema = a.get("/openapi.json").json()
    ops = [(m, t, op) for t, item in schema["paths"].items() for m, op in item.items()
           if (m, t) not in PUBLIC_ROUTES and (m, t) not in SKIPPED_ROUTES]
    ops.sort(key=lambda o: o[0] == "delete")  # deletions last, so the others meet A's resources
    statuses: Counter[int] = Counter()
    failures: list[str] = []

    def fuzzer(method: str, template: str, op: dict) -> Callable[[], None]:
        params = [p for p in op.get("parameters", []) if p["in"] in ("path", "query")]

        @FUZZ
        @given(data=st.data())
        def fuzz(data: st.DataObject) -> None:
            path, query = template, {}
            for p in params:
                valid = [w.values[p["name"]]] if p["name"] in w.values else []
                kind = p.get("schema", {}).get("type", "string")
                if kind == "integer":
                    value = data.draw(st.one_of(st.integers(-(2**65), 2**65).map(str), hostile_text(valid)))
                elif kind == "boolean":
                    value = data.draw(st.one_of(st.sampled_from(["true", "false"]), hostile_text(valid)))
                else:
                    value = data.draw(hostile_text(valid))
                if p["in"] == "path":
                    path = path.replace("{" + p["name"] + "}", quote(value, safe="") or "x")
                elif data.draw(st.booleans()):
                    query[p["name"]] = value
            kwargs: dict[str, Any] = {}
            if method == "put":
                kwargs["content"] = data.draw(st.binary(max_size=64))
            elif "requestBody" in op:
                kwargs["json"] = data.draw(st.one_of(json_body(), st.sampled_from([[], "x", 1, None])))
            resp = a.request(method, path, params=query, **kwargs)
            statuses[resp.status_code] += 1
            if resp.status_code >= 500:
                failures.append(f"{method.upper()} {path} {query} {kwargs}: {resp.status_code} {resp.text[:300]}")
            elif resp.status_code == 400 and not _names_field(resp.json()):
                failures.append(f"{method.upper()} {path} {query}: 400 names no field: {resp.text[:300]}")

        return fuzz

    for method, template, op in ops:
        fuzzer(method, template, op)()
    record("fuzz_http", http_fuzzed=sum(statuses.values()), http_5xx=sum(n for s, n in statuses.items() if s >= 500),
           http_routes_fuzzed=len(ops))
    assert not failures, "\n".join(failures[:20])


def test_fuzz_every_grpc_method(start_gateway, blackhole) -> None:
    g = start_gateway(targets={"reporter": blackhole}, tenant_rate_limit_per_s=0)
    w = build_world(g)
    names = [v for v in w.names.values()]
    codes: Counter[str] = Counter()
    failures: list[str] = []
    methods = sorted(_served(g.channel), key=lambda m: m.name.startswith(("Delete", "Cancel")))
    def fuzzer(md: MethodDescriptor) -> Callable[[], None]:
        path = f"/{md.containing_service.full_name}/{md.name}"
        cls = GetMessageClass(md.input_type)
        waits = md.server_streaming or md.name == "WaitOperation"

        @FUZZ
        @given(values=message(desc=md.input_type, names=names), aimed=st.booleans())
        def fuzz(values: dict, aimed: bool) -> None:
            if aimed:  # A's own resource named correctly, the other fields fuzzed: reaches past the name checks
                request = fill(_request_for(md, w.names), {k: v for k, v in values.items()
                                                           if k not in ("name", "parent", "inspection")})
            else:
                request = fill(cls(), values)
            out = GetMessageClass(md.output_type)
            try:
                if md.server_streaming:
                    call = g.channel.unary_stream(path, request_serializer=cls.SerializeToString,
                                                  response_deserializer=out.FromString)
                    next(iter(call(request, metadata=[("x-api-key", w.key_a)], timeout=3)), None)
                else:
                    g.channel.unary_unary(path, request_serializer=cls.SerializeToString,
                                          response_deserializer=out.FromString)(
                        request, metadata=[("x-api-key", w.key_a)], timeout=3 if waits else 20)
                codes["OK"] += 1
            except grpc.RpcError as err:
                codes[err.code().name] += 1
                if err.code() in (grpc.StatusCode.INTERNAL, grpc.StatusCode.UNKNOWN) or (
                        err.code() == grpc.StatusCode.DEADLINE_EXCEEDED and not waits):
                    failures.append(f"{path} {request}: {err.code()} {err.details()}")
                elif err.code() == grpc.StatusCode.INVALID_ARGUMENT:
                    info, fields = harness.decode_error(err)
                    if not fields and "field" not in info.metadata and info.reason not in STATE_REASONS:
                        failures.append(f"{path}: INVALID_ARGUMENT names no field: {info.reason} {err.details()}")

        return fuzz

    for md in methods:
        fuzzer(md)()
    # Bytes that are no message at all.
    for md in methods:
        path = f"/{md.containing_service.full_name}/{md.name}"
        for junk in (b"\xff" * 7, b"\x0a\xff\xff\xff\xff\x0f", b"\x12\x05ab"):
            try:
                g.channel.unary_unary(path)(junk, metadata=[("x-api-key", w.key_a)], timeout=5)
                codes["OK"] += 1
            except grpc.RpcError as err:
                codes[err.code().name] += 1
                # Before the fix in core.server grpc answered these INTERNAL ("Exception deserializing request!").
                if err.code() != grpc.StatusCode.INVALID_ARGUMENT or harness.decode_error(err)[1] != ["request"]:
                    failures.append(f"{path} junk {junk!r}: {err.code()} {err.details()}")
    record("fuzz_grpc", grpc_fuzzed=sum(codes.values()), grpc_internal=codes["INTERNAL"] + codes["UNKNOWN"],
           grpc_methods_fuzzed=len(methods))
    assert not failures, "\n".join(failures[:20])
