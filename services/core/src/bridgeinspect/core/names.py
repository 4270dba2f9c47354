"""Resource names (AIP-122) and Zenoh key expressions (the event scheme)."""

from __future__ import annotations

import re
from dataclasses import dataclass

# AIP-122 resource ids: lower-case letters, digits and hyphens, starting with a letter, at most 63 long.
RESOURCE_ID = re.compile(r"^[a-z][a-z0-9-]{0,62}$")
NO_SCOPE = "_"
EVENT_ROOT = "bridgeinspect/v1"


def valid_id(value: str) -> bool:
    """True when `value` is a valid resource id."""
    return bool(RESOURCE_ID.fullmatch(value)) and not value.endswith("-")


ID_RULE = "must be 1-63 characters of [a-z0-9-], starting with a letter and not ending with '-' (AIP-122)"


def parse_name(name: str, collections: tuple[str, ...], *, free_last: bool = False) -> dict[str, str]:
    """Split `name` (e.g. "tenants/t/bridges/b") into {collection: id}, checking the AIP-122 grammar.

    `collections` is the pattern's collection ids in order; every id segment must be a valid resource id,
    except the last one when `free_last` (its owner checks it, e.g. the gateway's artifact ids). Raises
    ValueError naming the rule the name breaks, before the name can reach storage.
    """
    expected = "/".join(f"{c}/{{{c.removesuffix('s')}}}" for c in collections)
    if len(name) > 2048:
        raise ValueError(f"must be at most 2048 characters, in the form {expected}")
    parts = name.split("/")
    if len(parts) != 2 * len(collections) or any(parts[2 * i] != c for i, c in enumerate(collections)):
        raise ValueError(f"must be {expected}")
    out: dict[str, str] = {}
    for i, collection in enumerate(collections):
        value = parts[2 * i + 1]
        last = i == len(collections) - 1
        if not (free_last and last) and not valid_id(value):
            raise ValueError(f"{collection.removesuffix('s')} id {value[:80]!r} {ID_RULE}")
        out[collection] = value
    return out


@dataclass(frozen=True)
class InspectionName:
    """tenants/{tenant}/bridges/{bridge}/inspections/{inspection}."""

    tenant: str
    bridge: str
    inspection: str

    def __str__(self) -> str:
        return f"tenants/{self.tenant}/bridges/{self.bridge}/inspections/{self.inspection}"

    @property
    def bridge_name(self) -> str:
        return f"tenants/{self.tenant}/bridges/{self.bridge}"

    @property
    def storage_prefix(self) -> str:
        """Object-store prefix that holds every artifact of this inspection."""
        return f"{self}/"

    @classmethod
    def parse(cls, name: str) -> InspectionName:
        """Parse a resource name; raise ValueError naming the rule it breaks."""
        parts = name.split("/")
        if len(parts) != 6 or parts[0] != "tenants" or parts[2] != "bridges" or parts[4] != "inspections":
            raise ValueError("must be tenants/{tenant}/bridges/{bridge}/inspections/{inspection}")
        for label, value in (("tenant", parts[1]), ("bridge", parts[3]), ("inspection", parts[5])):
            if not valid_id(value):
                raise ValueError(f"{label} id {value!r} must match {RESOURCE_ID.pattern} (AIP-122)")
        return cls(parts[1], parts[3], parts[5])


def event_key(*, service: str, event: str, inspection: str = "") -> str:
    """Key expression an event is published on.

    bridgeinspect/v1/{tenant}/bridges/{bridge}/inspections/{inspection}/{service}/{event}; "_" stands for
    tenant, bridge and inspection when the work belongs to none.
    """
    if inspection:
        name = InspectionName.parse(inspection)
        return f"{EVENT_ROOT}/{name}/{service}/{event}"
    return f"{EVENT_ROOT}/tenants/{NO_SCOPE}/bridges/{NO_SCOPE}/inspections/{NO_SCOPE}/{service}/{event}"


def inspection_events(inspection: str) -> str:
    """Key expression matching every event of one inspection."""
    return f"{EVENT_ROOT}/{InspectionName.parse(inspection)}/**"


def tenant_events(tenant: str) -> str:
    """Key expression matching every event of one tenant."""
    if not valid_id(tenant):
        raise ValueError(f"tenant id {tenant!r} must match {RESOURCE_ID.pattern}")
    return f"{EVENT_ROOT}/tenants/{tenant}/**"


ALL_EVENTS = f"{EVENT_ROOT}/**"


def liveliness_key(service: str, instance: str) -> str:
    """Liveliness token key of one running service instance."""
    return f"{EVENT_ROOT}/_services/{service}/{instance}"


LIVELINESS_ALL = f"{EVENT_ROOT}/_services/**"
