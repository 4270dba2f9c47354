"""The quality report of a model without a georeference: says so, and why, with no GPS figures."""

from __future__ import annotations

import numpy as np

from bridgeinspect.sfm.quality import not_georeferenced, report_png


def test_reasons_for_no_georeference() -> None:
    assert not_georeferenced(0) == "not georeferenced (no GPS)"
    assert "3 images with GPS" in not_georeferenced(3)
    assert not_georeferenced(11, disabled=True) == "not georeferenced (georegistration disabled)"


def test_png_of_an_ungeoreferenced_model(tmp_path) -> None:
    rng = np.random.default_rng(0)
    centres = [rng.normal(size=(11, 3))]
    png = report_png(centres, [None], "11/11 registered, " + not_georeferenced(0), georeferenced=False)
    assert png[:4] == b"\x89PNG" and len(png) > 10_000
    (tmp_path / "q.png").write_bytes(png)
