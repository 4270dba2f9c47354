"""open_channel: a resolver-scheme target balances calls over its replicas and skips one that is draining."""

from __future__ import annotations

import json
import time
from collections import Counter
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor

import grpc
import pytest
from grpc_health.v1 import health, health_pb2, health_pb2_grpc

from bridgeinspect.core.channels import BALANCED_SERVICE_CONFIG, channel_options, is_balanced, open_channel
from bridgeinspect.core.config import ServiceSettings

COUNTED = "counted"  # the health "service" the test calls; the channel's own watch asks for ""


# Ports, health servicers and calls answered per replica.
Replicas = tuple[list[int], list[health.HealthServicer], Counter[str]]


class _CountChecks(grpc.ServerInterceptor):
    """Counts the Check calls a replica answers, by replica."""

    def __init__(self, name: str, seen: Counter[str]) -> None:
        self.name, self.seen = name, seen

    def intercept_service(self, continuation: Callable[[grpc.HandlerCallDetails], grpc.RpcMethodHandler | None],
                          details: grpc.HandlerCallDetails) -> grpc.RpcMethodHandler | None:
        if details.method.endswith("/Check"):
            self.seen[self.name] += 1
        return continuation(details)


@pytest.fixture
def replicas() -> Iterator[Replicas]:
    """Two health servers on 127.0.0.1, each counting the calls it answers."""
    seen: Counter[str] = Counter()
    servers, ports, healths = [], [], []
    for name in ("a", "b"):
        server = grpc.server(ThreadPoolExecutor(max_workers=4), interceptors=[_CountChecks(name, seen)])
        servicer = health.HealthServicer()
        servicer.set("", health_pb2.HealthCheckResponse.SERVING)
        servicer.set(COUNTED, health_pb2.HealthCheckResponse.SERVING)
        health_pb2_grpc.add_HealthServicer_to_server(servicer, server)
        ports.append(server.add_insecure_port("127.0.0.1:0"))
        server.start()
        servers.append(server)
        healths.append(servicer)
    yield ports, healths, seen
    for server in servers:
        server.stop(0)


def _calls(channel: grpc.Channel, n: int) -> None:
    stub = health_pb2_grpc.HealthStub(channel)
    for _ in range(n):
        stub.Check(health_pb2.HealthCheckRequest(service=COUNTED), timeout=5, wait_for_ready=True)


def _b_share(channel: grpc.Channel, seen: Counter[str]) -> int:
    """How many of 4 fresh calls replica b answered."""
    seen.clear()
    _calls(channel, 4)
    return seen["b"]


def _until(predicate: Callable[[], bool], timeout_s: float, step: Callable[[], None]) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "condition not reached in time"
        step()
        time.sleep(0.05)


def test_only_resolver_scheme_targets_are_balanced() -> None:
    assert is_balanced("dns:///bolt-tda.bridgeinspect.svc.cluster.local:50066")
    assert is_balanced("ipv4:127.0.0.1:1,127.0.0.1:2")
    assert not is_balanced("127.0.0.1:50066")
    assert not is_balanced("bolt-tda:50066")
    assert channel_options("127.0.0.1:50066", [("grpc.max_receive_message_length", 5)]) == [
        ("grpc.max_receive_message_length", 5)]
    balanced = dict(channel_options("dns:///sfm:50063"))
    assert json.loads(balanced["grpc.service_config"]) == json.loads(BALANCED_SERVICE_CONFIG)
    own = ("grpc.service_config", '{"loadBalancingConfig": [{"pick_first": {}}]}')
    assert channel_options("dns:///sfm:50063", [own]) == [own]


def test_calls_alternate_over_replicas_and_skip_a_draining_one(replicas: Replicas) -> None:
    ports, healths, seen = replicas
    target = "ipv4:" + ",".join(f"127.0.0.1:{p}" for p in ports)
    with open_channel(target, ServiceSettings()) as channel:
        # Round robin starts balancing once both subchannels are connected and reported healthy.
        _until(lambda: seen["a"] > 0 and seen["b"] > 0, 10, lambda: _calls(channel, 1))
        seen.clear()
        _calls(channel, 20)
        assert seen == Counter({"a": 10, "b": 10})

        healths[1].set("", health_pb2.HealthCheckResponse.NOT_SERVING)  # b drains (what SIGTERM does)
        # The watch stream tells the channel within a moment; wait until a round of calls skips b.
        _until(lambda: _b_share(channel, seen) == 0, 10, lambda: None)
        seen.clear()
        _calls(channel, 20)
        assert seen == Counter({"a": 20})

        healths[1].set("", health_pb2.HealthCheckResponse.SERVING)  # b is back: it gets calls again
        _until(lambda: _b_share(channel, seen) > 0, 10, lambda: None)


def test_plain_target_stays_on_one_address(replicas: Replicas) -> None:
    ports, _healths, seen = replicas
    with open_channel(f"127.0.0.1:{ports[0]}", ServiceSettings()) as channel:
        _calls(channel, 10)
    assert seen == Counter({"a": 10})
