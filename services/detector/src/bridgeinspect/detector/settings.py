"""detector settings: the shared runtime's plus the image and inference limits (BRIDGEINSPECT_* variables)."""

from __future__ import annotations

from pydantic import Field

from bridgeinspect.core.config import ServiceSettings

from .images import DEFAULT_MAX_PIXELS


class DetectorSettings(ServiceSettings):
    """BRIDGEINSPECT_DETECTOR_MAX_IMAGE_PIXELS, BRIDGEINSPECT_DETECTOR_INTRA_OP_THREADS."""

    detector_max_image_pixels: int = Field(default=DEFAULT_MAX_PIXELS, gt=0,
                                           description="largest width x height decoded; larger headers are refused")
    detector_intra_op_threads: int = Field(default=0, ge=0,
                                           description="onnxruntime threads per graph; 0: one per core")
