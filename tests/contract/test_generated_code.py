"""The committed Python code under proto/python/src is exactly what proto/generate.py makes now."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[2]


def _load_generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("proto_generate", ROOT / "proto" / "generate.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_generated_code_is_not_stale(tmp_path: Path) -> None:
    gen = _load_generator()
    gen.generate(tmp_path)
    fresh = {p.relative_to(tmp_path): p.read_bytes() for p in (tmp_path / "bridgeinspect").rglob("*") if p.is_file()}
    committed_root = ROOT / "proto" / "python" / "src"
    committed = {
        p.relative_to(committed_root): p.read_bytes()
        for p in (committed_root / "bridgeinspect").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }
    assert set(fresh) == set(committed), "run `make protos`: generated files differ in name"
    stale = sorted(str(k) for k in fresh if fresh[k] != committed[k])
    assert not stale, f"run `make protos`: stale generated files {stale}"


def test_every_service_has_a_versioned_contract() -> None:
    services = ["planner", "quality_sim", "sfm", "detector", "mapper", "bolt_tda", "reporter", "gateway"]
    for name in services:
        assert (ROOT / "proto" / "bridgeinspect" / name / "v1" / f"{name}.proto").is_file(), name
