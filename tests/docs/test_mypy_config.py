"""mypy resolves `bridgeinspect.*` from every src folder of the workspace (issue #13).

mypy reads `mypy_path` literally (no globs), so a service whose src folder is missing there would have every
import of it seen as Any by the other packages, and its own modules' imports of each other too: mypy would pass
while checking far less than it says.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _mypy_config() -> dict[str, object]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]


def test_mypy_path_lists_every_src_folder() -> None:
    listed = set(_mypy_config()["mypy_path"])
    src = {p.relative_to(ROOT).as_posix() for p in ROOT.glob("services/*/src") if p.is_dir()}
    src |= {"gateway/src", "proto/python/src"}
    assert src - listed == set(), "add these to [tool.mypy] mypy_path in pyproject.toml"
    assert listed - src == set(), "these [tool.mypy] mypy_path entries are no src folder"
