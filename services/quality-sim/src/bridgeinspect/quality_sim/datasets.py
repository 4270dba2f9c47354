"""Named, reproducible datasets: splice-plate, girder-span, detector-train, detector-val.

Each dataset folder holds images/*.jpg (with EXIF), poses.json (ground-truth world-to-camera
poses, intrinsics, recorded GPS with error), labels/*.json (per image boxes, RLE masks, visible
fractions), labels_yolo/*.txt, coco.json, optional depth/*.npz, and the twin (ground_truth.json,
twin.ply, twin.gltf). `small=True` gives a tiny, fast variant for tests.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from datetime import datetime, timedelta
from pathlib import Path
from typing import Literal, overload

import numpy as np

from .render.cameras import Camera, Pose, camera_from_preset, look_at
from .render.exif import exif_bytes, jpeg_bytes
from .render.labels import frame_labels, rle_encode
from .render.raycaster import Lighting, Renderer, RenderSettings
from .twin.bridges import Bridge, BridgeParams, build_bridge, preset, random_params
from .twin.defects import DEFECT_CLASSES
from .twin.groundtruth import write_twin

DATASETS = ("splice-plate", "girder-span", "detector-train", "detector-val")
CLASSES = ("bolt", *DEFECT_CLASSES)


@dataclass(frozen=True)
class Shot:
    """One capture: which bridge (params, seed), camera, pose and render settings."""

    index: int
    params: BridgeParams
    bridge_seed: int
    camera: Camera
    pose: Pose
    settings: RenderSettings
    lighting: Lighting
    group: int = 0  # exposure group (one flight line): one locked exposure per group and bridge
    aim: tuple[str, int] | None = None  # detector datasets: (class, object id) the view is aimed at


def splice_plate_poses(bridge: Bridge, *, count: int = 168, distance: float = 1.4) -> list[Pose]:
    """Close-range views around the first web splice: rings of azimuth x elevation in front of the plate."""
    conn = next(c for c in bridge.connections if c.kind == "web_splice")
    n = conn.normal / np.linalg.norm(conn.normal)
    up = np.array([0.0, 0.0, 1.0])
    side = np.cross(up, n)
    rings = 4
    per = count // rings
    poses = []
    rng = np.random.default_rng(bridge.seed + 7)
    for k in range(count):
        r, j = divmod(k, per)
        el = np.radians(-36 + 24 * min(r, rings - 1))
        az = np.radians(-60 + 120 * (j + 0.5) / per)
        d = distance * (1 + 0.08 * np.sin(3 * az))
        dirv = np.cos(el) * (np.cos(az) * n + np.sin(az) * side) + np.sin(el) * up
        eye = conn.centre + d * dirv
        target = conn.centre + rng.normal(0, 0.03, 3)
        poses.append(look_at(eye, target))
    return poses


@overload
def girder_span_poses(bridge: Bridge, *, span: int = ..., front_overlap: float = ..., offset: float = ...,
                      sensor_along_mm: float = ..., focal_mm: float = ..., spacing: float | None = ...,
                      with_groups: Literal[False] = ...) -> list[Pose]: ...
@overload
def girder_span_poses(bridge: Bridge, *, span: int = ..., front_overlap: float = ..., offset: float = ...,
                      sensor_along_mm: float = ..., focal_mm: float = ..., spacing: float | None = ...,
                      with_groups: Literal[True]) -> tuple[list[Pose], list[int]]: ...
def girder_span_poses(bridge: Bridge, *, span: int = 0, front_overlap: float = 0.75, offset: float = 3.0,
                      sensor_along_mm: float = 8.8, focal_mm: float = 8.8, spacing: float | None = None,
                      with_groups: bool = False) -> list[Pose] | tuple[list[Pose], list[int]]:  # fmt: skip
    """Planner-style path for one span: underside lines per bay looking up, then both sides, obliquely.

    Waypoint spacing follows the planner's rule, footprint x (1 - front overlap), with the footprint
    along the row = distance to the inspected surface x sensor size along the row / focal length
    (`spacing` overrides it). Each flight line is one exposure group.
    """
    p = bridge.params
    x0 = float(sum(p.span_lengths[:span]))
    x1 = x0 + p.span_lengths[span]
    zb = p.soffit_height - p.girder_depth
    loc: list[tuple[np.ndarray, np.ndarray]] = []
    groups: list[int] = []
    ys = np.linspace(-p.deck_width / 2 + 1.0, p.deck_width / 2 - 1.0, max(p.girder_count, 2))
    bays = (ys[:-1] + ys[1:]) / 2
    z_under = zb - offset + 1.5
    d_under = p.soffit_height - z_under
    step_under = spacing or d_under * sensor_along_mm / focal_mm * (1 - front_overlap)
    xs = np.arange(x0 + 1.0, x1 - 1.0 + 1e-9, step_under)
    for bi, yb in enumerate(bays):
        line = xs if bi % 2 == 0 else xs[::-1]
        for x in line:
            loc.append((np.array([x, yb, z_under]), np.array([x + 0.8, yb + 0.6, p.soffit_height])))
            groups.append(bi)
    d_side = offset + 1.5 + 1.0
    step_side = spacing or d_side * sensor_along_mm / focal_mm * (1 - front_overlap)
    xs_side = np.arange(x0 + 1.0, x1 - 1.0 + 1e-9, step_side)
    for k, sgn in enumerate((-1, 1)):
        line = xs_side if sgn < 0 else xs_side[::-1]
        for x in line:
            yc = sgn * (p.deck_width / 2 + offset + 1.5)
            loc.append((np.array([x, yc, zb + 0.3]), np.array([x + 0.5, sgn * (p.deck_width / 2 - 1.0), zb + p.girder_depth * 0.4])))
            groups.append(len(bays) + k)
    poses = [look_at(bridge.to_enu(e[None])[0], bridge.to_enu(t[None])[0]) for e, t in loc]
    return (poses, groups) if with_groups else poses


# Detector datasets: views are drawn class first (weights below, renormalised over the classes a
# bridge has), then a target of that class uniformly, then a distance for that class's size and a
# viewpoint from which the target is not hidden by other geometry.
# Bolts come in groups (one view of a splice labels dozens) and every exposed rebar sits in a
# spall, so those two need fewer views of their own.
DETECTOR_CLASS_WEIGHTS: dict[str, float] = {
    "bolt": 0.8, "crack": 0.8, "spall": 0.6, "exposed_rebar": 1.4, "efflorescence": 1.0, "corrosion": 1.2,
}  # fmt: skip
# Defects per random bridge of the detector datasets (both families): more of the rarer classes than
# random_params gives, so that views of them see other instances and each class has many objects.
DETECTOR_DEFECT_COUNTS: tuple[tuple[str, int], ...] = (
    ("crack", 14), ("spall", 8), ("exposed_rebar", 8), ("efflorescence", 10), ("corrosion", 12),
)  # fmt: skip
DETECTOR_DISTANCES: dict[str, tuple[float, float]] = {  # metres from the target; small or recessed things closer
    "bolt": (1.5, 5.0), "crack": (1.2, 4.5), "spall": (1.5, 5.5), "exposed_rebar": (1.2, 4.0),
    "efflorescence": (2.0, 7.0), "corrosion": (1.5, 6.0),
}  # fmt: skip
DETECTOR_VIEW_TRIES = 12  # viewpoints tried per view before accepting a hidden target


@dataclass(frozen=True)
class DetectorTarget:
    """What one detector view is aimed at: a bolt or a defect, its point and outward normal (ENU)."""

    cls: str
    object_id: int
    point: np.ndarray
    normal: np.ndarray


def detector_targets(bridge: Bridge) -> dict[str, list[DetectorTarget]]:
    """Aim points per class: every present bolt (its head centre, axis), every defect (its outline centre, surface normal)."""
    out: dict[str, list[DetectorTarget]] = {c: [] for c in CLASSES}
    for b in bridge.bolts:
        if b.present:
            out["bolt"].append(DetectorTarget("bolt", b.id, np.asarray(b.centre, float), b.axis / np.linalg.norm(b.axis)))
    for d in bridge.defects:
        s = bridge.surfaces[d.surface]
        n = s.normal / np.linalg.norm(s.normal)
        out[d.cls].append(DetectorTarget(d.cls, d.id, s.to_3d(d.outline_uv.mean(0)[None])[0], n))
    return {c: t for c, t in out.items() if t}


def _sight_lines(bridge: Bridge) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Distances (N,) from eyes (N,3) along unit directions (N,3) to the first surface of the twin."""
    import open3d as o3d
    import open3d.core as o3c

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3c.Tensor(bridge.mesh.vertices.astype(np.float32)), o3c.Tensor(bridge.mesh.faces.astype(np.uint32)))

    def first_hit(eyes: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        rays = np.concatenate([eyes, dirs], 1).astype(np.float32)
        return scene.cast_rays(o3c.Tensor(rays))["t_hit"].numpy().astype(float)

    return first_hit


@overload
def detector_poses(bridge: Bridge, rng: np.random.Generator, count: int, *, weights: dict[str, float] | None = ...,
                   with_aims: Literal[False] = ...) -> list[Pose]: ...
@overload
def detector_poses(bridge: Bridge, rng: np.random.Generator, count: int, *, weights: dict[str, float] | None = ...,
                   with_aims: Literal[True]) -> tuple[list[Pose], list[tuple[str, int]]]: ...
def detector_poses(bridge: Bridge, rng: np.random.Generator, count: int, *, weights: dict[str, float] | None = None,
                   with_aims: bool = False) -> list[Pose] | tuple[list[Pose], list[tuple[str, int]]]:  # fmt: skip
    """Random inspection views aimed at bolts and defects, class-balanced (`weights`, default
    DETECTOR_CLASS_WEIGHTS) at class-specific distances (DETECTOR_DISTANCES).

    DETECTOR_VIEW_TRIES candidate eyes are drawn per view (jittered about the target's normal, kept
    above 0.5 m); the first from which the target is not hidden (the sight line meets no other
    geometry first and does not start inside a part) is used, else the first. `with_aims` also
    returns (class, object id) per view.
    """
    targets = detector_targets(bridge)
    w = weights or DETECTOR_CLASS_WEIGHTS
    classes = [c for c in CLASSES if c in targets and w.get(c, 0) > 0]
    p = np.array([w[c] for c in classes], float)
    p /= p.sum()
    first_hit = _sight_lines(bridge)
    poses, aims = [], []
    for _ in range(count):
        cls = classes[int(rng.choice(len(classes), p=p))]
        tg = targets[cls][int(rng.integers(len(targets[cls])))]
        lo, hi = DETECTOR_DISTANCES.get(cls, (1.5, 7.0))
        eyes = []
        for _try in range(DETECTOR_VIEW_TRIES):
            dirv = tg.normal + rng.normal(0, 0.45, 3)
            dirv /= np.linalg.norm(dirv)
            eye = tg.point + rng.uniform(lo, hi) * dirv
            eye[2] = max(eye[2], 0.5)
            eyes.append(eye)
        e = np.array(eyes)
        to = tg.point - e
        dist = np.linalg.norm(to, axis=1)
        hit = first_hit(e, to / dist[:, None])
        clear = np.flatnonzero(hit > dist - 0.08)  # a bolt head stands ~4 cm proud of its centre
        eye = e[clear[0]] if clear.size else e[0]
        poses.append(look_at(eye, tg.point + rng.normal(0, 0.3, 3)))
        aims.append((cls, tg.object_id))
    return (poses, aims) if with_aims else poses


def plan(name: str, *, seed: int = 0, small: bool = False, width: int = 1024, height: int = 768) -> list[Shot]:
    """The shots of a named dataset."""
    if small:
        width, height = 256, 192
    settings = RenderSettings(seed=seed)
    if name == "splice-plate":
        params = preset("benchmark-35")
        bridge = build_bridge(params, seed)
        cam = camera_from_preset("generic", width=width, height=height)
        poses = splice_plate_poses(bridge, count=8 if small else 168)
        light = Lighting(sun_azimuth_deg=200.0, sun_elevation_deg=55.0)
        return [Shot(i, params, seed, cam, pz, replace(settings, seed=seed * 100000 + i), light) for i, pz in enumerate(poses)]
    if name == "girder-span":
        params = preset("default")
        bridge = build_bridge(params, seed)
        cam = camera_from_preset("phantom4pro", width=width, height=height)
        poses, groups = girder_span_poses(bridge, spacing=6.0 if small else None, with_groups=True)
        if small:
            poses, groups = poses[:8], groups[:8]
        light = Lighting()
        return [Shot(i, params, seed, cam, pz, replace(settings, seed=seed * 100000 + i), light, g) for i, (pz, g) in enumerate(zip(poses, groups, strict=True))]
    if name in ("detector-train", "detector-val"):
        fam = "train" if name == "detector-train" else "val"
        n_bridges, per = (2, 3) if small else (40, 60)
        return detector_shots(fam, seed=seed, bridges=range(n_bridges), per=per, width=width, height=height)
    raise KeyError(f"unknown dataset {name!r}; choose from {DATASETS}")


def detector_shots(family: str, *, seed: int = 0, bridges: range | list[int] = range(40), per: int = 60,
                   width: int = 1024, height: int = 768) -> list[Shot]:  # fmt: skip
    """Shots of a detector dataset ('train' or 'val' family): `per` views of each random bridge in `bridges`.

    Train and val draw bridges from different seeds (val from seed x 1000 + 500000 on) and parameter
    ranges (`random_params(family=)`). Shot index = bridge number x `per` + view number, so a subset
    of bridges gives the same shots as the whole dataset.
    """
    base = seed * 1000 + (0 if family == "train" else 500_000)
    settings = RenderSettings(seed=seed)
    shots: list[Shot] = []
    for bi in bridges:
        rng = np.random.default_rng(base + bi)
        params = replace(random_params(rng, family=family), defect_counts=DETECTOR_DEFECT_COUNTS)
        bridge = build_bridge(params, base + bi)
        cam = camera_from_preset(str(rng.choice(["phantom4pro", "mavic3e", "zenmuse_h20"])), width=width, height=height)
        light = Lighting(sun_azimuth_deg=float(rng.uniform(0, 360)), sun_elevation_deg=float(rng.uniform(25, 70)))
        poses, aims = detector_poses(bridge, rng, per, with_aims=True)
        for j, (pz, aim) in enumerate(zip(poses, aims, strict=True)):
            k = bi * per + j
            shots.append(Shot(k, params, base + bi, cam, pz, replace(settings, seed=base * 7 + k), light, aim=aim))
    return shots


_WORKER: dict = {}


def _renderer(params: BridgeParams, seed: int, lighting: Lighting) -> Renderer:
    key = (params, seed, lighting)
    if _WORKER.get("key") != key:
        _WORKER["key"] = key
        _WORKER["renderer"] = Renderer(build_bridge(params, seed), lighting=lighting)
    return _WORKER["renderer"]


def render_shot(shot: Shot, out: Path, *, gps_sigma: tuple[float, float] = (1.0, 2.0), save_depth: bool = False) -> dict:
    """Render, label and write one shot; returns its record for poses.json."""
    r = _renderer(shot.params, shot.bridge_seed, shot.lighting)
    b = r.bridge
    frame = r.render(shot.camera, shot.pose, shot.settings)
    labels = frame_labels(b, shot.camera, shot.pose, frame)
    name = f"img_{shot.index:05d}"
    rng = np.random.default_rng(shot.settings.seed + 17)
    c = shot.pose.centre
    recorded = c + rng.normal(0, 1, 3) * [gps_sigma[0], gps_sigma[0], gps_sigma[1]]
    lat, lon, alt = b.params.georef.enu_to_geodetic(recorded[None])[0]
    taken = datetime(2025, 6, 1, 10, 0, 0) + timedelta(seconds=2.0 * shot.index)
    ex = exif_bytes(camera=shot.camera, latitude=lat, longitude=lon, altitude=alt, taken=taken)
    (out / "images" / f"{name}.jpg").write_bytes(jpeg_bytes(frame.image, ex))
    if save_depth:
        np.savez_compressed(out / "depth" / f"{name}.npz", depth=frame.depth.astype(np.float32))
    cam = shot.camera
    inst = [{"class": i.kind, "object_id": i.object_id, "bbox": [round(v, 2) for v in i.bbox], "pixel_count": i.pixel_count,
             "visible_fraction": round(i.visible_fraction, 4), "mask_rle": rle_encode(i.mask)} for i in labels]  # fmt: skip
    (out / "labels" / f"{name}.json").write_text(json.dumps({"image": f"images/{name}.jpg", "instances": inst}))
    yolo = []
    for i in labels:
        x0, y0, x1, y1 = i.bbox
        yolo.append(f"{CLASSES.index(i.kind)} {(x0 + x1) / 2 / cam.width:.6f} {(y0 + y1) / 2 / cam.height:.6f} {(x1 - x0) / cam.width:.6f} {(y1 - y0) / cam.height:.6f}")
    (out / "labels_yolo" / f"{name}.txt").write_text("\n".join(yolo) + ("\n" if yolo else ""))
    return {
        "image": f"images/{name}.jpg", "index": shot.index, "bridge_seed": shot.bridge_seed, "R": shot.pose.R.round(9).tolist(),
        "t": shot.pose.t.round(9).tolist(), "centre_enu": c.round(6).tolist(), "recorded_gps": [lat, lon, alt],
        "recorded_enu": recorded.round(4).tolist(), "taken": taken.isoformat(), "exposure_ev": frame.exposure_ev,
        **({"aimed_at": {"class": shot.aim[0], "object_id": shot.aim[1]}} if shot.aim else {}),
        "camera": {"width": cam.width, "height": cam.height, "fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy,
                   "k1": cam.k1, "k2": cam.k2, "p1": cam.p1, "p2": cam.p2, "k3": cam.k3, "make": cam.make, "model": cam.model},
        "labels": [{"class": i["class"], "object_id": i["object_id"], "bbox": i["bbox"], "visible_fraction": i["visible_fraction"],
                    "pixel_count": i["pixel_count"]} for i in inst],
    }  # fmt: skip


def lock_exposure(shots: list[Shot]) -> list[Shot]:
    """One metered exposure per (bridge, exposure group), as a drone with locked exposure per flight
    line would have; shots that already carry an exposure keep it."""
    out = list(shots)
    groups: dict[tuple, list[int]] = {}
    for i, sh in enumerate(shots):
        if sh.settings.exposure_ev is None:
            groups.setdefault((sh.params, sh.bridge_seed, sh.lighting, sh.group), []).append(i)
    for (params, seed, light, _g), idx in groups.items():
        ev = _renderer(params, seed, light).meter(shots[idx[0]].camera, [shots[i].pose for i in idx])
        for i in idx:
            out[i] = replace(shots[i], settings=replace(shots[i].settings, exposure_ev=ev))
    return out


def _job(args: tuple[Shot, str, bool]) -> dict:
    shot, out, depth = args
    return render_shot(shot, Path(out), save_depth=depth)


def generate(
    name: str, out: Path, *, seed: int = 0, small: bool = False, workers: int = 1, depth: bool = False,
    progress: Callable[[Iterator[dict], int], Iterator[dict]] | None = None, width: int = 1024, height: int = 768,
    limit: int | None = None,
) -> Path:
    """Write the named dataset into `out` (the first `limit` shots when given); renders in `workers` processes."""
    out = Path(out)
    for folder in ("images", "labels", "labels_yolo", *(["depth"] if depth else [])):
        (out / folder).mkdir(parents=True, exist_ok=True)
    shots = plan(name, seed=seed, small=small, width=width, height=height)
    shots = lock_exposure(shots[:limit] if limit else shots)
    for s in sorted({(sh.params, sh.bridge_seed) for sh in shots}, key=lambda x: x[1]):
        sub = out if len({sh.bridge_seed for sh in shots}) == 1 else out / "twins" / f"bridge_{s[1]}"
        write_twin(build_bridge(s[0], s[1]), sub)
    jobs = [(sh, str(out), depth) for sh in shots]
    if workers > 1:
        with ProcessPoolExecutor(workers) as ex:
            it: Iterator[dict] = ex.map(_job, jobs, chunksize=4)
            records = list(progress(it, len(jobs)) if progress else it)
    else:
        it = map(_job, jobs)
        records = list(progress(it, len(jobs)) if progress else it)
    (out / "poses.json").write_text(json.dumps({"dataset": name, "seed": seed, "frame": "local ENU metres; x_cam = R x + t (OpenCV)", "images": records}, indent=1))
    _write_coco(out, records)
    return out


def _write_coco(out: Path, records: list[dict]) -> None:
    images: list[dict] = []
    anns: list[dict] = []
    for r in records:
        images.append({"id": r["index"], "file_name": r["image"], "width": r["camera"]["width"], "height": r["camera"]["height"]})
        lab = json.loads((out / "labels" / (Path(r["image"]).stem + ".json")).read_text())
        for inst in lab["instances"]:
            x0, y0, x1, y1 = inst["bbox"]
            anns.append({"id": len(anns) + 1, "image_id": r["index"], "category_id": CLASSES.index(inst["class"]) + 1,
                         "bbox": [x0, y0, x1 - x0, y1 - y0], "area": inst["pixel_count"], "iscrowd": 0, "segmentation": inst["mask_rle"],
                         "object_id": inst["object_id"], "visible_fraction": inst["visible_fraction"]})  # fmt: skip
    cats = [{"id": i + 1, "name": c} for i, c in enumerate(CLASSES)]
    (out / "coco.json").write_text(json.dumps({"images": images, "annotations": anns, "categories": cats}))
