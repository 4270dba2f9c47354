"""Raster files of an orthoview: PNG with alpha, 32-bit float depth TIFF, world files and a GeoTIFF for the
plan view (GeoKeys written with Pillow's TIFF writer: ModelTransformation, GTModelType, ProjectedCSType; no
GDAL), with the affine from pixels to the projected CRS (UTM of the georeference) or to the view's metric
frame.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from PIL import Image, TiffImagePlugin, TiffTags

from .orthoframes import ViewFrame

FloatArray = NDArray[np.float64]
VIEW_METRIC = "view-metric"
TAG_MODEL_TRANSFORMATION = 34264
TAG_GEO_KEY_DIRECTORY = 34735


@dataclass(frozen=True)
class Affine:
    """x = c + a*col + b*row, y = f + d*col + e*row for pixel coordinates (0, 0 the top-left corner) in `crs`."""

    a: float
    b: float
    c: float
    d: float
    e: float
    f: float
    crs: str

    def __call__(self, uv: FloatArray) -> FloatArray:
        uv = np.atleast_2d(uv)
        return np.column_stack([self.c + self.a * uv[:, 0] + self.b * uv[:, 1],
                                self.f + self.d * uv[:, 0] + self.e * uv[:, 1]])

    def world_file(self) -> bytes:
        """ESRI world file: A, D, B, E, then the centre of the top-left pixel."""
        cx, cy = self(np.array([[0.5, 0.5]]))[0]
        return "\n".join(f"{x:.10f}" for x in (self.a, self.d, self.b, self.e, cx, cy)).encode() + b"\n"


def view_metric(frame: ViewFrame) -> Affine:
    """Metres right of the top-left corner and up from it."""
    return Affine(frame.gsd_m, 0.0, 0.0, 0.0, -frame.gsd_m, 0.0, VIEW_METRIC)


def utm_epsg(latitude_deg: float, longitude_deg: float) -> int:
    zone = int(np.floor((longitude_deg + 180) / 6)) % 60 + 1
    return (32600 if latitude_deg >= 0 else 32700) + zone


def projected(frame: ViewFrame, enu_to_geodetic: Callable[[FloatArray], FloatArray]) -> Affine:
    """The affine from pixels to the UTM zone of the view's centre, fitted on the view's corners (the local ENU
    plane differs from the UTM grid by the grid convergence and scale factor: a rotation and a scale the affine
    holds, with sub-millimetre curvature residuals over a bridge)."""
    from pyproj import Transformer

    w, h = frame.width_px, frame.height_px
    uv = np.array([[0, 0], [w, 0], [0, h], [w, h]], float)
    enu = frame.origin + frame.gsd_m * (uv[:, :1] * frame.right + uv[:, 1:] * frame.down)
    geo = enu_to_geodetic(enu)
    lat, lon = float(geo[:, 0].mean()), float(geo[:, 1].mean())
    epsg = utm_epsg(lat, lon)
    e, n = Transformer.from_crs("EPSG:4326", f"EPSG:{epsg}", always_xy=True).transform(geo[:, 1], geo[:, 0])
    a = np.column_stack([np.ones(4), uv])
    (c, aa, b), *_ = np.linalg.lstsq(a, np.asarray(e), rcond=None)
    (f, d, ee), *_ = np.linalg.lstsq(a, np.asarray(n), rcond=None)
    return Affine(float(aa), float(b), float(c), float(d), float(ee), float(f), f"EPSG:{epsg}")


def png(rgba: NDArray[np.uint8]) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(rgba, "RGBA" if rgba.shape[2] == 4 else "RGB").save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def depth_tiff(depth: NDArray[np.float32]) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(depth, np.float32), "F").save(buf, format="TIFF", compression="tiff_deflate")
    return buf.getvalue()


def geotiff(rgba: NDArray[np.uint8], affine: Affine) -> bytes:
    """An RGBA GeoTIFF: pixel-is-area raster, ModelTransformationTag from `affine`, projected CRS by EPSG."""
    epsg = int(affine.crs.split(":")[1])
    ifd = TiffImagePlugin.ImageFileDirectory_v2()
    ifd[TAG_MODEL_TRANSFORMATION] = (affine.a, affine.b, 0.0, affine.c, affine.d, affine.e, 0.0, affine.f,
                                     0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    ifd.tagtype[TAG_MODEL_TRANSFORMATION] = TiffTags.DOUBLE
    # GeoKey directory: version 1.1.0, 4 keys: GTModelType projected, GTRasterType pixel-is-area,
    # ProjectedCSType EPSG, ProjLinearUnits metre.
    keys = (1, 1, 0, 4, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, epsg, 3076, 0, 1, 9001)
    ifd[TAG_GEO_KEY_DIRECTORY] = keys
    ifd.tagtype[TAG_GEO_KEY_DIRECTORY] = TiffTags.SHORT
    buf = io.BytesIO()
    Image.fromarray(rgba, "RGBA").save(buf, format="TIFF", tiffinfo=ifd, compression="tiff_deflate")
    return buf.getvalue()
