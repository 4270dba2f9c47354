"""Make the synthetic-capture helpers importable under pytest's importlib import mode; the sparse runs that
several test modules share (one per session: the pipeline is deterministic)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from sparse_runs import Run

sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(scope="session")
def splice_run(tmp_path_factory) -> Run:
    """The 33-image splice-plate ring (3 rings of 11 around the plate) at 640 x 480."""
    from sparse_runs import run_capture

    return run_capture("splice-plate", tmp_path_factory.mktemp("splice"), {"count": 33})


@pytest.fixture(scope="session")
def ring17_runs(tmp_path_factory) -> dict[int, Run]:
    """The contract test's 17 images (every other of the 33) on 1 and on 4 threads."""
    from sparse_runs import run_capture

    return {t: run_capture("splice-plate", tmp_path_factory.mktemp(f"ring17-t{t}"), {"count": 33}, every=2, threads=t)
            for t in (1, 4)}
