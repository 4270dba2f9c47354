"""Issue #5's scale requirement, measured: sfm's Reconstruct (sparse only) on a 2,000-image capture.

The capture is quality-sim's SimulateCapture of a long twin (the default twin with ``--spans`` 30 m spans,
13 by default) along the twin's planner-style girder-span path flown span after span (underside rows
looking up, then both sides; 75 % front overlap; GPS from the capture). Each span is one SimulateCapture
(an explicit viewpoint list), rendered by ``--workers`` processes and cached on disk per span
(``BRIDGEINSPECT_SFM_CACHE``), so a rerun does not re-render. Capture times run on across spans.

Reconstruct runs in-process exactly as e2e_capture.py runs it (local-folder store, plain operation
context, the gateway's request), dense off, with a sampler thread reading /proc/self/status (VmRSS,
VmHWM) every 0.5 s; each step's peak RSS comes from the operation's progress stages, the merge step split
into merge:align (merge.merge_models) and merge:weld (merge.weld). VmHWM is reset when the operation starts
(/proc/self/clear_refs), so it is the operation's own; getrusage's max RSS still includes the harness's setup
(twin build, capture protos). Usage:

    python services/sfm/bench/bench_scale.py [--spans 13 --count 0 --threads 2 --workers 2]
    python services/sfm/bench/bench_scale.py --render-only          # just render / cache the capture

``--count N`` reconstructs the first N images in capture order. Three experiment switches patch the sparse
pipeline in this process only (off by default, so the run is the service's own): ``--max-num-models`` sets
COLMAP's IncrementalPipelineOptions.max_num_models (the service lifts COLMAP's default of 50, after which
the mapper stopped and left the rest of the images unregistered; ``--max-num-models 50`` shows that),
``--match-chunks`` sets features.MATCH_CHUNKS (pairs per matching call =
pairs / chunks), ``--mapper-threads`` sets sparse.MAPPER_THREADS (what mapping on one thread costs). The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import resource
import shutil
import sqlite3
import sys
import tempfile
import threading
import time
from datetime import datetime, timedelta
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from e2e_capture import CACHE, Context, LocalStore, camera_errors, gateway_request  # noqa: E402

if TYPE_CHECKING:
    import pycolmap

    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs_pb

SPAN_M = 30.0


def capture_root(spans: int, seed: int, width: int, height: int) -> Path:
    return CACHE / f"scale-capture-s{seed}-{spans}x{SPAN_M:g}m-{width}x{height}"


def twin_spec(spans: int, seed: int) -> qs_pb.TwinSpec:
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs

    return qs.TwinSpec(seed=seed, parameters=qs.BridgeParameters(span_lengths_m=[SPAN_M] * spans))


def _span_poses(spans: int, seed: int) -> list[list]:
    from bridgeinspect.quality_sim.datasets import girder_span_poses
    from bridgeinspect.quality_sim.requests import twin_from
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs

    bridge = twin_from(qs.TwinSource(spec=twin_spec(spans, seed)))
    return [list(girder_span_poses(bridge, span=k)) for k in range(spans)]  # type: ignore[arg-type]


def _render_span(args: tuple[int, int, int, int, int, int]) -> tuple[int, int, float]:
    """One span's SimulateCapture (a worker process); writes span{k}/response.pb under the capture root."""
    spans, seed, width, height, k, first = args
    from google.protobuf import timestamp_pb2

    from bridgeinspect.common.v1 import domain_pb2
    from bridgeinspect.quality_sim import operations as qs_operations
    from bridgeinspect.quality_sim.requests import twin_from
    from bridgeinspect.quality_sim.responses import pose_message
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs

    root = capture_root(spans, seed, width, height)
    done = root / f"span{k:02d}" / "response.pb"
    bridge = twin_from(qs.TwinSource(spec=twin_spec(spans, seed)))
    poses = _span_poses(spans, seed)[k]
    vl = domain_pb2.ViewpointList(viewpoints=[domain_pb2.Viewpoint(viewpoint_id=f"span{k:02d}-{i:04d}", pose=pose_message(p, bridge))
                                              for i, p in enumerate(poses)])
    start = timestamp_pb2.Timestamp()
    start.FromDatetime(datetime(2025, 6, 1, 10, 0, 0) + timedelta(seconds=2 * first))
    req = qs.SimulateCaptureRequest(twin=qs.TwinSource(spec=twin_spec(spans, seed)), viewpoint_list=vl,
                                    options=qs.SimulateCaptureOptions(width_px=width, height_px=height, capture_start_time=start))
    store = LocalStore(root)
    ctx = Context(store, root / f"work{k:02d}", qs.SimulateCaptureMetadata(), f"capture/span{k:02d}/")
    t0 = time.perf_counter()
    resp = qs_operations.simulate_capture(ctx, req)
    shutil.rmtree(root / f"work{k:02d}", ignore_errors=True)
    done.parent.mkdir(parents=True, exist_ok=True)
    tmp = done.with_suffix(".tmp")
    tmp.write_bytes(resp.SerializeToString())
    tmp.rename(done)
    return k, len(resp.images), time.perf_counter() - t0


def scale_capture(spans: int, seed: int, width: int, height: int, workers: int, count: int = 0
                  ) -> tuple[LocalStore, qs_pb.SimulateCaptureResponse]:
    """The long capture, rendered once per span and cached; returns (store, merged SimulateCaptureResponse).
    With `count`, only the spans holding the first `count` images are rendered and returned."""
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs

    root = capture_root(spans, seed, width, height)
    root.mkdir(parents=True, exist_ok=True)
    counts = [len(p) for p in _span_poses(spans, seed)]
    firsts = np.r_[0, np.cumsum(counts)[:-1]].astype(int).tolist()
    used = [k for k in range(spans) if not count or firsts[k] < count]
    todo = [(spans, seed, width, height, k, firsts[k]) for k in used
            if not (root / f"span{k:02d}" / "response.pb").exists()]
    if todo:
        print(f"rendering {sum(counts[t[4]] for t in todo)} images ({len(todo)} spans) with {workers} processes", file=sys.stderr)
        t0 = time.perf_counter()
        with mp.get_context("spawn").Pool(workers) as pool:
            for k, n, dt in pool.imap_unordered(_render_span, todo):
                print(f"  span {k}: {n} images in {dt:.0f} s ({time.perf_counter() - t0:.0f} s so far)", file=sys.stderr)
        print(f"rendered in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    merged = qs.SimulateCaptureResponse()
    for k in used:
        part = qs.SimulateCaptureResponse.FromString((root / f"span{k:02d}" / "response.pb").read_bytes())
        if k == 0:
            merged.camera.CopyFrom(part.camera)
        for im in part.images:
            im.view.image_id = f"s{k:02d}_{im.view.image_id}"  # unique across spans; the object keys already are
            merged.images.append(im)
    return LocalStore(root), merged


def _status_kib(field: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return 0


class Sampler:
    """VmRSS and VmHWM of this process every `period` s in a background thread, tagged with the current phase."""

    def __init__(self, period: float = 0.5) -> None:
        self.period = period
        self.phase = "setup"
        self.samples: list[tuple[float, str, int]] = []  # seconds since start, phase, VmRSS bytes
        self.hwm = 0
        self._stop = threading.Event()
        self._t0 = time.perf_counter()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def sample(self) -> None:
        self.samples.append((time.perf_counter() - self._t0, self.phase, _status_kib("VmRSS") * 1024))
        self.hwm = max(self.hwm, _status_kib("VmHWM") * 1024)

    def _run(self) -> None:
        while not self._stop.wait(self.period):
            self.sample()

    def start(self) -> Sampler:
        self.sample()
        self._thread.start()
        return self

    def wrap(self, module: ModuleType, name: str, phase: str) -> None:
        """Tag the calls of module.name as `phase` (sub-steps of the operation's steps; behaviour unchanged)."""
        fn = getattr(module, name)

        def tagged(*args: object, **kwargs: object) -> object:
            outer = self.phase
            self.set_phase(phase)
            try:
                return fn(*args, **kwargs)
            finally:
                self.set_phase(outer)

        setattr(module, name, tagged)

    def set_phase(self, phase: str) -> None:
        if phase != self.phase:
            self.sample()  # the previous phase's last sample
            self.phase = phase
            self.sample()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()
        self.sample()

    def peaks(self) -> dict[str, dict[str, float]]:
        """Per phase: seconds spent in it (summed over its visits) and the highest VmRSS sampled in it."""
        out: dict[str, dict[str, float]] = {}
        for k, (t, ph, rss) in enumerate(self.samples):
            d = out.setdefault(ph, {"seconds": 0.0, "peak_rss_bytes": 0})
            if k + 1 < len(self.samples) and self.samples[k + 1][1] == ph:
                d["seconds"] += self.samples[k + 1][0] - t
            d["peak_rss_bytes"] = max(d["peak_rss_bytes"], rss)
        return out


class PhaseContext(Context):
    """e2e_capture's operation context, also telling the sampler which step the operation is in."""

    def __init__(self, *args: object, sampler: Sampler, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)
        self.sampler = sampler

    def progress(self, stage: str, percent: float, message: str = "", *, done: int = 0, total: int = 0) -> None:
        phase = stage
        if stage == "feature_extraction" and (message.startswith("fetch")):
            phase = "intake"
        elif stage == "georegistration" and " registered in " in message:
            phase = "export"  # the service's per-model export (sparse tar, cameras.json, PLY, response)
        self.sampler.set_phase(phase)
        super().progress(stage, percent, message, done=done, total=total)


def _tree_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file()) if path.exists() else 0


def database_figures(db: Path) -> dict:
    """Size on disk of the COLMAP database (with any -wal) and its row counts and payload per table."""
    out: dict = {"database_bytes": sum(p.stat().st_size for p in db.parent.glob(db.name + "*"))}
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        for table, blob in (("images", None), ("keypoints", "data"), ("descriptors", "data"), ("matches", "data"),
                            ("two_view_geometries", "data")):
            rows, payload, n = con.execute(f"SELECT COUNT(*), COALESCE(SUM(LENGTH({blob or 'name'})), 0), "  # noqa: S608
                                           f"COALESCE(SUM({'rows' if blob else 0}), 0) FROM {table}").fetchone()
            out[table] = {"rows": rows, "payload_bytes": payload, **({"items": n} if blob else {})}
    finally:
        con.close()
    return out


def _patch_sparse(max_num_models: int, match_chunks: int, mapper_threads: int = 0) -> dict:
    """The experiment switches: patch the sparse pipeline in this process (nothing on disk changes)."""
    from bridgeinspect.sfm import features, mapping, sparse

    patched: dict = {}
    if mapper_threads:
        mapping.MAPPER_THREADS = mapper_threads
        patched["mapper_threads"] = mapper_threads
    if max_num_models:
        base = sparse.incremental_options

        def options(*args: object, **kwargs: object) -> pycolmap.IncrementalPipelineOptions:
            o = base(*args, **kwargs)
            o.max_num_models = max_num_models
            return o

        sparse.incremental_options = mapping.incremental_options = options  # type: ignore[assignment]
        patched["max_num_models"] = max_num_models
    if match_chunks:
        features.MATCH_CHUNKS = match_chunks
        patched["match_chunks"] = match_chunks
    return patched


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spans", type=int, default=13, help="30 m spans of the twin, 159 images each")
    ap.add_argument("--count", type=int, default=0, help="first N images in capture order (0: all)")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--workers", type=int, default=2, help="render processes")
    ap.add_argument("--threads", type=int, default=2, help="pycolmap threads (ReconstructOptions.threads)")
    ap.add_argument("--render-only", action="store_true")
    ap.add_argument("--gps-sigma", default="", help="H,V metres: recorded positions = truth + noise of this sigma "
                    "(issue #15: consumer 1,2 or RTK 0.03,0.03), stated in the request")
    ap.add_argument("--max-num-models", type=int, default=0, help="experiment: COLMAP's mapper model cap (0: as the service)")
    ap.add_argument("--match-chunks", type=int, default=0, help="experiment: features.MATCH_CHUNKS (0: as the service)")
    ap.add_argument("--mapper-threads", type=int, default=0,
                    help="experiment: sparse.MAPPER_THREADS (0: as the service, 1; more is not reproducible)")
    a = ap.parse_args()
    store, sim = scale_capture(a.spans, a.seed, a.width, a.height, a.workers, a.count)
    print(f"capture: {len(sim.images)} images under {store.root} ({_tree_bytes(store.root / 'capture') / 1e6:.0f} MB)",
          file=sys.stderr)
    if a.render_only:
        return
    from bridgeinspect.sfm import operations as service
    from bridgeinspect.sfm.v1 import sfm_pb2 as pb

    patched = _patch_sparse(a.max_num_models, a.match_chunks, a.mapper_threads)
    sigma = tuple(float(x) for x in a.gps_sigma.split(",")) if a.gps_sigma else None
    req = gateway_request(store, sim, a.seed, count=a.count, gps_sigma=sigma)  # type: ignore[arg-type]
    req.options.threads = a.threads
    n = len(req.images)
    work = Path(tempfile.mkdtemp(prefix="sfm-scale-"))
    sampler = Sampler().start()
    ctx = PhaseContext(LocalStore(work / "store", read_also=store.root), work / "op", pb.ReconstructMetadata(), "sfm/op/",
                       sampler=sampler)
    hwm_setup = _status_kib("VmHWM") * 1024  # the harness's own peak (twin build, capture protos) ...
    try:  # ... reset, so that VmHWM is the operation's own (Linux >= 4.0)
        Path("/proc/self/clear_refs").write_text("5")
        sampler.hwm = 0
    except OSError:
        pass
    from bridgeinspect.sfm import merge

    sampler.wrap(merge, "merge_models", "merge:align")  # merge_models (reads the verified matches, aligns pieces)
    sampler.wrap(merge, "weld", "merge:weld")  # weld (re-triangulation of a merged model from the database)
    rss_before = _status_kib("VmRSS") * 1024
    print(f"reconstructing {n} images, {a.threads} pycolmap threads; RSS before {rss_before / 2**20:.0f} MiB", file=sys.stderr)
    t0 = time.perf_counter()
    db_figures: dict = {}
    try:
        from bridgeinspect.sfm.submodels import map_in_process

        resp = service._reconstruct(ctx, req, map_in_process)  # noqa: SLF001 - the scratch folder is measured before it goes
        sampler.set_phase("done")
        seconds = time.perf_counter() - t0
        db_figures = database_figures(ctx.work_dir() / "sfm" / "database.db")
        db_figures["work_dir_bytes"] = _tree_bytes(ctx.work_dir())
        db_figures["work_images_bytes"] = _tree_bytes(ctx.work_dir() / "images")
    finally:
        sampler.stop()
        shutil.rmtree(ctx.work_dir(), ignore_errors=True)
    q = resp.quality
    ru_self = resource.getrusage(resource.RUSAGE_SELF)
    ru_child = resource.getrusage(resource.RUSAGE_CHILDREN)
    op_steps = {t.step: {"seconds": round(t.duration.ToTimedelta().total_seconds(), 2),
                         "peak_rss_mib": round(t.peak_memory_bytes / 2**20, 1)} for t in q.timings}
    phases = {ph: {"seconds": round(d["seconds"], 2), "peak_rss_mib": round(d["peak_rss_bytes"] / 2**20, 1)}
              for ph, d in sampler.peaks().items()}
    peak_sampled = max(r for _, _, r in sampler.samples)
    report = json.loads(ctx.store.get_bytes(resp.quality_report_json.key))
    out = {
        "images": n, "spans": a.spans, "size_px": [a.width, a.height], "threads": a.threads,
        "registered": q.registered_image_count, "models": q.model_count,
        "models_images": [m.registered_image_count for m in resp.models], "gps_sigma_m": list(sigma or ()),
        # issue #15: how each of the mapper's pieces was joined, and the largest expected join error (metres)
        "pieces_by_method": {pb.JoinMethod.Name(k): sum(p.method == k for m in resp.models for p in m.pieces)
                             for k in {p.method for m in resp.models for p in m.pieces}},
        "join_error_max_m": max((p.expected_join_error_m for m in resp.models for p in m.pieces), default=0.0),
        "load_avg": [round(x, 1) for x in os.getloadavg()],
        "seconds": round(seconds, 1), "seconds_per_image": round(seconds / n, 3),
        "rss_before_mib": round(rss_before / 2**20, 1), "vm_hwm_setup_mib": round(hwm_setup / 2**20, 1),
        "patched": patched,
        "peak_rss_sampled_mib": round(peak_sampled / 2**20, 1), "vm_hwm_mib": round(sampler.hwm / 2**20, 1),
        "ru_maxrss_self_mib": round(ru_self.ru_maxrss / 1024, 1), "ru_maxrss_children_mib": round(ru_child.ru_maxrss / 1024, 1),
        "cpu_s": round(ru_self.ru_utime + ru_self.ru_stime, 1),
        "phases": phases, "operation_steps": op_steps,
        "database_mib": round(db_figures.get("database_bytes", 0) / 2**20, 1),
        "database_bytes_per_image": round(db_figures.get("database_bytes", 0) / n),
        "database": db_figures,
        "strategy": report.get("matching_strategy"), "pairs": report.get("pairs_matched"),
        "gps_clusters": report.get("gps_clusters"),
        "mean_reprojection_error_px": q.mean_reprojection_error_px, "gps_rmse_m": q.gps_rmse_m,
        "skipped": len(resp.skipped_images), "warnings": list(q.warnings),
    }
    out.update(camera_errors(resp, sim, ctx.store))
    shutil.rmtree(work, ignore_errors=True)
    print(f"{n} images: {out['registered']} registered in {out['models']} models {out['models_images']}; "
          f"{seconds:.0f} s ({seconds / n:.2f} s/image, CPU {out['cpu_s']:.0f} s)")
    print(f"peak RSS {out['peak_rss_sampled_mib']:.0f} MiB sampled, VmHWM {out['vm_hwm_mib']:.0f} MiB, "
          f"getrusage self {out['ru_maxrss_self_mib']:.0f} (with the harness setup) / children {out['ru_maxrss_children_mib']:.0f} MiB "
          f"(before the operation {out['rss_before_mib']:.0f} MiB)")
    for ph, d in phases.items():
        print(f"  {ph:20s} {d['seconds']:8.1f} s  peak RSS {d['peak_rss_mib']:8.0f} MiB")
    print(f"COLMAP database {out['database_mib']:.1f} MiB ({out['database_bytes_per_image'] / 1024:.0f} KiB/image), "
          f"{out['pairs']} pairs ({out['strategy']}); work folder {db_figures.get('work_dir_bytes', 0) / 2**20:.0f} MiB")
    if "camera_rmse_after_alignment_m" in out:
        print(f"camera RMSE after alignment {out['camera_rmse_after_alignment_m']:.3f} m, "
              f"absolute {out['camera_absolute_rmse_m']:.3f} m")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
