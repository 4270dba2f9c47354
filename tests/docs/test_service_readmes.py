"""Every service's README follows the one template (services/README.template.md) and lists exactly the RPCs of
its contract and the event keys it publishes, so a README cannot drift from the code (issue #13).

The RPCs come from the proto descriptors of the gRPC services each ServiceDefinition serves; the events from
the code: core's OperationManager and OperationContext publish `operation` and `artifact` under the service's
name for every service that registers an operation, and a service's own `publish_event(service="...",
event="...")` calls add the rest (found by reading its source, not by a list kept here).
"""

from __future__ import annotations

import ast
import importlib
import re
import tomllib
from pathlib import Path

import pytest
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import descriptor_pool

from bridgeinspect.common.v1 import operations_pb2
from bridgeinspect.core import registry
from bridgeinspect.core.names import EVENT_ROOT

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "services" / "README.template.md"
SCOPE = "tenants/{tenant}/bridges/{bridge}/inspections/{inspection}"
NAMES = [s.name for s in (*registry.SERVICES, registry.GATEWAY)]
# core is no service of its own: it serves the operation services on every service's port.
OPERATION_SERVICES = (lro.DESCRIPTOR.services_by_name["Operations"].full_name,
                      operations_pb2.DESCRIPTOR.services_by_name["OperationWatchService"].full_name)


def folder(name: str) -> Path:
    return ROOT / ("gateway" if name == "gateway" else f"services/{name}")


def package(name: str) -> Path:
    module = "core" if name == "core" else registry.entry(name).module
    return folder(name) / "src" / "bridgeinspect" / module


def template_sections() -> list[str]:
    return re.findall(r"^## .+$", TEMPLATE.read_text(encoding="utf-8"), re.M)


def section(text: str, heading: str) -> str:
    start = next((m.end() for m in re.finditer(rf"^{re.escape(heading)}\b.*$", text, re.M)), None)
    assert start is not None, f"no {heading!r} section"
    nxt = re.search(r"^## ", text[start:], re.M)
    return text[start:start + nxt.start()] if nxt else text[start:]


def first_table(text: str) -> str:
    """The section's first Markdown table (later ones list options, not RPCs)."""
    lines = text.splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith("|")), len(lines))
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    return "\n".join(lines[start:end])


def methods(full_names: tuple[str, ...] | list[str]) -> set[str]:
    pool = descriptor_pool.Default()
    return {m.name for full in full_names for m in pool.FindServiceByName(full).methods}


def contract_rpcs(name: str) -> set[str]:
    """Methods of the gRPC services the service's definition serves (core: the operation services)."""
    if name == "core":
        return methods(OPERATION_SERVICES)
    definition = importlib.import_module(f"bridgeinspect.{registry.entry(name).module}.service").DEFINITION
    return methods(definition.grpc_services)


def _calls(path: Path) -> list[ast.Call]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)]


def _callee(call: ast.Call) -> str:
    f = call.func
    return f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""


def _keyword(call: ast.Call, key: str) -> ast.expr | None:
    return next((k.value for k in call.keywords if k.arg == key), None)


def published_events(name: str) -> set[str]:
    """Event names the service publishes under its own name, read from its source and core's."""
    own = [c for p in package(name).rglob("*.py") for c in _calls(p)]
    events: set[str] = set()
    if any(_callee(c) == "OperationSpec" for c in own):
        core = [c for p in package("core").rglob("*.py") for c in _calls(p) if _callee(c) == "publish_event"]
        # core publishes under the service it runs in (service=self.service)
        events |= {e.value for c in core if isinstance(e := _keyword(c, "event"), ast.Constant)
                   and isinstance(_keyword(c, "service"), ast.Attribute)}
    for c in own:
        service, event = _keyword(c, "service"), _keyword(c, "event")
        if _callee(c) == "publish_event" and isinstance(service, ast.Constant) and service.value == name:
            assert isinstance(event, ast.Constant), f"{name}: an event name that is not a literal"
            events.add(event.value)
    return events


def listed_keys(text: str) -> set[str]:
    """Keys named in the Events section (subscription patterns with `**` are not keys anything publishes on)."""
    keys = re.findall(rf"`({re.escape(EVENT_ROOT)}/[^`]+)`", section(text, "## Events"))
    return {k for k in keys if "**" not in k}


@pytest.mark.parametrize("name", [*NAMES, "core"])
def test_readme_follows_the_template_and_matches_the_contract(name: str) -> None:
    text = (folder(name) / "README.md").read_text(encoding="utf-8")
    assert re.match(rf"# {re.escape(name)}( — .+)?\n", text), "the title is the service's registry name"
    headings = template_sections()
    positions = [text.find(f"\n{h}\n") for h in headings]
    assert all(p > 0 for p in positions), [h for h, p in zip(headings, positions, strict=True) if p < 0]
    assert positions == sorted(positions), "sections out of the template's order"

    rows = re.findall(r"^\|\s*`([A-Za-z]+)`\s*\|", first_table(section(text, "## RPCs")), re.M)
    assert len(rows) == len(set(rows)), "an RPC listed twice"
    assert set(rows) == contract_rpcs(name), "the RPC table must list exactly the contract's methods"

    service = "{service}" if name == "core" else name
    events = {"operation", "artifact"} if name == "core" else published_events(name)
    published = {f"{EVENT_ROOT}/{SCOPE}/{service}/{e}" for e in events}
    liveliness = f"{EVENT_ROOT}/_services/{service}/{{instance}}"
    keys = listed_keys(text)
    assert keys == published | {liveliness}, f"event keys: listed {sorted(keys)}, published {sorted(published)}"


def test_every_service_publishes_operation_and_artifact_events() -> None:
    """The event reader above finds core's events (a change there would otherwise empty every expectation)."""
    assert all({"operation", "artifact"} <= published_events(n) for n in NAMES)
    assert {"upload", "run"} <= published_events("gateway")


def test_ruff_exempts_rpc_names_only_where_servicers_define_them() -> None:
    """pep8-naming is off (N802) only in the servicer modules (and tests with a fake peer), and every CamelCase method defined there is an RPC
    of the contract; elsewhere it exempts only the few names it explains."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    lint = config["tool"]["ruff"]["lint"]
    assert set(lint["pep8-naming"]["extend-ignore-names"]) == {"Check", "K", "showPage"}
    patterns = [p for p, rules in lint["per-file-ignores"].items() if "N802" in rules]
    files = sorted({f for p in patterns for f in ROOT.glob(p)})
    # servicers, and tests whose fake peers serve the contract's RPCs
    assert files and all(f.name in ("service.py", "operation_api.py", "grpc_api.py") or f.name.startswith("test_")
                         for f in files), patterns
    pool = descriptor_pool.Default()
    for s in (*registry.SERVICES, registry.GATEWAY):
        importlib.import_module(f"bridgeinspect.{s.module}.service")
    protos = [p.relative_to(ROOT / "proto").as_posix() for p in (ROOT / "proto" / "bridgeinspect").rglob("*.proto")]
    rpcs = methods([s.full_name for f in protos for s in pool.FindFileByName(f).services_by_name.values()])
    rpcs |= methods(OPERATION_SERVICES)
    for f in files:
        tree = ast.parse(f.read_text(encoding="utf-8"))
        camel = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
                 and n.name[:1].isupper()}
        assert camel <= rpcs, f"{f.relative_to(ROOT)}: {sorted(camel - rpcs)} are not RPCs of the contract"
