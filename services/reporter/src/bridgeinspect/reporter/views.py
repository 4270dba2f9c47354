"""Page images with the findings drawn: the mapper's orthoviews (seed 002: an under-deck view with the defects
mapped), and schematic plan and elevation views drawn from the element boxes when no orthoview is given.

Positions are local ENU metres; an orthoview's pixel of an ENU point comes from its georeferencing (origin of the
top-left pixel and the ENU step of one pixel right and down).
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402
from PIL import Image, ImageDraw  # noqa: E402

from .elements import FloatArray, Inventory  # noqa: E402
from .findings import Finding  # noqa: E402

COLOURS = {"crack": "#d62728", "spall": "#ff7f0e", "exposed_rebar": "#8c564b", "efflorescence": "#1f77b4",
           "corrosion": "#bcbd22", "missing_bolt": "#9467bd"}
MAX_PAGE_IMAGE_PX = 2400


def orthoview_pixels(points: FloatArray, origin: FloatArray, step_x: FloatArray, step_y: FloatArray) -> FloatArray:
    """Pixel coordinates (N,2) of ENU points in an orthoview (least squares in the view plane)."""
    a = np.stack([step_x, step_y], axis=1)  # 3x2
    sol, *_ = np.linalg.lstsq(a, (np.atleast_2d(points) - origin).T, rcond=None)
    return np.asarray(sol.T, dtype=np.float64)


def annotate_orthoview(png: bytes, *, origin: FloatArray, step_x: FloatArray, step_y: FloatArray,
                       findings: list[Finding]) -> tuple[bytes, int]:
    """The orthophoto (scaled to at most MAX_PAGE_IMAGE_PX) with a marker and id for every finding inside
    it; returns the PNG and the number of findings drawn."""
    image = Image.open(io.BytesIO(png)).convert("RGB")
    scale = min(1.0, MAX_PAGE_IMAGE_PX / max(image.width, image.height))
    if scale < 1.0:
        image = image.resize((int(image.width * scale), int(image.height * scale)), Image.Resampling.LANCZOS)
    draw = ImageDraw.Draw(image)
    r = max(6, image.width // 150)
    drawn = 0
    for f in findings:
        pts = f.outline if len(f.outline) else f.position[None, :]
        uv = orthoview_pixels(pts, origin, step_x, step_y) * scale
        c = orthoview_pixels(f.position[None, :], origin, step_x, step_y)[0] * scale
        if not (0 <= c[0] < image.width and 0 <= c[1] < image.height):
            continue
        colour = COLOURS.get(f.cls, "#ffffff")
        x0, y0 = uv.min(axis=0) - r
        x1, y1 = uv.max(axis=0) + r
        draw.rectangle([x0, y0, x1, y1], outline=colour, width=max(2, r // 3))
        draw.text((x1 + 2, y0), f.finding_id, fill=colour)
        drawn += 1
    buf = io.BytesIO()
    image.save(buf, format="PNG", optimize=True)
    return buf.getvalue(), drawn


def _frame(axis: FloatArray) -> FloatArray:
    """Rows: along the bridge axis (horizontal), across it, up."""
    a = np.asarray(axis, float)
    a = a - np.array([0, 0, a[2]])
    a = a / (np.linalg.norm(a) or 1.0)
    across = np.cross([0.0, 0.0, 1.0], a)
    return np.stack([a, across, [0.0, 0.0, 1.0]])


def schematic_views(inventory: Inventory, findings: list[Finding], axis: FloatArray) -> list[tuple[str, bytes]]:
    """A plan (looking down, deck outline, girders and substructure below it) and an elevation (looking
    across), drawn from the element boxes, each finding a marker with its number (F-012 as 012); titles and
    PNGs. The across and up axes are stretched to fill the page width."""
    frame = _frame(axis)
    out = []
    for title, (i, j), keep in (
        ("Framing plan, looking down (schematic from element bounds)", (0, 1), lambda e: e.type != "barrier"),
        ("Elevation, looking across the bridge (schematic from element bounds)", (0, 2), lambda e: True),
    ):
        fig, ax = plt.subplots(figsize=(11, 3.6), dpi=130)
        lo_all, hi_all = np.full(2, np.inf), np.full(2, -np.inf)
        for e in inventory.elements:
            if not e.has_geometry or not keep(e):
                continue
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
            pts = (e.centre + (corners * e.half) @ e.axes.T) @ frame.T
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            lo_all = np.minimum(lo_all, [lo[i], lo[j]])
            hi_all = np.maximum(hi_all, [hi[i], hi[j]])
            rect = [(lo[i], lo[j]), (hi[i], lo[j]), (hi[i], hi[j]), (lo[i], hi[j])]
            face = "#e8e8e8" if e.type == "deck" else "none"
            ax.add_patch(PolygonPatch(rect, closed=True, facecolor=face, edgecolor="#888888", linewidth=0.5))
        seen = sorted({f.cls for f in findings}, key=list(COLOURS).index)
        for cls in seen:  # one scatter per class and plain text labels: a 500-finding view in seconds
            mine = [f for f in findings if f.cls == cls]
            p = np.array([f.position for f in mine]) @ frame.T
            colour = COLOURS.get(cls, "k")
            ax.scatter(p[:, i], p[:, j], s=16, color=colour, edgecolors="k", linewidths=0.4, label=cls.replace("_", " "),
                       zorder=3)
            for f, q in zip(mine, p, strict=True):
                ax.text(q[i], q[j], " " + f.finding_id.removeprefix("F-"), fontsize=6, color=colour, va="bottom")
        if np.isfinite(lo_all).all():  # the structure's extent; across and up stretched to be readable
            pad = 0.04 * (hi_all - lo_all) + 0.3
            ax.set_xlim(lo_all[0] - pad[0], hi_all[0] + pad[0])
            ax.set_ylim(lo_all[1] - pad[1], hi_all[1] + pad[1] + 0.25 * (hi_all[1] - lo_all[1]))
        ax.set_xlabel("along the bridge axis, m")
        ax.set_ylabel("across, m (not to scale)" if j == 1 else "height, m (not to scale)")
        ax.set_title(title, fontsize=9)
        ax.grid(True, linewidth=0.3, alpha=0.5)
        if seen:
            ax.legend(fontsize=6, loc="upper right", ncols=min(len(seen), 6), framealpha=0.8)
        buf = io.BytesIO()
        fig.tight_layout()
        fig.savefig(buf, format="png")
        plt.close(fig)
        out.append((title, buf.getvalue()))
    return out
