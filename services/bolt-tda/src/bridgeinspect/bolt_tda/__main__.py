"""`python -m bridgeinspect.bolt_tda`: serve, or call an RPC from the command line (see --help)."""

from __future__ import annotations

from bridgeinspect.bolt_tda.service import DEFINITION
from bridgeinspect.core.cli import main as cli_main


def main(argv: list[str] | None = None) -> int:
    return cli_main(DEFINITION, argv)


if __name__ == "__main__":
    raise SystemExit(main())
