"""Tenant A's data (every kind of resource, each carrying a marker string) and tenant B, an attacker with a
valid key of its own, on an in-process gateway; the counts file every security test adds its figures to."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from tests.contract.gateway_helpers import jpeg_bytes
from tests.security.conftest import Gateway

MARKERS = ("MARKER-bridge-a", "MARKER-inspection-a", "MARKER-pin-a", "marker-photo-a.jpg", "MARKER-label-a")
COUNTS = "BRIDGEINSPECT_SECURITY_COUNTS"


@dataclass
class World:
    """A's resource names by kind, the path values of A's resources, B's key and tenant."""

    tenant_a: str
    key_a: str
    tenant_b: str
    key_b: str
    names: dict[str, str]
    values: dict[str, str]
    markers: tuple[str, ...] = MARKERS
    secrets: list[str] = field(default_factory=list)

    def leaks(self, text: str, sent: str = "") -> bool:
        """Whether a response shows any of A's data that the caller did not itself send (`sent`)."""
        return any(m in text and m not in sent for m in (*self.markers, *self.secrets))


def build_world(g: Gateway, tenant_a: str = "tenant-a", tenant_b: str = "tenant-b") -> World:
    key_a, key_b = g.new_tenant(tenant_a), g.new_tenant(tenant_b)
    a = g.http(key_a)
    bridge = a.post(f"/v1/tenants/{tenant_a}/bridges", params={"bridge_id": "br-a"},
                    json={"display_name": MARKERS[0], "labels": {"owner": MARKERS[4].lower()}}).json()["name"]
    inspection = a.post(f"/v1/{bridge}/inspections", params={"inspection_id": "in-a"},
                        json={"display_name": MARKERS[1]}).json()["name"]
    data = jpeg_bytes(64, 48, seed=3)
    spec = {"file_name": MARKERS[3], "size_bytes": str(len(data)), "sha256": hashlib.sha256(data).hexdigest(),
            "media_type": "image/jpeg"}
    done = a.post(f"/v1/{inspection}/uploads", params={"upload_id": "up-done"}, json=spec).json()
    assert a.put(f"/v1/{done['name']}/chunks/0", content=data).status_code == 200
    assert a.post(f"/v1/{done['name']}:commit").status_code == 200
    pending = a.post(f"/v1/{inspection}/uploads", params={"upload_id": "up-open"},
                     json=spec | {"file_name": "second-" + MARKERS[3]}).json()
    (artifact,) = a.get(f"/v1/{inspection}/artifacts").json()["artifacts"]
    started = a.post(f"/v1/{inspection}/runs", params={"run_id": "run-a"},
                     json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}}).json()
    pin = a.post(f"/v1/{inspection}/pins", params={"pin_id": "pin-a"},
                 json={"position_enu": {"x": 1, "y": 2, "z": 3}, "note": MARKERS[2]}).json()
    key_id = a.get(f"/v1/tenants/{tenant_a}/apiKeys").json()["api_keys"][0]["key_id"]
    names = {"tenant": f"tenants/{tenant_a}", "bridge": bridge, "inspection": inspection,
             "upload": pending["name"], "committed_upload": done["name"], "artifact": artifact["name"],
             "run": started["run"]["name"], "operation": started["operation"], "pin": pin["name"],
             "api_key": f"tenants/{tenant_a}/apiKeys/{key_id}"}
    values = {"tenant": tenant_a, "bridge": "br-a", "inspection": "in-a", "upload": "up-open", "index": "0",
              "run": "run-a", "artifact": artifact["name"].rsplit("/", 1)[1], "pin": "pin-a", "key_id": key_id,
              "layer": "cameras", "node": "r", "image_id": "a"}
    return World(tenant_a, key_a, tenant_b, key_b, names, values,
                 secrets=[key_a, hashlib.sha256(data).hexdigest(), started["operation"]])


def record(kind: str, **counts: int) -> None:
    """Add a test's figures to the counts file named by $BRIDGEINSPECT_SECURITY_COUNTS (summary.py reads it)."""
    path = os.environ.get(COUNTS)
    if path:
        with Path(path).open("a") as f:
            f.write(json.dumps({"kind": kind, **counts}) + "\n")
