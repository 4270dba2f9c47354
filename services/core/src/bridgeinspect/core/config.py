"""Service configuration from environment variables, validated once at start-up.

Every service reads one settings class derived from :class:`ServiceSettings`. Variables are prefixed
``BRIDGEINSPECT_`` (for example ``BRIDGEINSPECT_GRPC_PORT``); a bad or missing value stops start-up with a
message that names the variable and the rule it broke.
"""

from __future__ import annotations

import uuid
from pathlib import Path
from typing import Literal, TypeVar

from pydantic import Field, ValidationError, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

ENV_PREFIX = "BRIDGEINSPECT_"


class ConfigError(ValueError):
    """The environment holds an invalid configuration; the process prints it and exits with status 2."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class ServiceSettings(BaseSettings):
    """Settings shared by every service process."""

    model_config = SettingsConfigDict(env_prefix=ENV_PREFIX, extra="ignore", frozen=True)

    service_name: str = Field(default="service", description="Service name used in logs, metrics and events.")
    instance_id: str = Field(
        default_factory=lambda: uuid.uuid4().hex[:12],
        description="Id of this running instance; random per process unless set.",
    )
    grpc_host: str = Field(default="127.0.0.1", description="Address the gRPC server binds to.")
    grpc_port: int = Field(default=50051, ge=0, le=65535, description="gRPC port; 0 picks a free port.")
    metrics_port: int = Field(default=9100, ge=0, le=65535, description="Prometheus /metrics port; 0 = free.")
    grpc_workers: int = Field(default=16, ge=1, le=1024, description="Threads serving RPCs.")
    operation_workers: int = Field(default=2, ge=1, le=256, description="Threads running long operations.")
    max_message_bytes: int = Field(
        default=16 * 1024 * 1024, ge=1024, le=1024 * 1024 * 1024, description="Largest gRPC message."
    )
    shutdown_grace_s: float = Field(default=20.0, ge=0, le=3600, description="Grace for in-flight calls.")
    takeover_interval_s: float = Field(
        default=5.0, ge=0.2, le=300,
        description="Heartbeat and takeover scan interval: a dead replica's operations move to a live one within "
                    "about 15 s + this (core.takeover).")

    tls_cert_file: Path | None = Field(default=None, description="PEM server certificate; enables TLS.")
    tls_key_file: Path | None = Field(default=None, description="PEM private key for tls_cert_file.")
    tls_client_ca_file: Path | None = Field(default=None, description="PEM CA; when set, clients need certs.")
    outbound_tls_ca_file: Path | None = Field(
        default=None, description="PEM CA of the services this process calls; enables TLS on its outbound calls.")
    outbound_tls_cert_file: Path | None = Field(
        default=None, description="PEM client certificate this process presents on outbound calls (mTLS).")
    outbound_tls_key_file: Path | None = Field(default=None, description="PEM key of outbound_tls_cert_file.")

    s3_endpoint: str = Field(default="127.0.0.1:9000", description="MinIO host:port.")
    s3_access_key: str = Field(default="minioadmin", min_length=3)
    s3_secret_key: str = Field(default="minioadmin", min_length=8)
    s3_secure: bool = Field(default=False, description="Use HTTPS to reach MinIO.")
    s3_bucket: str = Field(default="bridgeinspect", min_length=3, max_length=63, pattern=r"^[a-z0-9][a-z0-9.-]+$")
    s3_region: str = Field(default="us-east-1")
    s3_outage_s: float = Field(default=60.0, ge=0, le=3600,
                               description="How long a store call waits out an unreachable or starting store.")

    zenoh_mode: Literal["client", "peer"] = Field(default="client", description="Zenoh session mode.")
    zenoh_connect: str = Field(
        default="tcp/127.0.0.1:7447", description="Comma-separated Zenoh endpoints to connect to."
    )
    zenoh_listen: str = Field(default="", description="Comma-separated Zenoh endpoints to listen on (peer).")
    zenoh_multicast_scouting: bool = Field(default=False, description="Multicast scouting; off by default.")

    log_level: Literal["DEBUG", "INFO", "WARNING", "ERROR"] = Field(default="INFO")
    work_dir: Path = Field(default=Path("/tmp/bridgeinspect"), description="Scratch space for operations.")

    @field_validator("zenoh_connect", "zenoh_listen")
    @classmethod
    def _endpoints(cls, value: str) -> str:
        for endpoint in filter(None, (v.strip() for v in value.split(","))):
            proto, _, address = endpoint.partition("/")
            if proto not in {"tcp", "udp", "tls", "quic", "unixsock-stream", "ws"} or not address:
                raise ValueError(f"endpoint {endpoint!r} must look like tcp/host:port")
        return value

    @field_validator("tls_key_file")
    @classmethod
    def _key_with_cert(cls, value: Path | None, info: object) -> Path | None:
        data = getattr(info, "data", {})
        if value is not None and data.get("tls_cert_file") is None:
            raise ValueError("tls_key_file needs tls_cert_file")
        return value

    @field_validator("outbound_tls_key_file")
    @classmethod
    def _outbound_pair(cls, value: Path | None, info: object) -> Path | None:
        data = getattr(info, "data", {})
        if (value is None) != (data.get("outbound_tls_cert_file") is None):
            raise ValueError("outbound_tls_cert_file and outbound_tls_key_file go together")
        return value

    def endpoints(self, which: Literal["connect", "listen"]) -> list[str]:
        raw = self.zenoh_connect if which == "connect" else self.zenoh_listen
        return [v.strip() for v in raw.split(",") if v.strip()]


SettingsT = TypeVar("SettingsT", bound=ServiceSettings)


def load_settings(cls: type[SettingsT], **overrides: object) -> SettingsT:
    """Read `cls` from the environment (overrides win); raise ConfigError naming each bad variable."""
    try:
        return cls(**overrides)  # type: ignore[arg-type]
    except ValidationError as exc:
        lines = []
        for err in exc.errors():
            field = ".".join(str(p) for p in err["loc"]) or "?"
            lines.append(f"  {ENV_PREFIX}{field.upper()}: {err['msg']} (got {err.get('input')!r})")
        raise ConfigError("invalid configuration:\n" + "\n".join(lines)) from None
