"""Contract-test fixtures: a service started as its own process on free ports, on real MinIO and Zenoh."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import grpc
import pytest

from bridgeinspect.core.localstack import ServiceProcess


@pytest.fixture
def start_service(service_env: dict[str, str], tmp_path: Path) -> Iterator[Callable[..., ServiceProcess]]:
    started: list[ServiceProcess] = []

    def start(name: str, module: str, *, grpc_port: int = 0, http_port: int = 0,
              credentials: grpc.ChannelCredentials | None = None, **env: str) -> ServiceProcess:
        proc = ServiceProcess(name, module, tmp_path / "logs", {**service_env, **env}, grpc_port=grpc_port,
                              http_port=http_port, credentials=credentials).start(timeout_s=90)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        proc.stop()


@pytest.fixture
def channel_to() -> Iterator[Callable[[ServiceProcess], grpc.Channel]]:
    channels: list[grpc.Channel] = []

    def open_channel(proc: ServiceProcess) -> grpc.Channel:
        ch = grpc.insecure_channel(proc.address)
        channels.append(ch)
        return ch

    yield open_channel
    for ch in channels:
        ch.close()
