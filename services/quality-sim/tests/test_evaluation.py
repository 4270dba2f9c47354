"""Plan evaluation (seed 002 eqs. 1-3, Table 4) against the project-1 twin, the sub-sampled ray grid against full
resolution, block models and target-count splits, outputs, and closed-loop plan repair with the library."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.planner.flightpaths import PlanParams
from bridgeinspect.planner.footprints import CAMERA_PRESETS
from bridgeinspect.planner.geodesy import build_region
from bridgeinspect.planner.plan import Plan, make_plan, world_to_camera
from bridgeinspect.planner.repair import ALL_SATISFIED, repair
from bridgeinspect.quality_sim import evaluation as ev
from bridgeinspect.quality_sim.render.cameras import Camera
from bridgeinspect.quality_sim.twin.bridges import build_bridge, preset

P4P = CAMERA_PRESETS["dji-phantom-4-pro"]
REGION = np.array([[0, -3], [36, -3], [36, 3], [0, 3]], float)
PIERS = [np.array([[x - 0.8, -2.7], [x + 0.8, -2.7], [x + 0.8, 2.7], [x - 0.8, 2.7]]) for x in (12, 24)]
K = Camera(P4P.width_px, P4P.height_px, P4P.fx_px, P4P.fy_px, P4P.cx_px, P4P.cy_px)


def project1_plan(max_pitch: float = 30.0) -> Plan:
    params = PlanParams(deck_top_m=6.8, deck_bottom_m=4.5, camera=P4P, max_pitch_deg=max_pitch)
    return make_plan(build_region(REGION, PIERS, []), params, LocalFrame(-33.8166, 150.8710, 30.0, 90.0))


@lru_cache(maxsize=1)
def twin_model() -> ev.ElementModel:
    return ev.model_from_twin(build_bridge(preset("seed002-project1")))


def frames_of(plan: Plan) -> list[ev.Frame]:
    pos, hd = plan.positions_enu(), plan.headings_deg()
    return [ev.Frame(str(i), world_to_camera(hd[i], w.pitch_deg), pos[i]) for i, w in enumerate(plan.waypoints)
            if w.take_photo]


def test_resolution_is_eq2_depth_over_focal_length() -> None:
    plane = ev.ElementModel(np.array([[-50, -50, 0], [50, -50, 0], [50, 50, 0], [-50, 50, 0]], float),
                            np.array([[0, 1, 2], [0, 2, 3]]), np.array([0, 0]), ["plane"])
    frame = ev.Frame("0", world_to_camera(0.0, -90.0), np.array([0.0, 0.0, 5.0]))
    r = ev.evaluate(plane, [frame], K, ray_grid_columns=64)
    e = r.elements[0]
    assert e.observations == 1 and e.best_resolution_depth_m == pytest.approx(5.0, rel=1e-4)
    assert e.best_resolution_mm == pytest.approx(5000 / P4P.fy_px, rel=1e-4)  # 1.37 mm/px at 5 m
    assert e.best_orientation_deg < 30 and e.visible_pixels == pytest.approx(K.width * K.height, rel=1e-6)


def test_project1_twin_table4_and_region_of_interest() -> None:
    model = twin_model()
    assert len(model.element_ids) == 45  # the twin's own elements, like the paper's 45 fragments
    r = ev.evaluate(model, frames_of(project1_plan()), K, roi_enu=REGION)
    s = r.summary
    for metric in ev.METRICS:
        assert sum(s[metric][c]["count"] for c in ("not_met", "acceptable", "satisfactory")) == s[metric]["element_count"]
        assert sum(s[metric][c]["percent"] for c in ("not_met", "acceptable", "satisfactory")) == pytest.approx(100, abs=0.05)
    outside = {e.element_id for e in r.elements if not e.in_roi}
    assert outside == {"ground", "abutment1", "abutment2"}  # ground and the ends outside the inspection span
    assert s["visibility"]["element_count"] == 45 and s["resolution"]["element_count"] == 42
    assert all(e.resolution_class == ev.NOT_EVALUATED for e in r.elements if not e.in_roi)
    assert s["visibility"]["satisfactory"]["count"] >= 43  # the paper: 43 of 45


def test_subsampled_grid_agrees_with_full_resolution() -> None:
    small = Camera(684, 456, P4P.fx_px / 8, P4P.fy_px / 8, 342, 228)  # the P4P at 1/8 resolution
    frames = frames_of(project1_plan())[::8]
    full = ev.evaluate(twin_model(), frames, small, full_resolution=True, roi_enu=REGION, min_visible_pixels=100)
    sub = ev.evaluate(twin_model(), frames, small, ray_grid_columns=192, roi_enu=REGION, min_visible_pixels=100)
    assert full.rays_cast == len(frames) * 684 * 456 and sub.rays_cast < full.rays_cast / 12
    for metric in ev.METRICS:
        a = [getattr(e, f"{metric}_class") for e in full.elements]
        b = [getattr(e, f"{metric}_class") for e in sub.elements]
        agree = np.mean(np.equal(a, b))
        # classes differ only for elements whose value sits on a class boundary (a few per cent of the elements)
        assert agree >= {"visibility": 0.9, "resolution": 0.95, "orientation": 0.85}[metric], (metric, agree)
    both = [(e, f) for e, f in zip(sub.elements, full.elements, strict=True) if e.observations and f.observations]
    assert np.median([abs(e.best_orientation_deg - f.best_orientation_deg) for e, f in both]) < 2.0
    assert np.median([abs(e.best_resolution_mm / f.best_resolution_mm - 1) for e, f in both]) < 0.02
    obs_full = np.array([e.observations for e in full.elements])
    obs_sub = np.array([e.observations for e in sub.elements])
    assert np.abs(obs_full - obs_sub).max() <= 2


def test_block_model_split_into_target_count_and_outputs(tmp_path) -> None:
    block = ev.block_model(REGION, PIERS, deck_top_m=6.8, deck_bottom_m=4.5)
    assert block.element_ids == ["deck", "pier-1", "pier-2", "ground"]
    split = ev.split_target_count(block, 45)
    assert 40 <= len(split.element_ids) <= 48
    _, _, area = split.element_geometry()
    _, _, area0 = block.element_geometry()
    assert area.sum() == pytest.approx(area0.sum(), rel=1e-9)
    r = ev.evaluate(split, frames_of(project1_plan())[::4], K, roi_enu=REGION)
    assert all(not e.in_roi for e in r.elements if e.component == "ground")
    ev.write_coloured_ply(split, ev.face_colours(split, r, "visibility"), tmp_path / "v.ply")
    head = (tmp_path / "v.ply").read_bytes()[:400]
    assert b"element vertex" in head and b"property uchar red" in head
    assert ev.render_png(split, r, "resolution", width=200, height=120)[:4] == b"\x89PNG"


def test_plan_repair_with_library_evaluate_reaches_all_satisfied() -> None:
    model = twin_model()

    def evaluate(plan: Plan) -> list[ev.ElementEvaluation]:
        return ev.evaluate(model, frames_of(plan), K, roi_enu=REGION, ray_grid_columns=96).elements

    plan = project1_plan()
    n0 = len(plan.waypoints)
    result = repair(plan, evaluate)
    assert result.stop_reason == ALL_SATISFIED, (result.unsatisfied, result.summary_after)
    inspection = [e for e in result.final_elements if e.in_roi]
    assert all(e.visibility_class == ev.SATISFACTORY for e in inspection)
    assert all(e.orientation_class >= ev.ACCEPTABLE and e.resolution_class >= ev.ACCEPTABLE for e in inspection)
    assert result.added == len(plan.waypoints) - n0 == len(result.changed_indices)
    assert result.summary_after["orientation"]["not_met"]["count"] <= result.summary_before["orientation"]["not_met"]["count"]
    assert all(plan.waypoints[i].added_by_optimizer and plan.waypoints[i].target_element_id for i in result.changed_indices)
