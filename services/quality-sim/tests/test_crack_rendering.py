"""Cracks render as dark lines of their true width: each pixel darkened by the share of it the crack covers
times the crack's contrast, so a crack thinner than a pixel stays visible by its coverage."""

from __future__ import annotations

import numpy as np
import pytest

from bridgeinspect.quality_sim.render.cameras import Camera, look_at
from bridgeinspect.quality_sim.render.overlays import CRACK_CONTRAST, crack_coverage
from bridgeinspect.quality_sim.render.raycaster import Renderer, RenderSettings
from bridgeinspect.quality_sim.twin.bridges import Bridge, build_bridge, preset
from bridgeinspect.quality_sim.twin.defects import Defect


@pytest.mark.parametrize("width", [0.05, 0.3, 1.0, 2.5])
def test_coverage_sums_to_the_crack_width_wherever_the_crack_lies(width: float) -> None:
    rng = np.random.default_rng(4)
    for offset in rng.uniform(-0.5, 0.5, 20):
        centres = np.arange(-6, 7) + offset  # pixel centres across the crack, one-pixel footprint
        cover = crack_coverage(np.abs(centres), width, np.ones(centres.size))
        assert cover.sum() == pytest.approx(width, abs=1e-9)
        assert cover.max() <= min(width, 1.0) + 1e-12
    assert crack_coverage(np.zeros(1), width, np.ones(1))[0] == pytest.approx(min(width, 1.0))


@pytest.fixture(scope="module")
def twin() -> tuple[Bridge, Renderer]:
    b = build_bridge(preset("default"), seed=7)
    return b, Renderer(b)


def _srgb_to_linear(img: np.ndarray) -> np.ndarray:
    c = img.astype(np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _frontal(b: Bridge, d: Defect, *, width_px: float, distance: float = 1.5) -> tuple[Camera, object]:
    """A camera square onto the crack's surface, `distance` m off its middle, at a focal length that makes the
    crack `width_px` pixels wide."""
    sf = b.surfaces[d.surface]
    mid = sf.to_3d(d.outline_uv[len(d.outline_uv) // 2][None])[0]
    n = sf.normal / np.linalg.norm(sf.normal)
    f = width_px * distance / d.width
    return Camera(240, 240, f, f, 120, 120), look_at(mid + distance * n, mid, sf.u)


def _dense(b: Bridge, d: Defect, step_m: float = 2e-4) -> np.ndarray:
    """Points (N, 3) every `step_m` along the crack's centreline."""
    uv = d.outline_uv
    cum = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(uv, axis=0), axis=1))]
    s = np.arange(0.0, cum[-1], step_m)
    return b.surfaces[d.surface].to_3d(np.column_stack([np.interp(s, cum, uv[:, 0]), np.interp(s, cum, uv[:, 1])]))


def _darkening(r: Renderer, d: Defect, cam: Camera, pose: object, monkeypatch: pytest.MonkeyPatch
               ) -> tuple[np.ndarray, np.ndarray]:
    """Linear darkening (H, W) the crack adds to the frame, and its label mask."""
    st = RenderSettings(noise=0.0, exposure_ev=-1.0, sky_visibility=False)  # below the highlight shoulder: linear
    with_crack = r.render(cam, pose, st)
    rects = r._defect_rects
    monkeypatch.setattr(r, "_defect_rects", lambda *a: {k: v for k, v in rects(*a).items() if k != d.id})
    without = r.render(cam, pose, st)
    monkeypatch.undo()
    a, b = _srgb_to_linear(with_crack.image).mean(axis=2), _srgb_to_linear(without.image).mean(axis=2)
    return 1 - a / np.maximum(b, 1e-6), with_crack.defect_id == d.id


@pytest.mark.parametrize("width_px", [0.25, 0.6, 3.0])
def test_a_rendered_crack_darkens_its_pixels_by_coverage_times_contrast(
        twin: tuple[Bridge, Renderer], width_px: float, monkeypatch: pytest.MonkeyPatch) -> None:
    b, r = twin
    checked = 0
    for d in (d for d in b.defects if d.cls == "crack" and d.width >= 3e-4):  # float32 hits resolve ~0.01 mm
        cam, pose = _frontal(b, d, width_px=width_px)
        dark, label = _darkening(r, d, cam, pose, monkeypatch)
        if label.sum() < 40:  # too little of it in view (or hidden): try the next crack
            continue
        uv = cam.project(pose.to_camera(_dense(b, d)))  # type: ignore[attr-defined]
        inside = (uv >= 0).all(axis=1) & (uv < 240).all(axis=1)
        step = np.linalg.norm(np.diff(uv, axis=0), axis=1)
        length_px = float(step[inside[1:] & inside[:-1]].sum())  # the part of the crack in the frame
        # All the light the crack takes, over what its area in pixels at full contrast takes: 1 when each pixel
        # is darkened by its true coverage (the first renderer's formula gave about 0.3).
        assert dark.sum() / (CRACK_CONTRAST * width_px * length_px) == pytest.approx(1.0, abs=0.12)
        if width_px >= 2:  # the core of a crack wider than a pixel is covered whole
            assert np.percentile(dark[label], 90) == pytest.approx(CRACK_CONTRAST, abs=0.03)
        checked += 1
        if checked == 2:
            break
    assert checked == 2
