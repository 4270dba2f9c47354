"""The sparse pipeline on the synthetic captures, as the sfm tests run it, and the session-wide runs they share.

The pipeline gives bit-identical models for the same images and options (issue #12), so one run of a capture
serves every test that reads it; a test that changes a model works on a copy (pycolmap.Reconstruction(rec)).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pycolmap
from synthetic_captures import Capture, capture

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.sfm.georegistration import alignment_rmse
from bridgeinspect.sfm.pipeline import ImageSource, Intake, intake
from bridgeinspect.sfm.sparse import SparseOptions, SparseResult, SubmodelMapping, camera_centres, run_sparse
from bridgeinspect.sfm.submodels import map_in_process

TWIN_ORIGIN = LocalFrame(-33.8166, 150.8710, 30.0)


@dataclass(frozen=True)
class Run:
    cap: Capture
    got: Intake
    res: SparseResult
    stages: list[str]
    work: Path  # images/ (the upright copies) and sfm/ (database.db, models)

    @property
    def image_dir(self) -> Path:
        return self.work / "images"


def run_capture(name: str, tmp: Path, capture_kw: dict | None = None, every: int = 1, threads: int = 2,
                submodel_mapping: SubmodelMapping = map_in_process, **options: object) -> Run:
    """Intake and the sparse pipeline on every `every`-th image of a capture (a split's sub-models mapped by
    `submodel_mapping`)."""
    cap = capture(name, **(capture_kw or {}))
    srcs = [ImageSource(n, (lambda p, n=n: shutil.copyfile(cap.images / n, p)), ".jpg") for n in cap.names[::every]]
    got = intake(srcs, tmp / "images", frame=TWIN_ORIGIN)
    stages: list[str] = []
    res = run_sparse(got.images, got.priors, tmp / "sfm", tmp / "images", SparseOptions(threads=threads, **options),
                     progress=lambda s, d, n, m: stages.append(s), submodel_mapping=submodel_mapping)
    return Run(cap, got, res, stages, tmp)


def errors(cap: Capture, got: Intake, rec: pycolmap.Reconstruction) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Camera-centre RMSE and errors after similarity alignment to the truth, and the centres compared."""
    cen = camera_centres(rec)
    idx = [cap.names.index(got.image_ids[n]) for n in cen]
    est, gt = np.array(list(cen.values())), cap.centres[idx]
    rmse, err = alignment_rmse(est, gt)
    return rmse, err, est, gt
