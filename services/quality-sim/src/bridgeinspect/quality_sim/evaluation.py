"""EvaluatePlan (seed 002, "Quality Evaluation and Feedback of Data Collection Plan"): ray cast every frame of a
plan against an a-priori model split into elements, and grade each element by redundant visibility (frames
observing it), resolution (eq. 2, best frame) and orientation (eq. 3, best frame) with Table 4 thresholds.

Per-element statistics need far fewer rays than image pixels: each frame casts a sub-sampled grid of rays
(`ray_grid_columns` columns, rows by the aspect ratio), each ray standing for (W/cols)*(H/rows) pixels. Local
ENU metres throughout; cameras (render.cameras.Camera) are cast as pinholes, lens distortion ignored;
world-to-camera x_cam = R x + t (OpenCV axes).
"""

from __future__ import annotations

import io
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import open3d as o3d
from numpy.typing import NDArray
from scipy import sparse

from .elementmodel import ElementModel as ElementModel
from .elementmodel import block_model as block_model
from .elementmodel import model_from_twin as model_from_twin
from .elementmodel import split_target_count as split_target_count
from .render.cameras import Camera

FloatArray = NDArray[np.float64]
NOT_MET, ACCEPTABLE, SATISFACTORY, NOT_EVALUATED = 1, 2, 3, 4  # bridgeinspect.quality_sim.v1.QualityClass
CLASS_NAMES = {NOT_MET: "not_met", ACCEPTABLE: "acceptable", SATISFACTORY: "satisfactory", NOT_EVALUATED: "not_evaluated"}
CLASS_RGB = {NOT_MET: (214, 39, 40), ACCEPTABLE: (240, 200, 30), SATISFACTORY: (44, 160, 44), NOT_EVALUATED: (150, 150, 150)}
METRICS = ("visibility", "resolution", "orientation")


HIT_CELL_M = 1.0  # edge of the surface cells (voxels of ray hits) the connectivity measure counts


@dataclass(frozen=True)
class Frame:
    frame_id: str
    R: FloatArray  # world -> camera
    centre: FloatArray  # ENU


@dataclass(frozen=True)
class Thresholds:
    """Seed 002 Table 4 defaults."""

    visibility_acceptable: int = 3
    visibility_satisfactory: int = 8
    resolution_satisfactory_mm: float = 5.0
    resolution_acceptable_mm: float = 10.0
    orientation_satisfactory_deg: float = 15.0
    orientation_acceptable_deg: float = 45.0


@dataclass
class ElementEvaluation:
    element_id: str
    component: str
    in_roi: bool
    area_m2: float
    centroid: FloatArray
    normal: FloatArray
    observations: int
    visible_pixels: int
    best_resolution_mm: float
    best_resolution_frame: str
    best_resolution_depth_m: float
    best_orientation_deg: float
    best_orientation_frame: str
    visibility_class: int
    resolution_class: int
    orientation_class: int


@dataclass
class Evaluation:
    elements: list[ElementEvaluation]
    summary: dict
    frame_count: int
    rays_cast: int
    duration_s: float
    cells_seen: sparse.csr_matrix | None = None  # (frames, surface cells of HIT_CELL_M) hit by a ray (connectivity.py)


# -- casting --------------------------------------------------------------------------------------------------
def ray_grid(cam: Camera, columns: int, full_resolution: bool) -> tuple[FloatArray, float]:
    """Unit camera-frame ray directions (K,3) of the grid, and the pixels each ray stands for."""
    cols = cam.width if full_resolution else min(columns, cam.width)
    rows = cam.height if full_resolution else max(1, round(cols * cam.height / cam.width))
    u = (np.arange(cols) + 0.5) * cam.width / cols
    v = (np.arange(rows) + 0.5) * cam.height / rows
    uu, vv = np.meshgrid(u, v)
    d = np.stack([(uu.ravel() - cam.cx) / cam.fx, (vv.ravel() - cam.cy) / cam.fy, np.ones(uu.size)], 1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d, cam.width * cam.height / (cols * rows)


def classify(value: float, good: float, ok: float, *, higher_is_better: bool) -> int:
    if higher_is_better:
        return SATISFACTORY if value >= good else ACCEPTABLE if value >= ok else NOT_MET
    return SATISFACTORY if value <= good else ACCEPTABLE if value <= ok else NOT_MET


def summary(elements: list[ElementEvaluation], frame_count: int) -> dict:
    """Table 4: count and percent per class per metric (visibility over all elements, the others over the ROI)."""
    out: dict = {"element_count": len(elements), "region_of_interest_element_count": sum(e.in_roi for e in elements),
                 "frame_count": frame_count}
    for metric in METRICS:
        cls = [getattr(e, f"{metric}_class") for e in elements if metric == "visibility" or e.in_roi]
        n = max(len(cls), 1)
        out[metric] = {"element_count": len(cls), **{CLASS_NAMES[c]: {"count": cls.count(c), "percent": round(100 * cls.count(c) / n, 2)}
                                                      for c in (NOT_MET, ACCEPTABLE, SATISFACTORY)}}
    out["all_satisfactory"] = all(
        e.visibility_class == SATISFACTORY and e.resolution_class == SATISFACTORY and e.orientation_class == SATISFACTORY
        for e in elements if e.in_roi)
    return out


def region_mask(model: ElementModel, roi_enu: FloatArray | None, excluded: tuple[str, ...] = ()) -> NDArray[np.bool_]:
    """Elements in the region of interest: centroid inside the polygon, not ground, not excluded."""
    cent, _, _ = model.element_geometry()
    if roi_enu is None:
        inside = np.ones(len(cent), bool)
    else:
        import shapely

        inside = shapely.contains_xy(shapely.Polygon(np.asarray(roi_enu)[:, :2]), cent[:, 0], cent[:, 1])
    ground = np.array([c == "ground" for c in model.component])
    ex = np.array([i in set(excluded) for i in model.element_ids])
    return inside & ~ground & ~ex


def evaluate(model: ElementModel, frames: list[Frame], cam: Camera, *, thresholds: Thresholds = Thresholds(),
             min_visible_pixels: int = 500, ray_grid_columns: int = 192, full_resolution: bool = False,
             max_depth_m: float = 200.0, roi_enu: FloatArray | None = None, excluded_ids: tuple[str, ...] = (),
             workers: int = 0, rays_per_batch: int = 2_000_000,
             progress: Callable[[int, int], None] | None = None) -> Evaluation:
    """Per-element visibility, resolution and orientation over all frames, and the Table 4 summary."""
    t0 = time.perf_counter()
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(model.vertices.astype(np.float32)), o3d.core.Tensor(model.faces.astype(np.uint32)))
    _, fn, _ = model.face_geometry()
    E, F = len(model.element_ids), len(frames)
    dirs_cam, px_per_ray = ray_grid(cam, ray_grid_columns, full_resolution)
    K = len(dirs_cam)
    count = np.zeros((F, E))
    depth = np.zeros((F, E))
    angle = np.zeros((F, E))
    nthreads = workers or os.cpu_count() or 1
    per = max(1, rays_per_batch // K)
    fe = model.face_element
    rays_cast = 0
    hits: list[NDArray[np.int64]] = []
    for start in range(0, F, per):
        chunk = frames[start:start + per]
        R = np.stack([f.R for f in chunk])  # (B,3,3)
        d_world = np.einsum("bji,kj->bki", R, dirs_cam)  # R^T d
        org = np.broadcast_to(np.stack([f.centre for f in chunk])[:, None, :], d_world.shape)
        rays = np.concatenate([org, d_world], -1).reshape(-1, 6).astype(np.float32)
        hit = scene.cast_rays(o3d.core.Tensor(rays), nthreads=nthreads)
        rays_cast += len(rays)
        t = hit["t_hit"].numpy()
        prim = hit["primitive_ids"].numpy().astype(np.int64)
        ok = np.isfinite(t) & (t <= max_depth_m)
        idx = np.flatnonzero(ok)
        b = idx // K
        el = fe[prim[idx]]
        z = t[idx] * dirs_cam[idx % K, 2]  # depth along the optical axis (the depth buffer of eq. 1)
        cosang = np.abs(np.einsum("ij,ij->i", d_world.reshape(-1, 3)[idx], fn[prim[idx]]))
        ang = np.degrees(np.arccos(np.clip(cosang, 0.0, 1.0)))
        key = b * E + el
        n = len(chunk) * E
        count[start:start + len(chunk)] = np.bincount(key, minlength=n).reshape(-1, E)
        depth[start:start + len(chunk)] = np.bincount(key, z, n).reshape(-1, E)
        angle[start:start + len(chunk)] = np.bincount(key, ang, n).reshape(-1, E)
        # Surface cells hit per frame (connectivity.py): 1 m voxels of the hit points, whatever the mesh's tessellation.
        cell = np.floor((org.reshape(-1, 3)[idx] + t[idx, None] * d_world.reshape(-1, 3)[idx]) / HIT_CELL_M)
        hits.append(np.unique(np.column_stack([b + start, cell.astype(np.int64)]), axis=0))
        if progress:
            progress(min(start + per, F), F)
    pixels = count * px_per_ray
    observed = pixels >= min_visible_pixels
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_depth = depth / count
        mean_angle = angle / count
    # eq. 2: R = 2 tan(F/2) D / H with F the vertical field of view and H the image height in pixels
    vfov = 2 * math.atan(cam.height / (2 * cam.fy))
    res_mm = 1000 * 2 * math.tan(vfov / 2) * mean_depth / cam.height
    res_mm = np.where(observed, res_mm, np.inf)
    ang_obs = np.where(observed, mean_angle, np.inf)
    roi = region_mask(model, roi_enu, excluded_ids)
    cent, nrm, area = model.element_geometry()
    th = thresholds
    out = []
    for e in range(E):
        obs = int(observed[:, e].sum())
        fr = int(np.argmin(res_mm[:, e])) if F else 0
        fo = int(np.argmin(ang_obs[:, e])) if F else 0
        best_r = float(res_mm[fr, e]) if obs else 0.0
        best_o = float(ang_obs[fo, e]) if obs else 0.0
        vis = classify(obs, th.visibility_satisfactory, th.visibility_acceptable, higher_is_better=True)
        if not roi[e]:
            rc = oc = NOT_EVALUATED
        elif not obs:
            rc = oc = NOT_MET
        else:
            rc = classify(best_r, th.resolution_satisfactory_mm, th.resolution_acceptable_mm, higher_is_better=False)
            oc = classify(best_o, th.orientation_satisfactory_deg, th.orientation_acceptable_deg, higher_is_better=False)
        out.append(ElementEvaluation(
            model.element_ids[e], model.component[e], bool(roi[e]), float(area[e]), cent[e], nrm[e], obs,
            int(round(pixels[:, e].sum())), best_r, frames[fr].frame_id if obs else "",
            float(mean_depth[fr, e]) if obs else 0.0, best_o, frames[fo].frame_id if obs else "", vis, rc, oc,
        ))  # fmt: skip
    all_hits = np.concatenate(hits) if hits else np.zeros((0, 4), np.int64)
    _, col = np.unique(all_hits[:, 1:], axis=0, return_inverse=True)
    seen = sparse.csr_matrix((np.ones(len(all_hits), bool), (all_hits[:, 0], col.ravel())),
                             shape=(F, int(col.max()) + 1 if len(col) else 0))
    return Evaluation(out, summary(out, F), F, rays_cast, time.perf_counter() - t0, seen)


# -- outputs --------------------------------------------------------------------------------------------------
def face_colours(model: ElementModel, ev: Evaluation, metric: str) -> NDArray[np.uint8]:
    cls = np.array([getattr(e, f"{metric}_class") for e in ev.elements])
    lut = np.array([CLASS_RGB.get(c, (0, 0, 0)) for c in range(5)], np.uint8)
    return lut[cls[model.face_element]]


def write_coloured_ply(model: ElementModel, colours: NDArray[np.uint8], path: Path) -> None:
    """Binary PLY with per-vertex traffic-light colours (vertices unshared so each face keeps its colour) and
    per-face element index."""
    v = model.vertices[model.faces].reshape(-1, 3).astype("<f4")
    c = np.repeat(colours, 3, axis=0)
    vert = np.empty(len(v), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
    vert["x"], vert["y"], vert["z"] = v[:, 0], v[:, 1], v[:, 2]
    vert["r"], vert["g"], vert["b"] = c[:, 0], c[:, 1], c[:, 2]
    face = np.empty(len(model.faces), dtype=[("n", "u1"), ("i", "<i4", (3,)), ("e", "<i4")])
    face["n"], face["i"], face["e"] = 3, np.arange(len(v), dtype="<i4").reshape(-1, 3), model.face_element
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(v)}\nproperty float x\nproperty float y\n"
              "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
              f"element face {len(face)}\nproperty list uchar int vertex_indices\nproperty int element_id\nend_header\n")
    with open(path, "wb") as fh:
        fh.write(header.encode())
        fh.write(vert.tobytes())
        fh.write(face.tobytes())


def render_png(model: ElementModel, ev: Evaluation, metric: str, *, frame_centres: FloatArray | None = None,
               width: int = 900, height: int = 560) -> bytes:
    """Two ray-cast views (from above and from below one side) of the traffic-light coloured model."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    roi = np.array([e.in_roi for e in ev.elements])
    cent, _, _ = model.element_geometry()
    focus = cent[roi] if roi.any() else cent
    target = focus.mean(0)
    ext = float(np.ptp(focus, axis=0).max()) + 5.0
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(model.vertices.astype(np.float32)), o3d.core.Tensor(model.faces.astype(np.uint32)))
    col = face_colours(model, ev, metric).astype(float) / 255
    _, fn, _ = model.face_geometry()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for ax, (elev, title) in zip(axes, ((35.0, "from above"), (-20.0, "from below")), strict=True):
        az = math.radians(-60.0)
        e = math.radians(elev)
        eye = target + ext * 1.1 * np.array([math.cos(e) * math.cos(az), math.cos(e) * math.sin(az), math.sin(e)])
        if elev < 0:
            eye[2] = max(eye[2], 0.3)
        fwd = target - eye
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, [0, 0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, fwd)
        f = 0.9 * width
        uu, vv = np.meshgrid(np.arange(width) - width / 2, np.arange(height) - height / 2)
        d = fwd[None] * f + right[None] * uu.reshape(-1, 1) - up[None] * vv.reshape(-1, 1)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        rays = np.c_[np.broadcast_to(eye, d.shape), d].astype(np.float32)
        hit = scene.cast_rays(o3d.core.Tensor(rays))
        prim = hit["primitive_ids"].numpy().astype(np.int64)
        ok = np.isfinite(hit["t_hit"].numpy())
        img = np.ones((len(d), 3))
        shade = 0.45 + 0.55 * np.abs(np.einsum("ij,ij->i", d[ok], fn[prim[ok]]))
        img[ok] = col[prim[ok]] * shade[:, None]
        ax.imshow(img.reshape(height, width, 3))
        ax.set_title(f"{metric}: {title}")
        ax.axis("off")
    s = ev.summary[metric]
    fig.suptitle(f"{metric}: " + ", ".join(f"{k} {s[k]['count']}" for k in ("not_met", "acceptable", "satisfactory")))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()
