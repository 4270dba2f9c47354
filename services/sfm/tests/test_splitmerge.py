"""Split-merge: the split on plain positions, and a capture mapped as sub-models and merged back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bridgeinspect.sfm.splitmerge import split


def _line(n: int, spacing: float = 2.0, lines: int = 1) -> np.ndarray:
    """`lines` parallel flight lines 10 m apart along x, n images in all, in capture order."""
    per = n // lines
    return np.vstack([np.column_stack([np.arange(per) * spacing, np.full(per, 10.0 * k), np.full(per, 30.0)])
                      for k in range(lines)])


def test_small_capture_is_one_submodel() -> None:
    parts = split(_line(40), 1500, 30)
    assert len(parts) == 1 and parts[0].core == list(range(40)) and not parts[0].overlap


@pytest.mark.parametrize(("n", "max_images", "lines"), [(2000, 1500, 1), (2000, 600, 4), (999, 100, 3)])
def test_parts_fit_cover_once_and_share_with_neighbours(n: int, max_images: int, lines: int) -> None:
    pos = _line(n, lines=lines)
    parts = split(pos, max_images, 30)
    assert len(parts) == int(np.ceil(len(pos) / max_images))
    cores = np.concatenate([p.core for p in parts])
    assert sorted(cores.tolist()) == list(range(len(pos)))  # every image owned exactly once
    assert all(len(p.core) <= max_images for p in parts)
    assert max(len(p.core) for p in parts) - min(len(p.core) for p in parts) <= 1  # balanced
    for p in parts:
        assert len(p.overlap) > 0 and not set(p.overlap) & set(p.core)
        own = pos[p.core][:, :2]
        for q in parts:
            if q is p:
                continue
            gap = np.min(np.linalg.norm(pos[q.core][:, None, :2] - own[None], axis=2), axis=1)
            taken = np.isin(q.core, p.overlap)
            if taken.any():  # a neighbour lends its images nearest to this part, at most `overlap` of them
                assert taken.sum() <= 30 and gap[taken].max() <= gap[~taken].min() + 1e-9
            else:  # and only a neighbour lends
                assert gap.min() > 5 * 2.0
    # Parts are compact along the bridge: the spread of a part's own images is about its share of the length.
    length = np.ptp(pos[:, 0])
    assert all(np.ptp(pos[p.core][:, 0]) <= 1.2 * length / len(parts) + 2.0 for p in parts)


def test_without_gps_parts_follow_the_capture_order() -> None:
    pos = np.full((250, 3), np.nan)
    parts = split(pos, 100, 10)
    assert [len(p.core) for p in parts] == [83, 84, 83]
    assert parts[1].overlap == list(range(73, 83)) + list(range(167, 177))


def test_images_without_gps_join_their_predecessor() -> None:
    pos = _line(300)
    pos[::7] = np.nan  # every 7th image lost its fix (image 0 too: it takes the first located image's place)
    parts = split(pos, 100, 5)
    owner = {i: p.index for p in parts for i in p.core}
    assert sorted(owner) == list(range(300))
    assert all(owner[i] == owner[i - 1] for i in range(7, 300, 7)) and owner[0] == owner[1]


@pytest.mark.slow
def test_splice_plate_as_two_submodels_merges_back(tmp_path: Path) -> None:
    """The 33-image ring mapped as two sub-models of at most 17 images (6 shared each way), then merged."""
    from sparse_runs import errors, run_capture

    run = run_capture("splice-plate", tmp_path, {"count": 33}, max_images_per_submodel=17, submodel_overlap_images=6)
    cap, got, res, stages = run.cap, run.got, run.res, run.stages
    assert any(w.startswith("split-merge: 33 images mapped as 2 sub-models") for w in res.warnings), res.warnings
    assert len(res.models) == 1 and res.models[0].merged_from, res.warnings
    rec = res.models[0].reconstruction
    assert rec.num_reg_images() >= 32
    rmse, err, _, _ = errors(cap, got, rec)
    assert rmse < 0.05, (rmse, err.max())
    assert "mapping" in stages
