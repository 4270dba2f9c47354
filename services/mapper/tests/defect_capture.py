"""A defect-rich twin's girder-span capture for MapDetections' evaluation: the default plate-girder bridge with
five times its defects (seed 11), photographed along the twin's built-in path over both spans with quality-sim's
renderer (`datasets.render_shot`: JPEGs, labels, true poses). Cached under BRIDGEINSPECT_MAPPER_CACHE."""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from twin_capture import CACHE

from bridgeinspect.mapper.boxes import Detections
from bridgeinspect.mapper.cameras import Intrinsics, Views

if TYPE_CHECKING:
    from bridgeinspect.quality_sim.twin.bridges import Bridge, BridgeParams

SEED = 11
RICH_DEFECTS = (("crack", 40), ("spall", 20), ("exposed_rebar", 10), ("efflorescence", 20), ("corrosion", 25))
CLASS_OF = {"crack": 1, "spall": 2, "exposed_rebar": 3, "efflorescence": 4, "corrosion": 5, "bolt": 6}


@dataclass
class DefectCapture:
    root: Path
    bridge: object
    views: Views
    records: list[dict]

    def image(self, v: int) -> np.ndarray:
        import cv2

        return cv2.cvtColor(cv2.imread(str(self.root / self.records[v]["image"])), cv2.COLOR_BGR2RGB)

    def labels(self, classes: set[int]) -> Detections:
        """The labels of `classes` as detections (truth attribute: 'defect-<id>' / 'bolt-<id>')."""
        rows, truth, ids = [], [], []
        for v, rec in enumerate(self.records):
            for k, lab in enumerate(rec["labels"]):
                c = CLASS_OF[lab["class"]]
                if c in classes:
                    rows.append((v, c, *lab["bbox"]))
                    truth.append(f"{'bolt' if c == 6 else 'defect'}-{lab['object_id']}")
                    ids.append(f"{self.views.image_ids[v]}/gt-{k}")
        r = np.array(rows, float).reshape(-1, 6)
        det = Detections(r[:, 0], r[:, 1], r[:, 2:6], np.ones(len(r)), ids)
        w, h = self.views.sizes[det.view].T
        det.box[:] = np.column_stack([np.clip(det.box[:, 0], 0, w), np.clip(det.box[:, 1], 0, h),
                                      np.clip(det.box[:, 2], 0, w), np.clip(det.box[:, 3], 0, h)])
        det.truth = np.array(truth)  # type: ignore[attr-defined]
        return det

    def mesh_ply(self) -> bytes:
        path = self.root / "twin" / "twin.ply"
        if not path.exists():
            from bridgeinspect.quality_sim.twin.groundtruth import write_twin

            write_twin(self.bridge, path.parent)  # type: ignore[arg-type]
        return path.read_bytes()


def _bridge() -> tuple[BridgeParams, Bridge]:
    from bridgeinspect.quality_sim.twin.bridges import build_bridge, preset

    params = replace(preset("default"), defect_counts=RICH_DEFECTS)
    return params, build_bridge(params, SEED)


def defect_capture(width: int = 640, height: int = 480, spans: tuple[int, ...] = (0, 1)) -> DefectCapture:
    from bridgeinspect.quality_sim import datasets
    from bridgeinspect.quality_sim.render.cameras import camera_from_preset
    from bridgeinspect.quality_sim.render.raycaster import Lighting, RenderSettings
    from bridgeinspect.quality_sim.render.settings import RENDER_REVISION

    params, bridge = _bridge()
    root = CACHE / f"defects-rich-s{SEED}-{width}x{height}-spans{''.join(map(str, spans))}-r{RENDER_REVISION}"
    done = root / "poses.json"
    if not done.exists():
        for sub in ("images", "labels", "labels_yolo"):
            (root / sub).mkdir(parents=True, exist_ok=True)
        cam = camera_from_preset("phantom4pro", width=width, height=height)
        shots = []
        for span in spans:
            poses, groups = datasets.girder_span_poses(bridge, span=span, with_groups=True)
            for p, g in zip(poses, groups, strict=True):
                k = len(shots)
                shots.append(datasets.Shot(k, params, SEED, cam, p, RenderSettings(seed=SEED * 100000 + k), Lighting(),
                                           g + 10 * span))
        shots = datasets.lock_exposure(shots)
        records = []
        for k, s in enumerate(shots):
            records.append(datasets.render_shot(s, root))
            if k % 20 == 0:
                print(f"rendered {k + 1} of {len(shots)}", file=sys.stderr)
        done.write_text(json.dumps({"images": records}))
    records = json.loads(done.read_text())["images"]
    c = records[0]["camera"]
    lens = Intrinsics(c["width"], c["height"], c["fx"], c["fy"], c["cx"], c["cy"],
                      (c["k1"], c["k2"], c["p1"], c["p2"], c["k3"], 0.0, 0.0, 0.0))
    views = Views([Path(r["image"]).stem for r in records], [lens], np.zeros(len(records)),
                  np.array([r["R"] for r in records]), np.array([r["t"] for r in records]))
    return DefectCapture(root, bridge, views, records)
