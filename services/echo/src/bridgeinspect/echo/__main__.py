"""`python -m bridgeinspect.echo`: serve, or call an RPC from the command line (see --help)."""

from __future__ import annotations

from bridgeinspect.core.cli import main as cli_main
from bridgeinspect.echo.service import DEFINITION


def main(argv: list[str] | None = None) -> int:
    return cli_main(DEFINITION, argv)


if __name__ == "__main__":
    raise SystemExit(main())
