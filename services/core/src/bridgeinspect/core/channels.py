"""Channels to other services: plaintext on a trusted loopback, mutual TLS in the stack's secure mode.

A process that calls other services (the gateway; the planner calling quality-sim) sets the outbound_tls_*
settings: the CA that signed the services' server certificates and this process's own client certificate.
The services then accept only client certificates signed by their tls_client_ca_file, which in the local
stack's secure mode signs the callers' certificates alone (not the services' own), so no other party, not
even a service, can call them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import grpc

from bridgeinspect.core.config import ServiceSettings


def outbound_credentials(settings: ServiceSettings) -> grpc.ChannelCredentials | None:
    """Client credentials for calls this process makes, or None for plaintext."""
    if settings.outbound_tls_ca_file is None:
        return None
    key = settings.outbound_tls_key_file.read_bytes() if settings.outbound_tls_key_file else None
    cert = settings.outbound_tls_cert_file.read_bytes() if settings.outbound_tls_cert_file else None
    return grpc.ssl_channel_credentials(root_certificates=settings.outbound_tls_ca_file.read_bytes(),
                                        private_key=key, certificate_chain=cert)


def open_channel(target: str, settings: ServiceSettings, options: Sequence[tuple[str, Any]] = ()) -> grpc.Channel:
    """A channel to `target` ("host:port") with this process's outbound TLS, if any."""
    creds = outbound_credentials(settings)
    if creds is None:
        return grpc.insecure_channel(target, options=list(options))
    return grpc.secure_channel(target, creds, options=list(options))
