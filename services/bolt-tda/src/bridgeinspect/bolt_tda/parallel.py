"""Many connections analysed in parallel worker processes, each failing alone (memory cap, crash, bad cloud)."""

from __future__ import annotations

import multiprocessing
import os
import resource
from collections.abc import Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

import numpy as np

from .connections import AnalysisOptions, ConnectionResult, EnuToWgs84, analyse_connection
from .preprocessing import PointCloudError


def _limit_memory(max_bytes: int | None) -> tuple[int, int] | None:
    """Cap this worker's further address-space growth at ``max_bytes`` (soft RLIMIT_AS); returns the old limits."""
    if not max_bytes:
        return None
    try:
        with open("/proc/self/statm") as fh:
            current = int(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        old = resource.getrlimit(resource.RLIMIT_AS)
        cap = current + int(max_bytes)
        if old[1] != resource.RLIM_INFINITY:
            cap = min(cap, old[1])
        resource.setrlimit(resource.RLIMIT_AS, (cap, old[1]))
        return old
    except (OSError, ValueError):
        return None


def _worker(
    connection_id: str,
    points: np.ndarray,
    options: AnalysisOptions,
    enu_to_wgs84: EnuToWgs84 | None,
    max_memory_bytes: int | None = None,
) -> ConnectionResult:
    old = _limit_memory(max_memory_bytes)
    try:
        return analyse_connection(points, connection_id=connection_id, options=options, enu_to_wgs84=enu_to_wgs84)
    except PointCloudError as exc:
        return ConnectionResult(connection_id=connection_id, error=str(exc), error_kind=exc.kind)
    except MemoryError:
        limit = f" of {max_memory_bytes / 2**20:.0f} MiB" if max_memory_bytes else ""
        return ConnectionResult(connection_id=connection_id, error_kind="memory",
                                error=f"connection {connection_id!r}: exceeded the memory limit{limit} per connection")
    except Exception as exc:  # one failure must not stop the others; the message names the connection
        return ConnectionResult(connection_id=connection_id, error_kind="failed",
                                error=f"connection {connection_id!r}: {type(exc).__name__}: {exc}")
    finally:
        if old is not None:
            resource.setrlimit(resource.RLIMIT_AS, old)


def analyse_many(
    regions: Iterable[tuple[str, np.ndarray] | tuple[str, np.ndarray, AnalysisOptions]],
    *,
    options: AnalysisOptions | None = None,
    workers: int | None = None,
    enu_to_wgs84: EnuToWgs84 | None = None,
    max_in_flight: int | None = None,
    max_memory_bytes: int | None = None,
    start_method: str | None = None,
) -> Iterator[ConnectionResult]:
    """Analyse (connection_id, points[, options]) tuples in worker processes; yields results as they complete.

    At most ``max_in_flight`` regions (default 2 x workers) are held by the pool at once, so memory stays
    bounded by the per-connection cap whatever the number of connections. Errors come back as results with
    ``error`` set. ``enu_to_wgs84`` must be picklable when workers > 1. ``max_memory_bytes`` caps each
    worker's growth per connection (a connection over it fails alone); with it, even one worker runs in a
    process of its own. ``start_method`` is the multiprocessing start method (default fork where available;
    a multi-threaded server should pass "forkserver" or "spawn").
    """
    opts = options or AnalysisOptions()
    workers = workers or min(os.cpu_count() or 1, 8)

    def unpack(item: tuple) -> tuple[str, np.ndarray, AnalysisOptions]:
        return (item[0], item[1], item[2]) if len(item) > 2 else (item[0], item[1], opts)

    if workers <= 1 and not max_memory_bytes:
        for item in regions:
            cid, pts, o = unpack(item)
            yield _worker(cid, pts, o, enu_to_wgs84)
        return
    limit = max_in_flight or 2 * workers
    method = start_method or ("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    ctx = multiprocessing.get_context(method)
    def outcome(f: Future, cid: str) -> ConnectionResult:
        try:
            return f.result()
        except Exception as exc:  # the worker process died (killed, out of memory): this connection fails alone
            return ConnectionResult(connection_id=cid, error_kind="failed",
                                    error=f"connection {cid!r}: worker process failed: {type(exc).__name__}: {exc}")

    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        pending: dict[Future, str] = {}
        for item in regions:
            cid, pts, o = unpack(item)
            pending[pool.submit(_worker, cid, pts, o, enu_to_wgs84, max_memory_bytes)] = cid
            if len(pending) >= limit:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                yield from (outcome(f, pending.pop(f)) for f in done)
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            yield from (outcome(f, pending.pop(f)) for f in done)
