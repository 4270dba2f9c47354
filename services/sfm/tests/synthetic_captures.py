"""Small synthetic captures of the digital twin for sfm tests and benchmarks, cached under /tmp.

Rendered with the quality-sim library (read-only use). Each capture folder holds images/*.jpg (EXIF GPS,
focal length, make and model) and poses.json with the ground-truth world-to-camera poses (x_cam = R x + t,
OpenCV frame, local ENU metres). A missing or incomplete cache is rendered again.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import open3d as o3d

CACHE = Path(os.environ.get("BRIDGEINSPECT_SFM_CACHE", "/tmp/bridgeinspect-sfm-cache"))


@dataclass(frozen=True)
class Capture:
    """A rendered capture and its ground truth."""

    root: Path
    names: list[str]  # image file names in capture order
    centres: np.ndarray  # (n, 3) true camera centres, local ENU metres
    rotations: np.ndarray  # (n, 3, 3) world-to-camera
    translations: np.ndarray  # (n, 3)
    camera: dict

    @property
    def images(self) -> Path:
        return self.root / "images"

    def paths(self) -> list[Path]:
        return [self.images / n for n in self.names]


def _shots(name: str, *, width: int, height: int, count: int | None, spacing: float | None) -> list:
    from bridgeinspect.quality_sim import datasets
    from bridgeinspect.quality_sim.twin.bridges import build_bridge

    if name == "splice-plate":
        shots = datasets.plan(name, seed=0, width=width, height=height)
        if count:
            # The plan's top ring (elevation +36 degrees) looks down on the deck from above it and never sees
            # the plate, so a small capture uses the three lower rings.
            rings, per = 3, len(shots) // 4
            k = max(count // rings, 2)
            step = per // k
            idx = [r * per + j * step + step // 2 for r in range(rings) for j in range(k)]
            shots = [shots[i] for i in idx]
        return shots
    if name == "girder-span":
        shots = datasets.plan(name, seed=0, width=width, height=height)
        if spacing:
            from dataclasses import replace

            bridge = build_bridge(shots[0].params, 0)
            poses, groups = datasets.girder_span_poses(bridge, spacing=spacing, with_groups=True)
            base = shots[0]
            shots = [replace(base, index=i, pose=p, group=g, settings=replace(base.settings, seed=i))
                     for i, (p, g) in enumerate(zip(poses, groups, strict=True))]
        if count:
            shots = shots[:count]
        return shots
    raise KeyError(name)


def capture(name: str, *, width: int = 640, height: int = 480, count: int | None = 32,
            spacing: float | None = None, workers: int = 1) -> Capture:
    """The named capture (rendered on first use), `count` images at width x height."""
    from bridgeinspect.quality_sim import datasets

    tag = f"{name}-{width}x{height}-n{count or 'all'}" + (f"-s{spacing}" if spacing else "")
    root = CACHE / tag
    poses_file = root / "poses.json"
    if not poses_file.exists():
        for sub in ("images", "labels", "labels_yolo"):
            (root / sub).mkdir(parents=True, exist_ok=True)
        # Per-shot auto exposure: one locked exposure over the whole splice-plate ring set saturates the top ring.
        shots = _shots(name, width=width, height=height, count=count, spacing=spacing)
        if name != "splice-plate":
            shots = datasets.lock_exposure(shots)
        shots = [s.__class__(**{**s.__dict__, "index": i}) for i, s in enumerate(shots)]
        if workers > 1:
            from concurrent.futures import ProcessPoolExecutor

            with ProcessPoolExecutor(workers) as ex:
                records = list(ex.map(datasets.render_shot, shots, [root] * len(shots)))
        else:
            records = [datasets.render_shot(s, root) for s in shots]
        tmp = poses_file.with_suffix(".tmp")
        tmp.write_text(json.dumps({"dataset": name, "images": records}))
        tmp.rename(poses_file)
    doc = json.loads(poses_file.read_text())
    recs = doc["images"]
    return Capture(
        root=root,
        names=[Path(r["image"]).name for r in recs],
        centres=np.array([r["centre_enu"] for r in recs], dtype=float),
        rotations=np.array([r["R"] for r in recs], dtype=float),
        translations=np.array([r["t"] for r in recs], dtype=float),
        camera=recs[0]["camera"],
    )


def true_mesh(name: str) -> o3d.geometry.TriangleMesh:
    """The twin's ground-truth surface for a dataset as an open3d triangle mesh (local ENU metres)."""
    import tempfile

    import open3d as o3d

    from bridgeinspect.quality_sim.twin.bridges import build_bridge, preset
    from bridgeinspect.quality_sim.twin.groundtruth import write_twin

    params = preset("benchmark-35" if name == "splice-plate" else "default")
    with tempfile.TemporaryDirectory() as d:
        write_twin(build_bridge(params, 0), Path(d))
        return o3d.io.read_triangle_mesh(str(Path(d) / "twin.ply"))
