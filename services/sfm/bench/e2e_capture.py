"""The gateway's Reconstruct input, end to end without gRPC: SimulateCapture of the twin's default path, then
sfm's Reconstruct operation on exactly what the gateway sends (ImageViews with image refs, capture time,
recorded position and camera_id "sim-camera"; the capture's FULL_OPENCV camera; the twin's georeference).

Both operations run in-process with a local-folder store and a plain operation context. The capture is
rendered once and cached (``BRIDGEINSPECT_SFM_CACHE``, default /tmp/bridgeinspect-sfm-cache). Usage:

    python services/sfm/bench/e2e_capture.py [--width 640 --height 480 --seed 7 --count 0 --dense]
        [--flight-plan plan.json [--spans 1] [--missions right-1,bottom-1]] [--gps-sigma 0.03,0.03]

With --flight-plan the capture flies that planner plan (PlanFlight's "flight_plan" JSON; the planner's
bench/connectivity_study.py --write-plans writes the default twin's plan before and after connectivity repair),
or the share of it that --spans / --missions choose (SimulateCaptureOptions.plan_share, issue #15).

The last printed line is one JSON object (time, registered, models, camera errors against the truth).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from bridgeinspect.common.v1 import common_pb2

if TYPE_CHECKING:
    from google.protobuf.message import Message
    from scipy.spatial.transform import Rotation

    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs_pb
    from bridgeinspect.sfm.v1 import sfm_pb2

CACHE = Path(os.environ.get("BRIDGEINSPECT_SFM_CACHE", "/tmp/bridgeinspect-sfm-cache"))


class LocalStore:
    """The subset of the artifact store the two operations use, on a local folder."""

    def __init__(self, root: Path, read_also: Path | None = None) -> None:
        self.root = root
        self.read_also = read_also  # a second folder whose objects may be read (the capture's)

    def _path(self, key: str) -> Path:
        path = self.root / key
        return path if path.exists() or self.read_also is None else self.read_also / key

    def _ref(self, key: str, data: bytes, media_type: str, role: str) -> common_pb2.ArtifactRef:
        path = self.root / key
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        return common_pb2.ArtifactRef(key=key, sha256=hashlib.sha256(data).hexdigest(), size_bytes=len(data),
                                      media_type=media_type, role=role)

    def put_bytes(self, data: bytes, key: str, *, media_type: str = "", role: str = "") -> common_pb2.ArtifactRef:
        return self._ref(key, data, media_type, role)

    def put_json(self, obj: object, key: str, *, role: str = "") -> common_pb2.ArtifactRef:
        return self._ref(key, json.dumps(obj).encode(), "application/json", role)

    def put_file(self, path: Path, key: str, *, media_type: str | None = None, role: str = "") -> common_pb2.ArtifactRef:
        return self._ref(key, Path(path).read_bytes(), media_type or "", role)

    def get_bytes(self, key: str) -> bytes:
        return self._path(key).read_bytes()

    def download(self, ref: common_pb2.ArtifactRef, path: Path) -> None:
        shutil.copyfile(self._path(ref.key), path)


class Context:
    """A plain operation context: progress printed every 10 %, never cancelled."""

    def __init__(self, store: LocalStore, work: Path, metadata: Message, prefix: str) -> None:
        self.store, self._work, self.metadata, self.prefix = store, work, metadata, prefix
        self.stages: dict[str, float] = {}
        self._t0 = time.perf_counter()
        self._last = -10.0

    def work_dir(self) -> Path:
        self._work.mkdir(parents=True, exist_ok=True)
        return self._work

    def check_cancelled(self) -> None:
        pass

    def progress(self, stage: str, percent: float, message: str = "", *, done: int = 0, total: int = 0) -> None:
        self.stages.setdefault(stage, time.perf_counter() - self._t0)
        if percent - self._last >= 10 or stage not in self.stages:
            self._last = percent
            print(f"  [{time.perf_counter() - self._t0:6.1f} s] {percent:5.1f} % {stage}: {message}", file=sys.stderr)

    def put_bytes(self, data: bytes, name: str, *, role: str, media_type: str) -> common_pb2.ArtifactRef:
        return self.store.put_bytes(data, self.prefix + name, media_type=media_type, role=role)

    def put_json(self, obj: object, name: str, *, role: str) -> common_pb2.ArtifactRef:
        return self.store.put_json(obj, self.prefix + name, role=role)

    def put_file(self, path: Path, name: str, *, role: str, media_type: str | None = None) -> common_pb2.ArtifactRef:
        return self.store.put_file(path, self.prefix + name, role=role, media_type=media_type)


def simulated_capture(width: int, height: int, seed: int, *, flight_plan: Path | None = None,
                      share: qs_pb.PlanShare | None = None) -> tuple[LocalStore, qs_pb.SimulateCaptureResponse]:
    """SimulateCapture of the default twin, cached; returns (store, response). Without `flight_plan`, along the
    twin's built-in girder-span path; with it (a planner flight plan JSON, role "flight_plan"), along that plan,
    or the `share` of it (issue #15: SimulateCaptureOptions.plan_share)."""
    from google.protobuf import json_format

    from bridgeinspect.quality_sim import operations as qs_operations
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs

    req = qs.SimulateCaptureRequest(twin=qs.TwinSource(spec=qs.TwinSpec(seed=seed)),
                                    options=qs.SimulateCaptureOptions(width_px=width, height_px=height))
    name = f"simulate-capture-default-s{seed}-{width}x{height}"
    if flight_plan is not None:
        json_format.Parse(flight_plan.read_text(), req.flight_plan, ignore_unknown_fields=True)
        if share is not None:
            req.options.plan_share.CopyFrom(share)
        key = hashlib.sha256(req.flight_plan.SerializeToString(deterministic=True) + req.options.SerializeToString(deterministic=True)).hexdigest()[:12]
        name = f"simulate-capture-plan-s{seed}-{width}x{height}-{key}"
    root = CACHE / name
    store = LocalStore(root)
    done = root / "response.pb"
    if done.exists():
        return store, qs.SimulateCaptureResponse.FromString(done.read_bytes())
    ctx = Context(store, root / "work", qs.SimulateCaptureMetadata(), "capture/")
    t0 = time.perf_counter()
    resp = qs_operations.simulate_capture(ctx, req)
    print(f"rendered {len(resp.images)} images in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    shutil.rmtree(root / "work", ignore_errors=True)
    done.write_bytes(resp.SerializeToString())
    return store, resp


def camera_errors(resp: sfm_pb2.ReconstructResponse, sim: qs_pb.SimulateCaptureResponse, store: LocalStore) -> dict:
    """Camera centres against the twin's truth: all registered images (one similarity), and each model aligned on
    its own (the SfM itself, without the GPS tie between models)."""
    from bridgeinspect.sfm.georegistration import alignment_rmse

    truth = {im.view.image_id: im.view.pose.centre_enu for im in sim.images}
    regs = [v for v in resp.registered_images if v.image_id in truth]
    out: dict = {}
    if len(regs) >= 3:
        est = np.array([[v.pose.centre_enu.x, v.pose.centre_enu.y, v.pose.centre_enu.z] for v in regs])
        gt = np.array([[truth[v.image_id].x, truth[v.image_id].y, truth[v.image_id].z] for v in regs])
        rmse, err = alignment_rmse(est, gt)
        out.update(camera_rmse_after_alignment_m=rmse, camera_max_error_m=float(err.max()),
                   camera_absolute_rmse_m=float(np.sqrt((np.linalg.norm(est - gt, axis=1) ** 2).mean())),
                   camera_error_median_m=float(np.median(err)), camera_error_p95_m=float(np.quantile(err, 0.95)),
                   cameras_over_0_1_m=int((err > 0.1).sum()))
        vid = {im.view.image_id: im.viewpoint_id for im in sim.images}
        worst = np.argsort(err)[::-1][:8]
        out["worst_cameras"] = [{"image_id": regs[k].image_id, "viewpoint_id": vid[regs[k].image_id],
                                 "error_m": round(float(err[k]), 3)} for k in worst]
    per_model = []
    for m in resp.models:
        doc = json.loads(store.get_bytes(m.cameras_json.key))
        ents = [e for e in doc["images"] if e["image_id"] in truth]
        if len(ents) >= 3:
            e = np.array([x["centre_enu"] for x in ents])
            g = np.array([[truth[x["image_id"]].x, truth[x["image_id"]].y, truth[x["image_id"]].z] for x in ents])
            r, er = alignment_rmse(e, g)
            per_model.append({"images": len(ents), "rmse_m": round(r, 4), "max_m": round(float(er.max()), 4)})
    out["per_model_camera_error"] = per_model
    return out


def gateway_request(store: LocalStore, sim: qs_pb.SimulateCaptureResponse, seed: int, *, count: int = 0,
                    dense: bool = False, gps_sigma: tuple[float, float] | None = None) -> sfm_pb2.ReconstructRequest:
    """The ReconstructRequest as the gateway builds it from a SimulateCapture.

    `gps_sigma` (horizontal, vertical metres) replaces the capture's recorded positions by the twin's true camera
    centres plus seeded Gaussian noise of that sigma, and states that accuracy in the request (consumer GPS:
    1-2 m; RTK: 0.03 m)."""
    from bridgeinspect.quality_sim.requests import twin_from
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs
    from bridgeinspect.sfm.v1 import sfm_pb2 as pb

    views = [im.view for im in sim.images][: count or None]
    req = pb.ReconstructRequest(images=views, options=pb.ReconstructOptions(
        dense=pb.DENSE_MODE_AUTO if dense else pb.DENSE_MODE_OFF))
    req.cameras.append(sim.camera)
    g = twin_from(qs.TwinSource(spec=qs.TwinSpec(seed=seed))).params.georef
    if gps_sigma is not None:
        rng = np.random.default_rng(seed + 1009)
        sig = np.array([gps_sigma[0], gps_sigma[0], gps_sigma[1]])
        for v in req.images:
            c = v.pose.centre_enu
            lat, lon, alt = g.enu_to_geodetic((np.array([c.x, c.y, c.z]) + rng.normal(0, 1, 3) * sig)[None])[0]
            v.recorded_position.CopyFrom(common_pb2.GeoPoint(latitude_deg=lat, longitude_deg=lon, altitude_m=alt))
        req.options.gps_prior_horizontal_sigma_m, req.options.gps_prior_vertical_sigma_m = gps_sigma
    req.georeference.origin.CopyFrom(common_pb2.GeoPoint(latitude_deg=g.latitude_deg, longitude_deg=g.longitude_deg,
                                                         altitude_m=g.height_m))
    return req


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--count", type=int, default=0, help="first N images only (0: all)")
    ap.add_argument("--dense", action="store_true")
    ap.add_argument("--corrupt", type=int, default=0, help="replace this many images with broken files")
    ap.add_argument("--gps-sigma", default="", help="H,V metres: recorded positions = truth + noise of this sigma")
    ap.add_argument("--no-join", action="store_true", help="issue #15's joining off: pieces returned as before")
    ap.add_argument("--no-tie-ba", action="store_true", help="GPS tie without its pose-prior bundle adjustment")
    ap.add_argument("--keep", default="", help="copy the operation's images and COLMAP database here")
    ap.add_argument("--flight-plan", default="", help="fly this planner flight plan JSON instead of the built-in path")
    ap.add_argument("--spans", default="", help="with --flight-plan: fly only these spans (plan_share), e.g. 1")
    ap.add_argument("--missions", default="", help="with --flight-plan: fly only these missions, e.g. top-1,left-1")
    a = ap.parse_args()
    from bridgeinspect.sfm import operations as service
    from bridgeinspect.sfm.v1 import sfm_pb2 as pb

    if a.no_join:  # the request has no switch for it: the pipeline's options, patched for the comparison
        import dataclasses

        from bridgeinspect.sfm import requests as sfm_requests

        plain = sfm_requests.sparse_options
        sfm_requests.sparse_options = lambda *x, **k: dataclasses.replace(plain(*x, **k), join_pieces=False)
    if a.no_tie_ba:
        from bridgeinspect.sfm import join

        join.pose_prior_adjust = lambda rec, *x: (rec, None)
    from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs

    share = None
    if a.spans or a.missions:
        share = qs.PlanShare(span_numbers=[int(x) for x in a.spans.split(",") if x],
                             mission_ids=[x for x in a.missions.split(",") if x])
    store, sim = simulated_capture(a.width, a.height, a.seed, flight_plan=Path(a.flight_plan) if a.flight_plan else None,
                                   share=share)
    sigma = tuple(float(x) for x in a.gps_sigma.split(",")) if a.gps_sigma else None
    req = gateway_request(store, sim, a.seed, count=a.count, dense=a.dense, gps_sigma=sigma)  # type: ignore[arg-type]
    work = Path(tempfile.mkdtemp(prefix="sfm-e2e-"))
    if a.corrupt:
        for k in range(a.corrupt):
            v = req.images[(k * 37 + 5) % len(req.images)]
            bad = LocalStore(work / "store").put_bytes(b"\xff\xd8\xff\xe0 not really a jpeg", f"bad/{v.image_id}.jpg", media_type="image/jpeg")
            v.image.CopyFrom(bad)
    ctx = Context(LocalStore(work / "store", read_also=store.root), work / "op", pb.ReconstructMetadata(), "sfm/op/")
    t0 = time.perf_counter()
    if a.keep:  # the operation's own scratch folder, kept for mapping studies
        try:
            from bridgeinspect.sfm.submodels import map_in_process

            resp = service._reconstruct(ctx, req, map_in_process)  # noqa: SLF001
            seconds = time.perf_counter() - t0
            keep = Path(a.keep)
            shutil.rmtree(keep, ignore_errors=True)
            keep.mkdir(parents=True)
            shutil.copytree(ctx.work_dir() / "images", keep / "images")
            shutil.copyfile(ctx.work_dir() / "sfm" / "database.db", keep / "database.db")
        finally:
            shutil.rmtree(ctx.work_dir(), ignore_errors=True)
    else:
        resp = service.reconstruct(ctx, req)
        seconds = time.perf_counter() - t0
    q = resp.quality
    out = {"images": len(req.images), "registered": q.registered_image_count, "models": q.model_count,
           "seconds": seconds, "seconds_per_image": seconds / len(req.images),
           "mean_reprojection_error_px": q.mean_reprojection_error_px, "gps_rmse_m": q.gps_rmse_m,
           "skipped": [f"{s.image_id}:{s.reason}" for s in resp.skipped_images],
           "timings_s": {t.step: t.duration.ToTimedelta().total_seconds() for t in q.timings},
           "warnings": list(q.warnings)}
    out.update(camera_errors(resp, sim, ctx.store))
    if resp.registered_images:  # camera orientation in ENU against the truth (georegistration only, no alignment)
        from scipy.spatial.transform import Rotation

        quat = {im.view.image_id: im.view.pose.rotation for im in sim.images}

        def rot(q: common_pb2.Quaternion) -> Rotation:
            return Rotation.from_quat([q.x, q.y, q.z, q.w])

        ang = np.degrees([(rot(v.pose.rotation) * rot(quat[v.image_id]).inv()).magnitude()
                          for v in resp.registered_images if v.image_id in quat])
        out.update(rotation_error_median_deg=float(np.median(ang)), rotation_error_max_deg=float(ang.max()))
    report = json.loads(ctx.store.get_bytes(resp.quality_report_json.key))
    out["strategy"], out["pairs"] = report.get("matching_strategy"), report.get("pairs_matched")
    if a.dense:
        out["dense_points"] = [m.dense_point_count for m in resp.models]
    shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
