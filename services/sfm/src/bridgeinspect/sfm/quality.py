"""Quality report of a reconstruction: counts, reprojection error, track length, GPS residuals, and a PNG with
camera positions and residual vectors."""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np
import pycolmap


def model_stats(rec: pycolmap.Reconstruction) -> dict[str, float]:
    n = rec.num_reg_images()
    return {
        "registered_images": n,
        "points": rec.num_points3D(),
        "observations": int(rec.compute_num_observations()),
        "mean_reprojection_error_px": float(rec.compute_mean_reprojection_error()) if rec.num_points3D() else 0.0,
        "mean_track_length": float(rec.compute_mean_track_length()) if rec.num_points3D() else 0.0,
        "mean_points_per_image": float(rec.compute_mean_observations_per_reg_image()) if n else 0.0,
    }


def combined_stats(recs: list[pycolmap.Reconstruction]) -> dict[str, float]:
    """Observation-weighted means over every model."""
    per = [model_stats(r) for r in recs]
    obs = sum(s["observations"] for s in per) or 1
    pts = sum(s["points"] for s in per) or 1
    reg = sum(s["registered_images"] for s in per) or 1
    return {
        "registered_images": sum(s["registered_images"] for s in per),
        "points": sum(s["points"] for s in per),
        "mean_reprojection_error_px": sum(s["mean_reprojection_error_px"] * s["observations"] for s in per) / obs,
        "mean_track_length": sum(s["mean_track_length"] * s["points"] for s in per) / pts,
        "mean_points_per_image": sum(s["mean_points_per_image"] * s["registered_images"] for s in per) / reg,
    }


def digest(recs: list[pycolmap.Reconstruction]) -> str:
    """SHA-256 over the models' registered poses (by image name), 3D points and camera parameters, in that
    order: two runs that give the same digest gave bit-identical models."""
    import hashlib

    h = hashlib.sha256()
    for rec in recs:
        for iid in sorted(rec.images):
            im = rec.images[iid]
            if im.has_pose:
                h.update(im.name.encode())
                h.update(np.asarray(im.cam_from_world().matrix(), float).tobytes())
        for pid in sorted(rec.points3D):
            h.update(np.asarray(rec.points3D[pid].xyz, float).tobytes())
        for cid in sorted(rec.cameras):
            h.update(np.asarray(rec.cameras[cid].params, float).tobytes())
    return h.hexdigest()


def not_georeferenced(with_gps: int, disabled: bool = False) -> str:
    """Why a model has no georeference, for the report."""
    if disabled:
        return "not georeferenced (georegistration disabled)"
    if with_gps == 0:
        return "not georeferenced (no GPS)"
    return f"not georeferenced ({with_gps} images with GPS: too few agree with the model)"


def report_png(centres_enu: Sequence[np.ndarray], gps_enu: Sequence[np.ndarray | None], title: str,
               residual_scale: float = 1.0, georeferenced: bool = True) -> bytes:
    """Plan view (east, north) of camera centres per model, GPS positions and residual vectors; PNG bytes. A model
    that is not georeferenced is drawn in its own frame (x, y in model units) with what would georeference it."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    ax, bx = axes
    for k, (c, g) in enumerate(zip(centres_enu, gps_enu, strict=True)):
        if len(c) == 0:
            continue
        ax.scatter(c[:, 0], c[:, 1], s=12, label=f"model {k} cameras")
        if g is not None:
            ok = np.isfinite(g).all(axis=1)
            ax.scatter(g[ok, 0], g[ok, 1], s=8, marker="x", c="grey", label="GPS" if k == 0 else None)
            for a, b in zip(c[ok], g[ok], strict=True):
                ax.plot([a[0], b[0]], [a[1], b[1]], c="red", lw=0.5)
            res = np.linalg.norm((g[ok] - c[ok]), axis=1)
            bx.hist(res, bins=20, alpha=0.6, label=f"model {k}")
        ax.scatter(c[:, 0], c[:, 1], s=0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    if georeferenced:
        ax.set_xlabel("east (m)")
        ax.set_ylabel("north (m)")
        ax.set_title("camera centres and GPS residuals (red)")
        bx.set_xlabel("GPS residual (m)")
        bx.set_ylabel("images")
        bx.set_title("GPS residuals")
    else:
        ax.set_xlabel("x (model units, arbitrary frame)")
        ax.set_ylabel("y (model units, arbitrary frame)")
        ax.set_title("camera centres (not georeferenced)")
        bx.axis("off")
        bx.text(0.02, 0.6, "Not georeferenced: no GPS residuals.\n\nThe model's frame, orientation and scale are\n"
                "arbitrary: distances are in model units, not metres.\n\nTo georeference it: photos with GPS (EXIF or\n"
                "the request's recorded_position) on at least\n3 registered images.", fontsize=10, va="top")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return buf.getvalue()
