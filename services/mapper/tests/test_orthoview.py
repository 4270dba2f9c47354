"""Orthoviews on plain arrays: a textured wall photographed by a line of cameras (with different exposures), its
elevation rendered at a requested GSD and checked against the wall's own texture; view frames and spans of a
two-span box structure; annotations; the GeoTIFF's keys."""

from __future__ import annotations

import io
from functools import lru_cache

import numpy as np
from PIL import Image

from bridgeinspect.mapper import georaster
from bridgeinspect.mapper.cameras import Views
from bridgeinspect.mapper.orthoannotations import Annotation3D, place
from bridgeinspect.mapper.orthoframes import FrameError, ViewFrame, ViewRequest, bridge_axes, view_frame
from bridgeinspect.mapper.orthoview import DepthModel, depth_model, seam_share, texture
from bridgeinspect.mapper.surface import Surface
from bridgeinspect.mapper.synthetic import checker_albedo, photographed_wall

CHECKER_M = 0.07
CHECKER_OFFSET_M = 0.013  # keeps the checker's edges off the texture patches' borders (every 0.25 m)


def _albedo(p: np.ndarray) -> np.ndarray:
    return checker_albedo(p, square_m=CHECKER_M, offset_m=CHECKER_OFFSET_M)


@lru_cache(maxsize=1)
def _scene() -> tuple[Views, Surface, list[np.ndarray]]:
    views, surface, photos, _ = photographed_wall(square_m=CHECKER_M, offset_m=CHECKER_OFFSET_M)
    return views, surface, photos


def _elevation(views: Views, surface: Surface, gsd: float) -> tuple[ViewFrame, DepthModel]:
    ax = bridge_axes(surface.vertices, axis_hint=views.centres)
    fr = view_frame(ViewRequest("custom", gsd, 16384, centre=np.array([0.0, 0.0, 1.25]), width_m=2.0, height_m=1.0,
                                direction=np.array([0.0, 1.0, 0.0])), ax)
    return fr, depth_model(surface, fr, start_m=-2.0)


def test_elevation_texture_lands_where_the_wall_has_it() -> None:
    views, surface, photos = _scene()
    fr, model = _elevation(views, surface, 0.004)
    assert (fr.width_px, fr.height_px) == (500, 250) and model.coverage == 1.0
    assert np.allclose(fr.right, [1, 0, 0]) and np.allclose(fr.down, [0, 0, -1])
    rgb, label, stats = texture(model, surface, views, lambda v: photos[v])
    assert (label >= 0).all() and len(stats.images_used) >= 3
    # Registration: the rendered greys against the wall's paint at every pixel's own surface point. Pixels
    # within a pixel of a checker edge are left out (bilinear mixing there is expected).
    truth = _albedo(model.points.reshape(-1, 3).astype(float)).reshape(rgb.shape)
    q = (model.points.reshape(-1, 3) - CHECKER_OFFSET_M) / CHECKER_M
    edge = np.minimum(np.abs(q[:, 0] - np.round(q[:, 0])), np.abs(q[:, 2] - np.round(q[:, 2]))) * CHECKER_M < 2 * fr.gsd_m
    err = np.abs(rgb.astype(float) - truth).mean(axis=2).ravel()[~edge]
    assert np.median(err) < 8 and np.percentile(err, 99) < 30, (np.median(err), np.percentile(err, 99))
    # The rust square: where the wall has it (centroid to half a pixel) and its size to 1 % of scale, measured
    # sub-pixel as the summed rust share of the pixels (red minus blue: its value inside the rust, 0 on the greys,
    # whatever gain the mosaic settled on).
    rb = rgb[:, :, 0].astype(float) - rgb[:, :, 2]
    (c0, r0), (c1, r1) = fr.to_pixels(np.array([[0.4, 0.0, 1.3], [0.5, 0.0, 1.2]]))[0].astype(int)
    share = np.clip(rb / np.median(rb[r0:r1, c0:c1]), 0, 1)
    share[share < 0.1] = 0
    rows, cols = np.mgrid[0:fr.height_px, 0:fr.width_px] + 0.5
    ((cu, cv),), _ = fr.to_pixels(np.array([[0.45, 0.0, 1.25]]))
    assert abs((share * cols).sum() / share.sum() - cu) < 0.5 and abs((share * rows).sum() / share.sum() - cv) < 0.5
    side_m = np.sqrt(share.sum()) * fr.gsd_m
    assert abs(side_m / 0.2 - 1) < 0.01, side_m


def test_gains_and_blending_hide_the_seams() -> None:
    views, surface, photos = _scene()
    _, model = _elevation(views, surface, 0.008)
    plain, label, _ = texture(model, surface, views, lambda v: photos[v], blend=False)
    blended, label2, stats = texture(model, surface, views, lambda v: photos[v], blend=True)
    seams_plain, borders = seam_share(plain, label)
    seams_blended, _ = seam_share(blended, label2)
    assert borders >= 2 and seams_plain >= 0.5, (seams_plain, borders)
    assert seams_blended <= 0.1, seams_blended
    g = np.array(list(stats.gains.values()))
    assert g.std() > 0.02  # the exposures were told apart


def _two_spans() -> np.ndarray:
    """Vertices of a two-span structure along +x: a deck slab (0..40 m), girders under it and a pier at 20 m."""
    rng = np.random.default_rng(1)
    deck = np.column_stack([rng.uniform(0, 40, 4000), rng.uniform(-4, 4, 4000), rng.uniform(5.8, 6.0, 4000)])
    girders = np.column_stack([rng.uniform(0, 40, 3000), rng.choice([-3, 0, 3], 3000), rng.uniform(4.8, 5.8, 3000)])
    pier = np.column_stack([rng.uniform(19.5, 20.5, 800), rng.uniform(-3, 3, 800), rng.uniform(0, 4.8, 800)])
    return np.concatenate([deck, girders, pier])


def test_frames_spans_and_zero_extent() -> None:
    ax = bridge_axes(_two_spans())
    assert np.allclose(ax.along, [1, 0, 0], atol=1e-2)
    assert len(ax.span_bounds) == 2 and abs(ax.span_bounds[0][1] - 20) < 0.3
    fr = view_frame(ViewRequest("under_deck", 0.01, 16384, span=2), ax)
    assert abs(fr.centre[0] - 30) < 0.5 and abs(fr.width_px * fr.gsd_m - 1.05 * 20) < 0.5
    assert np.allclose(fr.forward, [0, 0, 1]) and np.allclose(fr.down, [0, -1, 0], atol=1e-2)  # reflected plan
    left = view_frame(ViewRequest("elevation_left", 0.05, 16384), ax)
    assert np.allclose(left.forward, [0, -1, 0], atol=1e-2) and np.allclose(np.cross(left.right, left.down), left.forward)
    capped = view_frame(ViewRequest("plan_top", 0.001, 2000), ax)
    assert max(capped.width_px, capped.height_px) == 2000
    for bad, field in ((ViewRequest("under_deck", 0.01, 100, span=3), "span_number"),
                       (ViewRequest("custom", 0.01, 100, direction=np.zeros(3)), "direction"),
                       (ViewRequest("plan_top", 0.01, 100, near_m=1.0, far_m=1.0), "far_m")):
        try:
            view_frame(bad, ax)
        except FrameError as exc:
            assert exc.field == field
        else:
            raise AssertionError(f"{bad} was framed")
    flat = bridge_axes(np.array([[0.0, 0.0, 1.0]] * 5))
    try:
        view_frame(ViewRequest("elevation_right", 0.01, 100), flat)
    except FrameError as exc:
        assert exc.field in ("width_m", "height_m")
    else:
        raise AssertionError("a zero-extent view was framed")


def test_annotations_placed_and_occlusion() -> None:
    views, surface, _ = _scene()
    fr, model = _elevation(views, surface, 0.01)
    front = Annotation3D("spall-0001", "spall", np.array([[0.35, 0, 1.15], [0.55, 0, 1.15], [0.55, 0, 1.35]]), True, 2)
    hidden = Annotation3D("bolt-0001", "bolt", np.array([[0.0, 1.0, 1.0]]), False, 6)  # behind the wall
    out = place([front, hidden], fr, model.depth)
    assert len(out) == 2 and not out[0].occluded and out[1].occluded
    uv, _ = fr.to_pixels(front.points)
    assert np.allclose(out[0].outline_px, uv) and abs(uv[0, 0] - (0.35 + 1.0) / 0.01) < 1e-6


def test_geotiff_keys_and_world_file() -> None:
    from bridgeinspect.core.geodesy import LocalFrame

    ax = bridge_axes(_two_spans())
    fr = view_frame(ViewRequest("plan_top", 0.1, 16384), ax)
    lf = LocalFrame(-33.8166, 150.871, 30.0)
    aff = georaster.projected(fr, lf.enu_to_geodetic)
    assert aff.crs == "EPSG:32756"
    assert abs(np.hypot(aff.a, aff.d) - 0.1) < 1e-4 and abs(np.hypot(aff.b, aff.e) - 0.1) < 1e-4
    data = georaster.geotiff(np.zeros((fr.height_px, fr.width_px, 4), np.uint8), aff)
    tags = Image.open(io.BytesIO(data)).tag_v2
    assert 32756 in tags[georaster.TAG_GEO_KEY_DIRECTORY]
    assert abs(tags[georaster.TAG_MODEL_TRANSFORMATION][3] - aff.c) < 1e-6
    lines = aff.world_file().decode().split()
    assert len(lines) == 6 and abs(float(lines[0]) - aff.a) < 1e-9
