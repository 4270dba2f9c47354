"""Client-side load for the runtime benchmark: bounded call loops, latency statistics, and the three probes
(grpc.health.v1 Check, Operations.ListOperations, a malformed request answered INVALID_ARGUMENT)."""

from __future__ import annotations

import importlib
import threading
import time
from collections.abc import Callable
from typing import Any

import grpc
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import message_factory
from grpc_health.v1 import health_pb2, health_pb2_grpc

THREADS = 8
WARMUP_CALLS = 200
RPC_TIMEOUT_S = 10.0


# ----------------------------------------------------------------------------------------------- stats

def percentile(sorted_values: list[float], q: float) -> float:
    """Nearest-rank percentile of an ascending list (q in 0..100)."""
    if not sorted_values:
        return float("nan")
    rank = max(1, min(len(sorted_values), int(-(-q * len(sorted_values) // 100))))
    return sorted_values[rank - 1]


def summarise(latencies_s: list[float], elapsed_s: float, quantiles: tuple[int, ...] = (50, 95, 99)) -> dict[str, Any]:
    lat = sorted(latencies_s)
    out: dict[str, Any] = {"calls": len(lat), "seconds": round(elapsed_s, 3)}
    for q in quantiles:
        out[f"p{q}_ms"] = round(1000 * percentile(lat, q), 4)
    out["calls_per_s"] = round(len(lat) / elapsed_s, 1) if elapsed_s > 0 else None
    return out


def timed_loop(fn: Callable[[], object], max_calls: int, max_s: float) -> tuple[list[float], float]:
    """Call fn until max_calls calls or max_s seconds; per-call latencies and total elapsed."""
    lat: list[float] = []
    clock = time.perf_counter
    start = clock()
    deadline = start + max_s
    while len(lat) < max_calls:
        t = clock()
        fn()
        done = clock()
        lat.append(done - t)
        if done >= deadline:
            break
    return lat, clock() - start


def threaded_loop(make_fn: Callable[[], Callable[[], object]], threads: int, max_calls: int,
                  max_s: float) -> tuple[list[float], float]:
    """`threads` client threads sharing max_calls calls (or max_s seconds); latencies and wall time."""
    share = [max_calls // threads + (1 if i < max_calls % threads else 0) for i in range(threads)]
    results: list[list[float]] = [[] for _ in range(threads)]
    errors: list[BaseException] = []
    barrier = threading.Barrier(threads + 1)
    deadline_box: list[float] = [0.0]

    def worker(i: int) -> None:
        fn = make_fn()
        clock = time.perf_counter
        barrier.wait()
        lat = results[i]
        try:
            while len(lat) < share[i]:
                t = clock()
                fn()
                done = clock()
                lat.append(done - t)
                if done >= deadline_box[0]:
                    break
        except BaseException as exc:  # reported by the caller
            errors.append(exc)

    pool = [threading.Thread(target=worker, args=(i,), daemon=True) for i in range(threads)]
    for t in pool:
        t.start()
    start = time.perf_counter()
    deadline_box[0] = start + max_s
    barrier.wait()
    for t in pool:
        t.join(max_s + 30)
    elapsed = time.perf_counter() - start
    if errors:
        raise errors[0]
    return [x for r in results for x in r], elapsed


# ------------------------------------------------------------------------------------------- client side

def health_fn(channel: grpc.Channel) -> Callable[[], object]:
    stub = health_pb2_grpc.HealthStub(channel)
    req = health_pb2.HealthCheckRequest(service="")

    def call() -> object:
        resp = stub.Check(req, timeout=RPC_TIMEOUT_S)
        if resp.status != health_pb2.HealthCheckResponse.SERVING:
            raise RuntimeError(f"health check answered {resp.status}")
        return resp

    return call


class HealthBench:
    """Health Check figures of one target, gathered over interleaved rounds (so drift hits all peers alike)."""

    def __init__(self, address: str) -> None:
        self.channel = grpc.insecure_channel(address)
        grpc.channel_ready_future(self.channel).result(timeout=10)
        self.one = health_fn(self.channel)
        self.lat: dict[int, list[float]] = {1: [], THREADS: []}
        self.elapsed: dict[int, float] = {1: 0.0, THREADS: 0.0}

    def warm_up(self) -> None:
        for _ in range(WARMUP_CALLS):
            self.one()

    def round(self, calls: int, seconds: float) -> None:
        lat, el = timed_loop(self.one, calls, seconds)
        self.lat[1] += lat
        self.elapsed[1] += el
        lat, el = threaded_loop(lambda: health_fn(self.channel), THREADS, calls, seconds)
        self.lat[THREADS] += lat
        self.elapsed[THREADS] += el

    def figures(self) -> dict[str, Any]:
        return {f"threads_{n}": summarise(self.lat[n], self.elapsed[n]) for n in (1, THREADS)}

    def close(self) -> None:
        self.channel.close()


def malformed_request(service_module: str, tenant: str = "") -> tuple[str, Any]:
    """The full method name of the service's first RPC and a request its validation must reject.

    With `tenant` (the gateway, whose resources live in the caller's tenant), `parent` is that tenant and only
    `request_id` is malformed: a parent outside the tenant is answered NOT_FOUND by design.
    """
    pb = importlib.import_module(f"bridgeinspect.{service_module}.v1.{service_module}_pb2")
    service = next(iter(pb.DESCRIPTOR.services_by_name.values()))
    method = service.methods[0]
    request_type = message_factory.GetMessageClass(method.input_type)
    fields = request_type.DESCRIPTOR.fields_by_name
    req = request_type()
    for name in ("inspection", "parent", "name"):
        if name in fields and fields[name].type == fields[name].TYPE_STRING:
            setattr(req, name, f"tenants/{tenant}" if tenant and name == "parent" else "not/a/resource")
            break
    if "request_id" in fields:
        req.request_id = "not-a-uuid"
    return f"/{service.full_name}/{method.name}", req


class ServiceRpcBench:
    """ListOperations (object store read) and a validation-error round trip on the service's first RPC."""

    def __init__(self, channel: grpc.Channel, service_module: str, api_key: str = "", tenant: str = "") -> None:
        self.ops = operations_grpc_pb2.OperationsStub(channel)
        self.listed = 0
        self.method, self.bad = malformed_request(service_module, tenant)
        self.metadata = (("x-api-key", api_key),) if api_key else None
        self.stub = channel.unary_unary(self.method, request_serializer=type(self.bad).SerializeToString,
                                        response_deserializer=lro.Operation.FromString)
        self.codes: dict[str, int] = {}

    def list_ops(self) -> object:
        resp = self.ops.ListOperations(lro.ListOperationsRequest(page_size=10), timeout=RPC_TIMEOUT_S)
        self.listed = max(self.listed, len(resp.operations))
        return resp

    def invalid(self) -> str:
        try:
            self.stub(self.bad, timeout=RPC_TIMEOUT_S, metadata=self.metadata)
            code = "OK"
        except grpc.RpcError as err:
            code = err.code().name
        self.codes[code] = self.codes.get(code, 0) + 1
        return code

    def warm_up(self) -> None:
        for _ in range(20):
            self.list_ops()
            self.invalid()
        self.codes.clear()

    def measure(self, max_calls: int, max_s: float) -> dict[str, Any]:
        lat, el = timed_loop(self.list_ops, max_calls, max_s)
        out: dict[str, Any] = {
            "list_operations": {**summarise(lat, el, (50, 95)), "operations_listed": self.listed}}
        lat, el = timed_loop(self.invalid, max_calls, max_s)
        out["validation_error"] = {
            "rpc": self.method, "expected": "INVALID_ARGUMENT", "codes": dict(self.codes),
            "as_expected": set(self.codes) == {"INVALID_ARGUMENT"}, **summarise(lat, el, (50, 95)),
        }
        return out
