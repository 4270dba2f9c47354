"""One private stack per faults module (starting it costs ~40 s on 2 cores); each test heals it first."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.faults.stack import FaultStack


@pytest.fixture(scope="module")
def stack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FaultStack]:
    s = FaultStack(tmp_path_factory.mktemp("faults"))
    try:
        s.up(**{"quality-sim": {"BRIDGEINSPECT_INSTANCE_ID": "quality-sim-a"}})
        yield s
    finally:
        s.down()


@pytest.fixture
def healed(stack: FaultStack) -> FaultStack:
    stack.heal()
    return stack
