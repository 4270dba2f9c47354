"""The one cameras-document reader, on plain dicts shaped as sfm and quality-sim write them."""

from __future__ import annotations

import numpy as np
import pytest

from bridgeinspect.core.cameras_document import ColmapLens, Lens, parse_cameras_document

R90 = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # 90 degrees about z


def _focal(lens: Lens) -> float:
    """A stand-in camera type: the focal length in pixels; refuses an unknown model as a service would."""
    if isinstance(lens, ColmapLens):
        if lens.model not in ("PINHOLE", "SIMPLE_RADIAL"):
            raise ValueError(f"camera model {lens.model!r} unknown")
        return lens.params[0]
    if not lens.intrinsics.fx_px:
        raise ValueError("the capture's camera has no intrinsics")
    return lens.intrinsics.fx_px


def _sfm_doc() -> dict:
    return {
        "cameras": [{"camera_id": "1", "model": "PINHOLE", "width": 4000, "height": 3000,
                     "params": [3000.0, 3000.0, 2000.0, 1500.0]},
                    {"camera_id": "2", "model": "FISHEYE_X", "width": 10, "height": 10, "params": [1.0]},
                    {"camera_id": "3", "model": "PINHOLE"}],
        "images": [{"image_id": "a", "camera_id": "1", "rotation_matrix": R90, "translation": [1, 2, 3]},
                   {"image_id": "b", "camera_id": "2", "rotation_matrix": R90, "translation": [0, 0, 0]},
                   {"image_id": "c", "camera_id": "3", "rotation_matrix": R90, "translation": [0, 0, 0]},
                   {"image_id": "d", "camera_id": "9", "rotation_matrix": R90, "translation": [0, 0, 0]}],
        "origin_wgs84": {"latitude_deg": 48.77, "longitude_deg": 2.29, "altitude_m": 60.0},
    }


def test_sfm_document_keeps_usable_lenses_and_refuses_each_image_of_the_others() -> None:
    read = parse_cameras_document(_sfm_doc(), _focal)
    assert read.lenses == {"1": 3000.0}
    assert [im.image_id for im in read.images] == ["a"]
    np.testing.assert_array_equal(read.images[0].rotation, np.array(R90))
    np.testing.assert_array_equal(read.images[0].translation, [1.0, 2.0, 3.0])
    assert set(read.refused) == {"b", "c", "d"}
    assert "FISHEYE_X" in read.refused["b"] and "'width'" in read.refused["c"]
    assert "not in the document" in read.refused["d"]
    assert read.frame is not None and (read.frame.latitude_deg, read.frame.longitude_deg, read.frame.height_m) == (48.77, 2.29, 60.0)


def test_quality_sim_document_uses_its_one_camera_and_names_images_by_file() -> None:
    doc = {"camera": {"camera_id": "drone", "intrinsics": {"fx_px": 2400.0, "width_px": 4000, "height_px": 3000}},
           "images": [{"image": "images/shot-0007.jpg", "R": np.eye(3).tolist(), "t": [0, 0, 5]}]}
    read = parse_cameras_document(doc, _focal)
    assert read.lenses == {"drone": 2400.0}
    assert [(im.image_id, im.camera_id) for im in read.images] == [("shot-0007", "drone")]
    assert read.refused == {} and read.frame is None


@pytest.mark.parametrize(("doc", "message"), [
    ([], "'images' list"),
    ({"images": "x"}, "'images' list"),
    ({"camera": {"camera_id": "c"}, "images": []}, "no intrinsics"),
    ({"cameras": [], "images": [7]}, "images[0] is not an object"),
    ({"cameras": [], "images": [{"camera_id": "1"}]}, "images[0] has no image_id"),
])
def test_malformed_documents_raise_naming_what_is_wrong(doc: object, message: str) -> None:
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_cameras_document(doc, _focal)


@pytest.mark.parametrize(("rotation", "translation", "message"), [
    ([[1, 0], [0, 1]], [0, 0, 0], "3x3 rotation"),
    (R90, [0, 0], "3-vector translation"),
    ([[2, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 0], "not a rotation"),
    ([[float("nan"), 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 0], "3x3 rotation"),
])
def test_bad_poses_raise(rotation: list, translation: list, message: str) -> None:
    doc = _sfm_doc()
    doc["images"] = [{"image_id": "a", "camera_id": "1", "rotation_matrix": rotation, "translation": translation}]
    with pytest.raises(ValueError, match=message):
        parse_cameras_document(doc, _focal)


def test_colmap_lens_names_its_parameters_in_colmaps_order_and_refuses_other_counts() -> None:
    assert ColmapLens("OPENCV", 800, 600, (700, 710, 400, 300, -0.05, 0.01, 0.001, 0.002)).named() == {
        "fx": 700.0, "fy": 710.0, "cx": 400.0, "cy": 300.0, "k1": -0.05, "k2": 0.01, "p1": 0.001, "p2": 0.002}
    assert ColmapLens("simple_radial", 8, 6, (5, 4, 3, 0.1)).named() == {"f": 5.0, "cx": 4.0, "cy": 3.0, "k1": 0.1}
    with pytest.raises(ValueError, match="takes 4 parameters, got 3"):
        ColmapLens("PINHOLE", 8, 6, (1, 2, 3)).named()
    with pytest.raises(ValueError, match="'THIN_PRISM' is not supported"):
        ColmapLens("THIN_PRISM", 8, 6, ()).named()
