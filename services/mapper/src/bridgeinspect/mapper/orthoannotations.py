"""Annotations on an orthoview: defects, located bolts and missing bolts placed in the view (seed 002: "the 3D
annotations are transformed from the 3D point cloud into the specific orthoview"), tested for occlusion
against the view's depth model, drawn as a layer with callouts, and written as vector outlines in the view's
metric frame.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from PIL import Image, ImageDraw, ImageFont

from .orthoframes import ViewFrame

FloatArray = NDArray[np.float64]

# The reporter's colours (services/reporter views.COLOURS), so a view and its report page agree.
COLOURS = {"crack": "#d62728", "spall": "#ff7f0e", "exposed_rebar": "#8c564b", "efflorescence": "#1f77b4",
           "corrosion": "#bcbd22", "missing_bolt": "#9467bd", "bolt": "#2ca02c"}
OCCLUSION_TOLERANCE_M = 0.05  # an annotation this much behind the visible surface is hidden by it
OCCLUDED_SHARE = 0.5  # hidden when more than this share of its points is


@dataclass(frozen=True)
class Annotation3D:
    """Something to draw: id, class name (COLOURS' keys), ENU points (N, 3) of its outline (a polygon when
    `closed`, else a polyline; one point for a marker) and its ObjectClass number."""

    annotation_id: str
    cls: str
    points: FloatArray
    closed: bool
    object_class: int


@dataclass(frozen=True)
class Placed:
    """An annotation in a view: pixel outline (N, 2; (0, 0) the top-left corner), box (x0, y0, x1, y1) and
    whether nearer surface hides it."""

    source: Annotation3D
    outline_px: FloatArray
    box: tuple[float, float, float, float]
    occluded: bool


def place(items: list[Annotation3D], frame: ViewFrame, depth: NDArray[np.float32], *, margin_px: float = 0.0
          ) -> list[Placed]:
    """The annotations whose outline meets the view, with occlusion tested on the depth model (depth along the
    view direction, NaN where empty): hidden when most of its points lie behind the visible surface."""
    h, w = depth.shape
    out = []
    tol = max(OCCLUSION_TOLERANCE_M, 3 * frame.gsd_m)
    for a in items:
        uv, d = frame.to_pixels(a.points)
        if not np.isfinite(uv).all():
            continue
        x0, y0 = uv.min(axis=0)
        x1, y1 = uv.max(axis=0)
        if x1 < -margin_px or y1 < -margin_px or x0 > w + margin_px or y0 > h + margin_px:
            continue
        if not (np.isfinite(d).all() and (d >= frame.near_m).all() and (d <= frame.far_m).all()):
            continue
        ci = np.clip(uv[:, 0].astype(np.int64), 0, w - 1)
        ri = np.clip(uv[:, 1].astype(np.int64), 0, h - 1)
        seen = depth[ri, ci]
        behind = np.isfinite(seen) & (d > seen + tol)
        out.append(Placed(a, uv, (float(x0), float(y0), float(x1), float(y1)), bool(behind.mean() > OCCLUDED_SHARE)))
    return out


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow without scalable default font
        return ImageFont.load_default()


def draw(rgba: NDArray[np.uint8], placed: list[Placed], *, callouts: bool = True) -> bytes:
    """The orthophoto (h, w, 4 RGBA) with the annotations drawn on it, PNG: outlines in the class colour (thin
    for hidden ones), a ring around markers, and a callout with id and class unless `callouts` is False."""
    base = Image.fromarray(rgba, "RGBA")
    layer = Image.new("RGBA", base.size, (0, 0, 0, 0))
    g = ImageDraw.Draw(layer)
    h = base.size[1]
    lw = max(2, int(round(max(base.size) / 900)))
    font = _font(max(10, min(28, h // 40)))
    for p in placed:
        colour = COLOURS.get(p.source.cls, "#ffffff")
        width = 1 if p.occluded else lw
        pts = [tuple(map(float, q)) for q in p.outline_px]
        x0, y0, x1, y1 = p.box
        if len(pts) == 1 or (x1 - x0 < 3 * lw and y1 - y0 < 3 * lw):
            cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            r = 3 * lw + 0.5 * max(x1 - x0, y1 - y0)
            g.ellipse([cx - r, cy - r, cx + r, cy + r], outline=colour, width=width)
            x0, y0, x1, y1 = cx - r, cy - r, cx + r, cy + r
        elif p.source.closed:
            g.polygon(pts, outline=colour, width=width)
        else:
            g.line(pts, fill=colour, width=width, joint="curve")
        if callouts and p.source.cls != "bolt":  # hundreds of bolts would bury the view in labels
            text = f"{p.source.annotation_id} ({p.source.cls.replace('_', ' ')})"
            tx, ty = x1 + 2 * lw, y0 - 2 * lw
            tb = g.textbbox((tx, ty), text, font=font)
            g.line([(x1, y0), (tx, ty + (tb[3] - tb[1]) / 2)], fill=colour, width=1)
            g.rectangle(tb, fill=(0, 0, 0, 150))
            g.text((tx, ty), text, fill=colour, font=font)
    out = Image.alpha_composite(base, layer)
    buf = io.BytesIO()
    out.save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def vector_outlines(placed: list[Placed], to_crs: Callable[[FloatArray], FloatArray]) -> dict:
    """A GeoJSON FeatureCollection of the placed annotations; `to_crs` maps pixel coordinates (N, 2) to the
    output frame (the view's metric frame, or a projected CRS for a georeferenced plan)."""
    feats = []
    for p in placed:
        xy = np.asarray(to_crs(p.outline_px), float)
        coords = [[round(float(x), 4), round(float(y), 4)] for x, y in xy]
        if len(coords) == 1:
            geom = {"type": "Point", "coordinates": coords[0]}
        elif p.source.closed and len(coords) >= 3:
            geom = {"type": "Polygon", "coordinates": [[*coords, coords[0]]]}
        else:
            geom = {"type": "LineString", "coordinates": coords}
        feats.append({"type": "Feature", "geometry": geom, "properties": {
            "id": p.source.annotation_id, "class": p.source.cls, "occluded": p.occluded}})
    return {"type": "FeatureCollection", "features": feats}
