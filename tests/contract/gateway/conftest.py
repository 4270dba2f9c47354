"""The `gateway` fixture: a gateway process on free ports with a known admin key."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from bridgeinspect.core.localstack import ServiceProcess, free_port
from tests.contract.gateway_helpers import ADMIN


@pytest.fixture
def gateway(start_service) -> Callable[..., ServiceProcess]:
    def start(http_port: int = 0, **env: str) -> ServiceProcess:
        return start_service("gateway", "gateway", http_port=http_port or free_port(),
                             BRIDGEINSPECT_ADMIN_KEY=ADMIN, **env)

    return start
