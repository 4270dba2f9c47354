"""Gateway configuration (environment variables prefixed BRIDGEINSPECT_)."""

from __future__ import annotations

import os

from pydantic import Field, field_validator, model_validator

from bridgeinspect.core import registry
from bridgeinspect.core.config import ServiceSettings


def _targets_from_environment() -> dict[str, str]:
    """Each registered service's target: its BRIDGEINSPECT_<MODULE>_TARGET variable or the registry default."""
    return {s.name: os.environ.get(s.target_env, "") or s.default_target for s in registry.SERVICES}


# Runs (and viewer tile builds) one gateway process drives at once. Measured on the 2-core machine: see the
# README's Reliability section (runs per hour at 1, 2 and 4 workers under the 20-inspection load).
RUN_WORKERS = 2


class GatewaySettings(ServiceSettings):
    """Settings of the gateway: HTTP front, admin key, and where each service listens."""

    run_workers: int = Field(
        default=RUN_WORKERS, ge=1, le=64,
        description="Runs (and viewer tile builds) this gateway process drives at once: the workers of its "
                    "operation manager; more runs wait PENDING. Set per deployment (the ConfigMap's "
                    "BRIDGEINSPECT_RUN_WORKERS); an explicit BRIDGEINSPECT_OPERATION_WORKERS is honoured when "
                    "this is unset.")

    http_host: str = Field(default="127.0.0.1", description="Address the HTTP API binds to.")
    http_port: int = Field(default=8080, ge=0, le=65535, description="HTTP API port.")
    admin_key: str = Field(
        default="", description="Key that may create tenants (POST /v1/tenants); empty disables the admin API."
    )
    api_key_secret: str = Field(
        default="", description="Server secret that API keys are HMAC-SHA256'd with before storage; empty: a "
                                "random one kept in the bucket (set one from a secret store in production).")
    tenant_rate_limit_per_s: float = Field(
        default=100.0, ge=0, description="API calls a tenant may make per second on one gateway process "
                                         "(token bucket refill); 0 turns the limit off.")
    tenant_rate_burst: int = Field(default=1000, ge=1, description="Calls a tenant may make at once (bucket size).")
    max_tenant_concurrent_runs: int = Field(
        default=20, ge=1, description="Runs a tenant may have pending or running at once.")
    max_tenant_uploads_in_flight: int = Field(
        default=1000, ge=1, description="Uploads a tenant may have still receiving chunks at once.")
    targets: dict[str, str] = Field(
        default_factory=_targets_from_environment, validate_default=True,
        description="host:port of each service by name, from BRIDGEINSPECT_<MODULE>_TARGET (e.g. "
                    "BRIDGEINSPECT_QUALITY_SIM_TARGET), else the registry's default port on 127.0.0.1.")
    url_ttl_s: int = Field(default=900, ge=10, le=3600, description="Default presigned URL lifetime.")
    max_upload_bytes: int = Field(default=5 * 1024**3, ge=1, description="Largest single upload.")
    max_tenant_upload_bytes_in_flight: int = Field(
        default=50 * 1024**3, ge=1, description="Most bytes a tenant's uploads still receiving may declare together."
    )
    max_tenant_storage_bytes: int = Field(
        default=1024**4, ge=0, description="Most bytes a tenant may store (committed uploads and run artifacts; "
                                           "uploads still receiving count at their declared size); 0 turns the "
                                           "quota off.")
    upload_expiry_s: int = Field(default=7 * 24 * 3600, ge=60, le=30 * 24 * 3600,
                                 description="Lifetime of an uncommitted upload; then its chunks are deleted.")
    upload_sweep_interval_s: float = Field(default=300.0, ge=0.1, le=86400,
                                           description="How often expired uploads are swept.")

    @model_validator(mode="before")
    @classmethod
    def _run_workers_drive_the_operation_manager(cls, data: object) -> object:
        if not isinstance(data, dict):
            return data
        if data.get("run_workers") is not None:
            return {**data, "operation_workers": data["run_workers"]}
        if data.get("operation_workers") is not None:
            return {**data, "run_workers": data["operation_workers"]}
        return {**data, "operation_workers": RUN_WORKERS}

    @field_validator("targets")
    @classmethod
    def _host_ports(cls, value: dict[str, str]) -> dict[str, str]:
        for name, target in value.items():
            host, _, port = target.rpartition(":")
            if not host or not port.isdigit() or not 0 < int(port) < 65536:
                raise ValueError(f"{registry.entry(name).target_env}={target!r} must be host:port")
        return value

    def target(self, service: str) -> str:
        """Where `service` (a registry name such as "sfm") listens."""
        return self.targets.get(service) or registry.entry(service).default_target
