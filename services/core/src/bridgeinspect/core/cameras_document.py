"""The one reader of a cameras document: sfm's cameras JSON and quality-sim's cameras_ground_truth.

sfm writes ``cameras`` (COLMAP model name, width, height, params per camera) and ``images`` with
``camera_id``, ``rotation_matrix`` and ``translation``; quality-sim writes one
``camera`` (a bridgeinspect.common.v1.Camera message in JSON) and ``images`` with ``R`` and ``t``. Both poses
are world-to-camera (x_cam = R x_world + t, metres in the document's frame). Each service turns a lens into its
own camera type through the `lens` function it passes; the document's structure is read here only.
Pure: no storage, no gRPC.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import PurePosixPath
from typing import Generic, TypeAlias, TypeVar

import numpy as np
from google.protobuf import json_format

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.geodesy import LocalFrame

L = TypeVar("L")
# COLMAP parameter orders (colmap/src/colmap/sensor/models.h) of the models bridgeinspect speaks.
COLMAP_PARAMETERS: dict[str, tuple[str, ...]] = {
    "SIMPLE_PINHOLE": ("f", "cx", "cy"),
    "PINHOLE": ("fx", "fy", "cx", "cy"),
    "SIMPLE_RADIAL": ("f", "cx", "cy", "k1"),
    "RADIAL": ("f", "cx", "cy", "k1", "k2"),
    "OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"),
    "FULL_OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
}


@dataclass(frozen=True)
class ColmapLens:
    """A camera of sfm's document: COLMAP's model name, image size in pixels and parameter list."""

    model: str
    width: int
    height: int
    params: tuple[float, ...]

    def named(self) -> dict[str, float]:
        """The parameters by COLMAP's names ("f" or "fx" and "fy", "cx", "cy", "k1", ..., pixels); ValueError
        for a model not in COLMAP_PARAMETERS or a parameter count other than the model's."""
        names = COLMAP_PARAMETERS.get(self.model.upper())
        if names is None:
            raise ValueError(f"camera model {self.model!r} is not supported (use one of {', '.join(COLMAP_PARAMETERS)})")
        if len(self.params) != len(names):
            raise ValueError(f"camera model {self.model} takes {len(names)} parameters, got {len(self.params)}")
        return dict(zip(names, (float(x) for x in self.params), strict=True))


# A lens as the document gives it: sfm's COLMAP camera, or quality-sim's Camera message.
Lens: TypeAlias = "ColmapLens | common_pb2.Camera"


@dataclass(frozen=True)
class PosedImage:
    """One image's pose: world-to-camera rotation (3, 3) and translation (3,), metres."""

    image_id: str
    camera_id: str
    rotation: np.ndarray
    translation: np.ndarray


@dataclass(frozen=True)
class CamerasDocument(Generic[L]):
    """The usable lenses (document order), the posed images whose lens is usable, the images refused one by one
    (image id -> why) and the local frame's origin when the document states one."""

    lenses: dict[str, L]
    images: list[PosedImage]
    refused: dict[str, str] = field(default_factory=dict)
    frame: LocalFrame | None = None


def _frame_of(doc: dict) -> LocalFrame | None:
    o = doc.get("origin_wgs84")
    if isinstance(o, dict):
        return LocalFrame(float(o["latitude_deg"]), float(o["longitude_deg"]), float(o.get("altitude_m", 0.0)))
    g = doc.get("georeference")
    if isinstance(g, dict) and "latitude_deg" in g:
        return LocalFrame(float(g["latitude_deg"]), float(g["longitude_deg"]), float(g.get("height_m", 0.0)))
    return None


def _colmap_lens(c: dict) -> ColmapLens:
    return ColmapLens(str(c["model"]), int(c["width"]), int(c["height"]), tuple(float(x) for x in c["params"]))


def parse_cameras_document(doc: object, lens: Callable[[Lens], L]) -> CamerasDocument[L]:
    """Read a cameras document, turning each lens into the caller's camera type with `lens`.

    Raises ValueError when the document is neither kind, when an image has no id or no valid pose, or when
    quality-sim's single camera cannot be used (`lens` raising ValueError). A COLMAP camera that cannot be read
    or that `lens` refuses (ValueError) is dropped, and each image of it refused, naming the reason.
    """
    if not isinstance(doc, dict) or not isinstance(doc.get("images"), list):
        raise ValueError("expected a cameras JSON object with an 'images' list")
    lenses: dict[str, L] = {}
    problems: dict[str, str] = {}
    if isinstance(doc.get("camera"), dict):  # quality-sim's cameras_ground_truth: one Camera message
        cam = json_format.ParseDict(doc["camera"], common_pb2.Camera(), ignore_unknown_fields=True)
        default_lens = cam.camera_id or "camera"
        lenses[default_lens] = lens(cam)
    else:
        default_lens = ""
        for c in doc.get("cameras", []):
            cid = str(c.get("camera_id", ""))
            try:
                lenses[cid] = lens(_colmap_lens(c))
            except (KeyError, TypeError, ValueError) as exc:
                lenses.pop(cid, None)
                problems[cid] = str(exc)
    images: list[PosedImage] = []
    refused: dict[str, str] = {}
    for k, im in enumerate(doc["images"]):
        if not isinstance(im, dict):
            raise ValueError(f"images[{k}] is not an object")
        image_id = str(im.get("image_id") or PurePosixPath(str(im.get("image", im.get("file", "")))).stem)
        if not image_id:
            raise ValueError(f"images[{k}] has no image_id")
        cid = str(im.get("camera_id", default_lens))
        if cid not in lenses:
            refused[image_id] = f"camera {cid!r} is unusable: {problems.get(cid, 'not in the document')}"
            continue
        r = np.asarray(im.get("rotation_matrix", im.get("R")), float)
        t = np.asarray(im.get("translation", im.get("t")), float)
        if r.shape != (3, 3) or t.shape != (3,) or not (np.isfinite(r).all() and np.isfinite(t).all()):
            raise ValueError(f"images[{k}] ({image_id}): needs a 3x3 rotation and a 3-vector translation")
        if abs(np.linalg.det(r) - 1) > 1e-3:
            raise ValueError(f"images[{k}] ({image_id}): the rotation is not a rotation (det {np.linalg.det(r):.3f})")
        images.append(PosedImage(image_id, cid, r, t))
    return CamerasDocument(lenses, images, refused, _frame_of(doc))
