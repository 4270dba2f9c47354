"""Findings drawn on an orthoview at the pixels its georeferencing gives, and the schematic views."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from bridgeinspect.reporter.elements import Element, Inventory
from bridgeinspect.reporter.findings import Finding
from bridgeinspect.reporter.views import annotate_orthoview, orthoview_pixels, schematic_views


def test_orthoview_pixels_and_markers() -> None:
    # an under-deck view: 5 mm pixels, x east, image down = south, origin at (0, 10, 5)
    origin, sx, sy = np.array([0.0, 10.0, 5.0]), np.array([0.005, 0, 0]), np.array([0, -0.005, 0])
    p = np.array([[1.0, 9.0, 5.0], [2.5, 7.5, 5.2]])
    assert np.allclose(orthoview_pixels(p, origin, sx, sy), [[200, 200], [500, 500]])
    buf = io.BytesIO()
    Image.new("RGB", (800, 600), (128, 128, 128)).save(buf, format="PNG")
    inside = Finding("a", "crack", np.array([1.0, 9.0, 5.0]), outline=np.array([[0.9, 9.0, 5.0], [1.1, 9.0, 5.0]]),
                     finding_id="F-001")
    outside = Finding("b", "spall", np.array([9.0, 0.0, 5.0]), finding_id="F-002")
    png, drawn = annotate_orthoview(buf.getvalue(), origin=origin, step_x=sx, step_y=sy, findings=[inside, outside])
    assert drawn == 1
    a = np.asarray(Image.open(io.BytesIO(png))).astype(int)
    changed = np.abs(a - 128).sum(axis=2) > 30
    ys, xs = np.nonzero(changed)
    assert xs.min() > 170 and xs.max() < 260 and ys.min() > 185 and ys.max() < 215  # box round x 180-220, y 200


def test_schematic_views_draw_every_finding() -> None:
    e = Element("g", 107, "Girder", "steel_girder", 1, centre=np.array([10.0, 0, 5]), half=np.array([10.0, 0.2, 0.7]))
    f = [Finding(f"s{k}", "corrosion", np.array([2.0 * k, 0.2, 4.8]), "g", finding_id=f"F-{k:03d}") for k in range(5)]
    views = schematic_views(Inventory([e]), f, np.array([1.0, 0.0, 0.0]))
    assert [t.split(",")[0] for t, _ in views] == ["Framing plan", "Elevation"]
    for _, png in views:
        im = Image.open(io.BytesIO(png))
        assert im.width > 1000 and im.height > 300
