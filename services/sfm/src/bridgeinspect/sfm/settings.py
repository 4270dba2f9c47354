"""sfm settings: the shared ones plus where the sub-models of a split capture are mapped (issue #21)."""

from __future__ import annotations

from pydantic import Field

from bridgeinspect.core.config import ServiceSettings


class SfmSettings(ServiceSettings):
    """sfm settings: the shared ones plus the sub-model dispatch of split-merge."""

    sfm_submodel_target: str = Field(
        default="", description="Where a Reconstruct that splits its capture maps the sub-models: the sfm replicas "
                                "behind one target (dns:///sfm.<namespace>.svc.cluster.local:50063, or "
                                "ipv4:host:port,host:port), called with MapSubmodel; empty: mapped in-process.")
    sfm_submodel_attempts: int = Field(
        default=2, ge=1, le=10, description="Remote starts per sub-model before the coordinator maps it itself.")
    sfm_submodel_poll_s: float = Field(default=1.0, gt=0, le=60, description="How often remote sub-models are polled.")
    sfm_submodel_steal_after_s: float = Field(
        default=5.0, ge=0, le=3600,
        description="A sub-model still queued on a busy replica this long is taken back and mapped by the "
                    "coordinator once it has nothing else to map.")
    sfm_submodel_lost_after_s: float = Field(
        default=60.0, gt=0, le=3600,
        description="A peer unreachable this long counts as a failed attempt of the sub-model it maps.")
