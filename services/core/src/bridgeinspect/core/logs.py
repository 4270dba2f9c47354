"""Structured JSON logs that carry the tenant, inspection and operation a line belongs to."""

from __future__ import annotations

import contextlib
import contextvars
import json
import logging
import sys
import time
from collections.abc import Iterator

tenant_var: contextvars.ContextVar[str] = contextvars.ContextVar("tenant", default="")
inspection_var: contextvars.ContextVar[str] = contextvars.ContextVar("inspection", default="")
operation_var: contextvars.ContextVar[str] = contextvars.ContextVar("operation", default="")


class JsonFormatter(logging.Formatter):
    """One JSON object per line: time, level, service, logger, message, ids and extra fields."""

    def __init__(self, service: str, instance: str) -> None:
        super().__init__()
        self.service = service
        self.instance = instance

    def format(self, record: logging.LogRecord) -> str:
        entry: dict[str, object] = {
            "time": time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(record.created))
            + f".{int(record.msecs):03d}Z",
            "level": record.levelname,
            "service": self.service,
            "instance": self.instance,
            "logger": record.name,
            "message": record.getMessage(),
        }
        for key, var in (("tenant", tenant_var), ("inspection", inspection_var), ("operation", operation_var)):
            value = getattr(record, key, None) or var.get()
            if value:
                entry[key] = value
        fields = getattr(record, "fields", None)
        if isinstance(fields, dict):
            entry.update(fields)
        if record.exc_info:
            entry["exception"] = self.formatException(record.exc_info)
        return json.dumps(entry, default=str)


def configure_logging(service: str, instance: str, level: str = "INFO") -> None:
    """Send every logger's output to stderr as JSON lines."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(JsonFormatter(service, instance))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)
    for noisy in ("urllib3", "zenoh"):
        logging.getLogger(noisy).setLevel("WARNING")


def split_inspection(inspection: str) -> str:
    """Tenant id of an inspection resource name, or '' when the name is empty or malformed."""
    parts = inspection.split("/")
    return parts[1] if len(parts) >= 2 and parts[0] == "tenants" else ""


@contextlib.contextmanager
def log_context(*, inspection: str = "", operation: str = "", tenant: str = "") -> Iterator[None]:
    """Attach ids to every log line written inside the block (and in threads started from it)."""
    tokens = [
        tenant_var.set(tenant or split_inspection(inspection) or tenant_var.get()),
        inspection_var.set(inspection or inspection_var.get()),
        operation_var.set(operation or operation_var.get()),
    ]
    try:
        yield
    finally:
        for var, token in zip((tenant_var, inspection_var, operation_var), tokens, strict=True):
            var.reset(token)
