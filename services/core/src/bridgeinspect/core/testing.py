"""pytest plugin: a real MinIO server and a real Zenoh router for the whole test session.

Loaded by the repository's root conftest.py. Nothing is mocked: tests talk to the same servers the
services use in production, started on free loopback ports and stopped at the end of the session.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from bridgeinspect.core.bus import BusConfig, EventBus
from bridgeinspect.core.localstack import MinioServer, ZenohRouter, infra_env
from bridgeinspect.core.storage import ArtifactStore, StoreConfig


@pytest.fixture(scope="session")
def infra_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("infra")


@pytest.fixture(scope="session")
def minio_server(infra_dir: Path) -> Iterator[MinioServer]:
    server = MinioServer(infra_dir / "minio").start()
    yield server
    server.stop()


@pytest.fixture(scope="session")
def zenoh_router(infra_dir: Path) -> Iterator[ZenohRouter]:
    router = ZenohRouter(infra_dir / "logs").start()
    yield router
    router.stop()


@pytest.fixture
def bucket_name() -> str:
    return f"test-{uuid.uuid4().hex[:12]}"


@pytest.fixture
def store(minio_server: MinioServer, bucket_name: str) -> ArtifactStore:
    """A fresh bucket on the session's MinIO."""
    s = ArtifactStore(StoreConfig(minio_server.endpoint, minio_server.access_key, minio_server.secret_key,
                                  bucket_name))
    s.ensure_bucket()
    return s


@pytest.fixture
def bus(zenoh_router: ZenohRouter) -> Iterator[EventBus]:
    with EventBus(BusConfig(connect=(zenoh_router.endpoint,))) as b:
        yield b


@pytest.fixture
def service_env(minio_server: MinioServer, zenoh_router: ZenohRouter, bucket_name: str,
                tmp_path: Path) -> dict[str, str]:
    """Environment for a service process pointed at the session's infrastructure."""
    return {
        **infra_env(minio_server, zenoh_router, bucket_name),
        "BRIDGEINSPECT_WORK_DIR": str(tmp_path / "work"),
        "PYTHONUNBUFFERED": "1",
        "PATH": os.environ.get("PATH", ""),
    }
