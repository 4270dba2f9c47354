"""Sub-models of a split capture mapped by peers (issue #21): the jobs, and the schedule that hands them to other
sfm replicas, follows them, retries them and maps here what cannot be mapped there.

Free of gRPC and storage: a `Peer` (the service layer's client of the sfm replicas behind one balanced target)
starts, polls, fetches and cancels remote mappings; `map_with_peers` decides what runs where. The coordinator
merges what comes back exactly as it merges sub-models mapped in-process (`sparse.run_sparse`).

What runs where:
- every sub-model is started on a peer at once (round robin spreads them; each replica queues what its
  operation workers cannot run yet);
- while a sub-model's peer fails it (an error, or OPERATION_INTERRUPTED when the replica died and a live one took
  its operation over), it is started again, up to `attempts` times in all, then mapped here;
- a peer that cannot be reached for `lost_after_s` counts as a failed attempt;
- when the coordinator has nothing to map itself, it takes back a sub-model still queued (not running anywhere)
  after `steal_after_s` and maps it here: a replica whose workers are all busy, the coordinator's own included
  (its worker runs this very Reconstruct), would otherwise hold it back;
- a cancel (or any error) here cancels every sub-model still running on a peer; nothing is merged from a
  schedule that did not finish.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import pycolmap

if TYPE_CHECKING:
    from .mapping import MapperSettings, Progress

log = logging.getLogger(__name__)

LOCAL = "local"  # Placement.where of a sub-model mapped by the coordinator itself


@dataclass(frozen=True)
class SubmodelJob:
    """One sub-model to map: its index in the split and its images' names in the database."""

    index: int
    image_names: tuple[str, ...]


@dataclass(frozen=True)
class RemoteState:
    """A remote mapping as last seen."""

    done: bool
    queued: bool = False  # accepted, not running on any replica yet
    registered: int = 0  # images registered so far
    error: str = ""  # why it failed ("" while running, or when it succeeded)
    instance: str = ""  # the replica that runs (or ran) it


class PeerUnavailable(Exception):
    """The peers could not be reached (transport error); the schedule retries, then maps here."""


class Peer(Protocol):
    """Where sub-models are mapped besides here."""

    def prepare(self, database: Path, settings: MapperSettings) -> None:
        """Make the database and options available to the peers (once, before any start)."""

    def start(self, job: SubmodelJob, attempt: int) -> str:
        """Start mapping `job` on some peer (attempt 1, 2, ...); returns a handle. Raises PeerUnavailable."""

    def poll(self, handle: str) -> RemoteState:
        """The mapping's state. Raises PeerUnavailable."""

    def fetch(self, handle: str) -> list[pycolmap.Reconstruction]:
        """The finished mapping's reconstructions, largest first. Raises PeerUnavailable."""

    def cancel(self, handle: str) -> None:
        """Ask the peer to stop the mapping (best effort)."""

    def finish(self) -> None:
        """Remove what prepare made available."""


MapLocal = Callable[[SubmodelJob, "Progress"], list[pycolmap.Reconstruction]]


@dataclass(frozen=True)
class SubmodelPlan:
    """What a dispatch strategy gets from the sparse pipeline: the jobs, the database they read, the mapper's
    settings, how to map one here, and how to colour a model mapped elsewhere (from the images kept here)."""

    jobs: list[SubmodelJob]
    database: Path
    settings: MapperSettings
    map_local: MapLocal
    colour: Callable[[pycolmap.Reconstruction], None]
    progress: Progress


@dataclass
class Placement:
    """Where a sub-model was mapped in the end, after how many remote attempts, and what went wrong before."""

    index: int
    where: str = ""  # a replica's instance id, or LOCAL
    attempts: int = 0  # remote attempts started
    errors: list[str] = field(default_factory=list)
    stolen: bool = False  # taken back from a peer's queue


@dataclass
class DispatchResult:
    reconstructions: list[list[pycolmap.Reconstruction]]  # per job, in job order
    placements: list[Placement]


@dataclass
class _Remote:
    job: SubmodelJob
    handle: str
    attempt: int
    started: float
    last_seen: float
    state: RemoteState = field(default_factory=lambda: RemoteState(done=False, queued=True))


def map_in_process(plan: SubmodelPlan) -> DispatchResult:
    """Every sub-model here, one after another (the default: no peers configured)."""
    recs = [plan.map_local(job, plan.progress) for job in plan.jobs]
    return DispatchResult(recs, [Placement(j.index, LOCAL) for j in plan.jobs])


def map_with_peers(plan: SubmodelPlan, peer: Peer, *, attempts: int = 2, poll_s: float = 1.0,
                   steal_after_s: float = 5.0, lost_after_s: float = 60.0,
                   clock: Callable[[], float] = time.monotonic,
                   sleep: Callable[[float], None] = time.sleep) -> DispatchResult:
    """Map `plan.jobs` on peers, retried up to `attempts` remote starts each, the rest here (see the module doc).

    Seconds throughout; `clock` and `sleep` are the test's to replace."""
    jobs = {j.index: j for j in plan.jobs}
    total = sum(len(j.image_names) for j in plan.jobs)
    placements = {j.index: Placement(j.index) for j in plan.jobs}
    results: dict[int, list[pycolmap.Reconstruction]] = {}
    running: dict[int, _Remote] = {}
    here: deque[SubmodelJob] = deque()

    def report(extra: int = 0, note: str = "") -> None:
        done = sum(len(jobs[i].image_names) for i in results)
        remote = sum(min(r.state.registered, len(r.job.image_names)) for r in running.values())
        plan.progress("mapping", min(done + remote + extra, total), total,
                      f"sub-models: {len(results)} of {len(jobs)} mapped, {len(running)} on peers{note}")

    def start(job: SubmodelJob) -> None:
        p = placements[job.index]
        if p.attempts >= attempts:
            here.append(job)
            return
        p.attempts += 1
        try:
            handle = peer.start(job, p.attempts)
        except PeerUnavailable as exc:
            p.errors.append(f"attempt {p.attempts}: not started: {exc}")
            here.append(job)
            return
        now = clock()
        running[job.index] = _Remote(job, handle, p.attempts, now, now)

    def failed(r: _Remote, why: str) -> None:
        placements[r.job.index].errors.append(f"attempt {r.attempt}: {why}")
        log.warning("sub-model %d: attempt %d failed: %s", r.job.index, r.attempt, why)
        del running[r.job.index]
        start(r.job)

    def map_here(job: SubmodelJob) -> None:
        def sub_progress(stage: str, k: int, n: int, message: str) -> None:
            report(k, f", sub-model {job.index + 1} here: {message}")

        results[job.index] = plan.map_local(job, sub_progress)
        placements[job.index].where = LOCAL

    peer.prepare(plan.database, plan.settings)
    try:
        for job in plan.jobs:
            start(job)
        while len(results) < len(jobs):
            report()
            for index, r in list(running.items()):
                try:
                    r.state = peer.poll(r.handle)
                    r.last_seen = clock()
                except PeerUnavailable as exc:
                    if clock() - r.last_seen > lost_after_s:
                        failed(r, f"peer unreachable for {lost_after_s:g} s: {exc}")
                    continue
                if not r.state.done:
                    continue
                if r.state.error:
                    failed(r, r.state.error)
                    continue
                try:
                    got = peer.fetch(r.handle)
                except PeerUnavailable as exc:
                    failed(r, f"models not fetched: {exc}")
                    continue
                for rec in got:
                    plan.colour(rec)
                results[index] = got
                placements[index].where = r.state.instance or "peer"
                del running[index]
            if here:
                map_here(here.popleft())
                continue
            queued = [r for r in running.values() if r.state.queued and clock() - r.started >= steal_after_s]
            if queued:
                r = min(queued, key=lambda q: q.job.index)
                _cancel(peer, r)
                del running[r.job.index]
                placements[r.job.index].stolen = True
                log.info("sub-model %d: queued on a busy peer for %.0f s; mapped here instead", r.job.index,
                         clock() - r.started)
                map_here(r.job)
                continue
            if len(results) < len(jobs):
                sleep(poll_s)
    except BaseException:
        for r in running.values():
            _cancel(peer, r)
        raise
    finally:
        peer.finish()
    return DispatchResult([results[j.index] for j in plan.jobs], [placements[j.index] for j in plan.jobs])


def _cancel(peer: Peer, r: _Remote) -> None:
    try:
        peer.cancel(r.handle)
    except Exception:  # best effort: a peer that is gone has nothing left to stop
        log.warning("sub-model %d: could not cancel %s", r.job.index, r.handle, exc_info=True)
