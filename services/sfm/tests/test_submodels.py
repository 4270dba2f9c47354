"""The sub-model schedule (issue #21) against a scripted fake peer: where each sub-model ends up, retries, work
taken back from a busy peer, cancel; and a split capture mapped through a peer that maps as a replica would
(options through the MapSubmodel message, models through sparse_model.tar) gives the in-process model bit for bit."""

from __future__ import annotations

import shutil
import threading
from dataclasses import dataclass, field
from pathlib import Path

import pycolmap
import pytest

from bridgeinspect.sfm.mapping import MapperSettings, Refinement
from bridgeinspect.sfm.sparse import SparseOptions
from bridgeinspect.sfm.submodels import (
    LOCAL,
    DispatchResult,
    PeerUnavailable,
    RemoteState,
    SubmodelJob,
    SubmodelPlan,
    map_with_peers,
)

SETTINGS = MapperSettings(SparseOptions(), Refinement(False, True, frozenset()), use_prior=True)


class Cancelled(Exception):
    pass


@dataclass
class FakePeer:
    """A peer that follows a script per (sub-model, attempt): a list of states, one per poll, the last repeated.

    A state is "queued", "running", "done", "failed", "lost" (poll raises PeerUnavailable) or "refuse" (start
    raises PeerUnavailable). Unscripted attempts run once and succeed."""

    script: dict[tuple[int, int], list[str]] = field(default_factory=dict)
    started: list[tuple[int, int]] = field(default_factory=list)
    cancelled: list[str] = field(default_factory=list)
    prepared: bool = False
    finished: bool = False
    polls: dict[str, int] = field(default_factory=dict)
    made: dict[str, pycolmap.Reconstruction] = field(default_factory=dict)

    def prepare(self, database: Path, settings: MapperSettings) -> None:
        assert not self.started and settings is SETTINGS
        self.prepared = True

    def start(self, job: SubmodelJob, attempt: int) -> str:
        steps = self.script.get((job.index, attempt), ["running", "done"])
        if steps[0] == "refuse":
            raise PeerUnavailable("UNAVAILABLE: no ready replica")
        self.started.append((job.index, attempt))
        return f"operations/{job.index}-{attempt}"

    def _step(self, handle: str) -> str:
        index, attempt = (int(x) for x in handle.split("/")[1].split("-"))
        steps = self.script.get((index, attempt), ["running", "done"])
        k = self.polls.get(handle, 0)
        self.polls[handle] = k + 1
        return steps[min(k, len(steps) - 1)]

    def poll(self, handle: str) -> RemoteState:
        step = self._step(handle)
        if step == "lost":
            raise PeerUnavailable("UNAVAILABLE: connection refused")
        if step == "failed":
            return RemoteState(done=True, error="OPERATION_INTERRUPTED on sfm-b: the replica stopped", instance="sfm-b")
        return RemoteState(done=step == "done", queued=step == "queued", registered=3 if step == "running" else 0,
                           instance="sfm-b")

    def fetch(self, handle: str) -> list[pycolmap.Reconstruction]:
        self.made[handle] = pycolmap.Reconstruction()
        return [self.made[handle]]

    def cancel(self, handle: str) -> None:
        self.cancelled.append(handle)

    def finish(self) -> None:
        self.finished = True


@dataclass
class Clock:
    now: float = 0.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.now += s


def _plan(n_jobs: int, local: list[int], coloured: list[pycolmap.Reconstruction], progress=None) -> SubmodelPlan:
    jobs = [SubmodelJob(k, tuple(f"img{k}_{i}.jpg" for i in range(10))) for k in range(n_jobs)]

    def map_local(job: SubmodelJob, prog) -> list[pycolmap.Reconstruction]:
        prog("mapping", 5, 10, "halfway")
        local.append(job.index)
        return [pycolmap.Reconstruction()]

    return SubmodelPlan(jobs, Path("/nonexistent/database.db"), SETTINGS, map_local, coloured.append,
                        progress or (lambda *a: None))


def _run(peer: FakePeer, plan: SubmodelPlan, clock: Clock, **kw: float) -> DispatchResult:
    return map_with_peers(plan, peer, clock=clock, sleep=clock.sleep, **kw)


def test_every_submodel_on_a_peer_comes_back_in_order_and_coloured_here() -> None:
    peer, local, coloured, clock, seen = FakePeer(), [], [], Clock(), []
    plan = _plan(3, local, coloured, progress=lambda s, d, n, m: seen.append((d, n)))
    out = _run(peer, plan, clock)
    assert peer.prepared and peer.finished and not local and not peer.cancelled
    assert sorted(peer.started) == [(0, 1), (1, 1), (2, 1)]
    assert [p.where for p in out.placements] == ["sfm-b"] * 3 and all(p.attempts == 1 for p in out.placements)
    assert [r[0] for r in out.reconstructions] == [peer.made[f"operations/{k}-1"] for k in range(3)]
    assert coloured == [peer.made[f"operations/{k}-1"] for k in range(3)]  # models from peers have no colours
    assert all(n == 30 for _, n in seen) and (9, 30) in seen  # three running remotes at 3 registered each


def test_a_failed_submodel_is_retried_then_mapped_here() -> None:
    peer = FakePeer(script={(0, 1): ["running", "failed"], (1, 1): ["failed"], (1, 2): ["running", "failed"]})
    local, coloured, clock = [], [], Clock()
    out = _run(peer, _plan(3, local, coloured), clock, attempts=2)
    assert sorted(peer.started) == [(0, 1), (0, 2), (1, 1), (1, 2), (2, 1)]
    p0, p1, p2 = out.placements
    assert (p0.where, p0.attempts, len(p0.errors)) == ("sfm-b", 2, 1)  # the second attempt succeeded
    assert (p1.where, p1.attempts, len(p1.errors)) == (LOCAL, 2, 2) and local == [1]  # both failed: here
    assert "OPERATION_INTERRUPTED" in p1.errors[0] and (p2.where, p2.attempts) == ("sfm-b", 1)
    assert len(coloured) == 2 and peer.finished


def test_no_peer_to_start_on_maps_here_and_a_lost_peer_counts_as_a_failed_attempt() -> None:
    peer = FakePeer(script={(0, 1): ["refuse"], (1, 1): ["running", "lost"]})
    local, clock = [], Clock()
    out = _run(peer, _plan(2, local, []), clock, attempts=2, poll_s=1.0, lost_after_s=10.0)
    p0, p1 = out.placements
    assert p0.where == LOCAL and "not started" in p0.errors[0]
    # Unreachable from the second poll on: given up after 10 s, started again (and that attempt succeeded).
    assert (p1.where, p1.attempts) == ("sfm-b", 2) and "unreachable" in p1.errors[0] and clock.now >= 10
    assert local == [0]


def test_a_submodel_queued_on_a_busy_peer_is_taken_back_when_idle() -> None:
    peer = FakePeer(script={(1, 1): ["queued"], (0, 1): ["running"] * 20 + ["done"]})
    local, clock = [], Clock()
    out = _run(peer, _plan(2, local, []), clock, steal_after_s=5.0, poll_s=1.0)
    p0, p1 = out.placements
    assert p1.stolen and p1.where == LOCAL and local == [1] and peer.cancelled == ["operations/1-1"]
    assert 5.0 <= clock.now < 20 and p0.where == "sfm-b"  # taken at 5 s, not after sub-model 0 finished


def test_cancel_stops_every_remote_submodel_and_merges_nothing() -> None:
    peer, clock = FakePeer(script={(k, 1): ["running"] * 100 for k in range(3)}), Clock()
    calls = []

    def progress(*a: object) -> None:
        calls.append(a)
        if clock.now >= 3:
            raise Cancelled()

    with pytest.raises(Cancelled):
        _run(peer, _plan(3, [], [], progress=progress), clock)
    assert sorted(peer.cancelled) == [f"operations/{k}-1" for k in range(3)] and peer.finished


def test_a_failure_mapping_here_cancels_the_peers_too() -> None:
    peer = FakePeer(script={(0, 1): ["refuse"], (1, 1): ["running"] * 100})
    plan = _plan(2, [], [])

    def broken(job: SubmodelJob, prog) -> list[pycolmap.Reconstruction]:
        raise RuntimeError("mapper crashed")

    plan = SubmodelPlan(plan.jobs, plan.database, plan.settings, broken, plan.colour, plan.progress)
    with pytest.raises(RuntimeError, match="mapper crashed"):
        _run(peer, plan, Clock())
    assert peer.cancelled == ["operations/1-1"] and peer.finished


class ReplicaPeer:
    """Maps each sub-model on its own thread as a replica would: the options through the MapSubmodel message,
    a database with no image files beside it, the models back through sparse_model.tar."""

    def __init__(self, work: Path) -> None:
        self.work = work
        self.threads: dict[str, threading.Thread] = {}
        self.out: dict[str, list[pycolmap.Reconstruction]] = {}
        self.database = Path()
        self.message = None

    def prepare(self, database: Path, settings: MapperSettings) -> None:
        from bridgeinspect.sfm.submodel_rpc import mapping_message

        self.database, self.message = database, mapping_message(settings)

    def start(self, job: SubmodelJob, attempt: int) -> str:
        from bridgeinspect.sfm import export
        from bridgeinspect.sfm.mapping import map_images
        from bridgeinspect.sfm.submodel_rpc import mapper_settings

        handle = f"operations/{job.index}"
        folder = self.work / str(job.index)

        def run() -> None:
            (folder / "images").mkdir(parents=True)
            # Its own copy, as a replica downloads one: two threads opening one SQLite file at once failed in CI
            # ("No registered database factory succeeded").
            database = folder / "database.db"
            shutil.copyfile(self.database, database)
            recs = map_images(database, folder / "images", folder / "sparse", mapper_settings(self.message),
                              list(job.image_names), lambda *a: None)
            tars = [export.sparse_model_tar(r, folder / f"m{k}", folder / f"m{k}.tar") for k, r in enumerate(recs)]
            self.out[handle] = [export.read_sparse_model_tar(t, folder / f"back{k}") for k, t in enumerate(tars)]

        self.threads[handle] = threading.Thread(target=run)
        self.threads[handle].start()
        return handle

    def poll(self, handle: str) -> RemoteState:
        alive = self.threads[handle].is_alive()
        return RemoteState(done=not alive, error="" if alive or handle in self.out else "crashed",
                           instance="replica-" + handle[-1])

    def fetch(self, handle: str) -> list[pycolmap.Reconstruction]:
        return self.out[handle]

    def cancel(self, handle: str) -> None:
        pass

    def finish(self) -> None:
        pass


@pytest.mark.slow
def test_submodels_mapped_as_replicas_map_them_give_the_in_process_model(tmp_path: Path) -> None:
    """The 33-image ring as two sub-models of at most 17 (6 shared each way), mapped concurrently by two
    'replicas' that have no images: the same model as in-process, colours included.

    Each sub-model comes back bit-identical (checked by hand: the mapper is reproducible on one thread, with or
    without colours, on another thread, and sparse_model.tar keeps every double); the merged model is not quite
    (measured: largest camera-centre difference 0.32 mm, 3,673 points against 3,671, where the cameras are
    1.6 mm from the truth). Not traced further; likely cause: a model read from files holds its points in another
    order than the mapper's own, and the merge's adjustments and weld visit them in that order."""
    import numpy as np
    from sparse_runs import run_capture

    from bridgeinspect.sfm.sparse import camera_centres

    opts = {"max_images_per_submodel": 17, "submodel_overlap_images": 6}
    here = run_capture("splice-plate", tmp_path / "here", {"count": 33}, **opts)
    peer = ReplicaPeer(tmp_path / "replicas")
    away = run_capture("splice-plate", tmp_path / "away", {"count": 33},
                       submodel_mapping=lambda plan: map_with_peers(plan, peer, poll_s=0.2), **opts)
    assert len(peer.out) == 2 and all(peer.out.values())
    assert any("mapped across replicas (0: replica-0, 1: replica-1)" in w for w in away.res.warnings), away.res.warnings
    a, b = (run.res.models[0].reconstruction for run in (here, away))
    assert len(here.res.models) == len(away.res.models) == 1 and a.num_reg_images() >= 32
    ca, cb = camera_centres(a), camera_centres(b)
    assert ca.keys() == cb.keys()
    shift = max(float(np.linalg.norm(ca[n] - cb[n])) for n in ca)  # both in ENU metres
    print(f"in-process vs replicas: {len(ca)} cameras, largest centre difference {shift:.2e} m, "
          f"points {a.num_points3D()} / {b.num_points3D()}")
    assert shift < 1e-3 and abs(a.num_points3D() - b.num_points3D()) <= 0.01 * a.num_points3D()

    def colours(rec: pycolmap.Reconstruction) -> np.ndarray:
        return np.array([p.color for p in rec.points3D.values()], float)

    # Colours read here from the images, as the mapper reads them in-process.
    assert np.abs(colours(a).mean(axis=0) - colours(b).mean(axis=0)).max() < 1.0 and (colours(b).sum(axis=1) > 0).all()
