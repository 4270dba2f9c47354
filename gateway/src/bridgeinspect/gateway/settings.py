"""Gateway configuration (environment variables prefixed BRIDGEINSPECT_)."""

from __future__ import annotations

from pydantic import Field

from bridgeinspect.core.config import ServiceSettings


class GatewaySettings(ServiceSettings):
    """Settings of the gateway: HTTP front, admin key, and where each service listens."""

    http_host: str = Field(default="127.0.0.1", description="Address the HTTP API binds to.")
    http_port: int = Field(default=8080, ge=0, le=65535, description="HTTP API port.")
    admin_key: str = Field(
        default="", description="Key that may create tenants (POST /v1/tenants); empty disables the admin API."
    )
    planner_target: str = Field(default="127.0.0.1:50061")
    quality_sim_target: str = Field(default="127.0.0.1:50062")
    sfm_target: str = Field(default="127.0.0.1:50063")
    detector_target: str = Field(default="127.0.0.1:50064")
    mapper_target: str = Field(default="127.0.0.1:50065")
    bolt_tda_target: str = Field(default="127.0.0.1:50066")
    reporter_target: str = Field(default="127.0.0.1:50067")
    url_ttl_s: int = Field(default=900, ge=10, le=3600, description="Default presigned URL lifetime.")
    max_upload_bytes: int = Field(default=5 * 1024**3, ge=1, description="Largest single upload.")
    max_tenant_upload_bytes_in_flight: int = Field(
        default=50 * 1024**3, ge=1, description="Most bytes a tenant's uploads still receiving may declare together."
    )
    upload_expiry_s: int = Field(default=7 * 24 * 3600, ge=60, le=30 * 24 * 3600,
                                 description="Lifetime of an uncommitted upload; then its chunks are deleted.")
    upload_sweep_interval_s: float = Field(default=300.0, ge=0.1, le=86400,
                                           description="How often expired uploads are swept.")

    def target(self, service: str) -> str:
        return str(getattr(self, f"{service.replace('-', '_')}_target"))
